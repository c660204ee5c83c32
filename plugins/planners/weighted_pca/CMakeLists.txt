pretouch_add_plugin(pretouch_weighted_pca KIND grasp_planner SOURCES plugin.cpp LIBRARIES pretouch_planner_common)
pretouch_add_plugin_test(test_weighted_pca SOURCES test_weighted_pca.cpp
  LIBRARIES pretouch_planner_common pretouch_knn_mean_core pretouch_pad_mass_core)
if(TARGET test_weighted_pca)
  target_include_directories(test_weighted_pca PRIVATE ${PROJECT_SOURCE_DIR}/plugins/stability/knn_mean)
endif()
