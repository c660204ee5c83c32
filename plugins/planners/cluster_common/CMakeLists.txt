# The cluster bounding-box planner (Hsiao et al. 2010) and geometry shared by every planner of
# plugins/planners/. No plugin here: weighted_pca and pca_baseline wrap it, cgal_hull uses the
# geometry.
add_library(pretouch_planner_common STATIC planner_geometry.cpp cluster_box.cpp cluster_planner.cpp)
set_target_properties(pretouch_planner_common PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_planner_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_planner_common PUBLIC pretouch::framework)
