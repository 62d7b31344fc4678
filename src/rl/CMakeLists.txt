# rl: rollout collection, GAE, the PPO update, the training loop, checkpoints. SB3 PPO semantics.
# Task-agnostic: it sees environments only through env/vec_env.h and reads only the learner's
# config sections (rl/learner_config.h).
add_library(hyperrl_rl STATIC
  ppo_config.cpp   # plain: the ppo: section
  gae.cpp          # plain: GAE and explained variance (float32, SB3's order)
  run_dir.cpp      # plain: config.yaml, progress.csv schema, resume truncation, progress report
  ppo.cpp          # torch: losses, gradient clipping, Adam, epochs/minibatches
  rollout.cpp      # torch: rollout storage and collection, the batched value pass
  train_state.cpp  # torch: checkpoint bytes
  trainer.cpp      # torch: the training loop
)
target_link_libraries(hyperrl_rl PUBLIC hyperrl_nn hyperrl_env)
hyperrl_torch_pch(hyperrl_rl)
set_source_files_properties(ppo_config.cpp gae.cpp run_dir.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
