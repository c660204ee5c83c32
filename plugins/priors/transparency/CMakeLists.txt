add_library(pretouch_transparency_core STATIC transparency.cpp)
set_target_properties(pretouch_transparency_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_link_libraries(pretouch_transparency_core PUBLIC pretouch::framework PRIVATE pretouch_priors_common)
target_include_directories(pretouch_transparency_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

pretouch_add_plugin(pretouch_transparency KIND shape_prior SOURCES plugin.cpp LIBRARIES pretouch_transparency_core)
pretouch_add_plugin_test(test_transparency SOURCES test_transparency.cpp
                         LIBRARIES pretouch_transparency_core pretouch_test_support)
