# OMPL plans in SE(3); FCL checks the gripper's boxes against FCL's OcTree over the live map and
# the table. The logic is a static library so the plugin's tests and the benchmark link it directly.
find_package(ompl 1.5 REQUIRED)
find_package(fcl 0.7 REQUIRED)

# Debian's OMPL config gives variables only. Its include list contains /usr/include, which must
# not become -isystem (it breaks GCC's #include_next of the C library headers).
if(NOT TARGET pretouch_ompl)
  set(_ompl_dirs ${OMPL_INCLUDE_DIRS})
  list(REMOVE_ITEM _ompl_dirs /usr/include)
  add_library(pretouch_ompl INTERFACE IMPORTED GLOBAL)
  set_target_properties(pretouch_ompl PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_ompl_dirs}"
    INTERFACE_LINK_LIBRARIES "${OMPL_LIBRARIES}")
endif()

add_library(pretouch_ompl_fcl_core STATIC collision_scene.cpp ompl_fcl.cpp)
set_target_properties(pretouch_ompl_fcl_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                        VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(pretouch_ompl_fcl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_ompl_fcl_core PUBLIC pretouch::framework PRIVATE pretouch_ompl fcl)

pretouch_add_plugin(pretouch_ompl_fcl KIND motion_checker SOURCES plugin.cpp LIBRARIES pretouch_ompl_fcl_core)
pretouch_add_plugin_test(test_ompl_fcl SOURCES test_ompl_fcl.cpp LIBRARIES pretouch_ompl_fcl_core)
