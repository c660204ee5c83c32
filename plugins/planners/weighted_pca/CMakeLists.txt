pretouch_add_plugin(pretouch_weighted_pca KIND grasp_planner SOURCES plugin.cpp LIBRARIES pretouch_planner_common)
pretouch_add_plugin_test(test_weighted_pca SOURCES test_weighted_pca.cpp
  LIBRARIES pretouch_planner_common pretouch_test_support)
if(TARGET test_weighted_pca)
  # Two tests weigh the candidates with the stability plugins as the build ships them (loaded).
  add_dependencies(test_weighted_pca pretouch_knn_mean pretouch_pad_mass)
endif()
