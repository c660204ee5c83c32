# The command as a user runs it.
add_test(NAME cli.commands
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli> SRC=${PROJECT_SOURCE_DIR}
          PLUGINS=${PRETOUCH_TEST_PLUGIN_DIR} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh)
set_tests_properties(cli.commands PROPERTIES LABELS "integration")

add_executable(test_trial test_trial.cpp)
target_link_libraries(test_trial PRIVATE pretouch::framework GTest::gtest_main)
target_compile_definitions(test_trial PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              PRETOUCH_TEST_PLUGIN_DIR="${PRETOUCH_TEST_PLUGIN_DIR}")
add_dependencies(test_trial pretouch_test_plugins)
gtest_discover_tests(test_trial DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "integration")

# docs/config-reference.md is generated; this fails when a plugin's parameters changed without
# regenerating it (build/bin/pretouch plugins --markdown > docs/config-reference.md).
set(docs_without "")
if(NOT PRETOUCH_HAVE_ROS)
  set(docs_without "pr2")
endif()
add_test(NAME docs.config_reference_is_current
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli> REF=${PROJECT_SOURCE_DIR}/docs/config-reference.md
          "WITHOUT=${docs_without}" bash ${CMAKE_CURRENT_SOURCE_DIR}/check_config_reference.sh)
set_tests_properties(docs.config_reference_is_current PROPERTIES LABELS "integration")

# The oracle-map test: the planner on each object's true surface, judged by the simulator's judge
# (it links the sim's world and judge, and loads the planners from the build's plugin directory).
if(TARGET pretouch_sim_core)
  add_executable(test_oracle_grasp test_oracle_grasp.cpp)
  target_link_libraries(test_oracle_grasp PRIVATE pretouch_sim_core pretouch::framework GTest::gtest_main)
  target_compile_definitions(test_oracle_grasp PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  get_property(oracle_plugins GLOBAL PROPERTY PRETOUCH_PLUGINS)
  list(FILTER oracle_plugins EXCLUDE REGEX "^pretouch_test_")
  if(oracle_plugins)
    add_dependencies(test_oracle_grasp ${oracle_plugins})
  endif()
  gtest_discover_tests(test_oracle_grasp DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "integration")
endif()

# `pretouch bench` end to end: the command run as a user would, the database read back.
add_executable(test_bench test_bench.cpp)
target_link_libraries(test_bench PRIVATE pretouch::framework GTest::gtest_main)
target_compile_definitions(test_bench PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              PRETOUCH_TEST_PLUGIN_DIR="${PRETOUCH_TEST_PLUGIN_DIR}"
                                              PRETOUCH_CLI="$<TARGET_FILE:pretouch_cli>")
add_dependencies(test_bench pretouch_test_plugins pretouch_cli)
gtest_discover_tests(test_bench DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "integration")

# `pretouch report` end to end: a small bench, the report, the page opened in headless Chromium
# (DOM and screenshot checked by check_report.py). Skipped (77) where Chromium is not installed.
add_test(NAME report.page_in_chromium
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli> SRC=${PROJECT_SOURCE_DIR}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_report.sh)
set_tests_properties(report.page_in_chromium PROPERTIES LABELS "report;integration"
                     SKIP_RETURN_CODE 77 TIMEOUT 600)

# Sweeps on Slurm (scripts/slurm-bench). compare_results: two results databases agree row by row,
# times aside.
add_executable(compare_results compare_results.cpp)
target_link_libraries(compare_results PRIVATE pretouch::framework)
# The script's command line and the jobs it writes, with stand-ins for sbatch: no cluster needed.
add_test(NAME slurm.bench_script
  COMMAND ${CMAKE_COMMAND} -E env SRC=${PROJECT_SOURCE_DIR}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm_bench_script.sh)
set_tests_properties(slurm.bench_script PROPERTIES LABELS "integration;slurm" TIMEOUT 60)
# A real one-node cluster on localhost runs an experiment in 2 shards; exit 77 (skip) when Slurm,
# munge or root are missing, with the reason.
add_test(NAME slurm.cluster_sweep
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli>
          COMPARE=$<TARGET_FILE:compare_results> SRC=${PROJECT_SOURCE_DIR}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh)
set_tests_properties(slurm.cluster_sweep PROPERTIES LABELS "slurm" SKIP_RETURN_CODE 77 TIMEOUT 360)
