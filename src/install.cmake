# `cmake --install build --prefix P` (docs/cmake_package.md): the libraries with namespaced targets
# (hyperrl::core, hyperrl::config, hyperrl::sim, hyperrl::env, hyperrl::metrics, hyperrl::nn,
# hyperrl::rl, hyperrl::eval, hyperrl::export, hyperrl::tasks) that carry their dependencies, the headers, the
# `hyperrl` binary, the configs, experiments and shipped models under share/hyperrl, the Python
# module, and hyperrlConfig.cmake.
include(CMakePackageConfigHelpers)
set(HYPERRL_EXPORTED core config sim env metrics nn rl eval export tasks)
foreach(area ${HYPERRL_EXPORTED})
  set_target_properties(hyperrl_${area} PROPERTIES EXPORT_NAME ${area})
  add_library(hyperrl::${area} ALIAS hyperrl_${area})
  list(APPEND HYPERRL_EXPORTED_TARGETS hyperrl_${area})
endforeach()
install(TARGETS ${HYPERRL_EXPORTED_TARGETS} EXPORT hyperrlTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
install(TARGETS hyperrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/hyperrl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
        PATTERN "*.in" EXCLUDE)
install(FILES ${CMAKE_BINARY_DIR}/generated/hyperrl/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hyperrl/core COMPONENT dev)
install(DIRECTORY configs experiments models DESTINATION ${CMAKE_INSTALL_DATADIR}/hyperrl)
set(HYPERRL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hyperrl)
install(EXPORT hyperrlTargets NAMESPACE hyperrl:: DESTINATION ${HYPERRL_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/hyperrlConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/hyperrlConfig.cmake
                              INSTALL_DESTINATION ${HYPERRL_CMAKE_DIR}
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/hyperrlConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/hyperrlConfig.cmake ${CMAKE_BINARY_DIR}/hyperrlConfigVersion.cmake
        DESTINATION ${HYPERRL_CMAKE_DIR} COMPONENT dev)
