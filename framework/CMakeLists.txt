add_library(pretouch SHARED
  src/core/core.cpp
  src/core/params.cpp
  src/config/config_node.cpp
  src/config/config.cpp
  src/map/occupancy_map.cpp
  src/plugin/interfaces.cpp
  src/plugin/plugin_registry.cpp
  src/engine/engine.cpp
  src/engine/trial.cpp
)
add_library(pretouch::framework ALIAS pretouch)
target_include_directories(pretouch PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(pretouch PUBLIC
  BOOST_DLL_USE_STD_FS
  PRETOUCH_FRAMEWORK_VERSION="${PROJECT_VERSION}")
target_link_libraries(pretouch
  PUBLIC Eigen3::Eigen pretouch_octomap Boost::headers ${CMAKE_DL_LIBS}
  PRIVATE yaml-cpp Threads::Threads)
set_target_properties(pretouch PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  OUTPUT_NAME pretouch)

add_subdirectory(apps/pretouch)
