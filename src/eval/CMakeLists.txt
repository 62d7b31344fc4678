# eval: sources are globbed; the area's owner replaces this with an explicit list when it grows.
file(GLOB HYPERRL_eval_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hyperrl_eval STATIC ${HYPERRL_eval_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_eval PUBLIC hyperrl_rl hyperrl_export)
hyperrl_torch_pch(hyperrl_eval)
