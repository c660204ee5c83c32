# The metric itself is a static library so that its own tests can link it directly; the plugin
# module adds only the descriptor.
add_library(pretouch_knn_mean_core STATIC knn_mean.cpp)
set_target_properties(pretouch_knn_mean_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_link_libraries(pretouch_knn_mean_core PUBLIC pretouch::framework)

pretouch_add_plugin(pretouch_knn_mean KIND stability_metric SOURCES plugin.cpp LIBRARIES pretouch_knn_mean_core)
pretouch_add_plugin_test(test_knn_mean SOURCES test_knn_mean.cpp LIBRARIES pretouch_knn_mean_core)
