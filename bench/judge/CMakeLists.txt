# The sim's two grasp judges side by side: the median time per grasp of the geometric judge and of
# the physics judge's lift test (MuJoCo), on side grasps of every shipped object, and whether the
# lift test repeats bit for bit. Run: build/bin/bench_judge [--repeats N]
if(NOT TARGET pretouch_sim_core)
  return()
endif()
# The box queries of the judge and the probes against stock fcl::collide on the same input.
# Run: build/bin/bench_box_collider [--queries N]
find_package(fcl 0.7 REQUIRED)
add_executable(bench_box_collider bench_box_collider.cpp)
target_link_libraries(bench_box_collider PRIVATE pretouch_sim_core fcl)
target_compile_definitions(bench_box_collider PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

find_package(mujoco CONFIG QUIET)
if(NOT TARGET mujoco::mujoco)
  return()
endif()
add_executable(bench_judge bench_judge.cpp)
target_link_libraries(bench_judge PRIVATE pretouch_sim_core)
target_compile_definitions(bench_judge PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
