# libFuzzer targets (clang only; scripts/fuzz builds and runs them for a bounded time).
add_custom_target(pretouch_fuzz_targets)
function(pretouch_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pretouch::framework)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(pretouch_fuzz_targets ${name})
endfunction()
pretouch_add_fuzzer(fuzz_config fuzz_config.cpp)
