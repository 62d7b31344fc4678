# The Python module `hyperrl` (docs/python.md): pybind11 over the plain-C++ libraries only, so that
# `import hyperrl` never loads LibTorch. Built into ${CMAKE_BINARY_DIR}/python.
pybind11_add_module(hyperrl_python MODULE NO_EXTRAS module.cpp)   # no LTO (its lto-wrapper warns)
set_target_properties(hyperrl_python PROPERTIES OUTPUT_NAME hyperrl
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python CXX_VISIBILITY_PRESET hidden)
target_link_libraries(hyperrl_python PRIVATE hyperrl_metrics hyperrl_env hyperrl_sim hyperrl_config
                                             hyperrl_core)
install(TARGETS hyperrl_python LIBRARY DESTINATION ${HYPERRL_PYTHON_INSTALL_DIR} COMPONENT python)
