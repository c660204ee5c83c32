add_library(pretouch SHARED
  src/core/core.cpp
  src/core/params.cpp
  src/core/interrupt.cpp
  src/core/hash.cpp
  src/core/parallel.cpp
  src/config/config_node.cpp
  src/config/config.cpp
  src/config/sections.cpp
  src/map/occupancy_map.cpp
  src/map/aperture.cpp
  src/plugin/interfaces.cpp
  src/plugin/plugin_registry.cpp
  src/engine/engine.cpp
  src/engine/trial.cpp
  src/engine/trial_record.cpp
  src/engine/probe_planner.cpp
  src/experiment/experiment.cpp
  src/experiment/results_store.cpp
  src/perception/tabletop.cpp
  src/perception/recorded_frame.cpp
)
add_library(pretouch::framework ALIAS pretouch)
target_include_directories(pretouch PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(pretouch PUBLIC
  BOOST_DLL_USE_STD_FS
  PRETOUCH_FRAMEWORK_VERSION="${PROJECT_VERSION}")
find_package(SQLite3 REQUIRED)
target_link_libraries(pretouch
  PUBLIC Eigen3::Eigen pretouch_octomap Boost::headers ${CMAKE_DL_LIBS}
  PRIVATE yaml-cpp Threads::Threads SQLite::SQLite3)

# PCL only inside libpretouch (tabletop segmentation, PCD I/O): no public header includes it.
# Its config drags VTK, Qt and OpenNI into every target otherwise.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
set(CMAKE_DISABLE_FIND_PACKAGE_OpenNI TRUE)
set(CMAKE_DISABLE_FIND_PACKAGE_OpenNI2 TRUE)
find_package(PCL 1.12 REQUIRED COMPONENTS common search kdtree filters segmentation sample_consensus io)
target_include_directories(pretouch SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(pretouch PRIVATE pcl_common pcl_search pcl_kdtree pcl_filters pcl_segmentation
                                       pcl_sample_consensus pcl_io)
# Where an install puts the plugins, relative to the prefix (defaultPluginDir looks there too).
set_source_files_properties(src/plugin/plugin_registry.cpp PROPERTIES COMPILE_DEFINITIONS
  PRETOUCH_INSTALL_PLUGIN_RELDIR="${PRETOUCH_INSTALL_PLUGINDIR}")
target_link_options(pretouch PRIVATE "-Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/pretouch.map")
set_property(TARGET pretouch APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pretouch.map)
set_target_properties(pretouch PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  OUTPUT_NAME pretouch)

add_subdirectory(apps/pretouch)
