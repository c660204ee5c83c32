add_executable(bench_kinect bench_kinect.cpp)
target_link_libraries(bench_kinect PRIVATE pretouch_kinect_core benchmark::benchmark)
target_include_directories(bench_kinect PRIVATE ${PROJECT_SOURCE_DIR}/bench/common)
