find_package(CGAL 5.5 QUIET)
if(NOT CGAL_FOUND)
  message(STATUS "cgal_hull: CGAL not found (Debian: libcgal-dev); the plugin is not built")
  return()
endif()
include(CGAL_Eigen3_support)
# One CGAL feature per translation unit: they are the slowest files of the build.
add_library(pretouch_cgal_hull_core STATIC convex_hull.cpp oriented_box.cpp hull_planner.cpp)
set_target_properties(pretouch_cgal_hull_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_cgal_hull_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_cgal_hull_core PUBLIC pretouch_planner_common PRIVATE CGAL::CGAL CGAL::Eigen3_support)

pretouch_add_plugin(pretouch_cgal_hull KIND grasp_planner SOURCES plugin.cpp LIBRARIES pretouch_cgal_hull_core)
pretouch_add_plugin_test(test_cgal_hull SOURCES test_cgal_hull.cpp LIBRARIES pretouch_cgal_hull_core)
