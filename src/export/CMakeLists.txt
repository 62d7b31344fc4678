# export: TorchScript and plain-weights artefacts for deployment; flight-task metadata from env + sim.
add_library(hyperrl_export STATIC torchscript.cpp metadata.cpp c_source.cpp)
target_link_libraries(hyperrl_export PUBLIC hyperrl_nn hyperrl_env)
hyperrl_torch_pch(hyperrl_export)
set_source_files_properties(metadata.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
