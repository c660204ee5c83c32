# Install rules: `cmake --install build --prefix P` gives P/bin/pretouch, P/lib/libpretouch.so,
# P/lib/pretouch/plugins/*.so, P/include/pretouch/, P/share/pretouch/configs/ and the CMake
# package P/lib/cmake/pretouch (find_package(pretouch) -> pretouch::framework,
# pretouch_add_plugin(), pretouch_PLUGIN_DIR, pretouch_CONFIG_DIR). tests/install/ checks it with
# the out-of-tree example docs/examples/optical_proximity/.
include(CMakePackageConfigHelpers)
set(PRETOUCH_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pretouch)
set(PRETOUCH_INSTALL_PLUGINDIR ${CMAKE_INSTALL_LIBDIR}/pretouch/plugins)

function(pretouch_install_plugin target)
  install(TARGETS ${target} LIBRARY DESTINATION ${PRETOUCH_INSTALL_PLUGINDIR} COMPONENT plugins)
endfunction()

# Called once every target exists.
function(pretouch_install_package)
  set_target_properties(pretouch PROPERTIES EXPORT_NAME framework INSTALL_RPATH "$ORIGIN")
  set_target_properties(pretouch_octomap PROPERTIES EXPORT_NAME octomap)
  install(TARGETS pretouch pretouch_octomap EXPORT pretouchTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS pretouch_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/framework/include/pretouch DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pretouch/configs)
  install(EXPORT pretouchTargets NAMESPACE pretouch:: DESTINATION ${PRETOUCH_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pretouchConfig.cmake.in
    ${PROJECT_BINARY_DIR}/pretouchConfig.cmake INSTALL_DESTINATION ${PRETOUCH_INSTALL_CMAKEDIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/pretouchConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/pretouchConfig.cmake ${PROJECT_BINARY_DIR}/pretouchConfigVersion.cmake
          ${PROJECT_SOURCE_DIR}/cmake/PretouchPlugin.cmake DESTINATION ${PRETOUCH_INSTALL_CMAKEDIR})
endfunction()
