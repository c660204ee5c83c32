# The whole per-frame perception on the simulated coffee-press frame (the frame `pretouch run
# configs/default.yaml` captures first): Kinect integrate, tabletop segmentation, occlusion and
# transparency priors, against stock octomap insertPointCloud and the 33 ms (30 Hz) budget.
# Run: build/bin/bench_perception [--frames N] [--skip-stock] [benchmark flags]
if(NOT TARGET pretouch_sim_core OR NOT TARGET pretouch_kinect_core OR NOT TARGET pretouch_occlusion_core
   OR NOT TARGET pretouch_transparency_core)
  return()
endif()
add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE pretouch_sim_core pretouch_kinect_core pretouch_occlusion_core
                      pretouch_transparency_core benchmark::benchmark)
target_compile_definitions(bench_perception PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(bench_perception PRIVATE ${PROJECT_SOURCE_DIR}/bench/common)
