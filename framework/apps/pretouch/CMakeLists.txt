add_executable(pretouch_cli main.cpp commands_plugins.cpp commands_validate.cpp commands_run.cpp commands_perceive.cpp frame_input.cpp commands_plan.cpp commands_plot.cpp commands_bench.cpp commands_report.cpp)
set_target_properties(pretouch_cli PROPERTIES OUTPUT_NAME pretouch INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(pretouch_cli PRIVATE pretouch::framework)
# Lets `perceive` find configs/default.yaml of this source tree (installs fall back to share/).
set_source_files_properties(frame_input.cpp commands_bench.cpp PROPERTIES COMPILE_DEFINITIONS PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
