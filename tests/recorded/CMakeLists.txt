# Recorded frames through `perceive` and `plan`: camera-frame clouds with a pose, empty frames,
# a tabletop with several objects.
add_executable(compare_maps compare_maps.cpp)
target_link_libraries(compare_maps PRIVATE pretouch::framework)
add_test(NAME cli.recorded_frames
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli>
          COMPARE_MAPS=$<TARGET_FILE:compare_maps> SRC=${PROJECT_SOURCE_DIR}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_recorded.sh)
set_tests_properties(cli.recorded_frames PROPERTIES LABELS "integration" TIMEOUT 300)
