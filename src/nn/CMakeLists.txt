# nn: policies and critics in torch::nn.
file(GLOB HYPERRL_nn_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(hyperrl_nn STATIC ${HYPERRL_nn_SOURCES} ${PROJECT_SOURCE_DIR}/src/core/empty.cpp)
target_link_libraries(hyperrl_nn PUBLIC torch hyperrl_config)
hyperrl_torch_pch(hyperrl_nn)
