# Segmentation and both priors on one 640 x 480 frame: the perception part of the 33 ms budget.
add_executable(bench_priors bench_priors.cpp)
target_link_libraries(bench_priors PRIVATE pretouch_occlusion_core pretouch_transparency_core
                                           pretouch_test_support benchmark::benchmark)
