# The command as a user runs it.
add_test(NAME cli.commands
  COMMAND ${CMAKE_COMMAND} -E env PRETOUCH=$<TARGET_FILE:pretouch_cli> SRC=${PROJECT_SOURCE_DIR}
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh)
set_tests_properties(cli.commands PROPERTIES LABELS "integration")
