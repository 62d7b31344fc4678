# nn: policies and critics in torch::nn, their plain-C++ snapshot, fast forward and analysis.
add_library(hyperrl_nn STATIC
  actor_critic.cpp   # torch: actor-critics, Gaussian, weight files
  torchscript_file.cpp  # torch: checked loading of TorchScript files
  layers.cpp         # torch: SnLinear, HyperTrunk, MainNet
  model_config.cpp   # plain: model: section, counts, FLOPs
  snapshot.cpp       # plain: reference forward of a weight snapshot
  analysis.cpp       # ATen (double SVD): Lipschitz bound
  fast_actor.cpp     # plain, SIMD flags: hand-written forward
  fused.cpp          # torch (ATen GEMMs): fused forward + backward for the PPO update
  fused_kernels.cpp  # plain, SIMD flags: its elementwise parts
)
target_link_libraries(hyperrl_nn PUBLIC torch hyperrl_config)
hyperrl_torch_pch(hyperrl_nn)
# Plain-C++ TUs skip the torch PCH. The fast forward is compiled for this CPU (HYPERRL_SIMD_FLAGS);
# it uses no Eigen and exposes no vector types, so no CPU-specific code crosses its boundary. FMA contraction
# stays off (as in HYPERRL_SIMD_FLAGS): with it, GCC contracted the 4-row and 1-row kernels
# differently and a row's action depended on the batch size (last-bit differences; tested).
set_source_files_properties(model_config.cpp snapshot.cpp fast_actor.cpp fused_kernels.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
set(HYPERRL_FAST_ACTOR_FLAGS ${HYPERRL_SIMD_FLAGS} -O3 -ffp-contract=off)
if(HYPERRL_NATIVE)
  # GCC 12's tuning for this CPU prefers 128-bit vectors; the 4-row x 32-output register blocks want
  # full-width ones (as sim/batch.cpp).
  list(APPEND HYPERRL_FAST_ACTOR_FLAGS -mprefer-vector-width=512)
endif()
set_source_files_properties(fast_actor.cpp fused_kernels.cpp PROPERTIES COMPILE_OPTIONS
                            "${HYPERRL_FAST_ACTOR_FLAGS}")
