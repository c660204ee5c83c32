# Cost of the ompl_fcl motion checker on a coffee-press-like map: one planPath and one segmentFree.
# FCL is found again here because the checker's static library links it privately and its
# imported target is visible only where it was found.
find_package(fcl 0.7 REQUIRED)
add_executable(bench_motion bench_motion.cpp)
target_link_libraries(bench_motion PRIVATE pretouch_ompl_fcl_core benchmark::benchmark)
