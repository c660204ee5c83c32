// The grid's radius neighbours against PCL's k-d tree on the same points: the same sets in the
// same order, on a lattice of map cells (where distances tie exactly at the radius), on random
// points, far from the origin and on degenerate input.
#include <gtest/gtest.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <random>

#include "surface_normals.hpp"

using namespace pretouch;
using namespace pretouch::planning;

namespace {

void expectSameAsKdTree(const std::vector<Vec3>& points, double radius_m) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const Vec3& p : points)
    cloud->points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                               static_cast<float>(p.z()));
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const Neighbourhoods n = radiusNeighbours(points, radius_m);
  ASSERT_EQ(n.start.size(), points.size() + 1);
  std::vector<int> idx;
  std::vector<float> d2;
  std::size_t total = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    tree.radiusSearch(cloud->points[i], radius_m, idx, d2);
    const std::vector<int> ours(n.index.begin() + n.start[i], n.index.begin() + n.start[i + 1]);
    ASSERT_EQ(ours, idx) << "point " << i << " of " << points.size() << ", radius " << radius_m;
    total += idx.size();
  }
  EXPECT_GT(total, points.size());  // more than each point itself: there was something to find
}

std::vector<Vec3> lattice(const Vec3& origin, int n, double step) {
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if ((i + 2 * j + 3 * k) % 4 != 0)  // not every cell: holes, as a map has
          out.push_back(origin + step * Vec3(i + 0.5, j + 0.5, k + 0.5));
  return out;
}

}  // namespace

TEST(RadiusNeighbours, AreThoseOfPclsKdTreeInItsOrder) {
  // 5 mm cells a metre out: a radius of 2 cells ties exactly with the cells 2 steps away.
  for (double r : {0.005, 0.0051, 0.0075, 0.01, 0.012})
    expectSameAsKdTree(lattice(Vec3(0.6, -0.1, 0.75), 12, 0.005), r);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3> random;
  for (int i = 0; i < 3000; ++i) random.push_back(Vec3(0.7 + u(rng), u(rng), 0.8 + u(rng)));
  expectSameAsKdTree(random, 0.01);
  // Far from the origin and on the negative side (floor of negative cell coordinates).
  expectSameAsKdTree(lattice(Vec3(-250.0, 1234.5, -3.0), 8, 0.005), 0.0101);
  // Duplicates: equal distances, ordered by index.
  std::vector<Vec3> dup(20, Vec3(0.5, 0.5, 0.5));
  dup.push_back(Vec3(0.501, 0.5, 0.5));
  expectSameAsKdTree(dup, 0.005);
}

TEST(RadiusNeighbours, DegenerateInputIsEmptyNotACrash) {
  EXPECT_EQ(radiusNeighbours({}, 0.01).start, std::vector<int>{0});
  const Neighbourhoods zero = radiusNeighbours({Vec3::Zero(), Vec3::Zero()}, 0.0);
  EXPECT_EQ(zero.start, (std::vector<int>{0, 0, 0}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Neighbourhoods bad = radiusNeighbours({Vec3(nan, 0, 0), Vec3::Zero()}, 0.01);
  EXPECT_EQ(bad.start, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(bad.index, std::vector<int>{1});
}
