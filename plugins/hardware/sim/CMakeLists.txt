# The simulated tabletop world and the `sim` hardware plugin. The logic is a static library so
# the plugin's own tests link it directly; the module adds only the descriptor. CGAL and FCL are
# each confined to one translation unit behind a plain interface.
find_package(CGAL 5.5 REQUIRED)
find_package(fcl 0.7 REQUIRED)
# The physics judge (a lift test in MuJoCo) is built when MuJoCo is there (Debian libmujoco-dev,
# which scripts/setup installs); without it `judge: physics` is refused with a message.
find_package(mujoco CONFIG QUIET)

add_library(pretouch_sim_core STATIC
  mesh.cpp
  yaml_reader.cpp
  object_model.cpp
  mesh_obj.cpp
  mesh_soup_cgal.cpp
  scene.cpp
  triangle_index.cpp
  box_collider_fcl.cpp
  sim_world.cpp
  grasp_judge.cpp
  sim_hardware.cpp
  convex_pieces.cpp
  voxel_pieces.cpp)
if(TARGET mujoco::mujoco)
  target_sources(pretouch_sim_core PRIVATE physics_judge.cpp)
  message(STATUS "sim: physics judge with MuJoCo ${mujoco_VERSION}")
else()
  target_sources(pretouch_sim_core PRIVATE physics_judge_none.cpp)
  message(STATUS "sim: no MuJoCo found; the physics judge is left out")
endif()
set_target_properties(pretouch_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden)
target_include_directories(pretouch_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pretouch_sim_core PUBLIC pretouch::framework PRIVATE CGAL::CGAL fcl ${CMAKE_DL_LIBS})
if(TARGET mujoco::mujoco)
  target_link_libraries(pretouch_sim_core PRIVATE mujoco::mujoco)
  target_compile_definitions(pretouch_sim_core PUBLIC PRETOUCH_SIM_HAS_PHYSICS=1)
endif()
# Where the built-in scene lives in the source tree; an installed plugin falls back to
# <prefix>/share/pretouch/configs.
target_compile_definitions(pretouch_sim_core PRIVATE PRETOUCH_SIM_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")

pretouch_add_plugin(pretouch_sim KIND hardware SOURCES plugin.cpp LIBRARIES pretouch_sim_core)
pretouch_add_plugin_test(test_sim
  SOURCES test_world.cpp test_triangle_index.cpp test_loaders.cpp test_judge.cpp test_render.cpp
          test_physics.cpp
  LIBRARIES pretouch_sim_core pretouch_test_support Threads::Threads)
if(TARGET test_sim)
  # test_render renders through the kinect plugin as the build ships it (loaded, not linked).
  add_dependencies(test_sim pretouch_kinect)
  target_compile_definitions(test_sim PRIVATE PRETOUCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PRETOUCH_CMAKE_COMMAND="${CMAKE_COMMAND}")
endif()
