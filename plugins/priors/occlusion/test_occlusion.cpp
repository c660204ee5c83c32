#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "occlusion.hpp"
#include "pretouch/perception/tabletop.hpp"
#include "synthetic_scene.hpp"

using namespace pretouch;
using pretouch::plugins::OcclusionPrior;

namespace {

OcclusionPrior makePrior(const std::string& rule = "set", double max_depth_m = 0.30,
                         double depth_per_width = 1.0) {
  ParamSet p = ParamSet::defaults(OcclusionPrior::schema());
  p.set("rule", rule);
  p.set("max_depth_m", max_depth_m);
  p.set("depth_per_width", depth_per_width);
  return OcclusionPrior(p);
}

const Box kBox{Vec3(0.77, -0.04, 0.75), Vec3(0.85, 0.04, 0.87)};

struct Scan {
  DepthFrame frame;
  TabletopSegmentation seg;
  OccupancyMap map;
};

Scan scanOf(const test::SyntheticScene& scene, double noise = 1.0) {
  Scan s;
  s.frame = test::renderFrame(scene, test::tabletopCamera(), test::kinectIntrinsics(320), noise, 3);
  test::referenceIntegrate(s.frame, test::tabletopWorkspace(), s.map);
  s.seg = segmentTabletop(s.frame);
  return s;
}

/// One pixel seeing a surface 1 m away along world +x, no table: the ray runs free.
struct SinglePoint {
  DepthFrame frame;
  TabletopSegmentation seg;
  Vec3 point{1.0, 0.0, 1.0};
  Vec3 dir{1.0, 0.0, 0.0};
  SinglePoint() {
    frame.intrinsics = test::kinectIntrinsics(64);
    frame.world_T_camera = test::lookAt(Vec3(0.0, 0.0, 1.0), Vec3(1.0, 0.0, 1.0));
    frame.points_camera.assign(64 * 48, Vec3f::Constant(NAN));
    const int centre = 24 * 64 + 32;
    frame.points_camera[centre] = (frame.world_T_camera.inverse() * point).cast<float>();
    seg.object_pixels = {{centre}};
    point = frame.world_T_camera * frame.points_camera[centre].cast<double>();
  }
};

}  // namespace

TEST(OcclusionDecay, PaperNumbersHalfAtSeventeenCentimetres) {
  // p0 = 1, lambda = 4 /m: p = 0.5 at ln 2 / 4 = 0.173 m.
  EXPECT_GT(OcclusionPrior::decay(1.0, 4.0, 0.170), 0.5);
  EXPECT_LT(OcclusionPrior::decay(1.0, 4.0, 0.176), 0.5);
  EXPECT_NEAR(OcclusionPrior::decay(1.0, 4.0, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(OcclusionPrior::decay(0.8, 4.0, 0.1), 0.8 * std::exp(-0.4), 1e-12);
}

TEST(OcclusionPrior, RayBehindACertainSurfaceReachesHalfNearSeventeenCentimetres) {
  SinglePoint s;
  OccupancyMapParams mp;
  mp.clamp_max = 0.9999;  // let the sensed cell hold p0 = 1 (to 1e-4)
  OccupancyMap map(mp);
  CellKey k;
  ASSERT_TRUE(map.keyOf(s.point, &k));
  map.applyProbabilities({{k, 0.9999}});
  const auto stats = makePrior("set", 0.5, 0.0).apply(s.frame, s.seg, map);
  EXPECT_EQ(stats.rays, 1u);
  EXPECT_GT(stats.cells_written, 25u);
  double last_above = 0;
  for (double x = 0.01; x < 0.4; x += 0.001) {
    const double p = map.probability(s.point + x * s.dir);
    if (p > 0.5) last_above = x;
    if (x > 0.02 && x < 0.15) {
      EXPECT_NEAR(p, std::exp(-4.0 * x), 4.0 * 0.005) << "x = " << x;
    }
  }
  EXPECT_NEAR(last_above, std::log(2.0) / 4.0, 0.0075);  // 17.3 cm, to about a cell
}

TEST(OcclusionPrior, DecayStartsFromTheSensedOccupancy) {
  // One hit gives p0 = 0.7: p reaches 0.5 at ln(1.4) / 4 = 8.4 cm.
  SinglePoint s;
  OccupancyMap map;
  CellKey k;
  ASSERT_TRUE(map.keyOf(s.point, &k));
  map.applyScan({}, {k});
  makePrior("set", 0.30, 0.0).apply(s.frame, s.seg, map);  // the paper's decay, unbounded
  double last_above = 0;
  for (double x = 0.01; x < 0.3; x += 0.001)
    if (map.probability(s.point + x * s.dir) > 0.5) last_above = x;
  EXPECT_NEAR(last_above, std::log(1.4) / 4.0, 0.0075);
}

TEST(OcclusionPrior, FillsBehindAnOpaqueBoxAndStopsAtTheTable) {
  test::SyntheticScene scene;
  scene.add(kBox, false);
  Scan s = scanOf(scene);
  ASSERT_TRUE(s.seg.table_found);
  ASSERT_FALSE(s.seg.object_pixels.empty());

  const auto inside = test::cellCentresInside(kBox, 0.005);
  const double before = test::fractionAbove(s.map, inside);
  // Cells the sensor said were free, and the cells under the table, before the prior.
  std::vector<Vec3> free_cells;
  const auto tree = s.map.tree();
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
    if (it->getOccupancy() < 0.5) free_cells.emplace_back(it.getX(), it.getY(), it.getZ());
  const ProbabilisticCloud cloud_before = s.map.probabilisticCloud();
  std::size_t below_before = 0;
  for (const auto& p : cloud_before.points) below_before += p.position_m.z() < 0.75 ? 1 : 0;

  const auto stats = makePrior().apply(s.frame, s.seg, s.map);
  const double after = test::fractionAbove(s.map, inside);
  std::cout << "box interior cells with p > 0.5: sensor " << before << ", with occlusion prior "
            << after << " (" << stats.rays << " rays, " << stats.cells_written << " cells)\n";
  EXPECT_LT(before, 0.35);
  EXPECT_GT(after, 0.6);
  EXPECT_GT(after, before + 0.3);

  std::size_t below_after = 0, near_box = 0, total = 0;
  Box grown = kBox;
  grown.min_m -= Vec3::Constant(0.01),
      grown.max_m += Vec3(0.20, 0.01, 0.01);  // the box and what it hides
  const ProbabilisticCloud cloud_after = s.map.probabilisticCloud();
  for (const auto& p : cloud_after.points) below_after += p.position_m.z() < 0.75 ? 1 : 0;
  for (const auto& p : test::addedCells(s.map, cloud_before, cloud_after))
    ++total, near_box += grown.contains(p.position_m) ? 1 : 0;
  EXPECT_EQ(below_after, below_before) << "the prior wrote under the table";
  EXPECT_GT(total, 0u);
  EXPECT_EQ(near_box, total) << "inferred cells away from the box and its occluded volume";
  for (const auto& c : free_cells)
    ASSERT_LT(s.map.probability(c), 0.5) << "a sensed free cell was raised";
}

TEST(OcclusionPrior, SetIsIdempotentAddLogOddsAccumulates) {
  test::SyntheticScene scene;
  scene.add(kBox, false);
  Scan a = scanOf(scene), b = scanOf(scene);
  const auto set = makePrior("set"), add = makePrior("add_log_odds");
  set.apply(a.frame, a.seg, a.map);
  add.apply(b.frame, b.seg, b.map);
  const double pa1 = a.map.probabilisticCloud().mass(), pb1 = b.map.probabilisticCloud().mass();
  EXPECT_NEAR(pa1, pb1, 0.05 * pa1) << "on unknown cells both rules give p";
  const auto second = set.apply(a.frame, a.seg, a.map);
  EXPECT_EQ(second.cells_written, 0u) << "set: a second frame with the same view changes nothing";
  add.apply(b.frame, b.seg, b.map);
  EXPECT_GT(b.map.probabilisticCloud().mass(), pb1 * 1.05) << "add_log_odds: evidence adds up";
}

TEST(OcclusionPrior, BadCloudsAreHandled) {
  const auto prior = makePrior();
  auto run = [&](const DepthFrame& f) {
    OccupancyMap map;
    test::referenceIntegrate(f, test::tabletopWorkspace(), map);
    const TabletopSegmentation seg = segmentTabletop(f);
    return prior.apply(f, seg, map).cells_written;
  };
  DepthFrame empty;
  EXPECT_EQ(run(empty), 0u);
  DepthFrame nan;
  nan.intrinsics = test::kinectIntrinsics(64);
  nan.points_camera.assign(64 * 48, Vec3f::Constant(NAN));
  EXPECT_EQ(run(nan), 0u);
  DepthFrame inf = nan;
  for (auto& p : inf.points_camera) p = Vec3f(INFINITY, -INFINITY, INFINITY);
  EXPECT_EQ(run(inf), 0u);
  DepthFrame behind = nan;
  behind.world_T_camera = test::tabletopCamera();
  for (std::size_t i = 0; i < behind.points_camera.size(); ++i)
    behind.points_camera[i] = Vec3f(0.01f * (i % 64), 0.01f * (i / 64), -1.0f);
  EXPECT_EQ(run(behind), 0u);

  // Out-of-range pixel indices in a segmentation are skipped, not dereferenced.
  OccupancyMap map;
  TabletopSegmentation bad;
  bad.object_pixels = {{-5, 1 << 30, 3}};
  EXPECT_NO_THROW(prior.apply(nan, bad, map));

  // A million points: a 1000 x 1000 frame of a noisy table with a box.
  test::SyntheticScene scene;
  scene.add(kBox, false);
  CameraIntrinsics k = test::kinectIntrinsics(1000);
  k.height_px = 1000;
  k.cy_px = 499.5;
  const DepthFrame big = test::renderFrame(scene, test::tabletopCamera(), k, 1.0, 5);
  ASSERT_EQ(big.points_camera.size(), 1000000u);
  OccupancyMap big_map;
  CellKeySet occ;
  for (const auto& p : big.validPointsWorld()) {
    CellKey key;
    if (big_map.keyOf(p, &key)) occ.insert(key);
  }
  big_map.applyScan({}, occ);
  const auto t0 = std::chrono::steady_clock::now();
  const TabletopSegmentation seg = segmentTabletop(big);
  const auto stats = prior.apply(big, seg, big_map);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(seg.table_found);
  EXPECT_GT(stats.cells_written, 0u);
  EXPECT_LT(s, 5.0) << "segmentation + occlusion on a million points took " << s << " s";
}

// A wall 10 mm thick and 80 mm wide, whose top the camera sees: behind its face the prior
// reaches no further than a quarter of its width when told so (depth_per_width 0.25), and on
// for as far as the decay and the table allow without the bound (the paper's).
TEST(OcclusionPrior, StopsWhereAnObjectAsDeepAsItIsWideWouldEnd) {
  const Box wall{Vec3(0.77, -0.04, 0.75), Vec3(0.78, 0.04, 0.87)};
  test::SyntheticScene scene;
  scene.add(wall, false);
  auto deepest = [&](double depth_per_width) {
    Scan s = scanOf(scene);
    const ProbabilisticCloud before = s.map.probabilisticCloud();
    makePrior("set", 0.30, depth_per_width).apply(s.frame, s.seg, s.map);
    double x = 0.0;
    for (const auto& p : test::addedCells(s.map, before, s.map.probabilisticCloud()))
      x = std::max(x, p.position_m.x());
    return x;
  };
  const double bounded = deepest(0.25), unbounded = deepest(0.0);
  std::cout << "deepest hypothesised cell behind the wall: " << bounded << " m bounded, "
            << unbounded << " m without the bound\n";
  // The camera looks along about +x: 0.25 x 80 mm behind the face at 0.77 m, plus a cell.
  EXPECT_LT(bounded, 0.77 + 0.02 + 0.0075);
  EXPECT_GT(bounded, 0.77 + 0.01);
  EXPECT_GT(unbounded, bounded + 0.03);
}
