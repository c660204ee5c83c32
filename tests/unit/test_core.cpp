#include <gtest/gtest.h>

#include "pretouch/config/params.hpp"
#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/core/pose.hpp"
#include "pretouch/plugin/ground_truth.hpp"
#include "pretouch/plugin/reading_order.hpp"

using namespace pretouch;

TEST(Pose, FrameFromZIsRightHandedAndAligned) {
  const Eigen::Matrix3d r = frameFromZ(Vec3(0, 1, 1), Vec3::UnitX());
  EXPECT_NEAR((r.col(2) - Vec3(0, 1, 1).normalized()).norm(), 0, 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_NEAR((r.col(0) - Vec3::UnitX()).norm(), 0, 1e-12);
  // A hint parallel to z still gives a valid frame.
  EXPECT_NEAR(frameFromZ(Vec3::UnitX(), Vec3::UnitX()).determinant(), 1.0, 1e-12);
}

// Probing fingertip first, nothing on the gripper may stand ahead of the sensor: then the sensor
// comes near any surface in its way before another part of the gripper can reach it.
TEST(Gripper, PretouchSensorIsTheLeadingPointFingertipFirst) {
  const GripperModel g = GripperModel::pr2();
  for (double opening : {0.0, 0.04, 0.09})
    for (Finger f : {Finger::left, Finger::right}) {
      const Pose t = g.toolTSensor(f, opening);
      EXPECT_TRUE(t.linear().isUnitary(1e-12));
      EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
      EXPECT_TRUE(t.linear().col(2).isApprox(Vec3::UnitX())) << "the sensor looks forward";
      for (const Box& b :
           {g.palm, g.fingerBox(Finger::left, opening), g.fingerBox(Finger::right, opening)})
        EXPECT_LE(b.max_m.x(), t.translation().x() + 1e-12);
      // In the middle of its own finger's end face.
      const Box own = g.fingerBox(f, opening);
      EXPECT_NEAR(t.translation().y(), 0.5 * (own.min_m.y() + own.max_m.y()), 1e-12);
      EXPECT_NEAR(t.translation().z(), 0.0, 1e-12);
    }
}

// The rounded fingertip as boxes: every point of the real shape (straight part plus a half disc
// of fingertip_radius_m in the finger's x-z plane) is covered, nothing beyond the finger's box
// is, and what the boxes add outside the disc stays within 0.07 of the radius.
TEST(Gripper, FingerPartsCoverTheRoundedFingertipTightly) {
  const GripperModel g = GripperModel::pr2();
  const double r = g.fingertip_radius_m, opening = 0.03;
  const double cx = g.finger_end_x_m - r;
  const Box bound = g.fingerBox(Finger::right, opening);
  const std::vector<Box> parts = g.fingerParts(Finger::right, opening);
  ASSERT_GT(parts.size(), 1u);
  const double y = 0.5 * (bound.min_m.y() + bound.max_m.y());
  auto covered = [&](const Vec3& q) {
    for (const Box& b : parts)
      if (b.contains(q)) return true;
    return false;
  };
  double worst_excess = 0.0;
  for (int i = 0; i <= 200; ++i)
    for (int k = 0; k <= 200; ++k) {
      const Vec3 q(bound.min_m.x() + (bound.max_m.x() - bound.min_m.x()) * i / 200.0, y,
                   bound.min_m.z() + (bound.max_m.z() - bound.min_m.z()) * k / 200.0);
      const bool in_real = q.x() <= cx || std::hypot(q.x() - cx, q.z()) <= r;
      if (in_real) {
        EXPECT_TRUE(covered(q)) << q.transpose();
      } else if (covered(q)) {
        worst_excess = std::max(worst_excess, std::hypot(q.x() - cx, q.z()) - r);
      }
    }
  EXPECT_LT(worst_excess, 0.07 * r);
  for (const Box& b : parts) {
    EXPECT_GE(b.min_m.x(), bound.min_m.x() - 1e-12);
    EXPECT_LE(b.max_m.x(), bound.max_m.x() + 1e-12);
    EXPECT_LE(b.max_m.z(), bound.max_m.z() + 1e-12);
  }
  // The sensor at the middle of the end face is still the leading point.
  EXPECT_NEAR(g.toolTSensor(Finger::right, opening).translation().x(), g.finger_end_x_m, 1e-12);
  GripperModel square = g;
  square.fingertip_radius_m = 0.0;
  ASSERT_EQ(square.fingerParts(Finger::left, opening).size(), 1u);
  EXPECT_TRUE(square.fingerParts(Finger::left, opening)[0].max_m.isApprox(
      square.fingerBox(Finger::left, opening).max_m));
}

TEST(Gripper, Pr2GeometryMatchesTheClusterPlannerModel) {
  const GripperModel g = GripperModel::pr2();
  const Box left = g.fingerBox(Finger::left, 0.083);
  EXPECT_NEAR(left.min_m.y(), 0.0415, 1e-12);  // inner face at half the opening
  EXPECT_NEAR(left.max_m.y(), 0.0745, 1e-12);
  EXPECT_NEAR(g.padCentre(Finger::right, 0.08).y(), -0.04, 1e-12);
  EXPECT_TRUE(g.closingRegion(0.08).contains(Vec3(0.16, 0.0, 0.0)));
  EXPECT_FALSE(g.closingRegion(0.08).contains(Vec3(0.16, 0.05, 0.0)));
}

TEST(DepthFrame, CountsAndTransformsValidPoints) {
  DepthFrame f;
  f.intrinsics.width_px = 2;
  f.intrinsics.height_px = 1;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  f.points_camera = {Vec3f(0, 0, 1), Vec3f(nan, nan, nan)};
  f.world_T_camera = makePose(Vec3(1, 2, 3));
  EXPECT_TRUE(f.organised());
  EXPECT_EQ(f.validCount(), 1u);
  ASSERT_EQ(f.validPointsWorld().size(), 1u);
  EXPECT_NEAR((f.validPointsWorld()[0] - Vec3(1, 2, 4)).norm(), 0, 1e-9);
}

TEST(Params, TypedAccessChecksTypes) {
  ParamSet p =
      ParamSet::defaults({realParam("a_m", 0.5, "m", 0, 1, "a"), intParam("n", 3, 0, 9, "n")});
  EXPECT_DOUBLE_EQ(p.real("a_m"), 0.5);
  EXPECT_DOUBLE_EQ(p.real("n"), 3.0);  // integers read as reals
  EXPECT_THROW(p.integer("a_m"), Error);
  EXPECT_THROW(p.real("missing"), Error);
  EXPECT_EQ(formatValue(std::vector<double>{1, 2.5}), "[1, 2.5]");
}

namespace {
// A settings struct as a plugin writes one: every kind of parameter, declared once.
struct BoundSettings {
  double range_m = 0.004;
  std::size_t k = 40;
  bool noise = true;
  std::string frame = "base_link";
  std::string model;
  std::vector<double> weights{1.0, 2.0};
  enum class Rule { set, add_log_odds } rule = Rule::add_log_odds;
  bool pad_centre = false;
  void bind(ParamBinder& b) {
    b.real("range_m", range_m, "m", 0.0, 0.02, "Sensing range");
    b.integer("k", k, 1, 100, "Neighbours");
    b.boolean("noise", noise, "Noise on");
    b.string("frame", frame, {}, "A frame");
    b.path("model", model, "A file");
    b.realList("weights", weights, "", "Weights");
    b.choice("rule", rule, {{"set", Rule::set}, {"add_log_odds", Rule::add_log_odds}}, "Rule");
    b.choice("query", pad_centre, {{"contact", false}, {"pad_centre", true}}, "Query");
  }
};
}  // namespace

TEST(Params, ABoundStructDeclaresItsDefaultsAndReadsBackEveryField) {
  const ParamSchema schema = schemaOf<BoundSettings>();
  ASSERT_EQ(schema.size(), 8u);
  EXPECT_EQ(schema[0].name, "range_m");
  EXPECT_EQ(schema[0].type, ParamType::real);
  EXPECT_EQ(std::get<double>(schema[0].default_value), 0.004);
  EXPECT_EQ(schema[0].unit, "m");
  EXPECT_EQ(schema[0].max, 0.02);
  EXPECT_EQ(schema[1].type, ParamType::integer);
  EXPECT_EQ(std::get<std::int64_t>(schema[1].default_value), 40);
  EXPECT_EQ(schema[4].type, ParamType::path);
  EXPECT_EQ(schema[5].type, ParamType::real_list);
  // A choice is a string parameter whose default is the name of the field's value.
  EXPECT_EQ(schema[6].type, ParamType::string);
  EXPECT_EQ(std::get<std::string>(schema[6].default_value), "add_log_odds");
  EXPECT_EQ(schema[6].choices, (std::vector<std::string>{"set", "add_log_odds"}));
  EXPECT_EQ(std::get<std::string>(schema[7].default_value), "contact");

  // The defaults read back as the defaults; set values as set.
  const BoundSettings d = fromParams<BoundSettings>(ParamSet::defaults(schema));
  EXPECT_EQ(d.range_m, 0.004);
  EXPECT_EQ(d.rule, BoundSettings::Rule::add_log_odds);
  EXPECT_FALSE(d.pad_centre);
  ParamSet set = ParamSet::defaults(schema);
  set.set("range_m", 0.01);
  set.set("k", std::int64_t{7});
  set.set("noise", false);
  set.set("frame", std::string("odom"));
  set.set("model", std::string("/tmp/m.obj"));
  set.set("weights", std::vector<double>{3.0});
  set.set("rule", std::string("set"));
  set.set("query", std::string("pad_centre"));
  const BoundSettings o = fromParams<BoundSettings>(set);
  EXPECT_EQ(o.range_m, 0.01);
  EXPECT_EQ(o.k, 7u);
  EXPECT_FALSE(o.noise);
  EXPECT_EQ(o.frame, "odom");
  EXPECT_EQ(o.model, "/tmp/m.obj");
  EXPECT_EQ(o.weights, std::vector<double>{3.0});
  EXPECT_EQ(o.rule, BoundSettings::Rule::set);
  EXPECT_TRUE(o.pad_centre);
  // Defaults given explicitly (a plugin with a mode, like the unweighted cluster planner).
  BoundSettings other;
  other.rule = BoundSettings::Rule::set;
  EXPECT_EQ(std::get<std::string>(schemaOf(other)[6].default_value), "set");
}

TEST(Gripper, SweepClearanceMeetsTheNearSideOfTheFirstCell) {
  // A 2 cm box at the origin moving along world +x toward cells 10 cm and 15 cm away.
  ProbabilisticCloud cloud;
  cloud.resolution_m = 0.01;
  cloud.points = {{Vec3(0.10, 0.0, 0.0), 0.6}, {Vec3(0.15, 0.0, 0.0), 0.9}};
  const Box part{Vec3(-0.01, -0.01, -0.01), Vec3(0.01, 0.01, 0.01)};
  const Pose at_origin = Pose::Identity();
  // The box's front face (x = 0.01) meets the cell's near side (0.10 - 0.005).
  EXPECT_NEAR(sweepClearance(cloud, at_origin, part, Vec3::UnitX(), 0.5), 0.085, 1e-12);
  // Below min_p a cell is not there: the next one is met instead.
  EXPECT_NEAR(sweepClearance(cloud, at_origin, part, Vec3::UnitX(), 0.7), 0.135, 1e-12);
  // Moving away, or past it to the side, meets nothing.
  EXPECT_TRUE(std::isinf(sweepClearance(cloud, at_origin, part, -Vec3::UnitX(), 0.5)));
  const Pose aside = makePose(Vec3(0.0, 0.012, 0.0), 0, 0, 0);
  EXPECT_NEAR(sweepClearance(cloud, aside, part, Vec3::UnitX(), 0.5), 0.085, 1e-12)
      << "a cell whose cube overlaps the part's side by 3 mm is met";
  const Pose clear = makePose(Vec3(0.0, 0.0151, 0.0), 0, 0, 0);
  EXPECT_TRUE(std::isinf(sweepClearance(cloud, clear, part, Vec3::UnitX(), 0.5)));
  // The part's frame turned: a box long along its own x, turned 90 deg, is long along world y;
  // it moves along world y toward a cell, meeting it with its end.
  const Box rod{Vec3(-0.05, -0.005, -0.005), Vec3(0.05, 0.005, 0.005)};
  ProbabilisticCloud one;
  one.resolution_m = 0.01;
  one.points = {{Vec3(0.0, 0.2, 0.0), 0.9}};
  const Pose turned = makePose(Vec3::Zero(), 0, 0, M_PI / 2);
  EXPECT_NEAR(sweepClearance(one, turned, rod, Vec3::UnitY(), 0.5), 0.145, 1e-9);
  // A cell already touching: no travel at all.
  one.points[0].position_m = Vec3(0.0, 0.05, 0.0);
  EXPECT_EQ(sweepClearance(one, turned, rod, Vec3::UnitY(), 0.5), 0.0);
}

TEST(ReadingOrder, AcceptsEachLaterReadingAcrossTheCounterWrapAndDropsRepeatsAndEarlierOnes) {
  ReadingOrder order;
  EXPECT_EQ(order.accept(0xFFFFFF00u, "test reading"), "") << "the first reading is accepted";
  EXPECT_EQ(order.accept(0x00000010u, "test reading"), "") << "after the 32-bit counter wraps";
  const std::string repeat = order.accept(0x00000010u, "test reading");
  EXPECT_EQ(repeat,
            "repeated test reading timestamp 16 us: the same reading delivered twice; "
            "dropped");
  const std::string earlier = order.accept(0x00000008u, "test reading");
  EXPECT_NE(earlier.find("test reading timestamp 8 us is not after the previous 16 us"),
            std::string::npos)
      << earlier;
  // Half the counter's range ahead is still later; more than half is taken as earlier.
  EXPECT_EQ(order.accept(0x80000010u, "test reading"), "");
  EXPECT_NE(order.accept(0x00000011u, "test reading"), "");
  order.reset();
  EXPECT_EQ(order.accept(0x00000001u, "test reading"), "") << "a new probe starts afresh";
}

// The slab test the analytic worlds share: entry distance and the entered face's outward normal.
TEST(AlignedBox, ARayEntersThroughTheFaceItMeetsFirst) {
  const Box b{Vec3(1, -1, -1), Vec3(2, 1, 1)};
  double t = 0;
  Vec3 n;
  ASSERT_TRUE(rayEntersAlignedBox(Vec3(0, 0, 0), Vec3::UnitX(), b, &t, &n));
  EXPECT_DOUBLE_EQ(t, 1.0);
  EXPECT_EQ(n, Vec3(-1, 0, 0));
  ASSERT_TRUE(rayEntersAlignedBox(Vec3(1.5, 0, 5), -Vec3::UnitZ(), b, &t, &n));
  EXPECT_DOUBLE_EQ(t, 4.0);
  EXPECT_EQ(n, Vec3(0, 0, 1));
  const Vec3 d = Vec3(1, 1, 0).normalized();  // enters through y = -1 at x = 1.5
  ASSERT_TRUE(rayEntersAlignedBox(Vec3(0.5, -2, 0), d, b, &t, &n));
  EXPECT_NEAR(t, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(n, Vec3(0, -1, 0));
  EXPECT_FALSE(rayEntersAlignedBox(Vec3(0, 0, 0), -Vec3::UnitX(), b, &t, &n));   // away
  EXPECT_FALSE(rayEntersAlignedBox(Vec3(0, 2, 0), Vec3::UnitX(), b, &t, &n));    // parallel, beside
  EXPECT_FALSE(rayEntersAlignedBox(Vec3(1.5, 0, 0), Vec3::UnitX(), b, &t, &n));  // from inside
}

// The separating-axis test: a box turned 45 degrees about z reaches further along x than its
// half size, and its own face axes separate it from a box its bounds overlap.
TEST(AlignedBox, OverlapOfATurnedBoxIsDecidedOnEveryAxis) {
  const Box unit{Vec3(-0.5, -0.5, -0.5), Vec3(0.5, 0.5, 0.5)};
  const Box aligned{Vec3(1.0, -0.5, -0.5), Vec3(2.0, 0.5, 0.5)};
  EXPECT_FALSE(boxOverlapsAlignedBox(makePose(Vec3(0.4, 0, 0)), unit, aligned));
  EXPECT_TRUE(boxOverlapsAlignedBox(makePose(Vec3(0.4, 0, 0), 0, 0, M_PI / 4), unit, aligned));
  EXPECT_TRUE(boxOverlapsAlignedBox(makePose(Vec3(0.5, 0, 0)), unit, aligned));  // touching
  EXPECT_TRUE(boxOverlapsAlignedBox(makePose(Vec3(1.5, 0, 0), 0.3, 0.2, 0.1), unit, aligned));
  // Turned, the box's bounds reach 0.71 along x and y, past the corner at (0.6, 0.6); its face
  // towards that corner stands 0.5 from its centre, the corner 0.85.
  const Box corner{Vec3(0.6, 0.6, -0.5), Vec3(1.6, 1.6, 0.5)};
  EXPECT_FALSE(boxOverlapsAlignedBox(makePose(Vec3(0, 0, 0), 0, 0, M_PI / 4), unit, corner));
  EXPECT_TRUE(boxOverlapsAlignedBox(makePose(Vec3(0.3, 0.3, 0), 0, 0, M_PI / 4), unit, corner));
}
