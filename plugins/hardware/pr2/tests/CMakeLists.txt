# The fake PR2 (a ROS node running the simulated world) and the tests that run trials and faults
# through the pr2 plugin against a private ROS master.
add_executable(fake_pr2 fake_pr2.cpp)
target_include_directories(fake_pr2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fake_pr2 PRIVATE pretouch::framework PkgConfig::ROS1 Threads::Threads)
add_dependencies(fake_pr2 pretouch_pr2 pretouch_sim)

# Each test starts its own rosmaster on a free loopback port and stops it (CI runs no services).
set(pr2_test_env PRETOUCH=$<TARGET_FILE:pretouch_cli> FAKE_PR2=$<TARGET_FILE:fake_pr2> SRC=${PROJECT_SOURCE_DIR})
add_test(NAME pr2.trials_match_sim
  COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh trials coffee_press 2 6 7)
set_tests_properties(pr2.trials_match_sim PROPERTIES LABELS "integration;ros;ros_trials" TIMEOUT 900 RUN_SERIAL ON)
add_test(NAME pr2.trials_match_sim_bottle
  COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh trials juice_bottle 1 2)
set_tests_properties(pr2.trials_match_sim_bottle PROPERTIES LABELS "integration;ros;ros_trials" TIMEOUT 900 RUN_SERIAL ON)
add_test(NAME pr2.bag_gives_the_live_map
  COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh bag)
set_tests_properties(pr2.bag_gives_the_live_map PROPERTIES LABELS "integration;ros" TIMEOUT 180)
add_test(NAME pr2.contract
  COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} CONTRACT=$<TARGET_FILE:test_contract>
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh contract)
set_tests_properties(pr2.contract PROPERTIES LABELS "contract;ros" TIMEOUT 120)
add_test(NAME pr2.interrupt_holds_the_arm
  COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh interrupt)
set_tests_properties(pr2.interrupt_holds_the_arm PROPERTIES LABELS "integration;ros" TIMEOUT 120)
foreach(kind no_master silent_cloud stale_tf no_controller malformed_buffer)
  add_test(NAME pr2.fault.${kind}
    COMMAND ${CMAKE_COMMAND} -E env ${pr2_test_env} bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pr2.sh fault ${kind})
  set_tests_properties(pr2.fault.${kind} PROPERTIES LABELS "integration;ros" TIMEOUT 120)
endforeach()

pretouch_add_plugin_test(test_pr2_frame SOURCES test_pr2_frame.cpp LIBRARIES pretouch_pr2_core)
