# rl: sources are globbed; the area's owner replaces this with an explicit list when it grows.
file(GLOB HYPERRL_rl_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hyperrl_rl STATIC ${HYPERRL_rl_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_rl PUBLIC hyperrl_nn hyperrl_env)
hyperrl_torch_pch(hyperrl_rl)
