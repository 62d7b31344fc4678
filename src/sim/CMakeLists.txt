# sim: batched 6-DOF fixed-wing simulator, trim solver. Plain C++ double + Eigen; never torch.
add_library(hyperrl_sim STATIC aircraft.cpp dynamics.cpp batch.cpp trim.cpp)
target_link_libraries(hyperrl_sim PUBLIC hyperrl_config Eigen3::Eigen)
# Vectorised kernels (docs/build_and_speed.md §1): omp simd + libmvec, no errno, no FMA contraction.
target_compile_options(hyperrl_sim PRIVATE ${HYPERRL_SIMD_FLAGS})
if(HYPERRL_NATIVE)
  # GCC 12 tunes this CPU (znver3 tuning) for 128-bit vectors; the batch kernel wants 8 lanes.
  set_source_files_properties(batch.cpp PROPERTIES COMPILE_OPTIONS "-mprefer-vector-width=512")
endif()
# Relative aircraft paths fall back to $HYPERRL_DATA_DIR, the source tree, then the installed data
# (find_aircraft_file).
set_source_files_properties(aircraft.cpp PROPERTIES COMPILE_DEFINITIONS
    "HYPERRL_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}\";HYPERRL_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/hyperrl\"")
