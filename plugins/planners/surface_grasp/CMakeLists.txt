# Grasps from the cloud's surface: side, top and rim grasps, each checked with the sim judge's
# contact model (finger sweep, first touch, pad rule, friction cone on PCL normals). PCL is
# confined to surface_normals_pcl.cpp behind a plain interface.
# Without VTK, OpenNI and Qt: PCL's config links them into every target otherwise, and a plugin that
# loads VTK's libraries as its own unloads them with itself, before VTK's static clean-up runs at
# exit (a crash under AddressSanitizer). As in framework/CMakeLists.txt.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
set(CMAKE_DISABLE_FIND_PACKAGE_OpenNI TRUE)
set(CMAKE_DISABLE_FIND_PACKAGE_OpenNI2 TRUE)
find_package(PCL 1.12 QUIET COMPONENTS common search kdtree features)
if(NOT PCL_FOUND)
  message(STATUS "surface_grasp: PCL (features) not found (Debian: libpcl-dev); the plugin is not built")
  return()
endif()
add_library(pretouch_surface_grasp_core STATIC surface_normals_pcl.cpp surface_planner.cpp)
set_target_properties(pretouch_surface_grasp_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_surface_grasp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(pretouch_surface_grasp_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(pretouch_surface_grasp_core PUBLIC pretouch_planner_common PRIVATE pcl_common pcl_search pcl_kdtree pcl_features)

pretouch_add_plugin(pretouch_surface_grasp KIND grasp_planner SOURCES plugin.cpp LIBRARIES pretouch_surface_grasp_core)
pretouch_add_plugin_test(test_surface_grasp SOURCES test_surface_grasp.cpp test_neighbours.cpp
  LIBRARIES pretouch_surface_grasp_core pcl_common pcl_kdtree)
if(TARGET test_surface_grasp)
  # The neighbour test checks the grid against PCL's k-d tree on the same points.
  target_include_directories(test_surface_grasp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()
