# pretouch_add_plugin(<target> KIND <kind> SOURCES <src>... [LIBRARIES <lib>...] [NO_INSTALL])
#
# Builds a plugin library the host can load: a MODULE with hidden visibility (only the
# descriptor is exported), no undefined symbols, linked to the framework, placed in the
# plugin directory of the build (and of the install).
function(pretouch_add_plugin target)
  cmake_parse_arguments(P "NO_INSTALL" "KIND" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT P_KIND)
    message(FATAL_ERROR "pretouch_add_plugin(${target}): KIND is required")
  endif()
  set(kinds shape_prior grasp_planner stability_metric depth_sensor pretouch_sensor hardware motion_checker)
  if(NOT P_KIND IN_LIST kinds)
    message(FATAL_ERROR "pretouch_add_plugin(${target}): unknown KIND '${P_KIND}'; one of: ${kinds}")
  endif()
  add_library(${target} MODULE ${P_SOURCES})
  target_link_libraries(${target} PRIVATE pretouch::framework ${P_LIBRARIES})
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  if(NOT DEFINED PRETOUCH_PLUGIN_OUTPUT_DIR)
    set(PRETOUCH_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${PRETOUCH_PLUGIN_OUTPUT_DIR}
    INSTALL_RPATH "$ORIGIN/../..")
  set_property(GLOBAL APPEND PROPERTY PRETOUCH_PLUGINS ${target})
  if(COMMAND pretouch_install_plugin AND NOT P_NO_INSTALL)
    pretouch_install_plugin(${target})
  endif()
endfunction()

# Adds every immediate subfolder (or sub-subfolder with `DEPTH 2`) that has a CMakeLists.txt, so
# a new plugin is a new folder and nothing else changes.
function(pretouch_add_subdirectories)
  cmake_parse_arguments(S "" "DEPTH" "" ${ARGN})
  if(S_DEPTH EQUAL 2)
    set(pattern "*/*/CMakeLists.txt")
  else()
    set(pattern "*/CMakeLists.txt")
  endif()
  file(GLOB lists CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
  list(SORT lists)
  foreach(l IN LISTS lists)
    get_filename_component(dir ${l} DIRECTORY)
    add_subdirectory(${dir})
  endforeach()
endfunction()

# pretouch_add_plugin_test(<name> SOURCES <src>... LIBRARIES <lib>...): a GoogleTest program
# beside a plugin, registered with CTest under the plugin's label.
function(pretouch_add_plugin_test name)
  if(NOT PRETOUCH_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE pretouch::framework GTest::gtest_main ${T_LIBRARIES})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "unit")
endfunction()
