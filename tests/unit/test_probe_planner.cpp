// The probe planner on hand-made clouds, with a motion checker whose free space the test sets.
#include <gtest/gtest.h>

#include "pretouch/engine/probe_planner.hpp"

using namespace pretouch;

namespace {

constexpr double kCell = 0.005;

/// A block of cells, centres on a 5 mm grid, at probability p.
ProbabilisticCloud block(const Vec3& lo, const Vec3& hi, double p) {
  ProbabilisticCloud c;
  c.resolution_m = kCell;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += kCell)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += kCell)
      for (double z = lo.z(); z <= hi.z() + 1e-9; z += kCell)
        c.points.push_back({Vec3(x, y, z), p});
  return c;
}

/// A side grasp along world +x across world y (left finger on +y) of the block around
/// (0.70, 0, 0.82), its pads at the block's sides.
GraspCandidate sideGrasp(const GripperModel& g) {
  GraspCandidate c;
  c.world_T_tool.translation() = Vec3(0.70 - g.pad_centre_x_m, 0.0, 0.82);
  c.world_T_pregrasp = c.world_T_tool;
  c.world_T_pregrasp.translation().x() -= g.pregrasp_backoff_m;
  c.opening_m = 0.06;
  c.contacts_world = {Vec3(0.70, 0.02, 0.82), Vec3(0.70, -0.02, 0.82)};
  c.family = "side";
  return c;
}

/// Free space is a straight corridor: segments are free up to `free_m` from where a probe
/// starts; paths are found or not as the test says. Records the obstacle thresholds it saw.
class CorridorChecker final : public MotionChecker {
 public:
  double free_m = 1.0;
  bool path_found = true;
  double threshold = 0.5;
  std::vector<double> thresholds_in_segments;
  void setEnvironment(const OccupancyMap&, const TablePlane&, const GripperModel&) override {}
  MotionPlan planPath(const Pose&, const Pose& goal, double) override {
    MotionPlan p;
    p.found = path_found;
    if (!p.found) p.reason = "the corridor is closed";
    p.waypoints = {goal};
    return p;
  }
  double obstacleThreshold() const override { return threshold; }
  void setObstacleThreshold(double p) override { threshold = p; }
  bool segmentFree(const Pose& from, const Pose& to, double, std::string* why) override {
    thresholds_in_segments.push_back(threshold);
    const bool ok = (to.translation() - from.translation()).norm() <= free_m + 1e-12;
    if (!ok && why) *why = "a wall";
    return ok;
  }
};

struct ProbePlannerTest : ::testing::Test {
  LoopConfig loop;
  GripperModel gripper;
  ProbabilisticCloud cloud = block(Vec3(0.69, -0.02, 0.81), Vec3(0.71, 0.02, 0.83), 0.6);
  ProbePlanner planner{loop, gripper, kCell, Vec3::UnitZ()};
  GraspCandidate g = sideGrasp(gripper);
};

}  // namespace

TEST_F(ProbePlannerTest, AimsAlongTheClosingDirectionFromTheBackoff) {
  const ProbePlan left = planner.aim(g, Finger::left, FingerStability{}, cloud);
  ASSERT_TRUE(left.ok);
  // The left finger closes toward -y; it first meets the block's +y face, at y = 0.02.
  EXPECT_NEAR(left.motion.direction.y(), -1.0, 1e-9);
  EXPECT_NEAR(left.motion.target_m.y(), 0.02, 0.5 * kCell);
  EXPECT_NEAR(left.motion.world_T_sensor_start.translation().y(), 0.02 + loop.probe_backoff_m,
              0.5 * kCell);
  EXPECT_DOUBLE_EQ(left.motion.travel_m, loop.probe_backoff_m + loop.probe_overshoot_m);
  // The sensor's z is the line of travel; the probe is closed at the gripper's smallest opening.
  EXPECT_TRUE(left.motion.world_T_sensor_start.linear().col(2).isApprox(left.motion.direction));
  EXPECT_DOUBLE_EQ(left.motion.opening_m, gripper.min_opening_m);
  // The sensor sits where the tool pose says it does.
  const Pose sensor = left.world_T_tool * gripper.toolTSensor(Finger::left, left.motion.opening_m);
  EXPECT_TRUE(sensor.isApprox(left.motion.world_T_sensor_start, 1e-9));

  const ProbePlan right = planner.aim(g, Finger::right, FingerStability{}, cloud);
  EXPECT_NEAR(right.motion.direction.y(), 1.0, 1e-9);
  EXPECT_NEAR(right.motion.target_m.y(), -0.02, 0.5 * kCell);
}

TEST_F(ProbePlannerTest, TheKnnTargetIsTheMetricsCentroid) {
  LoopConfig knn = loop;
  knn.probe_target = LoopConfig::ProbeTarget::knn_centroid;
  const ProbePlanner p(knn, gripper, kCell, Vec3::UnitZ());
  FingerStability fs;
  fs.contact_centroid_m = Vec3(0.70, 0.02, 0.815);
  const ProbePlan plan = p.aim(g, Finger::left, fs, cloud);
  // Along the direction of travel the aim is the centroid's; across, it slides onto the cells.
  EXPECT_NEAR(plan.motion.target_m.y(), 0.02, 1e-9);
}

TEST_F(ProbePlannerTest, FirstTouchIsTheOutermostCellNearestThePadCentre) {
  ProbabilisticCloud c = cloud;
  c.points.push_back({Vec3(0.70, 0.03, 0.82), 0.55});  // a bump sticking out toward the left pad
  EXPECT_TRUE(planner.firstTouch(g, Finger::left, c).isApprox(Vec3(0.70, 0.03, 0.82)));
  // Nothing in the finger's sweep: the planner's own contact.
  EXPECT_TRUE(
      planner.firstTouch(g, Finger::left, ProbabilisticCloud{}).isApprox(g.contacts_world[0]));
}

TEST_F(ProbePlannerTest, FaceContactMeasuresBothFingertipFaces) {
  const ProbePlan plan = planner.aim(g, Finger::left, FingerStability{}, cloud);
  const FaceContact fc =
      planner.faceContact(cloud, plan.motion.world_T_sensor_start, -1.0, plan.motion.travel_m);
  // The probing face reaches the block after the backoff, within a cell.
  EXPECT_NEAR(fc.own_first_m, loop.probe_backoff_m, kCell);
  EXPECT_GE(fc.other_first_m, fc.own_first_m);
}

TEST_F(ProbePlannerTest, ARepeatedProbeIsPassedOver) {
  const ProbePlan plan = planner.aim(g, Finger::left, FingerStability{}, cloud);
  EXPECT_TRUE(planner.unlessRepeated(plan, {}).ok);
  const ProbePlan again = planner.unlessRepeated(plan, {plan.motion});
  EXPECT_FALSE(again.ok);
  EXPECT_TRUE(again.repeat);
  EXPECT_NE(again.why_not.find("already probed there"), std::string::npos);
  ProbeMotion opposite = plan.motion;
  opposite.direction = -opposite.direction;  // the same place from the other side is new
  EXPECT_TRUE(planner.unlessRepeated(plan, {opposite}).ok);
}

TEST_F(ProbePlannerTest, ClearCutsTheTravelWhereTheCorridorEndsAndRestoresTheThreshold) {
  CorridorChecker m;
  const ProbePlan plan = planner.aim(g, Finger::left, FingerStability{}, cloud);
  m.free_m = 0.04;
  const ProbePlan cut = planner.clear(plan, m, Pose::Identity(), cloud);
  ASSERT_TRUE(cut.ok) << cut.why_not;
  EXPECT_NEAR(cut.motion.travel_m, 0.04, 1e-4);  // bisection to 70 mm / 2^10
  EXPECT_LE(cut.motion.travel_m, 0.04);
  for (double t : m.thresholds_in_segments) EXPECT_DOUBLE_EQ(t, loop.probe_obstacle_min_p);
  EXPECT_DOUBLE_EQ(m.threshold, 0.5) << "the checker's threshold is restored";

  m.free_m = 0.01;  // less than half the backoff
  const ProbePlan blocked = planner.clear(plan, m, Pose::Identity(), cloud);
  EXPECT_FALSE(blocked.ok);
  EXPECT_NE(blocked.why_not.find("probe travel blocked after"), std::string::npos);
  EXPECT_FALSE(blocked.repeat);

  m.free_m = 1.0;
  m.path_found = false;
  const ProbePlan nopath = planner.clear(plan, m, Pose::Identity(), cloud);
  EXPECT_FALSE(nopath.ok);
  EXPECT_NE(nopath.why_not.find("no free path to the probe start: the corridor is closed"),
            std::string::npos);
}

TEST_F(ProbePlannerTest, ThePalmAndTheOtherFingerStopShortOfBelievedCells) {
  CorridorChecker m;  // the checker sees nothing in the way
  // A believed cell beside the probing finger, where the other finger (closed, beside it along
  // the table normal) passes: the travel stops before it.
  const ProbePlan plan = planner.aim(g, Finger::left, FingerStability{}, cloud);
  ProbabilisticCloud c = cloud;
  const Pose tool = plan.world_T_tool;
  const Box other = gripper.fingerBox(Finger::right, plan.motion.opening_m);
  // 65 mm ahead of the finger box's centre: 41.5 mm ahead of its leading face, less the margins.
  const Vec3 in_path = tool * (0.5 * (other.min_m + other.max_m)) + 0.065 * plan.motion.direction;
  c.points.push_back({in_path, 0.55});
  const ProbePlan cut = planner.clear(plan, m, Pose::Identity(), c);
  ASSERT_TRUE(cut.ok) << cut.why_not;
  EXPECT_NEAR(cut.motion.travel_m, 0.0415 - 2 * 0.5 * kCell, 1e-6);
  // Nearer than half the backoff: no probe at all.
  c.points.push_back({in_path - 0.03 * plan.motion.direction, 0.55});
  const ProbePlan blocked = planner.clear(plan, m, Pose::Identity(), c);
  EXPECT_FALSE(blocked.ok);
  EXPECT_NE(blocked.why_not.find("probe travel blocked"), std::string::npos);
}

TEST_F(ProbePlannerTest, OffersTheFingersStackedAlongTheNormalFirstThenSideBySide) {
  const std::vector<ProbePlan> ways = planner.aimings(g, Finger::left, FingerStability{}, cloud);
  ASSERT_EQ(ways.size(), 4u);
  for (std::size_t k = 0; k < ways.size(); ++k) {
    const ProbePlan& w = ways[k];
    EXPECT_TRUE(w.ok);
    EXPECT_TRUE(w.motion.direction.isApprox(ways[0].motion.direction));
    // Tool y runs from the right finger to the left one: along the table normal for the first
    // two, level for the other two.
    const double along_up = std::abs(w.world_T_tool.linear().col(1).dot(Vec3::UnitZ()));
    EXPECT_NEAR(along_up, k < 2 ? 1.0 : 0.0, 1e-9) << "way " << k;
    // Whichever way it is held, the probing sensor leads toward the contact area.
    const Pose sensor = w.world_T_tool * gripper.toolTSensor(Finger::left, w.motion.opening_m);
    EXPECT_TRUE(sensor.isApprox(w.motion.world_T_sensor_start, 1e-9));
    EXPECT_NEAR(w.motion.target_m.y(), 0.02, 0.5 * kCell);
  }
  // The two level ways are mirror images: the other finger on either side of the probing one.
  EXPECT_NEAR(ways[2].world_T_tool.linear().col(1).dot(ways[3].world_T_tool.linear().col(1)), -1.0,
              1e-9);
  EXPECT_TRUE(planner.aim(g, Finger::left, FingerStability{}, cloud)
                  .world_T_tool.isApprox(ways[0].world_T_tool, 1e-12));
}

TEST_F(ProbePlannerTest, ChoosesTheFirstWayTheCheckerClearsUnlessTheSpotWasProbed) {
  CorridorChecker m;  // the checker sees nothing in the way
  const std::vector<ProbePlan> ways = planner.aimings(g, Finger::left, FingerStability{}, cloud);
  const ProbePlan chosen =
      planner.choose(g, Finger::left, FingerStability{}, cloud, {}, &m, Pose::Identity());
  ASSERT_TRUE(chosen.ok) << chosen.why_not;
  EXPECT_TRUE(chosen.world_T_tool.isApprox(ways[0].world_T_tool, 1e-12));
  // A believed cell where the first way's other finger passes, 15 mm ahead of its face: that way
  // is blocked (less than half the backoff), so the next one is taken.
  ProbabilisticCloud c = cloud;
  const Box other = gripper.fingerBox(Finger::right, ways[0].motion.opening_m);
  c.points.push_back({ways[0].world_T_tool * Vec3(other.max_m.x(),
                                                  0.5 * (other.min_m.y() + other.max_m.y()), 0.0) +
                          0.015 * ways[0].motion.direction,
                      0.6});
  ASSERT_FALSE(planner.clear(ways[0], m, Pose::Identity(), c).ok);
  const ProbePlan next =
      planner.choose(g, Finger::left, FingerStability{}, c, {}, &m, Pose::Identity());
  ASSERT_TRUE(next.ok) << next.why_not;
  EXPECT_FALSE(next.world_T_tool.isApprox(ways[0].world_T_tool, 1e-9));
  // Without a motion checker the first way is taken as aimed.
  EXPECT_TRUE(
      planner.choose(g, Finger::left, FingerStability{}, c, {}, nullptr, Pose::Identity())
          .world_T_tool.isApprox(
              planner.aimings(g, Finger::left, FingerStability{}, c)[0].world_T_tool, 1e-12));
  // Where a probe already ran, every way is a repeat; no path to any start: the first reason.
  const ProbePlan again = planner.choose(g, Finger::left, FingerStability{}, cloud, {chosen.motion},
                                         &m, Pose::Identity());
  EXPECT_FALSE(again.ok);
  EXPECT_TRUE(again.repeat);
  m.path_found = false;
  const ProbePlan none =
      planner.choose(g, Finger::left, FingerStability{}, cloud, {}, &m, Pose::Identity());
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.why_not.find("no free path to the probe start"), std::string::npos);
}

TEST_F(ProbePlannerTest, TheAimSlidesOntoTheLeadingCellsAlongBothAxesOfTheFace) {
  // A thin upright rod 6 mm to the side of and 5 mm below the grasp's contact: each way of
  // holding the gripper centres its sensor on the rod, whichever axis of the fingertip's face
  // lies across it.
  const ProbabilisticCloud rod = block(Vec3(0.705, 0.015, 0.81), Vec3(0.705, 0.02, 0.83), 0.6);
  for (const ProbePlan& w : planner.aimings(g, Finger::left, FingerStability{}, rod))
    EXPECT_NEAR(w.motion.world_T_sensor_start.translation().x(), 0.705, 1e-3);
}

TEST_F(ProbePlannerTest, TheProbingFaceEntersAHypothesisOnlyWhereItsSensorLooks) {
  CorridorChecker m;  // the checker sees nothing in the way
  const ProbePlan plan = planner.aim(g, Finger::left, FingerStability{}, cloud);
  const Pose& sensor = plan.motion.world_T_sensor_start;
  const Vec3 dir = plan.motion.direction;
  // A hypothesised cell on the sensor's axis, 30 mm ahead: the sensor would report it before
  // the face reaches it, so the probe may go on into it.
  ProbabilisticCloud on_axis;
  on_axis.resolution_m = kCell;
  on_axis.points.push_back({sensor.translation() + 0.03 * dir, 0.6});
  const ProbePlan through = planner.clear(plan, m, Pose::Identity(), on_axis);
  ASSERT_TRUE(through.ok) << through.why_not;
  EXPECT_DOUBLE_EQ(through.motion.travel_m, plan.motion.travel_m);
  EXPECT_EQ(through.limited_by, "") << "nothing shortens the travel";
  // The same cell 10 mm to the side, still under the fingertip's face (sensor y runs along the
  // finger's 23 mm height): met unannounced, so the travel ends half a cell before it.
  ProbabilisticCloud beside = on_axis;
  beside.points[0].position_m += 0.01 * sensor.linear().col(1);
  const ProbePlan cut = planner.clear(plan, m, Pose::Identity(), beside);
  ASSERT_TRUE(cut.ok) << cut.why_not;
  EXPECT_NEAR(cut.motion.travel_m, 0.03 - 0.5 * kCell, 1e-6);
  EXPECT_EQ(cut.limited_by, "a hypothesised cell off the sensor's axis");
  // A faint hypothesis (below loop.probe_face_min_p) does not stop the face.
  LoopConfig faint_loop = loop;
  faint_loop.probe_face_min_p = 0.65;
  const ProbePlanner faint(faint_loop, gripper, kCell, Vec3::UnitZ());
  const ProbePlan past = faint.clear(plan, m, Pose::Identity(), beside);
  ASSERT_TRUE(past.ok) << past.why_not;
  EXPECT_DOUBLE_EQ(past.motion.travel_m, plan.motion.travel_m);
}
