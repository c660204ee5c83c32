#include <gtest/gtest.h>

#include "cluster_planner.hpp"
#include "test_clouds.hpp"

using namespace pretouch;
using namespace pretouch::planning;
using namespace pretouch::planning::test;

namespace {
const TablePlane kTable = TablePlane::horizontal(0.75);
ClusterGraspPlanner baseline() {
  return ClusterGraspPlanner(ParamSet::defaults(ClusterPlannerOptions::baselineSchema()), false);
}
}  // namespace

TEST(PcaBaseline, IgnoresProbabilities) {
  // Same geometry, different p: the unweighted planner returns the same grasps.
  const GripperModel g;
  const auto sensed = boxCloud(0.6, 0.0, 0.75, Vec3(0.08, 0.05, 0.12), false, constantP(0.97));
  const auto mixed = boxCloud(0.6, 0.0, 0.75, Vec3(0.08, 0.05, 0.12), false,
                              [](const Vec3& x) { return x.x() > 0.6 ? 0.97 : 0.55; });
  const auto a = baseline().plan(sensed, g, kTable), b = baseline().plan(mixed, g, kTable);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].world_T_tool.isApprox(b[i].world_T_tool, 1e-12));
    EXPECT_DOUBLE_EQ(a[i].score, b[i].score);
  }
  ClusterPlanStats st;
  baseline().plan(mixed, g, kTable, &st);
  EXPECT_NEAR(st.box.massCentreWorld().x(), 0.6, 1e-9);
  EXPECT_DOUBLE_EQ(st.box.total_weight, static_cast<double>(mixed.size()));
}

TEST(PcaBaseline, CandidatesAreCollisionFreeAndDegenerateCloudsGiveNone) {
  const GripperModel g;
  const auto cloud = cylinderCloud(0.6, 0.0, 0.75, 0.035, 0.2, true, constantP(0.6));
  const auto cands = baseline().plan(cloud, g, kTable);
  ASSERT_FALSE(cands.empty());
  EXPECT_FALSE(anyCandidateCollides(cands, cloud, g, kTable));
  ProbabilisticCloud line;
  for (int i = 0; i < 40; ++i) line.points.push_back({Vec3(0.5, -0.1 + 0.005 * i, 0.7525), 0.97});
  EXPECT_TRUE(baseline().plan(line, g, kTable).empty());
  const auto disk = cylinderCloud(0.6, 0.0, 0.75, 0.04, 0.005, true, constantP(0.97));
  EXPECT_TRUE(baseline().plan(disk, g, kTable).empty());
}
