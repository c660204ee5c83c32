# Dependencies every part of the build uses. Heavy ones (PCL, CGAL, OMPL, FCL, FFTW) are found
# by the plugin folders that need them, so the framework never compiles against them.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

# Debian's octomap config gives include dirs and library names; wrap them in one target.
if(NOT TARGET pretouch_octomap)
  add_library(pretouch_octomap INTERFACE)
  target_include_directories(pretouch_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(pretouch_octomap INTERFACE ${OCTOMAP_LIBRARIES})
endif()

# CGAL is found once here (its config adds module paths, e.g. CGAL_Eigen3_support, only in the
# scope that finds it first); only plugin folders link it.
find_package(CGAL 5.5 QUIET)
