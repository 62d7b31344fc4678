# config: YAML -> typed structs, validation, overrides. No torch.
add_library(hyperrl_config STATIC config.cpp reader.cpp writer.cpp)
target_link_libraries(hyperrl_config PUBLIC hyperrl_core PRIVATE yaml-cpp)
