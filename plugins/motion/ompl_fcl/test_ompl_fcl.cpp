#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ompl_fcl.hpp"
#include "pretouch/core/error.hpp"

using namespace pretouch;
using plugins::OmplFclMotionChecker;

namespace {

constexpr double kTableZ = 0.75;
constexpr double kOpening = 0.08;

// Writes every cell whose centre lies in [lo, hi] with probability p (as a shape prior would).
void addCells(OccupancyMap& map, const Vec3& lo, const Vec3& hi, double p) {
  const double r = map.resolution();
  std::vector<std::pair<CellKey, double>> cells;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += r)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += r)
      for (double z = lo.z(); z <= hi.z() + 1e-9; z += r) {
        CellKey k;
        if (map.keyOf(Vec3(x, y, z), &k)) cells.emplace_back(k, p);
      }
  map.applyPrior(cells, PriorRule::set);
}

// A wall across the straight way from x = 0.4 to x = 0.8 at z = 1.0 (the gripper spans tool x
// +0.04 to +0.185), 2 cm thick, 40 cm wide, from the table up to z = 1.10.
void addWall(OccupancyMap& map, double p = 0.97) {
  addCells(map, Vec3(0.7025, -0.1975, 0.7525), Vec3(0.7175, 0.1975, 1.0975), p);
}

std::unique_ptr<OmplFclMotionChecker> checker(
    const std::map<std::string, ParamValue>& overrides = {}) {
  ParamSet p = ParamSet::defaults(OmplFclMotionChecker::schema());
  for (const auto& [k, v] : overrides) p.set(k, v);
  return std::make_unique<OmplFclMotionChecker>(p);
}

const Pose kStart = makePose(Vec3(0.4, 0.0, 1.0));
const Pose kGoal = makePose(Vec3(0.8, 0.0, 1.0));

bool samePath(const MotionPlan& a, const MotionPlan& b) {
  if (a.waypoints.size() != b.waypoints.size()) return false;
  for (std::size_t i = 0; i < a.waypoints.size(); ++i)
    if (!(a.waypoints[i].matrix().array() == b.waypoints[i].matrix().array()).all()) return false;
  return true;
}

}  // namespace

TEST(OmplFcl, FreeSpaceIsFree) {
  OccupancyMap map;
  auto m = checker();
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  std::string why = "stale";
  EXPECT_TRUE(m->segmentFree(kStart, kGoal, kOpening, &why)) << why;
  EXPECT_TRUE(why.empty());
  const MotionPlan straight = m->planPath(kStart, kGoal, kOpening);
  ASSERT_TRUE(straight.found) << straight.reason;
  ASSERT_EQ(straight.waypoints.size(), 2u);  // the free straight segment, no planning
  EXPECT_TRUE(straight.waypoints.back().isApprox(kGoal));

  // Planning proper (no straight shortcut) also ends exactly at the caller's goal.
  auto planned = checker({{"try_straight_first", false}});
  planned->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  const Pose turned = makePose(Vec3(0.6, 0.2, 1.1), 0.3, 0.0, 1.2);
  const MotionPlan p = planned->planPath(kStart, turned, kOpening);
  ASSERT_TRUE(p.found) << p.reason;
  EXPECT_TRUE(p.waypoints.front().isApprox(kStart));
  EXPECT_TRUE(p.waypoints.back().isApprox(turned));
  EXPECT_GT(p.planning_time_s, 0.0);
}

TEST(OmplFcl, TheTableBlocks) {
  OccupancyMap map;
  auto m = checker();
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  std::string why;
  // The palm spans tool z -0.026 to +0.026: 4 mm above the table top is free, 4 mm into it is not.
  EXPECT_TRUE(
      m->segmentFree(makePose(Vec3(0.5, 0, 0.78)), makePose(Vec3(0.6, 0, 0.78)), kOpening, &why))
      << why;
  EXPECT_FALSE(
      m->segmentFree(makePose(Vec3(0.5, 0, 1.0)), makePose(Vec3(0.5, 0, 0.772)), kOpening, &why));
  EXPECT_NE(why.find("table"), std::string::npos) << why;
  EXPECT_NE(why.find("palm"), std::string::npos) << why;
  // A table whose plane is tilted: a pose that is free over a flat table at that height is not.
  TablePlane tilted;
  tilted.normal = Vec3(-0.3, 0.0, 1.0).normalized();  // rising towards +x
  tilted.centre_m = Vec3(0.5, 0.0, kTableZ);
  tilted.offset_m = -tilted.normal.dot(tilted.centre_m);
  m->setEnvironment(map, tilted, GripperModel{});
  EXPECT_FALSE(
      m->segmentFree(makePose(Vec3(0.45, 0, 0.78)), makePose(Vec3(0.45, 0, 0.78)), kOpening, &why));
}

TEST(OmplFcl, AWallBlocksTheStraightWayButThePlannerGoesAround) {
  OccupancyMap map;
  addWall(map);
  auto m = checker();
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  EXPECT_GT(m->scene().obstacleCells(), 20000u);
  std::string why;
  ASSERT_FALSE(m->segmentFree(kStart, kGoal, kOpening, &why));
  EXPECT_NE(why.find("map cell"), std::string::npos) << why;
  EXPECT_NE(why.find("p = 0.97"), std::string::npos) << why;

  const MotionPlan plan = m->planPath(kStart, kGoal, kOpening);
  ASSERT_TRUE(plan.found) << plan.reason;
  ASSERT_GE(plan.waypoints.size(), 3u);
  EXPECT_TRUE(plan.waypoints.front().isApprox(kStart));
  EXPECT_TRUE(plan.waypoints.back().isApprox(kGoal));
  double top_z = 0.0;
  for (const Pose& w : plan.waypoints) top_z = std::max(top_z, w.translation().z());
  EXPECT_GT(top_z, 1.10) << "the way around leads over the wall";

  // Every waypoint and every interpolated step is free, at the planner's own step and, by an
  // independent checker, at a step four times finer.
  auto fine = checker({{"step_m", 0.0005}, {"step_deg", 0.5}});
  fine->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  for (std::size_t i = 0; i + 1 < plan.waypoints.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_TRUE(m->segmentFree(plan.waypoints[i], plan.waypoints[i + 1], kOpening, &why)) << why;
    EXPECT_TRUE(fine->segmentFree(plan.waypoints[i], plan.waypoints[i + 1], kOpening, &why)) << why;
  }
}

TEST(OmplFcl, HypothesisedCellsBlockOnlyWhenAboveTheObstacleThreshold) {
  OccupancyMap map;
  addCells(map, Vec3(0.7025, -0.0175, 0.9825), Vec3(0.7175, 0.0175, 1.0175),
           0.55);  // a prior's guess
  std::string why;
  auto cautious = checker({{"obstacle_min_p", 0.5}});
  cautious->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  EXPECT_FALSE(cautious->segmentFree(kStart, kGoal, kOpening, &why));
  EXPECT_NE(why.find("p = 0.55"), std::string::npos) << why;
  auto bold = checker({{"obstacle_min_p", 0.6}});
  bold->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  EXPECT_TRUE(bold->segmentFree(kStart, kGoal, kOpening, &why)) << why;
  EXPECT_EQ(bold->scene().obstacleCells(), 0u);
}

TEST(OmplFcl, ThePalmReachesIntoFaintCellsOnlyByItsInset) {
  // Cells between the fingers whose cubes begin at world x = 0.640; the palm's front (tool x
  // 0.138) stands 2 mm into them with the tool at x = 0.504, 3.5 mm with it at x = 0.5055.
  const Pose two_mm_in = makePose(Vec3(0.504, 0.0, 1.0)), deeper = makePose(Vec3(0.5055, 0.0, 1.0));
  auto freeAt = [](double p, double inset_m, const Pose& pose) {
    OccupancyMap map;
    addCells(map, Vec3(0.6425, -0.0125, 0.9875), Vec3(0.6425, 0.0125, 1.0125), p);
    auto m = checker({{"obstacle_min_p", 0.66}, {"palm_inset_m", inset_m}});
    m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
    std::string why;
    return m->segmentFree(pose, pose, kOpening, &why);
  };
  EXPECT_TRUE(freeAt(0.75, 0.0025, two_mm_in));  // a hypothesis: its surface is a guess
  EXPECT_FALSE(freeAt(0.75, 0.0, two_mm_in));    // no inset: every cell stops it at its face
  EXPECT_FALSE(freeAt(0.9, 0.0025, two_mm_in));  // a firm cell stops it at its face
  EXPECT_FALSE(freeAt(0.75, 0.0025, deeper));    // no further than the inset
  EXPECT_TRUE(freeAt(0.75, 0.0, makePose(Vec3(0.5015, 0.0, 1.0))));  // short of the face
}

TEST(OmplFcl, ThePalmAboveTheFingersReachesIntoFirmCellsWithPalmOutsidePadsInset) {
  // Firm cells (p 0.9) whose cubes begin at world x = 0.640, between the fingers, either above
  // the fingers' height (z 1.015 - 1.025: the palm reaches 1.026) or beside it (z 0.995 -
  // 1.005); the palm's front stands 2 mm into them with the tool at x = 0.504.
  const Pose two_mm_in = makePose(Vec3(0.504, 0.0, 1.0));
  auto freeAt = [&](double z_lo, double z_hi, bool outside) {
    OccupancyMap map;
    addCells(map, Vec3(0.6425, -0.0125, z_lo), Vec3(0.6425, 0.0125, z_hi), 0.9);
    auto m = checker(
        {{"obstacle_min_p", 0.66}, {"palm_inset_m", 0.0025}, {"palm_outside_pads_inset", outside}});
    m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
    std::string why;
    return m->segmentFree(two_mm_in, two_mm_in, kOpening, &why);
  };
  EXPECT_TRUE(freeAt(1.0175, 1.0225, true));    // above the fingers: a lid's rim cells
  EXPECT_FALSE(freeAt(1.0175, 1.0225, false));  // without the option firm cells stop it
  EXPECT_FALSE(freeAt(0.9975, 1.0025, true));   // beside the fingers they always do
}

TEST(OmplFcl, TheFingersAreWhereTheOpeningPutsThem) {
  OccupancyMap map;
  // One column of cells on the closing axis between the pads (tool x = 0.16 at the pose below).
  addCells(map, Vec3(0.6625, -0.0025, 0.9625), Vec3(0.6625, -0.0025, 1.0375), 0.97);
  auto m = checker();
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  const Pose around = makePose(Vec3(0.5, 0.0, 1.0));
  std::string why;
  EXPECT_TRUE(m->segmentFree(around, around, 0.08, &why))
      << why;                                               // the column stands between the pads
  EXPECT_FALSE(m->segmentFree(around, around, 0.0, &why));  // closed fingers go through it
  EXPECT_NE(why.find("finger"), std::string::npos) << why;
}

TEST(OmplFcl, StartOrGoalInCollisionIsReportedNotPlanned) {
  OccupancyMap map;
  addWall(map);
  auto m = checker();
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  const Pose in_wall =
      makePose(Vec3(0.6, 0.0, 1.0));  // palm from x 0.64 to 0.738, through the wall
  const MotionPlan a = m->planPath(in_wall, kGoal, kOpening);
  EXPECT_FALSE(a.found);
  EXPECT_TRUE(a.waypoints.empty());
  EXPECT_EQ(a.reason.rfind("start pose is in collision", 0), 0u) << a.reason;
  EXPECT_NE(a.reason.find("map cell"), std::string::npos) << a.reason;
  const MotionPlan b = m->planPath(kStart, makePose(Vec3(0.5, 0.0, 0.74)), kOpening);
  EXPECT_FALSE(b.found);
  EXPECT_EQ(b.reason.rfind("goal pose is in collision", 0), 0u) << b.reason;
  EXPECT_NE(b.reason.find("table"), std::string::npos) << b.reason;
}

TEST(OmplFcl, NoPathIsANamedFailureWithinTheTimeLimit) {
  OccupancyMap map;
  // Goal inside a closed box of cells: free itself, unreachable from outside.
  addCells(map, Vec3(0.5025, -0.1475, 0.8525), Vec3(0.9975, 0.1475, 0.8575), 0.97);
  addCells(map, Vec3(0.5025, -0.1475, 1.1425), Vec3(0.9975, 0.1475, 1.1475), 0.97);
  addCells(map, Vec3(0.5025, -0.1475, 0.8525), Vec3(0.5075, 0.1475, 1.1475), 0.97);
  addCells(map, Vec3(0.9925, -0.1475, 0.8525), Vec3(0.9975, 0.1475, 1.1475), 0.97);
  addCells(map, Vec3(0.5025, -0.1475, 0.8525), Vec3(0.9975, -0.1425, 1.1475), 0.97);
  addCells(map, Vec3(0.5025, 0.1425, 0.8525), Vec3(0.9975, 0.1475, 1.1475), 0.97);
  auto m = checker({{"time_limit_s", 0.2}});
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  const Pose inside = makePose(Vec3(0.55, 0.0, 1.0)), outside = makePose(Vec3(0.2, 0.0, 1.0));
  std::string why;
  ASSERT_TRUE(m->segmentFree(inside, inside, kOpening, &why)) << why;
  ASSERT_TRUE(m->segmentFree(outside, outside, kOpening, &why)) << why;
  const MotionPlan p = m->planPath(outside, inside, kOpening);
  EXPECT_FALSE(p.found);
  EXPECT_NE(p.reason.find("no collision-free path"), std::string::npos) << p.reason;
  EXPECT_LT(p.planning_time_s, 1.0);
}

TEST(OmplFcl, SameSeedGivesTheSamePath) {
  OccupancyMap map;
  addWall(map);
  auto a = checker({{"seed", std::int64_t{7}}});
  auto b = checker({{"seed", std::int64_t{7}}});
  auto other = checker({{"seed", std::int64_t{8}}});
  a->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  b->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  other->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  const MotionPlan first = a->planPath(kStart, kGoal, kOpening);
  ASSERT_TRUE(first.found) << first.reason;
  const MotionPlan from_other =
      other->planPath(kStart, kGoal, kOpening);  // moves OMPL's seed sequence on
  ASSERT_TRUE(from_other.found) << from_other.reason;
  const MotionPlan second = b->planPath(kStart, kGoal, kOpening);
  const MotionPlan again = a->planPath(kStart, kGoal, kOpening);
  EXPECT_TRUE(samePath(first, second));
  EXPECT_TRUE(samePath(first, again));
  EXPECT_FALSE(samePath(first, from_other)) << "a different seed should explore differently";
}

TEST(OmplFcl, EveryPlannerFindsAWayOverALowWall) {
  // Lower than the wall above, to keep ten planners quick; still across the straight way.
  OccupancyMap map;
  addCells(map, Vec3(0.7025, -0.1975, 0.7525), Vec3(0.7175, 0.1975, 0.9975), 0.97);
  for (const std::string name : {"rrt", "rrt_star", "prm", "lazy_prm", "kpiece", "bkpiece",
                                 "lbkpiece", "est", "bi_est", "sbl"}) {
    SCOPED_TRACE(name);
    auto m = checker({{"planner", name}, {"time_limit_s", 0.5}});
    m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
    const MotionPlan p = m->planPath(kStart, kGoal, kOpening);
    ASSERT_TRUE(p.found) << p.reason;
    std::string why;
    ASSERT_FALSE(m->segmentFree(kStart, kGoal, kOpening, &why));
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i)
      EXPECT_TRUE(m->segmentFree(p.waypoints[i], p.waypoints[i + 1], kOpening, &why)) << why;
  }
}

TEST(OmplFcl, BadInputIsAClearError) {
  OccupancyMap map;
  auto m = checker();
  std::string why;
  EXPECT_THROW(m->segmentFree(kStart, kGoal, kOpening, &why), Error);  // no environment yet
  EXPECT_THROW(m->planPath(kStart, kGoal, kOpening), Error);
  m->setEnvironment(map, TablePlane::horizontal(kTableZ), GripperModel{});
  EXPECT_THROW(m->segmentFree(kStart, kGoal, 0.2, &why), Error);  // wider than the gripper opens
  EXPECT_THROW(m->planPath(kStart, kGoal, -0.01), Error);
  Pose bad = kGoal;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(m->segmentFree(kStart, bad, kOpening, &why), Error);
  EXPECT_THROW(m->planPath(bad, kGoal, kOpening), Error);
  try {
    m->planPath(kStart, kGoal, 0.5);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("opening"), std::string::npos) << e.what();
  }
  TablePlane broken = TablePlane::horizontal(kTableZ);
  broken.normal = Vec3::Zero();
  EXPECT_THROW(m->setEnvironment(map, broken, GripperModel{}), Error);
}
