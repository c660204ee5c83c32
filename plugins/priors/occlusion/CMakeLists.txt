add_library(pretouch_occlusion_core STATIC occlusion.cpp)
set_target_properties(pretouch_occlusion_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_link_libraries(pretouch_occlusion_core PUBLIC pretouch::framework pretouch_priors_common)
target_include_directories(pretouch_occlusion_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

pretouch_add_plugin(pretouch_occlusion KIND shape_prior SOURCES plugin.cpp LIBRARIES pretouch_occlusion_core)
pretouch_add_plugin_test(test_occlusion SOURCES test_occlusion.cpp
                         LIBRARIES pretouch_occlusion_core pretouch_test_support)
