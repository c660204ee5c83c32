// The grasp judge on hand-made cases, probes through the plugin class with a fake pretouch
// model, the depth capture through a fake depth model, and the lifecycle.
#include <gtest/gtest.h>

#include <cstring>

#include "grasp_judge.hpp"
#include "sim_hardware.hpp"
#include "test_util.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::errorOf;
using pretouch::sim::test::sourceConfig;
using pretouch::sim::test::TempDir;

namespace {

constexpr double kTable = 0.75;

SimWorld boxWorld(const Vec3& size, const TablePose& p = {0.6, 0.0, 0.0}) {
  ObjectModel m;
  m.name = "box";
  m.mesh = boxMesh(size, Material{"cardboard", false, false, 2.0});
  m.closed = true;
  TableSpec t;
  t.height_m = kTable;
  return SimWorld(t, {m}, {p});
}

/// A side grasp along +x at height z: the object's centre sits `depth_m` in front of the tool
/// origin (0.170 puts a 6 cm box's front face just ahead of the palm).
GraspCandidate sideGrasp(const Vec3& object_centre, double opening, double depth_m = 0.170,
                         double yaw = 0.0) {
  GraspCandidate g;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  g.world_T_tool = Pose::Identity();
  g.world_T_tool.linear() = r;
  g.world_T_tool.translation() = object_centre - r * Vec3(depth_m, 0, 0);
  g.world_T_pregrasp = g.world_T_tool;
  g.world_T_pregrasp.translation() -= r * Vec3(0.10, 0, 0);
  g.approach_dir = r * Vec3::UnitX();
  g.closing_axis = r * Vec3::UnitY();
  g.opening_m = opening;
  return g;
}

// A pretouch model whose raw reading is the true distance along the sensor's z (8 bytes, a
// double), so the test's callback can decide "detected" from it.
class FakeSource final : public PretouchSource {
 public:
  RawReading read(const GroundTruth& world, const Pose& world_T_sensor, double stamp_s) override {
    const RayHit h =
        world.castRay(world_T_sensor.translation(), world_T_sensor.linear().col(2), 0.05);
    const double d = h.hit ? h.distance_m : 1.0;
    RawReading r;
    r.stamp_s = stamp_s;
    r.world_T_sensor = world_T_sensor;
    r.bytes.resize(sizeof d);
    std::memcpy(r.bytes.data(), &d, sizeof d);
    return r;
  }
};
double distanceOf(const RawReading& r) {
  double d = 0;
  std::memcpy(&d, r.bytes.data(), sizeof d);
  return d;
}
class FakePretouch final : public PretouchSensor {
 public:
  double readingPeriod_s() const override { return 0.01; }
  double sensingRange_m() const override { return 0.004; }
  std::unique_ptr<PretouchSource> makeSource(std::uint64_t seed) const override {
    last_seed = seed;
    return std::make_unique<FakeSource>();
  }
  std::unique_ptr<PretouchDecoder> makeDecoder() const override { return nullptr; }
  std::size_t integrate(const PretouchMeasurement&, OccupancyMap&) const override { return 0; }
  mutable std::uint64_t last_seed = 0;
};

// A depth model that records what it was asked to render and puts the true depth of the
// optical axis in the middle pixel.
class FakeDepth final : public DepthSensor {
 public:
  DepthFrame render(const GroundTruth& world, const Pose& world_T_camera,
                    std::uint64_t seed) const override {
    last_pose = world_T_camera;
    last_seed = seed;
    last_centre = world.castRay(world_T_camera.translation(), world_T_camera.linear().col(2), 4.0);
    return DepthFrame{};
  }
  ScanStats integrate(const DepthFrame&, const Box&, OccupancyMap&) const override { return {}; }
  mutable Pose last_pose = Pose::Identity();
  mutable std::uint64_t last_seed = 0;
  mutable RayHit last_centre;
};

// A scene with the shipped box at a fixed pose: front face at x = 0.65, 12 cm tall.
std::string boxScene(const TempDir& dir) {
  return dir.write("box_scene.yaml",
                   "seed: 3\n"
                   "table: {height_m: 0.75, min_xy_m: [0.3, -0.5], max_xy_m: [1.1, 0.5]}\n"
                   "camera: {position_m: [0.08, 0, 1.4], look_at_m: [0.68, 0, 0.82]}\n"
                   "objects:\n  - model: " +
                       sourceConfig("objects/box.yaml") + "\n    pose: {x_m: 0.68, y_m: 0.0}\n");
}

std::unique_ptr<SimHardware> hardware(const std::string& scene) {
  ParamSet p = ParamSet::defaults(SimHardware::schema());
  p.set("scene", scene);
  return std::make_unique<SimHardware>(p);
}

}  // namespace

// Fingertip first past a box's top edge, 8 mm beside the fingertip's middle: a square tip would
// reach 1 mm into the box there, the rounded one (radius 11.5 mm) is 3.2 mm further back.
TEST(GripperHits, TheRoundedFingertipClearsAnEdgeASquareOneWouldMeet) {
  const SimWorld world = boxWorld(Vec3(0.06, 0.06, 0.12));  // x 0.57 - 0.63, top at 0.87
  GripperModel rounded = GripperModel::pr2();
  GripperModel square = rounded;
  square.fingertip_radius_m = 0.0;
  Pose tool = Pose::Identity();
  tool.translation() = Vec3(0.571 - rounded.finger_end_x_m, 0.0, kTable + 0.12 + 0.008);
  EXPECT_GE(gripperHitsObject(world, square, tool, 0.0).object, 0);
  EXPECT_LT(gripperHitsObject(world, rounded, tool, 0.0).object, 0);
  // Straight on, the rounded tip meets the face where the square one does.
  tool.translation().z() = kTable + 0.06;
  EXPECT_GE(gripperHitsObject(world, rounded, tool, 0.0).object, 0);
  tool.translation().x() -= 0.002;
  EXPECT_LT(gripperHitsObject(world, rounded, tool, 0.0).object, 0);
}

TEST(GraspJudge, CentredAntipodalGraspOnTheBoxSucceeds) {
  const SimWorld w = boxWorld(Vec3(0.06, 0.06, 0.10));
  const GraspJudgement j =
      judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, 0.80), 0.08), GraspJudgeParams{});
  EXPECT_TRUE(j.outcome.success) << j.outcome.reason;
  EXPECT_FALSE(j.outcome.disturbed);
  EXPECT_TRUE(j.pad_contact[0] && j.pad_contact[1]);
  EXPECT_NEAR(j.final_opening_m, 0.06, 0.001);
  EXPECT_NEAR(j.contact_point_m[0].y(), 0.03, 1e-6);
  EXPECT_NEAR(j.contact_point_m[1].y(), -0.03, 1e-6);
  EXPECT_LT(j.normal_angle_rad[0], 1e-6);
  EXPECT_LT(j.normal_angle_rad[1], 1e-6);
  // The same grasp turned 90 degrees about the vertical, from the side, still succeeds.
  const SimWorld turned = boxWorld(Vec3(0.06, 0.06, 0.10), {0.6, 0.0, 0.3});
  GraspCandidate g = sideGrasp(Vec3(0.6, 0, 0.80), 0.08, 0.170, 0.3);
  EXPECT_TRUE(judgeGrasp(turned, GripperModel{}, g, GraspJudgeParams{}).outcome.success);
}

TEST(GraspJudge, GraspOnAirFails) {
  const SimWorld w = boxWorld(Vec3(0.06, 0.06, 0.10));
  const GraspJudgement j =
      judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0.25, 0.80), 0.08), GraspJudgeParams{});
  EXPECT_FALSE(j.outcome.success);
  EXPECT_FALSE(j.outcome.disturbed);
  EXPECT_NE(j.outcome.reason.find("nothing"), std::string::npos) << j.outcome.reason;
  EXPECT_NEAR(j.final_opening_m, 0.0, 1e-9);
  // Grazing the top edge: the fingers meet the box 1.5 mm up their lower edge, below the pads.
  const GraspJudgement graze =
      judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0.0, 0.86), 0.08), GraspJudgeParams{});
  EXPECT_FALSE(graze.outcome.success);
  EXPECT_FALSE(graze.outcome.disturbed) << graze.outcome.reason;
  EXPECT_NE(graze.outcome.reason.find("off its pad"), std::string::npos) << graze.outcome.reason;
  // ...and says where: with the finger's lower edge, below every ray of its inner face.
  EXPECT_NE(graze.outcome.reason.find("with an edge of the finger"), std::string::npos)
      << graze.outcome.reason;
  // Too shallow: the box's face lies only under the fingertips, past the pads.
  const GraspJudgement tip = judgeGrasp(
      w, GripperModel{}, sideGrasp(Vec3(0.6, 0.0, 0.80), 0.08, 0.210), GraspJudgeParams{});
  EXPECT_FALSE(tip.outcome.success) << tip.outcome.reason;
  EXPECT_NE(tip.outcome.reason.find("toward its tip"), std::string::npos) << tip.outcome.reason;
  // Rolled 35 degrees about the approach: the box's face meets the finger along its side edge,
  // the whole length of the finger at once, and the pad's edge is 3.3 mm x tan 35 deg = 2.3 mm
  // further away, beyond the 2 mm pad tolerance. The judge names the side, not the tip or root
  // (which the touching line reaches as well).
  const SimWorld tall = boxWorld(Vec3(0.06, 0.06, 0.20));  // the rolled palm clears the table
  GraspCandidate rolled = sideGrasp(Vec3(0.6, 0.0, 0.86), 0.09);
  rolled.world_T_tool.linear() =
      rolled.world_T_tool.linear() * Eigen::AngleAxisd(35.0 * M_PI / 180.0, Vec3::UnitX());
  rolled.world_T_pregrasp.linear() = rolled.world_T_tool.linear();
  rolled.closing_axis = rolled.world_T_tool.linear() * Vec3::UnitY();
  const GraspJudgement side = judgeGrasp(tall, GripperModel{}, rolled, GraspJudgeParams{});
  EXPECT_FALSE(side.outcome.success) << side.outcome.reason;
  EXPECT_NE(side.outcome.reason.find("off its pad (at its side, "), std::string::npos)
      << side.outcome.reason;
  EXPECT_NE(side.outcome.reason.find("the pad 2.3 mm short of the surface"), std::string::npos)
      << side.outcome.reason;
}

TEST(GraspJudge, ApproachThroughTheObjectIsADisturbance) {
  const SimWorld w = boxWorld(Vec3(0.06, 0.06, 0.10));
  // Too deep: the palm would have to pass through the box's front face.
  GraspJudgement j =
      judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, 0.80), 0.08, 0.12), GraspJudgeParams{});
  EXPECT_TRUE(j.outcome.disturbed);
  EXPECT_FALSE(j.outcome.success);
  EXPECT_NE(j.outcome.reason.find("palm"), std::string::npos) << j.outcome.reason;
  // Opened narrower than the box: the fingertips hit it on the way in.
  j = judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, 0.80), 0.05), GraspJudgeParams{});
  EXPECT_TRUE(j.outcome.disturbed);
  EXPECT_NE(j.outcome.reason.find("finger"), std::string::npos) << j.outcome.reason;
  // An opening beyond the PR2's 9 cm is refused before moving.
  j = judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, 0.80), 0.10), GraspJudgeParams{});
  EXPECT_FALSE(j.outcome.success);
  EXPECT_FALSE(j.outcome.disturbed);
  EXPECT_NE(j.outcome.reason.find("range"), std::string::npos) << j.outcome.reason;
}

TEST(GraspJudge, SlopedSidesNeedEnoughFriction) {
  // A box tipped 35 degrees about the approach axis: its side normals lean 35 degrees off the
  // closing axis, outside the cone of mu = 0.5 (26.6 degrees), inside that of mu = 1.0 (45).
  const double tilt = 35.0 * M_PI / 180.0;
  ObjectModel tipped;
  tipped.name = "tipped_box";
  tipped.mesh = boxMesh(Vec3(0.06, 0.04, 0.10), Material{"cardboard"});
  Pose centre_up = Pose::Identity();
  centre_up.translation() = Vec3(0, 0, 0.06);
  Pose tilt_about_centre =
      centre_up * Pose(Eigen::AngleAxisd(tilt, Vec3::UnitX())) * Eigen::Translation3d(0, 0, -0.05);
  tipped.mesh.transform(tilt_about_centre);
  tipped.closed = true;
  TableSpec t;
  const SimWorld w(t, {tipped}, {{0.6, 0.0, 0.0}});
  GraspJudgeParams p;
  p.pad_tolerance_m = 0.004;  // a flat pad on a slope touches along its lower edge first
  const GraspCandidate g = sideGrasp(Vec3(0.6, 0, kTable + 0.06), 0.08);
  GraspJudgement j = judgeGrasp(w, GripperModel{}, g, p);
  EXPECT_FALSE(j.outcome.success);
  EXPECT_FALSE(j.outcome.disturbed) << j.outcome.reason;
  EXPECT_NE(j.outcome.reason.find("friction"), std::string::npos) << j.outcome.reason;
  EXPECT_NEAR(j.normal_angle_rad[0], tilt, 1e-6);
  p.mu = 1.0;
  j = judgeGrasp(w, GripperModel{}, g, p);
  EXPECT_TRUE(j.outcome.success) << j.outcome.reason;
  EXPECT_NEAR(j.normal_angle_rad[1], tilt, 1e-6);
}

namespace {

SimWorld shippedWorld(const std::string& object, const TablePose& p = {0.7, 0.0, 0.0}) {
  TableSpec t;
  t.height_m = kTable;
  return SimWorld(t, {loadObjectModel(sourceConfig("objects/" + object + ".yaml"))}, {p});
}

/// A side grasp along +x at height `z_object_m` (object frame) whose pads are centred on the
/// object's axis, or as far in as the palm allows on a part of radius `radius_m`.
GraspCandidate graspAtHeight(const TablePose& p, double z_object_m, double radius_m,
                             double opening_m) {
  const GripperModel g;
  // Pad centre on the axis unless the palm would then reach into the part: stop 2 mm short.
  const double depth = std::max(g.pad_centre_x_m, g.finger_start_x_m + radius_m + 0.002);
  return sideGrasp(Vec3(p.x_m, p.y_m, kTable + z_object_m), opening_m, depth);
}

}  // namespace

// The coffee press's plunger (rod and knob) slides through its lid: pinching the knob is a stable
// grasp of the knob, and lifts only the plunger.
TEST(GraspJudge, AGraspOfOnlyTheKnobFailsTheJugIsLifted) {
  const TablePose pose{0.7, 0.0, 0.4};
  const SimWorld w = shippedWorld("coffee_press", pose);
  const auto& bodies = w.objects()[0].bodies;
  ASSERT_EQ(bodies.size(), 2u);
  EXPECT_EQ(bodies[0].name, "coffee_press");
  EXPECT_FALSE(bodies[0].detaches);
  EXPECT_EQ(bodies[1].name, "plunger");
  EXPECT_TRUE(bodies[1].detaches);

  // The knob: 24 mm across, from 235 to 250 mm up.
  const GraspJudgement knob =
      judgeGrasp(w, GripperModel{}, graspAtHeight(pose, 0.2425, 0.012, 0.05), GraspJudgeParams{});
  EXPECT_FALSE(knob.outcome.success);
  EXPECT_FALSE(knob.outcome.disturbed) << knob.outcome.reason;
  EXPECT_EQ(knob.outcome.reason,
            "the grasp holds only the plunger, which slides out of the lid when lifted");
  // Every other check passed: both pads on the knob, within the friction cone.
  EXPECT_TRUE(knob.pad_contact[0] && knob.pad_contact[1]);
  EXPECT_EQ(knob.contact_body[0], 1);
  EXPECT_EQ(knob.contact_body[1], 1);
  EXPECT_NEAR(knob.final_opening_m, 0.024, 0.0015);  // each finger stops a close step in

  // The glass jug of the same press, halfway up: lifts the press.
  const GraspJudgement jug =
      judgeGrasp(w, GripperModel{}, graspAtHeight(pose, 0.09, 0.038, 0.085), GraspJudgeParams{});
  EXPECT_TRUE(jug.outcome.success) << jug.outcome.reason;
  EXPECT_EQ(jug.contact_body[0], 0);
  EXPECT_EQ(jug.contact_body[1], 0);
  EXPECT_NEAR(jug.final_opening_m, 0.076, 0.0015);
}

TEST(GraspJudge, TheBottleCapIsScrewedOnAndLiftsTheBottle) {
  const TablePose pose{0.7, 0.0, -1.1};
  const SimWorld w = shippedWorld("juice_bottle", pose);
  const auto& bodies = w.objects()[0].bodies;
  ASSERT_EQ(bodies.size(), 2u);
  EXPECT_EQ(bodies[1].name, "cap");
  EXPECT_FALSE(bodies[1].detaches);
  // The cap: 32 mm across, from 195 to 215 mm up.
  const GraspJudgement cap =
      judgeGrasp(w, GripperModel{}, graspAtHeight(pose, 0.205, 0.016, 0.05), GraspJudgeParams{});
  EXPECT_TRUE(cap.outcome.success) << cap.outcome.reason;
  EXPECT_EQ(cap.contact_body[0], 1);
  EXPECT_NEAR(cap.final_opening_m, 0.032, 0.0015);
}

// One pad on a loose panel, the other on the crate it leans on: squeezing them lifts the panel
// off the crate, not the crate. Moved clear of the panel, the same grasp lifts the crate.
TEST(GraspJudge, APadOnOnlyALooseBodyFailsTheGrasp) {
  TempDir dir;
  const std::string file =
      dir.write("crate.yaml",
                "name: crate\nmaterials: {wood: {}}\n"
                "bodies:\n  panel: {detaches: true, when_lifted: falls away from the crate}\n"
                "parts:\n"
                "  - {type: box, size_m: [0.06, 0.06, 0.10], material: wood}\n"
                "  - {type: box, size_m: [0.04, 0.01, 0.07], material: wood, body: panel,\n"
                "     offset_m: [0.0, 0.035, 0.0]}\n");
  TableSpec t;
  t.height_m = kTable;
  const SimWorld w(t, {loadObjectModel(file)}, {{0.6, 0.0, 0.0}});
  // At 40 mm up the left pad (+y) meets the panel, 10 mm proud of the crate's side.
  GraspJudgement j = judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, kTable + 0.04), 0.085),
                                GraspJudgeParams{});
  EXPECT_FALSE(j.outcome.success);
  EXPECT_FALSE(j.outcome.disturbed) << j.outcome.reason;
  EXPECT_EQ(j.outcome.reason,
            "the left pad holds only the panel, which falls away from the crate when lifted");
  EXPECT_EQ(j.contact_body[0], 1);
  EXPECT_EQ(j.contact_body[1], 0);
  // Above the panel (it is 70 mm tall) both pads hold the crate.
  j = judgeGrasp(w, GripperModel{}, sideGrasp(Vec3(0.6, 0, kTable + 0.085), 0.085),
                 GraspJudgeParams{});
  EXPECT_TRUE(j.outcome.success) << j.outcome.reason;
  EXPECT_NEAR(j.final_opening_m, 0.06, 0.0015);
}

TEST(SimProbe, RunningIntoTheObjectIsADisturbanceAndStopsThere) {
  TempDir dir;
  auto hw = hardware(boxScene(dir));
  FakePretouch pretouch;
  HardwareContext ctx;
  ctx.pretouch = &pretouch;
  ASSERT_EQ(hw->configure(ctx), HardwareStatus::ok);
  ASSERT_EQ(hw->activate(), HardwareStatus::ok);
  ASSERT_EQ(hw->beginTrial(1), HardwareStatus::ok);
  ProbeMotion m;
  m.world_T_sensor_start = Pose::Identity();
  m.world_T_sensor_start.linear() = frameFromZ(Vec3::UnitX(), Vec3::UnitZ());
  m.world_T_sensor_start.translation() = Vec3(0.55, 0.0, 0.81);
  m.direction = Vec3::UnitX();
  m.travel_m = 0.15;
  int calls = 0;
  ProbeResult r =
      hw->probe(m, [&](const RawReading&) { return ++calls, false; });  // never "detects"
  EXPECT_TRUE(r.completed);
  EXPECT_TRUE(r.disturbed);
  EXPECT_FALSE(r.detected);
  EXPECT_NEAR(r.travelled_m, 0.10, 0.0001);  // the fingertip reaches the face at x = 0.65
  EXPECT_EQ(r.readings, calls);
  EXPECT_GT(calls, 2000);  // 0.1 m at 4.7 mm/s, a reading every 10 ms
  EXPECT_EQ(hw->disturbances(), 1);
  // Stopping on detection 3 mm from the face: no disturbance.
  double last = 0;
  r = hw->probe(m, [&](const RawReading& reading) { return (last = distanceOf(reading)) < 0.003; });
  EXPECT_TRUE(r.detected);
  EXPECT_FALSE(r.disturbed);
  EXPECT_NEAR(r.detection_point_m.x(), 0.647, 0.0001);
  EXPECT_LT(last, 0.003);
  EXPECT_EQ(hw->disturbances(), 1);
  // The whole gripper moves with the sensor: passing 2 cm over the box's top (z = 0.87), the
  // sensor's axis meets nothing, but the other finger, below it, runs into the front face.
  ProbeMotion over = m;
  over.world_T_sensor_start.translation() = Vec3(0.55, 0.0, 0.89);
  r = hw->probe(over, [&](const RawReading&) { return false; });
  EXPECT_TRUE(r.disturbed);
  EXPECT_NE(r.detail.find("right finger"), std::string::npos) << "detail: " << r.detail;
  EXPECT_NE(r.detail.find("more than 100 mm"), std::string::npos) << r.detail;
  EXPECT_EQ(hw->disturbances(), 2);
  // A short probe that ends in the air: completed, nothing found, nothing touched.
  m.travel_m = 0.02;
  r = hw->probe(m, [&](const RawReading& reading) { return distanceOf(reading) < 0.003; });
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(r.detected || r.disturbed);
  EXPECT_NEAR(r.travelled_m, 0.02, 1e-12);
  // A new trial starts counting afresh.
  hw->beginTrial(2);
  EXPECT_EQ(hw->disturbances(), 0);
}

TEST(SimHardwareLifecycle, OutOfOrderCallsAndMissingSensorsAreRefused) {
  TempDir dir;
  auto hw = hardware(boxScene(dir));
  EXPECT_EQ(hw->activate(), HardwareStatus::not_ready);
  EXPECT_EQ(hw->beginTrial(1), HardwareStatus::not_ready);
  EXPECT_NE(errorOf([&] { hw->captureDepth(); }).find("configure"), std::string::npos);
  EXPECT_NE(errorOf([&] { hw->executeGrasp(GraspCandidate{}); }).find("configure"),
            std::string::npos);
  ASSERT_EQ(hw->configure(HardwareContext{}), HardwareStatus::ok);
  ASSERT_EQ(hw->activate(), HardwareStatus::ok);
  EXPECT_EQ(hw->configure(HardwareContext{}), HardwareStatus::not_ready);  // while active
  EXPECT_NE(errorOf([&] { hw->captureDepth(); }).find("beginTrial"), std::string::npos);
  ASSERT_EQ(hw->beginTrial(1), HardwareStatus::ok);
  EXPECT_NE(errorOf([&] { hw->captureDepth(); }).find("depth sensor"), std::string::npos);
  EXPECT_NE(errorOf([&] {
              hw->probe(ProbeMotion{}, [](const RawReading&) { return false; });
            }).find("pretouch sensor"),
            std::string::npos);
  hw->deactivate();
  EXPECT_NE(errorOf([&] { hw->captureDepth(); }).find("activate"), std::string::npos);
}

TEST(SimHardwareLifecycle, CaptureRendersTheSceneCameraDeterministically) {
  TempDir dir;
  const std::string scene = boxScene(dir);
  FakeDepth depth;
  HardwareContext ctx;
  ctx.depth = &depth;
  auto run = [&](std::uint64_t trial, int captures) {
    auto hw = hardware(scene);
    hw->configure(ctx);
    hw->activate();
    hw->beginTrial(trial);
    for (int i = 0; i < captures; ++i) hw->captureDepth();
    return depth.last_seed;
  };
  const std::uint64_t a = run(4, 1), b = run(4, 1), c = run(4, 2), d = run(5, 1);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
  EXPECT_NEAR(depth.last_pose.translation().z(), 1.4, 1e-12);
  // The camera looks at the box: its optical axis meets the object.
  EXPECT_EQ(depth.last_centre.object_id, 0);
}

TEST(SimHardwareLifecycle, TrialsSampleTheObjectPoseFromTheSeed) {
  auto hw = hardware(sourceConfig("scenes/coffee_press.yaml"));
  hw->configure(HardwareContext{});
  hw->activate();
  hw->beginTrial(7);
  const TablePose a = hw->poses()[0];
  const Vec3 placed = hw->world().objects()[0].world_T_object.translation();
  EXPECT_NEAR(placed.x(), a.x_m, 1e-12);
  EXPECT_NEAR(placed.z(), 0.75, 1e-12);
  // The ground truth moved with it: a ray down the jug's axis meets the lid at its height.
  const RayHit top = hw->groundTruth()->castRay(Vec3(a.x_m, a.y_m, 1.5), -Vec3::UnitZ(), 2.0);
  ASSERT_TRUE(top.hit);
  EXPECT_NEAR(top.point_m.z(), 0.75 + 0.252, 0.003);
  hw->beginTrial(8);
  EXPECT_NE(hw->poses()[0].x_m, a.x_m);
  hw->beginTrial(7);
  EXPECT_EQ(hw->poses()[0].x_m, a.x_m);
  EXPECT_EQ(hw->poses()[0].yaw_rad, a.yaw_rad);
}

TEST(SimHardwareLifecycle, DefaultSceneIsTheCoffeePressAndBadScenesFailAtCreation) {
  const SimHardware hw(ParamSet::defaults(SimHardware::schema()));
  EXPECT_EQ(hw.scene().name, "coffee_press");
  EXPECT_NE(SimHardware::defaultScenePath().find("scenes/coffee_press.yaml"), std::string::npos);
  TempDir dir;
  const std::string bad = dir.write("bad.yaml", "seed: -3\n");
  const std::string e = errorOf([&] { hardware(bad); });
  EXPECT_NE(e.find("bad.yaml:1:"), std::string::npos) << e;
}
