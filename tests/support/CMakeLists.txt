# What tests share (header-only): the analytic test worlds (BoxWorld: a table and one box;
# SyntheticScene: pinhole frames rendered from them) and the way to load a plugin of the build
# from another folder's test, through the framework's plugin registry rather than by linking the
# plugin's internals. Added whether or not the tests are built, for the benchmarks.
add_library(pretouch_test_support INTERFACE)
target_include_directories(pretouch_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_test_support INTERFACE pretouch::framework)
