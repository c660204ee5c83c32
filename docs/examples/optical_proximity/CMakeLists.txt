# An out-of-tree pretouch plugin: a new pretouch modality built against an installed framework.
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=<pretouch prefix>
#   cmake --build build && ctest --test-dir build
cmake_minimum_required(VERSION 3.16)
project(optical_proximity VERSION 0.1.0 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# pretouch::framework, pretouch_add_plugin() and pretouch_CONFIG_DIR (the installed configs).
find_package(pretouch 0.1 REQUIRED)

# The model in a static library, so the plugin and its test share it.
add_library(optical_proximity_core STATIC src/optical_sensor.cpp)
set_target_properties(optical_proximity_core PROPERTIES POSITION_INDEPENDENT_CODE ON
                                                        CXX_VISIBILITY_PRESET hidden)
target_include_directories(optical_proximity_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(optical_proximity_core PUBLIC pretouch::framework)

# The plugin lands in ${CMAKE_BINARY_DIR}/plugins: `pretouch --plugin-dir build/plugins ...`.
pretouch_add_plugin(optical_proximity KIND pretouch_sensor SOURCES src/plugin.cpp
                    LIBRARIES optical_proximity_core)

# The example config, with its `include:` pointed at the installed default.yaml, so that it
# runs from the build directory wherever this folder was copied to.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/optical_proximity.yaml config_text)
string(REGEX REPLACE "\ninclude: [^\n]*" "\ninclude: ${pretouch_CONFIG_DIR}/default.yaml"
       config_text "${config_text}")
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/optical_proximity.yaml CONTENT "${config_text}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/optical_proximity.yaml)

# The model's own checks (no test framework needed).
include(CTest)
if(BUILD_TESTING)
  add_executable(test_optical tests/test_optical.cpp)
  target_link_libraries(test_optical PRIVATE optical_proximity_core)
  add_test(NAME optical_proximity_model COMMAND test_optical)
endif()
