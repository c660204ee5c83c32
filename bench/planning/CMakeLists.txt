# One decision step of the pretouch loop (probabilistic cloud -> plan -> stability of the best
# candidate) for each planner. Run: build/bin/bench_planning [--cloud FILE.pcd] [--table_z_m Z]
if(NOT TARGET pretouch_planner_common OR NOT TARGET pretouch_knn_mean_core OR NOT TARGET pretouch_pad_mass_core)
  return()
endif()
add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE pretouch::framework pretouch_planner_common pretouch_knn_mean_core
                      pretouch_pad_mass_core benchmark::benchmark)
target_include_directories(bench_planning PRIVATE ${PROJECT_SOURCE_DIR}/plugins/stability/knn_mean)
if(TARGET pretouch_cgal_hull_core)
  target_link_libraries(bench_planning PRIVATE pretouch_cgal_hull_core)
  target_compile_definitions(bench_planning PRIVATE PRETOUCH_BENCH_WITH_HULL=1)
endif()

# The surface planner's neighbour grid against PCL's k-d tree. Run: build/bin/bench_normals
if(TARGET pretouch_surface_grasp_core)
  find_package(PCL 1.12 QUIET COMPONENTS common kdtree)
  add_executable(bench_normals bench_normals.cpp)
  target_link_libraries(bench_normals PRIVATE pretouch_surface_grasp_core pcl_common pcl_kdtree)
  target_include_directories(bench_normals SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_include_directories(bench_normals PRIVATE ${PROJECT_SOURCE_DIR}/plugins/planners/cluster_common)
endif()
