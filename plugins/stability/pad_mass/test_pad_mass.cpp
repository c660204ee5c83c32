#include <gtest/gtest.h>

#include "pad_mass.hpp"

using namespace pretouch;

namespace {

constexpr double kRes = 0.005;

// A wall of cells in the plane y = y0 (one cell thick), x and z on the 5 mm lattice around
// (0.6, y0, 0.8), each with probability p(x, z).
template <class F>
ProbabilisticCloud wall(double y0, double half_m, F p) {
  ProbabilisticCloud c;
  c.resolution_m = kRes;
  const int n = static_cast<int>(half_m / kRes);
  for (int i = -n; i <= n; ++i)
    for (int k = -n; k <= n; ++k) {
      const Vec3 x(0.6 + i * kRes, y0, 0.8 + k * kRes);
      c.points.push_back({x, p(x)});
    }
  return c;
}

// A grasp approaching along +x whose left pad meets the wall at (0.6, y0, 0.8).
GraspCandidate leftContactAt(double y0) {
  GraspCandidate g;
  g.world_T_tool = makePose(Vec3(0.6 - 0.18, y0 - 0.03, 0.8));
  g.opening_m = 0.06;
  g.contacts_world = {Vec3(0.6, y0, 0.8), Vec3(0.6, y0 - 0.06, 0.8)};
  return g;
}

plugins::PadMassStability metric() {
  return plugins::PadMassStability(ParamSet::defaults(plugins::PadMassStability::schema()));
}

}  // namespace

TEST(PadMass, SensedWallIsStableHypothesisedIsNot) {
  const auto m = metric();
  const auto sensed = wall(0.03, 0.04, [](const Vec3&) { return 0.97; });
  const auto guessed = wall(0.03, 0.04, [](const Vec3&) { return 0.55; });
  const auto a = m.evaluate(leftContactAt(0.03), GripperModel{}, sensed);
  const auto b = m.evaluate(leftContactAt(0.03), GripperModel{}, guessed);
  EXPECT_GE(a[Finger::left].s, 0.7);
  EXPECT_NEAR(a[Finger::left].s, 0.97 / 0.971, 1e-9);  // every footprint cell sensed
  EXPECT_LT(b[Finger::left].s, 0.7);
  EXPECT_NEAR(b[Finger::left].s, 0.55 / 0.971, 1e-9);
  // 28 x 17 mm pad on a 5 mm lattice: 5 x 3 or 5 x 4 sites depending on phase.
  EXPECT_GE(a[Finger::left].support_points, 15u);
  EXPECT_LE(a[Finger::left].support_points, 24u);
  // The right pad faces nothing.
  EXPECT_EQ(a[Finger::right].s, 0.0);
  EXPECT_EQ(a[Finger::right].support_points, 0u);
}

TEST(PadMass, HalfCoveredPadIsHalfSupported) {
  // The wall ends at x = 0.6: only the half of the pad at x <= 0.6 has cells behind it.
  const auto cloud = wall(0.03, 0.04, [](const Vec3&) { return 0.97; });
  ProbabilisticCloud half;
  half.resolution_m = kRes;
  for (const auto& p : cloud.points)
    if (p.position_m.x() <= 0.6 + 1e-9) half.points.push_back(p);
  const auto r = metric().evaluate(leftContactAt(0.03), GripperModel{}, half);
  EXPECT_GT(r[Finger::left].s, 0.45);
  EXPECT_LT(r[Finger::left].s, 0.7);
  // The probe target moves to the supported half.
  EXPECT_LT(r[Finger::left].contact_centroid_m.x(), 0.6 - 0.002);
}

TEST(PadMass, OnlyTheLayerAtTheContactCounts) {
  // Hypothesised cells deeper inside the object (behind the contact layer) and cells outside the
  // footprint do not raise the score; a denser cloud is clamped to 1.
  auto cloud = wall(0.03, 0.04, [](const Vec3&) { return 0.55; });
  const auto inner = wall(0.025, 0.04, [](const Vec3&) { return 0.97; });
  cloud.points.insert(cloud.points.end(), inner.points.begin(), inner.points.end());
  const auto r = metric().evaluate(leftContactAt(0.03), GripperModel{}, cloud);
  EXPECT_NEAR(r[Finger::left].s, 0.55 / 0.971, 1e-9);

  auto doubled = wall(0.03, 0.04, [](const Vec3&) { return 0.97; });
  const auto copy = doubled.points;
  doubled.points.insert(doubled.points.end(), copy.begin(), copy.end());
  EXPECT_EQ(metric().evaluate(leftContactAt(0.03), GripperModel{}, doubled)[Finger::left].s, 1.0);
}

TEST(PadMass, DeeperFootprintNormalisesByItsOwnCells) {
  // With a two-cell footprint a one-layer sensed wall is only half of a fully sensed pad.
  ParamSet p = ParamSet::defaults(plugins::PadMassStability::schema());
  p.set("depth_m", 0.01);
  const auto cloud = wall(0.03, 0.04, [](const Vec3&) { return 0.971; });
  const auto r = plugins::PadMassStability(p).evaluate(leftContactAt(0.03), GripperModel{}, cloud);
  EXPECT_NEAR(r[Finger::left].s, 0.5, 1e-9);
}

TEST(PadMass, FootprintFollowsTheToolOrientation) {
  // The same wall approached from above (tool x = -z): the footprint's long side is now along z
  // of the tool, i.e. world x, and still covers the wall.
  const auto cloud = wall(0.03, 0.04, [](const Vec3&) { return 0.97; });
  GraspCandidate g;
  g.world_T_tool.linear() = frameFromXY(-Vec3::UnitZ(), Vec3::UnitY());
  g.world_T_tool.translation() = Vec3(0.6, 0.0, 0.8 + 0.18);
  g.opening_m = 0.06;
  g.contacts_world = {Vec3(0.6, 0.03, 0.8), Vec3(0.6, -0.03, 0.8)};
  const auto r = metric().evaluate(g, GripperModel{}, cloud);
  EXPECT_NEAR(r[Finger::left].s, 0.97 / 0.971, 1e-9);
}

TEST(PadMass, EmptyCloudGivesZero) {
  const auto r = metric().evaluate(leftContactAt(0.03), GripperModel{}, ProbabilisticCloud{});
  EXPECT_EQ(r[Finger::left].s, 0.0);
  EXPECT_EQ(r[Finger::right].s, 0.0);
  EXPECT_TRUE(r[Finger::left].contact_centroid_m.allFinite());
}
