# sim: batched 6-DOF fixed-wing simulator, trim. Plain C++ double + Eigen; never torch.
file(GLOB HYPERRL_sim_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hyperrl_sim STATIC ${HYPERRL_sim_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_sim PUBLIC hyperrl_config Eigen3::Eigen)
target_compile_options(hyperrl_sim PRIVATE ${HYPERRL_SIMD_FLAGS})
