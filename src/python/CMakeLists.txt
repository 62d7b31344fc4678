# The Python package `hyperrl` (docs/python.md): the extension `hyperrl._hyperrl` (pybind11 over the
# plain-C++ libraries only, so that `import hyperrl` never loads LibTorch) and the pure-Python
# front ends beside it (hyperrl.gym, hyperrl.sb3). Built into ${CMAKE_BINARY_DIR}/python/hyperrl.
set(HYPERRL_PY_PACKAGE ${CMAKE_BINARY_DIR}/python/hyperrl)
pybind11_add_module(hyperrl_python MODULE NO_EXTRAS module.cpp vec_env.cpp common.cpp)  # no LTO
set_target_properties(hyperrl_python PROPERTIES OUTPUT_NAME _hyperrl
                      LIBRARY_OUTPUT_DIRECTORY ${HYPERRL_PY_PACKAGE} CXX_VISIBILITY_PRESET hidden)
target_link_libraries(hyperrl_python PRIVATE hyperrl_metrics hyperrl_env hyperrl_sim hyperrl_config
                                             hyperrl_core)
# the pure-Python files are copied at configure time (an edit re-runs the configure step)
set(HYPERRL_PY_SOURCES hyperrl/__init__.py hyperrl/_front.py hyperrl/gym.py hyperrl/sb3.py)
foreach(f ${HYPERRL_PY_SOURCES})
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()
list(TRANSFORM HYPERRL_PY_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
install(TARGETS hyperrl_python LIBRARY DESTINATION ${HYPERRL_PYTHON_INSTALL_DIR}/hyperrl
        COMPONENT python)
install(FILES ${HYPERRL_PY_SOURCES} DESTINATION ${HYPERRL_PYTHON_INSTALL_DIR}/hyperrl
        COMPONENT python)
