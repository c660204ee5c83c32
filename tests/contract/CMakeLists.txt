# One harness for every plugin the build ships: each plugin found in the build's plugin directory
# is run through the checks of its kind.
add_executable(test_contract contract.cpp)
target_link_libraries(test_contract PRIVATE pretouch::framework pretouch_test_support GTest::gtest)
get_property(all_plugins GLOBAL PROPERTY PRETOUCH_PLUGINS)
list(FILTER all_plugins EXCLUDE REGEX "^pretouch_test_")
if(all_plugins)
  add_dependencies(test_contract ${all_plugins})
endif()
gtest_discover_tests(test_contract DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "contract")
