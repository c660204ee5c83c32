# What both priors share (parameter helpers, map reads). Header-only. The synthetic scenes their
# tests render are in tests/support.
add_library(pretouch_priors_common INTERFACE)
target_include_directories(pretouch_priors_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pretouch_priors_common INTERFACE pretouch::framework)

# The issue's scene check on the simulated world; skips itself when sim or kinect is missing.
pretouch_add_plugin_test(test_scene_priors SOURCES test_scene_priors.cpp
                         LIBRARIES pretouch_priors_common pretouch_test_support)
if(TARGET test_scene_priors)
  target_compile_definitions(test_scene_priors PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_scene_priors pretouch_occlusion pretouch_transparency)
endif()

pretouch_add_plugin_test(test_depth_bound SOURCES test_depth_bound.cpp LIBRARIES pretouch_priors_common)
