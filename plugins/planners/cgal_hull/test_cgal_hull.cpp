#include <gtest/gtest.h>

#include "hull_geometry.hpp"
#include "hull_planner.hpp"
#include "pretouch/core/error.hpp"
#include "test_clouds.hpp"

using namespace pretouch;
using namespace pretouch::planning;
using namespace pretouch::planning::test;

namespace {
const TablePlane kTable = TablePlane::horizontal(0.75);
HullGraspPlanner planner() {
  return HullGraspPlanner(ParamSet::defaults(HullPlannerOptions::schema()));
}
}  // namespace

TEST(CgalHull, HullAndBoxOfABox) {
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), true, constantP(0.97));
  std::vector<Vec3> pts;
  for (const auto& p : cloud.points) pts.push_back(p.position_m);
  const HullMesh hull = convexHull(pts);
  ASSERT_GE(hull.triangles.size(), 12u);
  // Every point lies inside (or on) every outward-facing triangle's plane.
  for (const auto& t : hull.triangles) {
    const Vec3 n = (hull.vertices[t[1]] - hull.vertices[t[0]])
                       .cross(hull.vertices[t[2]] - hull.vertices[t[0]]);
    for (const Vec3& p : pts) ASSERT_LE(n.normalized().dot(p - hull.vertices[t[0]]), 1e-9);
  }
  const OrientedBox obb = orientedBoundingBox(hull.vertices);
  Vec3 size = obb.size();
  std::sort(size.data(), size.data() + 3);
  EXPECT_NEAR(size[0], 0.035, 1e-4);  // cell centres span size - one cell
  EXPECT_NEAR(size[1], 0.055, 1e-4);
  EXPECT_NEAR(size[2], 0.095, 1e-4);
  std::vector<Vec3> flat = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0),
                            Vec3(0.5, 0.5, 0)};
  EXPECT_TRUE(convexHull(flat).triangles.empty());
}

TEST(CgalHull, AntipodalGraspsOnABoxAreCollisionFreeWithContactsOnOppositeFaces) {
  const GripperModel g;
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(0.97));
  HullPlanStats st;
  const auto cands = planner().plan(cloud, g, kTable, &st);
  ASSERT_FALSE(cands.empty());
  EXPECT_GT(st.antipodal_pairs, 0u);
  EXPECT_FALSE(anyCandidateCollides(cands, cloud, g, kTable));
  for (const auto& c : cands) {
    SCOPED_TRACE(c.family);
    EXPECT_EQ(c.family.rfind("antipodal_", 0), 0u);
    const double width = std::abs(c.closing_axis.x()) > 0.9 ? 0.06 : 0.04;
    EXPECT_NEAR((c.contacts_world[0] - c.contacts_world[1]).dot(c.closing_axis), width - 0.005,
                1e-6);
    EXPECT_LE(c.opening_m, g.max_opening_m);
    EXPECT_GT(c.opening_m, width);
  }
}

TEST(CgalHull, PrefersFacesThatStandOnEvidence) {
  // A 5 x 5 cm box: the +-x faces were seen (0.97), the +-y faces only inferred (0.55).
  const GripperModel g;
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.05, 0.05, 0.10), false, [](const Vec3& x) {
    return std::abs(std::abs(x.x() - 0.6) - 0.0225) < 1e-6 ? 0.97 : 0.55;
  });
  const auto cands = planner().plan(cloud, g, kTable);
  ASSERT_FALSE(cands.empty());
  EXPECT_GT(std::abs(cands.front().closing_axis.x()), 0.999);
  bool saw_y = false;
  for (const auto& c : cands)
    if (std::abs(c.closing_axis.y()) > 0.999) {
      saw_y = true;
      EXPECT_LT(c.score, cands.front().score);
    }
  EXPECT_TRUE(saw_y) << "the hypothesised pair is still a candidate, ranked lower";
}

TEST(CgalHull, EmptyDegenerateAndTooWideCloudsGiveNoCandidate) {
  const GripperModel g;
  ProbabilisticCloud empty, one, line;
  one.points = {{Vec3(0.6, 0, 0.8), 0.9}};
  for (int i = 0; i < 30; ++i) line.points.push_back({Vec3(0.55 + 0.005 * i, 0.0, 0.7525), 0.97});
  const auto disk = cylinderCloud(0.6, 0.0, 0.75, 0.04, 0.005, true, constantP(0.97));
  const auto wide = boxCloud(0.6, 0.0, 0.75, Vec3(0.12, 0.12, 0.08), true, constantP(0.97));
  for (const ProbabilisticCloud* c :
       std::initializer_list<const ProbabilisticCloud*>{&empty, &one, &line, &disk, &wide})
    EXPECT_TRUE(planner().plan(*c, g, kTable).empty());
}

TEST(CgalHull, CylinderGraspsAreCollisionFree) {
  const GripperModel g;
  const auto cloud = cylinderCloud(0.6, 0.0, 0.75, 0.035, 0.2, true,
                                   [](const Vec3& x) { return x.x() < 0.6 ? 0.97 : 0.6; });
  const auto cands = planner().plan(cloud, g, kTable);
  ASSERT_FALSE(cands.empty());
  EXPECT_FALSE(anyCandidateCollides(cands, cloud, g, kTable));
}

TEST(CgalHull, BadInputIsAClearError) {
  auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(0.97));
  cloud.points[0].p = std::numeric_limits<double>::infinity();
  EXPECT_THROW(planner().plan(cloud, GripperModel{}, kTable), Error);
}
