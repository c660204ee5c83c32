// The surface planner's neighbour search against stock PCL on the same cells: KdTreeFLANN's
// radiusSearch per cell (the tree built once) beside radiusNeighbours' grid, on the walls of
// cylinders of 5 mm cells the size of the shipped objects, at the planner's normal radius and
// twice it. Every neighbourhood is compared (same indices, same order).
//
//   bench_normals [--repeats N]
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "surface_normals.hpp"
#include "test_clouds.hpp"

using namespace pretouch;
using namespace pretouch::planning;
using test::constantP;
using test::cylinderCloud;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0 && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_normals [--repeats N]\n");
      return 2;
    }
  }
  struct Case {
    const char* what;
    double radius_m, height_m;
  };
  const Case cases[] = {
      {"tumbler 35 mm", 0.035, 0.095}, {"press 50 mm", 0.05, 0.25}, {"jug 60 mm", 0.06, 0.2}};
  std::printf("%-16s %7s %9s %10s %10s %8s  %s\n", "cloud", "cells", "radius_m", "pcl_ms",
              "ours_ms", "ratio", "neighbours");
  bool all_equal = true;
  for (const Case& c : cases) {
    const ProbabilisticCloud cloud =
        cylinderCloud(0.7, 0.0, 0.75, c.radius_m, c.height_m, false, constantP(0.9));
    std::vector<Vec3> pts;
    for (const auto& p : cloud.points) pts.push_back(p.position_m);
    for (const double r : {0.0125, 0.025}) {
      double pcl_ms = 1e30, ours_ms = 1e30;
      std::vector<std::vector<int>> theirs(pts.size());
      Neighbourhoods ours;
      for (int k = 0; k < repeats; ++k) {
        const auto t0 = Clock::now();
        pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
        for (const Vec3& p : pts)
          pc->points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                  static_cast<float>(p.z()));
        pc->width = static_cast<std::uint32_t>(pc->points.size());
        pc->height = 1;
        pcl::KdTreeFLANN<pcl::PointXYZ> tree;
        tree.setInputCloud(pc);
        std::vector<float> d2;
        for (std::size_t i = 0; i < pts.size(); ++i)
          tree.radiusSearch(pc->points[i], r, theirs[i], d2);
        const auto t1 = Clock::now();
        ours = radiusNeighbours(pts, r);
        const auto t2 = Clock::now();
        pcl_ms = std::min(pcl_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
        ours_ms = std::min(ours_ms, std::chrono::duration<double, std::milli>(t2 - t1).count());
      }
      bool equal = true;
      for (std::size_t i = 0; i < pts.size(); ++i)
        equal &= std::vector<int>(ours.index.begin() + ours.start[i],
                                  ours.index.begin() + ours.start[i + 1]) == theirs[i];
      all_equal &= equal;
      std::printf("%-16s %7zu %9.4f %10.2f %10.2f %7.1fx  %s\n", c.what, pts.size(), r, pcl_ms,
                  ours_ms, pcl_ms / ours_ms, equal ? "all equal" : "DIFFER");
    }
  }
  std::printf(
      "\nbest of %d runs, one core; pcl: the k-d tree built and searched per cell; ratio: pcl / "
      "ours; every neighbourhood equal: %s\n",
      repeats, all_equal ? "yes" : "NO");
  return all_equal ? 0 : 1;
}
