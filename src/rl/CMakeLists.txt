# rl: rollout collection, GAE, the PPO update, the training loop, checkpoints. SB3 PPO semantics.
add_library(hyperrl_rl STATIC
  ppo_config.cpp   # plain: the ppo: section
  gae.cpp          # plain: GAE and explained variance (float32, SB3's order)
  ppo.cpp          # torch: losses, gradient clipping, Adam, epochs/minibatches
  trainer.cpp      # torch: the training loop, run directory, checkpoints, resume
)
target_link_libraries(hyperrl_rl PUBLIC hyperrl_nn hyperrl_env)
hyperrl_torch_pch(hyperrl_rl)
set_source_files_properties(ppo_config.cpp gae.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

# Embed experiments/quick.yaml and pendulum.yaml (re-generated whenever they change).
file(READ ${PROJECT_SOURCE_DIR}/experiments/quick.yaml HYPERRL_QUICK_YAML)
file(READ ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml HYPERRL_PENDULUM_YAML)
configure_file(embedded_experiments.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/experiments/quick.yaml ${PROJECT_SOURCE_DIR}/experiments/pendulum.yaml)
target_sources(hyperrl_rl PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/embedded_experiments.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
