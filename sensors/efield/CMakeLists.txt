# The electric-field pretouch sensor: a deliberately simple stub modality (see README.md).
add_library(pretouch_efield_core STATIC src/efield_sensor.cpp)
set_target_properties(pretouch_efield_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_efield_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pretouch_efield_core PUBLIC pretouch::framework)

pretouch_add_plugin(pretouch_efield KIND pretouch_sensor SOURCES src/plugin.cpp LIBRARIES pretouch_efield_core)
pretouch_add_plugin_test(test_efield SOURCES tests/test_efield.cpp LIBRARIES pretouch_efield_core)
