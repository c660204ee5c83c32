#include <gtest/gtest.h>

#include <cmath>

#include "pretouch/perception/tabletop.hpp"
#include "synthetic_scene.hpp"
#include "transparency.hpp"

using namespace pretouch;
using pretouch::plugins::TransparencyPrior;

namespace {

TransparencyPrior makePrior(const std::string& rule = "set", double shadow_seed_p = 0.8,
                            double depth_per_width = 1.0) {
  ParamSet p = ParamSet::defaults(TransparencyPrior::schema());
  p.set("rule", rule);
  p.set("shadow_seed_p", shadow_seed_p);
  p.set("depth_per_width", depth_per_width);
  return TransparencyPrior(p);
}

// A glass body on an opaque base (a coffee press in boxes).
const Box kBase{Vec3(0.77, -0.04, 0.75), Vec3(0.85, 0.04, 0.78)};
const Box kBody{Vec3(0.77, -0.04, 0.78), Vec3(0.85, 0.04, 0.90)};

struct Scan {
  DepthFrame frame;
  TabletopSegmentation seg;
  OccupancyMap map;
};

// A glass tumbler in a box: glass from the table up, nothing opaque about it.
const Box kTumbler{Vec3(0.77, -0.035, 0.75), Vec3(0.84, 0.035, 0.845)};

Scan scanOf(bool transparent_body, bool with_base = true) {
  test::SyntheticScene scene;
  if (with_base) {
    scene.add(kBase, false);
    scene.add(kBody, transparent_body);
  } else {
    scene.add(kTumbler, transparent_body);
  }
  Scan s;
  s.frame = test::renderFrame(scene, test::tabletopCamera(), test::kinectIntrinsics(320), 1.0, 11);
  test::referenceIntegrate(s.frame, test::tabletopWorkspace(), s.map);
  TabletopParams tp;
  tp.min_object_points = 130 / 4;  // a quarter of the Kinect's pixels
  s.seg = segmentTabletop(s.frame, tp);
  return s;
}

bool rayHitsBox(const Vec3& o, const Vec3& target, const Box& b) {
  const Vec3 d = target - o;
  double t0 = 0, t1 = 1;
  for (int a = 0; a < 3; ++a) {
    double ta = (b.min_m[a] - o[a]) / d[a], tb = (b.max_m[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

}  // namespace

TEST(TransparencyPrior, ShadowLiesBehindTheGlassAsSeenFromTheSensor) {
  const Scan s = scanOf(true);
  ASSERT_TRUE(s.seg.table_found);
  const auto shadows = makePrior().findShadows(s.frame, s.seg, 0.005);
  ASSERT_FALSE(shadows.empty());
  Box grown = kBody;
  grown.min_m -= Vec3::Constant(0.005), grown.max_m += Vec3::Constant(0.005);
  std::size_t n = 0, behind = 0;
  for (const auto& c : shadows)
    for (const auto& g : c) {
      ++n;
      behind += rayHitsBox(s.frame.origin_world(), g, grown) ? 1 : 0;
      EXPECT_NEAR(g.z(), 0.75, 0.01) << "shadow points lie on the table plane";
    }
  EXPECT_GT(n, 50u);
  EXPECT_GT(static_cast<double>(behind) / n, 0.95);
}

TEST(TransparencyPrior, OpaqueObjectCastsNoShadowAndGetsNothing) {
  Scan s = scanOf(false);
  EXPECT_TRUE(makePrior().findShadows(s.frame, s.seg, 0.005).empty());
  EXPECT_EQ(makePrior().apply(s.frame, s.seg, s.map).cells_written, 0u);
}

TEST(TransparencyPrior, MarksTheGlassAboveTheOpaqueBase) {
  Scan s = scanOf(true);
  const auto inside = test::cellCentresInside(kBody, 0.005);
  const double before = test::fractionAbove(s.map, inside);
  std::vector<Vec3> free_cells;
  const auto tree = s.map.tree();
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
    if (it->getOccupancy() < 0.5) free_cells.emplace_back(it.getX(), it.getY(), it.getZ());
  const ProbabilisticCloud cloud_before = s.map.probabilisticCloud();

  const auto stats = makePrior().apply(s.frame, s.seg, s.map);
  const double after = test::fractionAbove(s.map, inside);
  std::cout << "glass body cells with p > 0.5: sensor " << before << ", with transparency prior "
            << after << " (" << stats.rays << " rays, " << stats.cells_written << " cells)\n";
  EXPECT_EQ(before, 0.0) << "the sensor sees nothing of the glass";
  EXPECT_GT(stats.cells_written, 30u);
  EXPECT_GT(after, 0.02);

  // The inferred cells (p below the sensor's 0.7) are the glass: inside the body, over the base.
  Box grown = kBody;
  grown.min_m -= Vec3::Constant(0.0051), grown.max_m += Vec3::Constant(0.0051);
  std::size_t inferred = 0, in_body = 0;
  for (const auto& p : test::addedCells(s.map, cloud_before, s.map.probabilisticCloud())) {
    ++inferred;
    in_body += grown.contains(p.position_m) ? 1 : 0;
  }
  EXPECT_GT(inferred, 30u);
  EXPECT_GT(static_cast<double>(in_body) / inferred, 0.95);
  for (const auto& c : free_cells)
    ASSERT_LT(s.map.probability(c), 0.5) << "a sensed free cell was raised";
}

TEST(TransparencyPrior, RulesCombineAsDocumented) {
  Scan a = scanOf(true), b = scanOf(true);
  const auto set = makePrior("set"), add = makePrior("add_log_odds");
  set.apply(a.frame, a.seg, a.map);
  add.apply(b.frame, b.seg, b.map);
  const double mass_b = b.map.probabilisticCloud().mass();
  EXPECT_EQ(set.apply(a.frame, a.seg, a.map).cells_written, 0u);
  add.apply(b.frame, b.seg, b.map);
  EXPECT_GT(b.map.probabilisticCloud().mass(), mass_b);
}

TEST(TransparencyPrior, BadCloudsAreHandled) {
  const auto prior = makePrior();
  OccupancyMap map;
  DepthFrame empty;
  EXPECT_EQ(prior.apply(empty, segmentTabletop(empty), map).cells_written, 0u);
  DepthFrame nan;
  nan.intrinsics = test::kinectIntrinsics(64);
  nan.points_camera.assign(64 * 48, Vec3f::Constant(NAN));
  EXPECT_EQ(prior.apply(nan, segmentTabletop(nan), map).cells_written, 0u);
  DepthFrame inf = nan;
  for (auto& p : inf.points_camera) p = Vec3f(INFINITY, NAN, -INFINITY);
  EXPECT_EQ(prior.apply(inf, segmentTabletop(inf), map).cells_written, 0u);
  // A segmentation claiming a table and objects with indices outside the frame.
  TabletopSegmentation bad;
  bad.table_found = true;
  bad.table = TablePlane::horizontal(0.75);
  bad.table_pixels = {-1, 99999999};
  bad.object_pixels = {{-3, 1 << 30}};
  EXPECT_EQ(prior.apply(nan, bad, map).cells_written, 0u);
  // An unorganised frame carries no "expected return" information.
  Scan s = scanOf(true);
  s.frame.points_camera.pop_back();
  EXPECT_TRUE(prior.findShadows(s.frame, s.seg, 0.005).empty());
  EXPECT_EQ(map.knownCells(), 0u);
}

// All glass: the sensor sees nothing of it and no sensed cell stands in its shadow. The shadow
// begins at its front face (the side towards the sensor), so something stands there; the glass
// is somewhere on the rays into the shadow, on columns from the table: that is the hypothesis.
TEST(TransparencyPrior, AnObjectSeenNotAtAllIsSeededFromItsShadow) {
  Scan s = scanOf(true, false);
  ASSERT_TRUE(s.seg.table_found);
  const auto prior = makePrior();
  const auto shadows = prior.findShadows(s.frame, s.seg, 0.005);
  ASSERT_EQ(shadows.size(), 1u);
  const auto base = prior.shadowBase(s.frame, s.seg, shadows[0], 0.005);
  ASSERT_GE(base.size(), 10u) << "the front edge is 70 mm wide: about 14 grid points";
  std::size_t at_front = 0;
  for (const Vec3& b : base) {
    EXPECT_NEAR(b.z(), 0.75, 0.01);
    EXPECT_GE(b.x(), kTumbler.min_m.x() - 0.0051) << "not in front of the glass";
    EXPECT_LE(std::abs(b.y()), kTumbler.max_m.y() + 0.0051);
    at_front += b.x() <= kTumbler.min_m.x() + 0.0051 ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(at_front) / base.size(), 0.8) << "the base is the front edge";

  const auto glass = test::cellCentresInside(kTumbler, 0.005);
  const ProbabilisticCloud before = s.map.probabilisticCloud();
  EXPECT_EQ(test::fractionAbove(s.map, glass), 0.0);
  const auto stats = prior.apply(s.frame, s.seg, s.map);
  const double held = test::fractionAbove(s.map, glass);
  // Up to where the columns' p decays to 0.5: 0.8 exp(-4 x) = 0.5 at x = 0.1175 m, above the
  // glass's 95 mm.
  const double top = 0.75 + std::log(0.8 / 0.5) / 4.0 + 0.0026;
  const Vec3 eye = s.frame.origin_world();
  std::size_t added = 0, in_glass = 0, behind_shadow = 0;
  Box grown = kTumbler;
  grown.min_m -= Vec3::Constant(0.0051), grown.max_m += Vec3::Constant(0.0051);
  for (const auto& p : test::addedCells(s.map, before, s.map.probabilisticCloud())) {
    ++added;
    in_glass += grown.contains(p.position_m) ? 1 : 0;
    EXPECT_LE(p.p, 0.8 + 1e-6);
    EXPECT_GT(p.position_m.z(), 0.75);
    EXPECT_LT(p.position_m.z(), top);
    EXPECT_GE(p.position_m.x(), grown.min_m.x()) << "nothing in front of the glass";
    // On a ray into the shadow: where it meets the table, the sensor saw no table.
    const Vec3 on_table =
        eye + (p.position_m - eye) * ((eye.z() - 0.75) / (eye.z() - p.position_m.z()));
    double nearest = 1e9;
    for (const Vec3& g : shadows[0]) nearest = std::min(nearest, (g - on_table).norm());
    behind_shadow += nearest < 0.0075 ? 1 : 0;
  }
  std::cout << stats.cells_written << " cells, " << added << " added above 0.5, holding " << held
            << " of the glass; " << in_glass << " in it\n";
  EXPECT_GT(held, 0.8) << "the glass is in the hypothesis";
  EXPECT_GT(in_glass, 300u);
  EXPECT_EQ(behind_shadow, added) << "every hypothesised cell is on a ray into the shadow";
  // It is more than the glass (a single view cannot tell its back from its top), but not the
  // whole table behind it: the shadow bounds it.
  EXPECT_LT(added, 4 * in_glass);

  // Off, the prior leaves it alone (the paper's behaviour).
  Scan off = scanOf(true, false);
  EXPECT_EQ(makePrior("set", 0.5).apply(off.frame, off.seg, off.map).cells_written, 0u);
  // Opaque, it casts no shadow: nothing to seed.
  Scan opaque = scanOf(false, false);
  EXPECT_EQ(prior.apply(opaque.frame, opaque.seg, opaque.map).cells_written, 0u);
}

// Glass on an opaque base: the shadow's rays meet the base's columns, so the seed from the
// shadow's edge plays no part and the result is the paper's.
TEST(TransparencyPrior, AShadowWithASensedCellInItIsNotSeeded) {
  Scan a = scanOf(true), b = scanOf(true);
  const auto with_seed = makePrior("set", 0.8).apply(a.frame, a.seg, a.map);
  const auto without = makePrior("set", 0.5).apply(b.frame, b.seg, b.map);
  EXPECT_GT(without.cells_written, 30u);
  EXPECT_EQ(with_seed.cells_written, without.cells_written);
  EXPECT_EQ(with_seed.rays, without.rays);
  EXPECT_DOUBLE_EQ(a.map.probabilisticCloud().mass(), b.map.probabilisticCloud().mass());
}

// The tumbler's shadow runs about twice its depth back from its foot (it is 95 mm tall, seen from
// above at a slant). Seeded over the whole shadow, the hypothesis runs as far; bounded to as deep
// as the shadow is wide, it ends about where the glass does, and still holds the glass.
TEST(TransparencyPrior, TheSeedFromAShadowReachesAsFarBackAsTheShadowIsWide) {
  auto seeded = [&](double depth_per_width, double* held) {
    Scan s = scanOf(true, false);
    const ProbabilisticCloud before = s.map.probabilisticCloud();
    makePrior("set", 0.8, depth_per_width).apply(s.frame, s.seg, s.map);
    *held = test::fractionAbove(s.map, test::cellCentresInside(kTumbler, 0.005));
    double x = 0.0;
    for (const auto& p : test::addedCells(s.map, before, s.map.probabilisticCloud()))
      x = std::max(x, p.position_m.x());
    return x;
  };
  double held_bounded = 0, held_whole = 0;
  const double bounded = seeded(1.0, &held_bounded), whole = seeded(0.0, &held_whole);
  std::cout << "deepest seeded cell: " << bounded << " m bounded (holding " << held_bounded
            << " of the glass), " << whole << " m over the whole shadow (" << held_whole << ")\n";
  // Within two cells of the glass's back: the width is the foot's (the near edge's), not the
  // wider shadow of the top (which put it a cell and more further back).
  EXPECT_LT(bounded, kTumbler.max_m.x() + 0.0101);
  EXPECT_GT(whole, bounded + 0.03);
  EXPECT_GT(held_bounded, 0.8);
}
