# The `hyperrl` executable: one file per subcommand, on hyperrl_tasks (the experiment config, the
# task registry that builds a run's environments and Trainer from it, and the experiment files
# compiled into the binary).
add_library(hyperrl_tasks STATIC env_registry.cpp memory.cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp)
target_include_directories(hyperrl_tasks PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hyperrl_tasks PUBLIC hyperrl_rl hyperrl_env)

# Embed experiments/quick.yaml and pendulum.yaml (re-generated whenever they change).
file(READ ${PROJECT_SOURCE_DIR}/experiments/quick.yaml HYPERRL_QUICK_YAML)
file(READ ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml HYPERRL_PENDULUM_YAML)
configure_file(embedded_experiments.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/experiments/quick.yaml ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml)

file(GLOB HYPERRL_cli_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM HYPERRL_cli_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/env_registry.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/memory.cpp)
add_executable(hyperrl ${HYPERRL_cli_SOURCES})
target_link_libraries(hyperrl PRIVATE hyperrl_tasks hyperrl_eval hyperrl_export hyperrl_rl hyperrl_env
                                      hyperrl_sim hyperrl_nn hyperrl_config hyperrl_core CLI11::CLI11)
hyperrl_torch_pch(hyperrl)
