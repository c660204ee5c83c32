# What both priors share (parameter helpers, map reads) and the synthetic scenes their tests and
# the perception benchmark render. Header-only.
add_library(pretouch_priors_common INTERFACE)
target_include_directories(pretouch_priors_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pretouch_priors_common INTERFACE pretouch::framework)

# Test support: a pinhole ray caster over the contract harness's BoxWorld.
add_library(pretouch_priors_testing INTERFACE)
target_include_directories(pretouch_priors_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/testing
                                                             ${PROJECT_SOURCE_DIR}/tests/contract)
target_link_libraries(pretouch_priors_testing INTERFACE pretouch_priors_common)

# Tests of the framework's tabletop segmentation and PCD frames, on these synthetic scenes.
pretouch_add_plugin_test(test_tabletop SOURCES test_tabletop.cpp LIBRARIES pretouch_priors_testing)

# The issue's scene check on the simulated world; skips itself when sim or kinect is missing.
pretouch_add_plugin_test(test_scene_priors SOURCES test_scene_priors.cpp LIBRARIES pretouch_priors_common)
if(TARGET test_scene_priors)
  target_compile_definitions(test_scene_priors PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_scene_priors pretouch_occlusion pretouch_transparency)
endif()

pretouch_add_plugin_test(test_depth_bound SOURCES test_depth_bound.cpp LIBRARIES pretouch_priors_common)
