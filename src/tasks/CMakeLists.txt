# tasks: the front end of a run, shared by the CLI, the Python module and the tests: the experiment
# file (tasks::ExperimentConfig), the task registry that builds a run's environments and Trainer
# from it (run.task), and the experiment files compiled into the library.
add_library(hyperrl_tasks STATIC registry.cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp)
target_link_libraries(hyperrl_tasks PUBLIC hyperrl_rl hyperrl_env)

# Embed experiments/quick.yaml and pendulum.yaml (re-generated whenever they change).
file(READ ${PROJECT_SOURCE_DIR}/experiments/quick.yaml HYPERRL_QUICK_YAML)
file(READ ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml HYPERRL_PENDULUM_YAML)
configure_file(embedded_experiments.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/experiments/quick.yaml ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml)
