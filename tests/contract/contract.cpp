// The contract every plugin must keep, checked on every plugin the build ships. A plugin author
// gets these checks for free by putting a library in the plugin directory, or by pointing
// PRETOUCH_PLUGIN_PATH at their own (`--gtest_filter='*my_plugin*'` runs only theirs).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>

#include <cctype>
#include <cmath>

#include "box_world.hpp"
#include "pretouch/engine/plugin_registry.hpp"
#include "pretouch/plugin/depth_sensor.hpp"
#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/hardware.hpp"
#include "pretouch/plugin/motion_checker.hpp"
#include "pretouch/plugin/pretouch_sensor.hpp"
#include "pretouch/plugin/shape_prior.hpp"
#include "pretouch/plugin/stability_metric.hpp"

using namespace pretouch;

namespace {

const PluginRegistry& registry() {
  static PluginRegistry r(PluginRegistry::trustedDirs());
  return r;
}

std::vector<std::string> namesOf(PluginKind kind) {
  return registry().names(kind);
}

std::vector<std::string> allPlugins() {
  std::vector<std::string> out;
  for (const auto& p : registry().plugins())
    out.push_back(std::string(toString(p.kind)) + "/" + p.name);
  return out;
}

template <class T>
PluginInstance<T> make(PluginKind kind, const std::string& name) {
  const PluginInfo* info = registry().find(kind, name);
  EXPECT_NE(info, nullptr);
  return registry().create<T>(kind, name, ParamSet::defaults(info->schema));
}

std::string safeName(const ::testing::TestParamInfo<std::string>& i) {
  std::string s;
  for (char c : i.param) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return s;
}

// A 6 x 6 x 10 cm box of cells on a table at z = 0.75, centred at (0.6, 0, 0.8).
ProbabilisticCloud boxCloud(double p) {
  ProbabilisticCloud c;
  for (double x = -0.03; x <= 0.03 + 1e-9; x += 0.005)
    for (double y = -0.03; y <= 0.03 + 1e-9; y += 0.005)
      for (double z = 0.0; z <= 0.10 + 1e-9; z += 0.005) {
        const bool surface = std::abs(std::abs(x) - 0.03) < 1e-6 ||
                             std::abs(std::abs(y) - 0.03) < 1e-6 || z > 0.0999;
        if (surface) c.points.push_back({Vec3(0.6 + x, y, 0.7525 + z), p});
      }
  return c;
}

bool unit(const Vec3& v) {
  return std::abs(v.norm() - 1.0) < 1e-6;
}

}  // namespace

// ---------------------------------------------------------------- every plugin
class AnyPlugin : public ::testing::TestWithParam<std::string> {};

TEST_P(AnyPlugin, DeclaresAUsableSchemaAndCreatesWithDefaults) {
  const auto slash = GetParam().find('/');
  PluginKind kind;
  ASSERT_TRUE(parsePluginKind(GetParam().substr(0, slash).c_str(), &kind));
  const PluginInfo* info = registry().find(kind, GetParam().substr(slash + 1));
  ASSERT_NE(info, nullptr);
  EXPECT_FALSE(info->summary.empty());
  EXPECT_FALSE(info->version.empty());
  for (const auto& s : info->schema) {
    SCOPED_TRACE(s.name);
    for (char c : s.name)
      EXPECT_TRUE(std::islower(static_cast<unsigned char>(c)) ||
                  std::isdigit(static_cast<unsigned char>(c)) || c == '_');
    EXPECT_FALSE(s.doc.empty()) << "every parameter needs one line of doc";
    if (s.type == pretouch::ParamType::real) {
      ASSERT_TRUE(std::holds_alternative<double>(s.default_value));
      const double d = std::get<double>(s.default_value);
      EXPECT_TRUE(d >= s.min && d <= s.max) << "default outside its own range";
    }
    if (s.type == pretouch::ParamType::integer) {
      ASSERT_TRUE(std::holds_alternative<std::int64_t>(s.default_value));
      const double d = static_cast<double>(std::get<std::int64_t>(s.default_value));
      EXPECT_TRUE(d >= s.min && d <= s.max) << "default outside its own range";
    }
    if (s.type == pretouch::ParamType::boolean) {
      EXPECT_TRUE(std::holds_alternative<bool>(s.default_value));
    }
    if (s.type == pretouch::ParamType::string || s.type == pretouch::ParamType::path) {
      ASSERT_TRUE(std::holds_alternative<std::string>(s.default_value));
      if (!s.choices.empty()) {
        EXPECT_NE(
            std::find(s.choices.begin(), s.choices.end(), std::get<std::string>(s.default_value)),
            s.choices.end());
      }
    }
    if (s.type == pretouch::ParamType::real_list) {
      EXPECT_TRUE(std::holds_alternative<std::vector<double>>(s.default_value));
    }
  }
  auto obj = registry().createRaw(kind, info->name, ParamSet::defaults(info->schema));
  EXPECT_NE(obj.get(), nullptr);
}
INSTANTIATE_TEST_SUITE_P(Plugins, AnyPlugin, ::testing::ValuesIn(allPlugins()), safeName);

// ---------------------------------------------------------------- stability metrics
class StabilityContract : public ::testing::TestWithParam<std::string> {};

TEST_P(StabilityContract, EmptyCloudIsUnstable) {
  auto m = make<StabilityMetric>(PluginKind::stability_metric, GetParam());
  GraspCandidate g;
  g.contacts_world = {Vec3(0.6, 0.03, 0.8), Vec3(0.6, -0.03, 0.8)};
  const auto r = m.call(
      [&](StabilityMetric& s) { return s.evaluate(g, GripperModel{}, ProbabilisticCloud{}); });
  EXPECT_EQ(r[Finger::left].s, 0.0);
  EXPECT_EQ(r[Finger::right].s, 0.0);
}

TEST_P(StabilityContract, SensedBeatsHypothesisedAndStaysInRange) {
  auto m = make<StabilityMetric>(PluginKind::stability_metric, GetParam());
  GraspCandidate g;
  g.world_T_tool = makePose(Vec3(0.6 - 0.18, 0, 0.8));
  g.opening_m = 0.06;
  g.contacts_world = {Vec3(0.6, 0.03, 0.8), Vec3(0.6, -0.03, 0.8)};
  const auto sensed =
      m.call([&](StabilityMetric& s) { return s.evaluate(g, GripperModel{}, boxCloud(0.97)); });
  const auto guessed =
      m.call([&](StabilityMetric& s) { return s.evaluate(g, GripperModel{}, boxCloud(0.55)); });
  for (int f = 0; f < 2; ++f) {
    EXPECT_GE(sensed.finger[f].s, 0.0);
    EXPECT_LE(sensed.finger[f].s, 1.0);
    EXPECT_GT(sensed.finger[f].s, guessed.finger[f].s);
    EXPECT_TRUE(sensed.finger[f].contact_centroid_m.allFinite());
  }
}
INSTANTIATE_TEST_SUITE_P(Plugins, StabilityContract,
                         ::testing::ValuesIn(namesOf(PluginKind::stability_metric)), safeName);

// ---------------------------------------------------------------- grasp planners
class PlannerContract : public ::testing::TestWithParam<std::string> {};

TEST_P(PlannerContract, NoCandidateFromEmptyOrDegenerateClouds) {
  auto p = make<GraspPlanner>(PluginKind::grasp_planner, GetParam());
  const TablePlane table = TablePlane::horizontal(0.75);
  ProbabilisticCloud one;
  one.points = {{Vec3(0.6, 0, 0.8), 0.9}};
  EXPECT_TRUE(p.call([&](GraspPlanner& g) {
                 return g.plan(ProbabilisticCloud{}, GripperModel{}, table);
               }).empty());
  EXPECT_TRUE(p.call([&](GraspPlanner& g) { return g.plan(one, GripperModel{}, table); }).empty());
}

TEST_P(PlannerContract, CandidatesAreRankedWellFormedAndCollisionFree) {
  auto p = make<GraspPlanner>(PluginKind::grasp_planner, GetParam());
  const GripperModel gripper;
  const auto cloud = boxCloud(0.97);
  const auto cands =
      p.call([&](GraspPlanner& g) { return g.plan(cloud, gripper, TablePlane::horizontal(0.75)); });
  ASSERT_FALSE(cands.empty()) << "a 6 cm box on a table must be graspable";
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const auto& c = cands[i];
    SCOPED_TRACE("candidate " + std::to_string(i) + " " + c.family);
    if (i > 0) {
      EXPECT_LE(c.score, cands[i - 1].score);
    }
    EXPECT_TRUE(unit(c.approach_dir));
    EXPECT_TRUE(unit(c.closing_axis));
    EXPECT_NEAR(c.approach_dir.dot(c.closing_axis), 0.0, 1e-6);
    EXPECT_GE(c.opening_m, gripper.min_opening_m - 1e-9);
    EXPECT_LE(c.opening_m, gripper.max_opening_m + 1e-9);
    EXPECT_TRUE(c.world_T_tool.matrix().allFinite());
    const Vec3 back = c.world_T_tool.translation() - c.world_T_pregrasp.translation();
    EXPECT_GT(back.dot(c.approach_dir), 0.0) << "the pregrasp stands behind the grasp";
    const Pose tool_T_world = c.world_T_tool.inverse();
    for (const auto& pt : cloud.points) {
      const Vec3 q = tool_T_world * pt.position_m;
      EXPECT_FALSE(gripper.palm.contains(q));
      EXPECT_FALSE(gripper.fingerBox(Finger::left, c.opening_m).contains(q));
      EXPECT_FALSE(gripper.fingerBox(Finger::right, c.opening_m).contains(q));
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Plugins, PlannerContract,
                         ::testing::ValuesIn(namesOf(PluginKind::grasp_planner)), safeName);

// ---------------------------------------------------------------- shape priors
class PriorContract : public ::testing::TestWithParam<std::string> {};

TEST_P(PriorContract, EmptyFrameWritesNothing) {
  auto p = make<ShapePrior>(PluginKind::shape_prior, GetParam());
  OccupancyMap map;
  DepthFrame frame;
  frame.points_camera.assign(640 * 480, Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  const auto stats =
      p.call([&](ShapePrior& s) { return s.apply(frame, TabletopSegmentation{}, map); });
  EXPECT_EQ(stats.cells_written, 0u);
  EXPECT_TRUE(map.probabilisticCloud().empty());
}
INSTANTIATE_TEST_SUITE_P(Plugins, PriorContract,
                         ::testing::ValuesIn(namesOf(PluginKind::shape_prior)), safeName);

// ---------------------------------------------------------------- depth sensors
class DepthContract : public ::testing::TestWithParam<std::string> {};

TEST_P(DepthContract, RendersDeterministicallyAndIntegrates) {
  auto d = make<DepthSensor>(PluginKind::depth_sensor, GetParam());
  const test::BoxWorld world(0.75, Box{Vec3(0.77, -0.03, 0.75), Vec3(0.83, 0.03, 0.85)});
  Pose cam = Pose::Identity();
  cam.linear() = frameFromZ(Vec3(0.8, 0, 0.8) - Vec3(0, 0, 1.5), Vec3(0, -1, 0));
  cam.translation() = Vec3(0, 0, 1.5);
  const auto a = d.call([&](DepthSensor& s) { return s.render(world, cam, 7); });
  const auto b = d.call([&](DepthSensor& s) { return s.render(world, cam, 7); });
  ASSERT_TRUE(a.organised());
  ASSERT_EQ(a.points_camera.size(), b.points_camera.size());
  for (std::size_t i = 0; i < a.points_camera.size(); ++i)
    if (a.points_camera[i].allFinite() || b.points_camera[i].allFinite()) {
      ASSERT_EQ(a.points_camera[i], b.points_camera[i]) << "same seed, same frame";
    }
  EXPECT_GT(a.validCount(), 1000u);
  OccupancyMap map;
  const auto stats = d.call([&](DepthSensor& s) { return s.integrate(a, Box{}, map); });
  EXPECT_GT(stats.occupied_cells, 0u);
  EXPECT_GT(map.probabilisticCloud().size(), 0u);
}

TEST_P(DepthContract, EmptyAndNonFiniteFramesAreHarmless) {
  auto d = make<DepthSensor>(PluginKind::depth_sensor, GetParam());
  OccupancyMap map;
  DepthFrame empty;
  EXPECT_EQ(d.call([&](DepthSensor& s) { return s.integrate(empty, Box{}, map); }).cells_updated,
            0u);
  DepthFrame bad;
  bad.points_camera.assign(640 * 480, Vec3f(std::numeric_limits<float>::infinity(), 0, 1));
  EXPECT_NO_THROW(d.call([&](DepthSensor& s) { return s.integrate(bad, Box{}, map); }));
}
INSTANTIATE_TEST_SUITE_P(Plugins, DepthContract,
                         ::testing::ValuesIn(namesOf(PluginKind::depth_sensor)), safeName);

// ---------------------------------------------------------------- pretouch sensors
class PretouchContract : public ::testing::TestWithParam<std::string> {};

TEST_P(PretouchContract, MalformedReadingIsNeverADetection) {
  auto p = make<PretouchSensor>(PluginKind::pretouch_sensor, GetParam());
  EXPECT_GT(p->readingPeriod_s(), 0.0);
  EXPECT_GT(p->sensingRange_m(), 0.0);
  auto decoder = p->makeDecoder();
  RawReading r;
  for (std::size_t n : {0u, 3u, 100000u}) {
    r.bytes.assign(n, 0x5a);
    const auto m = decoder->push(r);
    EXPECT_FALSE(m.detected);
    EXPECT_EQ(m.status, PretouchMeasurement::Status::malformed);
    EXPECT_FALSE(m.detail.empty());
  }
}

TEST_P(PretouchContract, FarFromEverythingNeverDetects) {
  auto p = make<PretouchSensor>(PluginKind::pretouch_sensor, GetParam());
  const test::BoxWorld world(0.0, Box{Vec3(5, 5, 0), Vec3(5.1, 5.1, 0.1)});
  auto source = p->makeSource(3);
  auto decoder = p->makeDecoder();
  const Pose pose = makePose(Vec3(0, 0, 1.0));  // sensor looking up at nothing
  for (int i = 0; i < 60; ++i) {
    const auto reading = source->read(world, pose, i * p->readingPeriod_s());
    EXPECT_FALSE(decoder->push(reading).detected);
  }
}
INSTANTIATE_TEST_SUITE_P(Plugins, PretouchContract,
                         ::testing::ValuesIn(namesOf(PluginKind::pretouch_sensor)), safeName);

// ---------------------------------------------------------------- motion checkers
class MotionContract : public ::testing::TestWithParam<std::string> {};

TEST_P(MotionContract, FreeSpaceIsFreeAndTheTableIsNot) {
  auto m = make<MotionChecker>(PluginKind::motion_checker, GetParam());
  OccupancyMap map;
  m->setEnvironment(map, TablePlane::horizontal(0.75), GripperModel{});
  const Pose a = makePose(Vec3(0.4, 0.0, 1.1)), b = makePose(Vec3(0.5, 0.1, 1.1));
  std::string why;
  EXPECT_TRUE(m->segmentFree(a, b, 0.08, &why)) << why;
  EXPECT_TRUE(m->planPath(a, b, 0.08).found);
  const Pose under = makePose(Vec3(0.5, 0.0, 0.70));  // gripper inside the table
  EXPECT_FALSE(m->segmentFree(a, under, 0.08, &why));
}
INSTANTIATE_TEST_SUITE_P(Plugins, MotionContract,
                         ::testing::ValuesIn(namesOf(PluginKind::motion_checker)), safeName);

// ---------------------------------------------------------------- hardware
class HardwareContract : public ::testing::TestWithParam<std::string> {};

TEST_P(HardwareContract, CallsOutOfOrderAreRefused) {
  auto h = make<Hardware>(PluginKind::hardware, GetParam());
  EXPECT_EQ(h->activate(), HardwareStatus::not_ready);  // before configure
  EXPECT_EQ(h->beginTrial(1), HardwareStatus::not_ready);
  EXPECT_THROW(h->captureDepth(), Error);
}

// A robot may be absent: activate() then faults with a reason, promptly. With
// PRETOUCH_CONTRACT_REQUIRE_ACTIVE set (a robot or its fake is up) it must come up, start a trial,
// go down and come up again.
TEST_P(HardwareContract, ActivatesOrFaultsWithAReason) {
  auto h = make<Hardware>(PluginKind::hardware, GetParam());
  HardwareContext ctx;
  ctx.seed = 1;
  ASSERT_EQ(h->configure(ctx), HardwareStatus::ok) << h->lastError();
  const bool require = std::getenv("PRETOUCH_CONTRACT_REQUIRE_ACTIVE") != nullptr;
  for (int round = 0; round < 2; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    const HardwareStatus s = h->activate();
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(secs, 10.0) << "activate() took " << secs << " s";
    if (s != HardwareStatus::ok) {
      EXPECT_FALSE(require) << "activate(): " << toString(s) << ": " << h->lastError();
      EXPECT_EQ(s, HardwareStatus::fault);
      EXPECT_FALSE(h->lastError().empty()) << "a fault names its reason";
      return;
    }
    EXPECT_EQ(h->beginTrial(1), HardwareStatus::ok) << h->lastError();
    h->deactivate();
    EXPECT_EQ(h->beginTrial(1), HardwareStatus::not_ready) << "beginTrial() after deactivate()";
  }
}
INSTANTIATE_TEST_SUITE_P(Plugins, HardwareContract,
                         ::testing::ValuesIn(namesOf(PluginKind::hardware)), safeName);

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(StabilityContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PlannerContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PriorContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(DepthContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PretouchContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(MotionContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(HardwareContract);

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (const auto& p : registry().problems()) std::cerr << "warning: " << p << "\n";
  return RUN_ALL_TESTS();
}
