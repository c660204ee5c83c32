add_executable(test_framework test_parallel.cpp test_config.cpp test_map.cpp test_registry.cpp test_core.cpp
  test_trial_record.cpp test_probe_planner.cpp test_results_store.cpp test_tabletop.cpp)
target_link_libraries(test_framework PRIVATE pretouch::framework pretouch_test_support GTest::gtest_main
                                             ${CMAKE_DL_LIBS})
target_compile_definitions(test_framework PRIVATE
  PRETOUCH_TEST_PLUGIN_DIR="${PRETOUCH_TEST_PLUGIN_DIR}"
  PRETOUCH_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
add_dependencies(test_framework pretouch_test_plugins)
gtest_discover_tests(test_framework DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "unit")
