# eval: protocols, metrics and reports. Links env, nn and core only (no rl, no export).
add_library(hyperrl_eval STATIC
  metrics.cpp    # plain: per-episode metrics, Table I, Fig. 2 data
  protocol.cpp   # torch: policies (weights, TorchScript) flying fixed episode sets, traces
  report.cpp     # torch: Tables II-IV and Lipschitz bounds from run directories
  stats.cpp      # plain: crossed seeds x episodes bootstrap, paired differences, verdicts
  study.cpp      # plain: Table I with intervals, paired differences, the paper's claims
)
target_link_libraries(hyperrl_eval PUBLIC hyperrl_env hyperrl_nn hyperrl_core)
hyperrl_torch_pch(hyperrl_eval)
