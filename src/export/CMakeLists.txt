# export: TorchScript and plain-weights artefacts for deployment.
file(GLOB HYPERRL_export_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hyperrl_export STATIC ${HYPERRL_export_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_export PUBLIC hyperrl_nn)
hyperrl_torch_pch(hyperrl_export)
