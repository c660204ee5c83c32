# Test-only plugins live outside the build's plugin directory so `pretouch plugins` and the
# contract harness never see them.
set(PRETOUCH_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/plugins)
add_subdirectory(plugins)
add_subdirectory(unit)
add_subdirectory(contract)
add_subdirectory(integration)
add_subdirectory(recorded)
add_subdirectory(install)
