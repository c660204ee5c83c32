# The seashell acoustic pretouch sensor. The signal chain (calibration, synthesiser, decoder) and
# the sensor model live in a static library that the plugin, its tests, the benchmark and the
# firmware-in-the-loop test link; the plugin module adds only the descriptor.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

add_library(pretouch_seashell_core STATIC
  src/calibration.cpp
  src/synthesizer.cpp
  src/decoder.cpp
  src/seashell_sensor.cpp)
set_target_properties(pretouch_seashell_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_seashell_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pretouch_seashell_core PUBLIC pretouch::framework PRIVATE PkgConfig::FFTW3 ${CMAKE_DL_LIBS})

pretouch_add_plugin(pretouch_seashell KIND pretouch_sensor SOURCES src/plugin.cpp LIBRARIES pretouch_seashell_core)
target_include_directories(pretouch_seashell PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

pretouch_add_plugin_test(test_seashell
  SOURCES tests/test_calibration.cpp tests/test_decoder.cpp tests/test_sensor.cpp
  LIBRARIES pretouch_seashell_core pretouch_test_support)
if(TARGET test_seashell)
  target_include_directories(test_seashell PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()
