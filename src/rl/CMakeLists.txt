# rl: rollout collection, GAE, the PPO update, the training loop, checkpoints. SB3 PPO semantics.
# Task-agnostic: it sees environments only through env/vec_env.h and reads only the learner's
# config sections (rl/learner_config.h).
add_library(hyperrl_rl STATIC
  ppo_config.cpp   # plain: the ppo: section
  gae.cpp          # plain: GAE and explained variance (float32, SB3's order)
  run_dir.cpp      # plain: config.yaml, progress.csv schema, resume truncation, progress report
  ppo.cpp          # torch: the PPO loss, gradient clipping, the epoch/minibatch loop
  ppo_parts.cpp    # torch: the fused loss with its gradients, CAPS' terms
  rollout.cpp      # torch: rollout storage and collection, the batched value pass
  train_state.cpp  # torch: checkpoint bytes
  trainer.cpp      # torch: the training loop
  world.cpp        # torch: the data-parallel world (c10d TCPStore + ProcessGroupGloo)
)
target_link_libraries(hyperrl_rl PUBLIC hyperrl_nn hyperrl_env)
# LibTorch ships c10d with Gloo; its headers include Gloo's (libgloo-dev). Without them hyperrl
# builds, and a world of more than one rank is refused with a clear error.
find_path(HYPERRL_GLOO_INCLUDE_DIR gloo/config.h)
if(HYPERRL_GLOO_INCLUDE_DIR)
  set_source_files_properties(world.cpp PROPERTIES
    COMPILE_DEFINITIONS "HYPERRL_WITH_GLOO;USE_DISTRIBUTED;USE_C10D_GLOO"
    SKIP_PRECOMPILE_HEADERS ON)
  if(NOT HYPERRL_GLOO_INCLUDE_DIR STREQUAL "/usr/include")
    set_property(SOURCE world.cpp APPEND PROPERTY INCLUDE_DIRECTORIES "${HYPERRL_GLOO_INCLUDE_DIR}")
  endif()
  message(STATUS "hyperrl: distributed training with c10d Gloo (headers in ${HYPERRL_GLOO_INCLUDE_DIR})")
else()
  message(STATUS "hyperrl: Gloo headers not found (libgloo-dev): distributed training disabled")
endif()
hyperrl_torch_pch(hyperrl_rl)
set_source_files_properties(ppo_config.cpp gae.cpp run_dir.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
