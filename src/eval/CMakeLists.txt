# eval: protocols, metrics and reports. Links env, nn and core only (no rl, no export).
# hyperrl_metrics is the plain-C++ part (no torch), which the Python module links as well.
add_library(hyperrl_metrics STATIC
  metrics.cpp    # per-episode metrics, Table I, Fig. 2 data
  stats.cpp      # crossed seeds x episodes bootstrap, paired differences, verdicts
  study.cpp      # Table I with intervals, paired differences, the paper's claims
)
target_link_libraries(hyperrl_metrics PUBLIC hyperrl_env hyperrl_core)
add_library(hyperrl_eval STATIC
  protocol.cpp   # torch: policies (weights, TorchScript) flying fixed episode sets, traces
  report.cpp     # torch: Tables II-IV and Lipschitz bounds from run directories
)
target_link_libraries(hyperrl_eval PUBLIC hyperrl_metrics hyperrl_env hyperrl_nn hyperrl_export hyperrl_core)
hyperrl_torch_pch(hyperrl_eval)
