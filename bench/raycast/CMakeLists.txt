# The sim's triangle index against stock CGAL's AABB tree on the same triangles: microseconds per
# camera ray and per closest point on every shipped object, their ratio, and whether every
# answer agrees. Run: build/bin/bench_ray_cast [--stride N]
if(NOT TARGET pretouch_sim_core)
  return()
endif()
find_package(CGAL 5.5 REQUIRED)
add_executable(bench_ray_cast bench_ray_cast.cpp)
target_link_libraries(bench_ray_cast PRIVATE pretouch_sim_core CGAL::CGAL)
target_compile_definitions(bench_ray_cast PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
