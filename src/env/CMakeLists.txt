# env: sources are globbed (the flight task's stages live in flight/); the area's owner replaces
# this with an explicit list when it grows.
file(GLOB HYPERRL_env_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/flight/*.cpp)
add_library(hyperrl_env STATIC ${HYPERRL_env_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_env PUBLIC hyperrl_sim)   # plain C++: env never sees torch
target_compile_options(hyperrl_env PRIVATE ${HYPERRL_SIMD_FLAGS})
# The autopilot's design (Eigen's complex LU and eigen solvers) trips GCC 12's
# -Wmaybe-uninitialized inside avx512fintrin.h under -march=native: a false positive in the
# compiler's own intrinsics header, not in our code.
set_source_files_properties(autopilot_design.cpp autopilot_analysis.cpp PROPERTIES COMPILE_OPTIONS
                            "-Wno-maybe-uninitialized")
