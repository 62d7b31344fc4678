# The `hyperrl` executable: one file per subcommand, on hyperrl_tasks (the experiment file and the
# task registry, src/tasks).
file(GLOB HYPERRL_cli_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(hyperrl ${HYPERRL_cli_SOURCES})
target_link_libraries(hyperrl PRIVATE hyperrl_tasks hyperrl_eval hyperrl_export hyperrl_rl hyperrl_env
                                      hyperrl_sim hyperrl_nn hyperrl_config hyperrl_core CLI11::CLI11)
hyperrl_torch_pch(hyperrl)
