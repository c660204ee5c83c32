// The coffee press scene through the simulated Kinect: how much of the true object surface the
// map covers (a true surface cell counts when a p > 0.5 cell lies within one cell of it), with
// the Kinect model alone and with both priors. Needs the `sim` hardware and `kinect` depth
// plugins; skips when the build has not got them.
#include <gtest/gtest.h>

#include <filesystem>

#include "built_plugins.hpp"
#include "pretouch/perception/tabletop.hpp"
#include "pretouch/plugin/depth_sensor.hpp"
#include "pretouch/plugin/hardware.hpp"
#include "pretouch/plugin/shape_prior.hpp"

using namespace pretouch;

namespace {

/// Fraction of true surface cells (centres within half a cell diagonal of an object surface,
/// inside `region`) that have a cell with p > 0.5 within one cell.
double coverage(const GroundTruth& truth, const OccupancyMap& map, const Box& region) {
  const double r = map.resolution();
  std::size_t surface = 0, covered = 0;
  for (double x = region.min_m.x(); x < region.max_m.x(); x += r)
    for (double y = region.min_m.y(); y < region.max_m.y(); y += r)
      for (double z = region.min_m.z(); z < region.max_m.z(); z += r) {
        const Vec3 c(x, y, z);
        if (truth.distanceToObjects(c) > 0.87 * r) continue;
        ++surface;
        bool hit = false;
        for (int i = -1; i <= 1 && !hit; ++i)
          for (int j = -1; j <= 1 && !hit; ++j)
            for (int k = -1; k <= 1 && !hit; ++k)
              hit = map.probability(c + r * Vec3(i, j, k)) > 0.5;
        covered += hit;
      }
  return surface ? static_cast<double>(covered) / surface : 0.0;
}

struct SceneRun {
  double kinect_only = 0, with_priors = 0;
};

SceneRun runScene(const std::string& scene_file, const Box& region) {
  ParamSet hp;
  hp.set("scene", scene_file);
  auto hw = test::makeBuiltPlugin<Hardware>(PluginKind::hardware, "sim", hp);
  auto kinect = test::makeBuiltPlugin<DepthSensor>(PluginKind::depth_sensor, "kinect");
  auto occlusion = test::makeBuiltPlugin<ShapePrior>(PluginKind::shape_prior, "occlusion");
  auto transparency = test::makeBuiltPlugin<ShapePrior>(PluginKind::shape_prior, "transparency");
  HardwareContext ctx;
  ctx.depth = &kinect.get();
  ctx.seed = 1;
  EXPECT_EQ(hw->configure(ctx), HardwareStatus::ok) << hw->lastError();
  EXPECT_EQ(hw->activate(), HardwareStatus::ok) << hw->lastError();
  EXPECT_EQ(hw->beginTrial(1), HardwareStatus::ok) << hw->lastError();
  const DepthFrame frame = hw->captureDepth();
  const GroundTruth* truth = hw->groundTruth();
  EXPECT_NE(truth, nullptr);
  OccupancyMap map;
  kinect->integrate(frame, Box{}, map);
  SceneRun out;
  out.kinect_only = coverage(*truth, map, region);
  const TabletopSegmentation seg = segmentTabletop(frame);
  EXPECT_TRUE(seg.table_found);
  occlusion->apply(frame, seg, map);
  transparency->apply(frame, seg, map);
  out.with_priors = coverage(*truth, map, region);
  hw->deactivate();
  return out;
}

std::string sceneFile(const std::string& name) {
  return (std::filesystem::path(PRETOUCH_SOURCE_DIR) / "configs" / "scenes" / name).string();
}

// The default config's workspace.
const Box kWorkspace{Vec3(0.30, -0.40, 0.60), Vec3(1.10, 0.40, 1.10)};

bool haveSimAndKinect() {
  return test::haveBuiltPlugin(PluginKind::hardware, "sim") &&
         test::haveBuiltPlugin(PluginKind::depth_sensor, "kinect");
}

}  // namespace

TEST(ScenePriors, CoffeePressMostlyCoveredWithPriors) {
  if (!haveSimAndKinect()) GTEST_SKIP() << "the sim and kinect plugins are not built";
  const std::string scene = sceneFile("coffee_press.yaml");
  if (!std::filesystem::exists(scene)) GTEST_SKIP() << scene << " does not exist";
  // The region of the object above the table: the whole workspace of the default config.
  const SceneRun r = runScene(scene, Box{Vec3(0.30, -0.40, 0.60), Vec3(1.10, 0.40, 1.10)});
  std::cout << "coffee press surface cells covered: Kinect alone " << r.kinect_only
            << ", with priors " << r.with_priors << "\n";
  EXPECT_GT(r.with_priors, 0.5);
  EXPECT_GT(r.with_priors, r.kinect_only + 0.1);
}

TEST(ScenePriors, JuiceBottleNeckCovered) {
  if (!haveSimAndKinect()) GTEST_SKIP() << "the sim and kinect plugins are not built";
  const std::string scene = sceneFile("juice_bottle.yaml");
  if (!std::filesystem::exists(scene)) GTEST_SKIP() << scene << " does not exist";
  const SceneRun r = runScene(scene, Box{Vec3(0.30, -0.40, 0.60), Vec3(1.10, 0.40, 1.10)});
  std::cout << "juice bottle surface cells covered: Kinect alone " << r.kinect_only
            << ", with priors " << r.with_priors << "\n";
  EXPECT_GT(r.with_priors, r.kinect_only);
}

// The clear tumbler is seen not at all: its hypothesis comes from its shadow alone. Where the
// shadow's near edge is an arc, the hypothesis stands on the disc through it, so its middle is
// the glass's (a strip as deep as the shadow is wide put it about 11 mm behind, as the shadow
// of the rim, higher up, is wider than the foot). Measured on the true footprint: the glass's
// bottom, found by rays up from the table.
TEST(ScenePriors, AnUnseenTumblersHypothesisStandsWhereTheGlassDoes) {
  if (!haveSimAndKinect()) GTEST_SKIP() << "the sim and kinect plugins are not built";
  const std::string scene = sceneFile("clear_tumbler.yaml");
  if (!std::filesystem::exists(scene)) GTEST_SKIP() << scene << " does not exist";
  ParamSet hp;
  hp.set("scene", scene);
  auto hw = test::makeBuiltPlugin<Hardware>(PluginKind::hardware, "sim", hp);
  auto kinect = test::makeBuiltPlugin<DepthSensor>(PluginKind::depth_sensor, "kinect");
  auto transparency = test::makeBuiltPlugin<ShapePrior>(PluginKind::shape_prior, "transparency");
  HardwareContext ctx;
  ctx.depth = &kinect.get();
  ASSERT_EQ(hw->configure(ctx), HardwareStatus::ok) << hw->lastError();
  ASSERT_EQ(hw->activate(), HardwareStatus::ok) << hw->lastError();
  double worst_m = 0.0, sum_m = 0.0;
  const int seeds = 6;
  for (int seed = 1; seed <= seeds; ++seed) {
    ASSERT_EQ(hw->beginTrial(static_cast<std::uint64_t>(seed)), HardwareStatus::ok);
    const DepthFrame frame = hw->captureDepth();
    const GroundTruth* truth = hw->groundTruth();
    ASSERT_NE(truth, nullptr);
    // The footprint's centroid: grid points whose ray up from just above the table meets the
    // glass's floor within 2 cm.
    Vec3 foot = Vec3::Zero();
    int n = 0;
    for (double x = 0.55; x < 0.85; x += 0.002)
      for (double y = -0.15; y < 0.15; y += 0.002)
        if (truth->castRay(Vec3(x, y, 0.7505), Vec3::UnitZ(), 0.02).hit)
          foot += Vec3(x, y, 0.0), ++n;
    ASSERT_GT(n, 100);
    foot /= n;
    OccupancyMap map;
    kinect->integrate(frame, kWorkspace, map);
    transparency->apply(frame, segmentTabletop(frame), map);
    // The hypothesis: the cells above the table's (the camera saw none of the glass; the
    // table's depth noise reaches a cell up), by p.
    Vec3 mid = Vec3::Zero();
    double mass = 0.0;
    for (const auto& p : map.probabilisticCloud().points)
      if (p.position_m.z() > 0.76 && p.p > 0.5) {
        mid += p.p * Vec3(p.position_m.x(), p.position_m.y(), 0.0);
        mass += p.p;
      }
    ASSERT_GT(mass, 100.0) << "seed " << seed << ": no hypothesis";
    mid /= mass;
    const double off = (mid - foot).norm();
    std::cout << "seed " << seed << ": the hypothesis's middle is " << 1e3 * off
              << " mm from the glass's\n";
    worst_m = std::max(worst_m, off), sum_m += off;
  }
  EXPECT_LT(sum_m / seeds, 0.005);
  EXPECT_LT(worst_m, 0.008);
  hw->deactivate();
}
