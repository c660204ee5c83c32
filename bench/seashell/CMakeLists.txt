# Seashell signal processing against the sensor's own data rate.
if(TARGET pretouch_seashell_core)
  add_executable(bench_seashell bench_seashell.cpp)
  target_link_libraries(bench_seashell PRIVATE pretouch_seashell_core benchmark::benchmark)
endif()
