# The out-of-tree path a plugin author takes: install the framework to a temporary prefix, build
# docs/examples/optical_proximity against it with find_package(pretouch), and run the installed
# `pretouch` with that plugin. It rebuilds, so it is left out of sanitizer and fuzz builds.
option(PRETOUCH_TEST_INSTALL "Test the installed package with the out-of-tree example plugin" ON)
if(NOT PRETOUCH_TEST_INSTALL OR PRETOUCH_SANITIZE OR PRETOUCH_FUZZ)
  return()
endif()
set(launcher "")
if(CCACHE_PROGRAM)
  set(launcher ${CCACHE_PROGRAM})
endif()
add_test(NAME install_out_of_tree_plugin
  COMMAND ${CMAKE_COMMAND} -E env
    PRETOUCH_BUILD_DIR=${PROJECT_BINARY_DIR}
    PRETOUCH_EXAMPLE_DIR=${PROJECT_SOURCE_DIR}/docs/examples/optical_proximity
    PRETOUCH_WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    PRETOUCH_CXX=${CMAKE_CXX_COMPILER}
    PRETOUCH_GENERATOR=${CMAKE_GENERATOR}
    PRETOUCH_LAUNCHER=${launcher}
    PRETOUCH_CONTRACT=$<TARGET_FILE:test_contract>
    bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh)
set_tests_properties(install_out_of_tree_plugin PROPERTIES LABELS "install" TIMEOUT 600)
