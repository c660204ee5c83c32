add_executable(pretouch_cli main.cpp commands_plugins.cpp commands_validate.cpp commands_run.cpp)
set_target_properties(pretouch_cli PROPERTIES OUTPUT_NAME pretouch INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(pretouch_cli PRIVATE pretouch::framework)
