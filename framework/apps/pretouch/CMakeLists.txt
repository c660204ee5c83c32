add_executable(pretouch_cli main.cpp commands_plugins.cpp commands_validate.cpp commands_run.cpp commands_perceive.cpp frame_input.cpp bag_frame.cpp commands_plan.cpp commands_plot.cpp commands_bench.cpp commands_report.cpp)
set_target_properties(pretouch_cli PROPERTIES OUTPUT_NAME pretouch INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(pretouch_cli PRIVATE pretouch::framework)
# Lets `perceive` find configs/default.yaml of this source tree (installs fall back to share/).
set_source_files_properties(frame_input.cpp commands_bench.cpp PROPERTIES COMPILE_DEFINITIONS PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# `--bag` deserialises ROS 1 messages when ROS 1 is there (bag_frame.cpp says why not rosbag).
if(PRETOUCH_HAVE_ROS)
  pkg_check_modules(ROS1_TF2 QUIET IMPORTED_TARGET tf2 tf2_msgs)
  # Compressed bags: Debian's libbz2-dev and liblz4-dev (which scripts/setup installs).
  find_package(BZip2 QUIET)
  pkg_check_modules(LZ4 QUIET IMPORTED_TARGET liblz4)
  if(ROS1_TF2_FOUND AND BZIP2_FOUND AND LZ4_FOUND)
    set_property(SOURCE bag_frame.cpp APPEND PROPERTY COMPILE_DEFINITIONS PRETOUCH_WITH_ROS_MSGS)
    target_link_libraries(pretouch_cli PRIVATE PkgConfig::ROS1_TF2 PkgConfig::ROS1 BZip2::BZip2
                                               PkgConfig::LZ4)
  endif()
endif()
