# The Kinect models are a static library so that the plugin's tests and the benchmark link
# them directly; the plugin module adds only the descriptor.
add_library(pretouch_kinect_core STATIC src/kinect_sensor.cpp src/integrate.cpp)
set_target_properties(pretouch_kinect_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_kinect_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(pretouch_kinect_core PUBLIC pretouch::framework Threads::Threads)

pretouch_add_plugin(pretouch_kinect KIND depth_sensor SOURCES plugin.cpp LIBRARIES pretouch_kinect_core)
pretouch_add_plugin_test(test_kinect SOURCES tests/test_kinect.cpp LIBRARIES pretouch_kinect_core)
