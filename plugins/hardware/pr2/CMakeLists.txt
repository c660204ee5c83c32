# The `pr2` hardware plugin: the PR2 over ROS 1 (roscpp from Debian, found by pkg-config in the
# top-level CMakeLists.txt). Built only when ROS 1 is there; nothing else depends on it.
if(NOT PRETOUCH_HAVE_ROS)
  return()
endif()

add_library(pretouch_pr2_core STATIC pr2_hardware.cpp)
set_target_properties(pretouch_pr2_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_pr2_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_pr2_core PUBLIC pretouch::framework PRIVATE PkgConfig::ROS1 Threads::Threads)

pretouch_add_plugin(pretouch_pr2 KIND hardware SOURCES plugin.cpp LIBRARIES pretouch_pr2_core)

if(PRETOUCH_BUILD_TESTS)
  add_subdirectory(tests)
endif()
