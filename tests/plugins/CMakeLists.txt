set(PRETOUCH_PLUGIN_OUTPUT_DIR ${PRETOUCH_TEST_PLUGIN_DIR})
pretouch_add_plugin(pretouch_test_echo KIND stability_metric SOURCES test_echo.cpp NO_INSTALL)
pretouch_add_plugin(pretouch_test_throwing_create KIND grasp_planner SOURCES test_throwing_create.cpp NO_INSTALL)
pretouch_add_plugin(pretouch_test_abort KIND grasp_planner SOURCES test_abort.cpp NO_INSTALL)
pretouch_add_plugin(pretouch_test_deaf_pretouch KIND pretouch_sensor SOURCES test_deaf_pretouch.cpp NO_INSTALL)
pretouch_add_plugin(pretouch_test_bad_abi KIND stability_metric SOURCES test_bad_abi.cpp NO_INSTALL)
pretouch_add_plugin(pretouch_test_bad_fingerprint KIND stability_metric SOURCES test_bad_fingerprint.cpp NO_INSTALL)
# A shared library that is not a plugin: it exports no descriptor.
add_library(pretouch_test_no_descriptor MODULE test_no_descriptor.cpp)
set_target_properties(pretouch_test_no_descriptor PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PRETOUCH_TEST_PLUGIN_DIR})
# A file that only looks like a library.
file(WRITE ${PRETOUCH_TEST_PLUGIN_DIR}/libpretouch_test_not_elf.so "this is not a shared object\n")
add_custom_target(pretouch_test_plugins DEPENDS pretouch_test_echo pretouch_test_throwing_create pretouch_test_abort
  pretouch_test_deaf_pretouch pretouch_test_bad_abi pretouch_test_bad_fingerprint pretouch_test_no_descriptor)
