#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "pretouch/core/error.hpp"
#include "pretouch/kinect/kinect_sensor.hpp"
#include "pretouch/kinect/noise_model.hpp"
#include "pretouch/kinect/tabletop_world.hpp"

using namespace pretouch;
using namespace pretouch::kinect;

namespace {

// A wall (x = distance, facing the camera) and nothing else; the camera at the origin looks along
// +x.
TabletopWorld wallAt(double distance_m) {
  TabletopWorld w;
  w.floor = false;
  w.table = Box{Vec3(100, 100, 100), Vec3(100.1, 100.1, 100.1)};
  w.boxes.push_back({Box{Vec3(distance_m, -5, -5), Vec3(distance_m + 0.1, 5, 5)}, Material{}});
  return w;
}
Pose lookingAlongX() {
  Pose p = Pose::Identity();
  p.linear() = frameFromZ(Vec3::UnitX(), Vec3(0, -1, 0));
  return p;
}
KinectOptions exact() {
  KinectOptions o;
  o.noise = false;
  o.quantise_disparity = false;
  return o;
}
const Vec3f& pixel(const DepthFrame& f, int u, int v) {
  return f.points_camera[v * f.intrinsics.width_px + u];
}

double spreadOfDepth(const DepthFrame& f, double* mean) {
  double s = 0, s2 = 0;
  std::size_t n = 0;
  for (const auto& p : f.points_camera)
    if (p.allFinite()) s += p.z(), s2 += double(p.z()) * p.z(), ++n;
  *mean = s / n;
  return std::sqrt(s2 / n - *mean * *mean);
}

}  // namespace

TEST(KinectRender, BoxFaceAtKnownDistance) {
  const auto world = wallAt(1.3);
  const KinectSensor exact_sensor(exact());
  const DepthFrame f = exact_sensor.render(world, lookingAlongX(), 1);
  ASSERT_TRUE(f.organised());
  EXPECT_EQ(f.validCount(), 640u * 480u);  // a wall fills the view
  for (int v : {0, 240, 479})
    for (int u : {0, 320, 639}) {
      const Vec3f& p = pixel(f, u, v);
      EXPECT_NEAR(p.z(), 1.3, 1e-5);
      EXPECT_NEAR(p.x(), (u - 319.5) / 525.0 * 1.3, 1e-5);  // optical frame: x right
      EXPECT_NEAR(p.y(), (v - 239.5) / 525.0 * 1.3, 1e-5);  // y down
    }
  // World position: the wall's face.
  const Vec3 w = f.world_T_camera * pixel(f, 100, 50).cast<double>();
  EXPECT_NEAR(w.x(), 1.3, 1e-5);

  KinectOptions q = exact();
  q.quantise_disparity = true;
  const DepthFrame fq = KinectSensor(q).render(world, lookingAlongX(), 1);
  const double half_step = 0.5 * depthStep_m(1.3, 525, 0.075, 0.125);
  const Vec3f& c = pixel(fq, 320, 240);
  EXPECT_NEAR(c.z(), 1.3, half_step * 1.01);
  // On the disparity grid: f b / z is a multiple of 1/8 px.
  const double d8 = 525 * 0.075 / c.z() * 8;
  EXPECT_NEAR(d8, std::round(d8), 1e-3);
}

TEST(KinectRender, NothingNearerThanMinOrBeyondMaxRange) {
  const KinectSensor s(exact());
  EXPECT_EQ(s.render(wallAt(0.45), lookingAlongX(), 1).validCount(), 0u);
  EXPECT_EQ(s.render(wallAt(4.2), lookingAlongX(), 1).validCount(), 0u);
  // At 3.9 m the centre still returns, the corners (further than 4 m along their rays but at
  // depth 3.9) too: the limit is on depth.
  EXPECT_EQ(s.render(wallAt(3.9), lookingAlongX(), 1).validCount(), 640u * 480u);
}

TEST(KinectRender, AxialNoiseHasTheModelsSpreadAt1And2m) {
  const KinectSensor s{KinectOptions{}};  // noise and quantisation on
  for (double z : {1.0, 2.0}) {
    const DepthFrame f = s.render(wallAt(z), lookingAlongX(), 42);
    double mean = 0;
    const double spread = spreadOfDepth(f, &mean);
    const double model = axialSigma_m(z, 0.0);
    EXPECT_NEAR(spread, model, 0.1 * model) << "at " << z << " m";
    EXPECT_NEAR(mean, z, 0.3 * model) << "unbiased at " << z << " m";
  }
  // And without quantisation the Gaussian alone has the model's spread.
  KinectOptions o;
  o.quantise_disparity = false;
  double mean = 0;
  const double spread =
      spreadOfDepth(KinectSensor(o).render(wallAt(2.0), lookingAlongX(), 5), &mean);
  EXPECT_NEAR(spread, axialSigma_m(2.0, 0.0), 0.05 * axialSigma_m(2.0, 0.0));
}

TEST(KinectRender, NoiseModelNumbers) {
  EXPECT_NEAR(axialSigma_m(1.0, 0.0), 0.0012 + 0.0019 * 0.36, 1e-12);
  EXPECT_DOUBLE_EQ(axialSigma_m(1.5, 0.9), axialSigma_m(1.5, 0.0));  // below 60 deg: no angle term
  EXPECT_GT(axialSigma_m(1.5, 1.3), axialSigma_m(1.5, 0.0) + 0.001);
  EXPECT_NEAR(lateralSigma_px(0.0), 0.8, 1e-12);
  EXPECT_NEAR(depthStep_m(1.0, 525, 0.075, 0.125), 1.0 / (525 * 0.075 * 8), 1e-12);
}

TEST(KinectRender, TransparentObjectGivesNoReturnAndShadowsTheTable) {
  TabletopWorld w = benchTabletop();
  w.cylinders[0].material.transparent = true;
  KinectOptions o = exact();
  o.specular_return_probability = 0.0;
  const Pose cam = benchCameraPose();
  const DepthFrame f = KinectSensor(o).render(w, cam, 3);

  TabletopWorld opaque = benchTabletop();
  std::size_t object_pixels = 0, shadow_checked = 0;
  TabletopWorld table_only = benchTabletop();
  table_only.cylinders.clear();
  const DepthFrame ft = KinectSensor(o).render(table_only, cam, 3);
  const DepthFrame fo = KinectSensor(o).render(opaque, cam, 3);
  for (std::size_t i = 0; i < f.points_camera.size(); ++i) {
    // Pixels whose ray meets the object first (its grazing silhouette included).
    const int u = static_cast<int>(i % 640), v = static_cast<int>(i / 640);
    const Vec3 d_cam((u - 319.5) / 525.0, (v - 239.5) / 525.0, 1.0);
    const RayHit h = opaque.castRay(cam.translation(), cam.linear() * d_cam.normalized(), 10.0);
    const bool on_object = h.hit && h.object_id >= 0;
    if (!on_object) {
      // Away from the object the transparent scene looks like the table-only scene.
      if (ft.points_camera[i].allFinite()) {
        ASSERT_TRUE(f.points_camera[i].allFinite());
      }
      continue;
    }
    ++object_pixels;
    EXPECT_FALSE(f.points_camera[i].allFinite()) << "pixel " << i << " sees through glass";
    if (ft.points_camera[i].allFinite()) ++shadow_checked;  // the table was there behind it
  }
  EXPECT_GT(object_pixels, 1000u);
  EXPECT_GT(shadow_checked, 1000u);

  // A specular chance gives about that fraction of returns on the glass.
  o.specular_return_probability = 0.3;
  const DepthFrame fs = KinectSensor(o).render(w, cam, 3);
  std::size_t returns = 0, glass_pixels = 0;
  for (std::size_t i = 0; i < f.points_camera.size(); ++i) {
    const bool seen_glass = fo.points_camera[i].allFinite() && ft.points_camera[i].allFinite() &&
                            std::abs(fo.points_camera[i].z() - ft.points_camera[i].z()) > 1e-4;
    if (seen_glass) ++glass_pixels;
    if (seen_glass && fs.points_camera[i].allFinite()) {
      ++returns;
      EXPECT_NEAR(fs.points_camera[i].z(), fo.points_camera[i].z(), 1e-5)
          << "a specular return is the glass";
    }
  }
  EXPECT_NEAR(double(returns) / glass_pixels, 0.3, 0.03);
}

TEST(KinectRender, DeterministicBySeedAndThreadCount) {
  const auto w = benchTabletop();
  KinectOptions one;
  one.threads = 1;
  const KinectSensor s1(one), s2{KinectOptions{}};
  const DepthFrame a = s2.render(w, benchCameraPose(), 11);
  const DepthFrame b = s2.render(w, benchCameraPose(), 11);
  const DepthFrame c = s1.render(w, benchCameraPose(), 11);
  const DepthFrame d = s2.render(w, benchCameraPose(), 12);
  std::size_t differ = 0, valid = 0;
  for (std::size_t i = 0; i < a.points_camera.size(); ++i) {
    const bool fa = a.points_camera[i].allFinite();
    ASSERT_EQ(fa, b.points_camera[i].allFinite());
    ASSERT_EQ(fa, c.points_camera[i].allFinite());
    if (!fa) continue;
    ++valid;
    ASSERT_EQ(a.points_camera[i], b.points_camera[i]);
    ASSERT_EQ(a.points_camera[i], c.points_camera[i]) << "thread count changed pixel " << i;
    if (!d.points_camera[i].allFinite() || d.points_camera[i] != a.points_camera[i]) ++differ;
  }
  EXPECT_GT(valid, 200000u);
  EXPECT_GT(differ, valid / 2) << "another seed gives other noise";
}

// ------------------------------------------------------------------ inverse model

namespace {
struct Agreement {
  std::size_t cells = 0, same_value = 0, same_side = 0, known_ref = 0;
};
Agreement compareInBox(const OccupancyMap& map, const octomap::OcTree& ref, const Box& ws) {
  Agreement a;
  const octomap::OcTree& t = *map.tree();
  const auto lo = t.coordToKey(ws.min_m.x(), ws.min_m.y(), ws.min_m.z());
  const auto hi = t.coordToKey(ws.max_m.x(), ws.max_m.y(), ws.max_m.z());
  for (unsigned x = lo[0]; x <= hi[0]; ++x)
    for (unsigned y = lo[1]; y <= hi[1]; ++y)
      for (unsigned z = lo[2]; z <= hi[2]; ++z) {
        const octomap::OcTreeKey k(x, y, z);
        const auto* m = t.search(k);
        const auto* r = ref.search(k);
        ++a.cells;
        if (r) ++a.known_ref;
        const double lm = m ? m->getLogOdds() : 0.0, lr = r ? r->getLogOdds() : 0.0;
        if ((m != nullptr) == (r != nullptr) && std::abs(lm - lr) < 1e-5) ++a.same_value;
        if ((lm > 0) == (lr > 0)) ++a.same_side;
      }
  return a;
}
octomap::OcTree reference(const DepthFrame& f, double maxrange) {
  octomap::OcTree ref(0.005);
  const OccupancyMapParams p;
  ref.setProbHit(p.p_hit);
  ref.setProbMiss(p.p_miss);
  ref.setClampingThresMin(p.clamp_min);
  ref.setClampingThresMax(p.clamp_max);
  ref.insertPointCloud(worldPoints(f), sensorOriginWorld(f), maxrange, false, true);
  return ref;
}
KinectOptions smallCamera() {
  KinectOptions o;  // a small image keeps octomap's reference quick; same field of view
  o.intrinsics.width_px = 160;
  o.intrinsics.height_px = 120;
  o.intrinsics.fx_px = o.intrinsics.fy_px = 131.25;
  o.intrinsics.cx_px = 79.5;
  o.intrinsics.cy_px = 59.5;
  return o;
}
// The bench scene with a shorter table and no floor: fewer long rays for the reference.
TabletopWorld integrationScene() {
  TabletopWorld w = benchTabletop();
  w.table.max_m.x() = 1.6;
  w.floor = false;
  return w;
}
}  // namespace

TEST(KinectIntegrate, EqualsOctomapInsertPointCloudInTheWorkspace) {
  const KinectSensor s(smallCamera());
  const DepthFrame f = s.render(integrationScene(), benchCameraPose(), 9);
  const Box ws = benchWorkspace();
  OccupancyMap map;
  const ScanStats st = s.integrate(f, ws, map);
  EXPECT_GT(st.occupied_cells, 300u);
  EXPECT_GT(st.free_cells, 10000u);
  EXPECT_EQ(st.cells_updated, st.free_cells + st.occupied_cells);
  const auto ref = reference(f, s.options().integration_max_range_m);
  const Agreement a = compareInBox(map, ref, ws);
  EXPECT_GT(a.known_ref, 10000u) << "the comparison has something to compare";
  EXPECT_GE(double(a.same_value) / a.cells, 0.999);
  EXPECT_GE(double(a.same_side) / a.cells, 0.999);
  // Nothing is written outside the workspace.
  const auto cloud = map.probabilisticCloud(0.0);
  for (const auto& p : cloud.points)
    ASSERT_TRUE(Box({ws.min_m - Vec3::Constant(0.005), ws.max_m + Vec3::Constant(0.005)})
                    .contains(p.position_m));

  // A second frame adds to the first exactly as octomap does.
  const DepthFrame g = s.render(integrationScene(), benchCameraPose(), 10);
  s.integrate(g, ws, map);
  auto ref2 = reference(f, s.options().integration_max_range_m);
  ref2.insertPointCloud(worldPoints(g), sensorOriginWorld(g), s.options().integration_max_range_m,
                        false, true);
  const Agreement a2 = compareInBox(map, ref2, ws);
  EXPECT_GE(double(a2.same_value) / a2.cells, 0.999);
}

TEST(KinectIntegrate, WithoutWorkspaceEqualsOctomapEverywhereNearTheScene) {
  const KinectSensor s(smallCamera());
  const DepthFrame f = s.render(integrationScene(), benchCameraPose(), 4);
  OccupancyMap map;
  s.integrate(f, Box{}, map);
  const auto ref = reference(f, s.options().integration_max_range_m);
  const Agreement a = compareInBox(map, ref, Box{Vec3(0.0, -0.3, 0.7), Vec3(1.3, 0.3, 1.5)});
  EXPECT_GE(double(a.same_value) / a.cells, 0.999);
  EXPECT_EQ(map.tree()->getNumLeafNodes() > 0, true);
}

TEST(KinectIntegrate, BeyondMaxRangeOnlyClearsUpToMaxRange) {
  KinectOptions o;
  o.integration_max_range_m = 2.0;
  const KinectSensor s(o);
  DepthFrame f;  // camera at the origin looking along +x, one point 3 m ahead
  f.world_T_camera = lookingAlongX();
  f.points_camera.assign(640 * 480, Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  f.points_camera[240 * 640 + 320] = Vec3f(0.001f, 0.001f, 3.0f);
  OccupancyMap map;
  const ScanStats st = s.integrate(f, Box{}, map);
  EXPECT_EQ(st.occupied_cells, 0u);
  // The point is at world (3, -0.001, -0.001): optical x right is world -y, optical y down is -z.
  EXPECT_LT(map.probability(Vec3(1.9, -0.0025, -0.0025)), 0.5);
  EXPECT_EQ(map.probability(Vec3(2.1, -0.0025, -0.0025)), 0.5);
  EXPECT_EQ(map.probability(Vec3(3.0, -0.0025, -0.0025)), 0.5);
  const auto ref = reference(f, 2.0);
  const Agreement a = compareInBox(map, ref, Box{Vec3(-0.05, -0.05, -0.05), Vec3(3.1, 0.05, 0.05)});
  EXPECT_EQ(a.same_value, a.cells);
}

TEST(KinectIntegrate, BadCloudsAreHarmless) {
  const KinectSensor s{KinectOptions{}};
  const Box ws = benchWorkspace();
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  OccupancyMap map;
  DepthFrame f;
  EXPECT_EQ(s.integrate(f, ws, map).cells_updated, 0u);  // empty
  f.world_T_camera = benchCameraPose();
  f.points_camera.assign(640 * 480, Vec3f::Constant(nan));
  EXPECT_EQ(s.integrate(f, ws, map).cells_updated, 0u);  // all NaN
  f.points_camera.assign(640 * 480, Vec3f(inf, 0, 1));
  EXPECT_EQ(s.integrate(f, Box{}, map).cells_updated, 0u);  // inf
  f.points_camera.assign(640 * 480, Vec3f(0.1f, 0.1f, -1.0f));
  EXPECT_EQ(s.integrate(f, Box{}, map).cells_updated, 0u);  // behind the camera
  EXPECT_EQ(map.knownCells(), 0u);

  // A million points, unorganised, spread in front of the camera.
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> xy(-1.5f, 1.5f), z(0.3f, 3.5f);
  f.points_camera.resize(1000000);
  for (auto& p : f.points_camera) p = Vec3f(xy(rng), xy(rng), z(rng));
  ScanStats st;
  EXPECT_NO_THROW(st = s.integrate(f, ws, map));
  EXPECT_GT(st.cells_updated, 0u);
  EXPECT_EQ(st.points_in, 1000000u);

  // Invalid inputs are errors that say what to fix.
  Box inverted{Vec3(1, 1, 1), Vec3(0, 0, 0)};
  EXPECT_THROW(s.integrate(f, inverted, map), Error);
  f.world_T_camera.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(s.integrate(f, ws, map), Error);
}

TEST(OccupancyMapBulk, ApplyScanCellsEqualsApplyScan) {
  // Random cells on a tree that already holds a pruned block (exercises node expansion).
  OccupancyMap a, b;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> coord(32768 - 40, 32768 + 40);
  CellKeySet pre;
  for (unsigned x = 32768; x < 32776; ++x)
    for (unsigned y = 32768; y < 32776; ++y)
      for (unsigned z = 32768; z < 32776; ++z) pre.insert(CellKey(x, y, z));
  for (OccupancyMap* m : {&a, &b}) {
    m->applyScan({}, pre);
    std::const_pointer_cast<octomap::OcTree>(m->tree())->prune();
  }
  ASSERT_LT(a.tree()->getNumLeafNodes(), 512u);
  CellKeySet free, occupied;
  for (int i = 0; i < 20000; ++i) free.insert(CellKey(coord(rng), coord(rng), coord(rng)));
  for (int i = 0; i < 3000; ++i) occupied.insert(CellKey(coord(rng), coord(rng), coord(rng)));
  free.insert(CellKey(32770, 32770, 32770));  // inside the pruned block
  std::vector<ScanCell> cells;
  for (const auto& k : free)
    if (!occupied.count(k)) cells.push_back({k, false});
  for (const auto& k : occupied) cells.push_back({k, true});
  EXPECT_EQ(a.applyScan(free, occupied), b.applyScanCells(cells));
  for (const auto& c : cells) ASSERT_FLOAT_EQ(a.probability(c.key), b.probability(c.key));
  // Inner nodes hold the maximum of their children, as octomap's updateInnerOccupancy leaves them.
  octomap::OcTree copy(*b.tree());
  copy.updateInnerOccupancy();
  for (auto it = b.tree()->begin_tree(), jt = copy.begin_tree(); it != b.tree()->end_tree();
       ++it, ++jt)
    ASSERT_FLOAT_EQ(it->getLogOdds(), jt->getLogOdds());
}

TEST(OccupancyMapBulk, WholeFreeBlocksAreWrittenAsOneNodeWithTheSameCellValues) {
  // A dense region of misses (complete aligned blocks of 2, 4, 8, 16 cells per axis) over a tree
  // that holds a pruned occupied block, single finer cells and an older free block, in Morton
  // order as the depth model emits them and in reverse order.
  for (bool reversed : {false, true}) {
    OccupancyMap a, b;
    CellKeySet pre_occupied, pre_free;
    for (unsigned x = 32768; x < 32776; ++x)
      for (unsigned y = 32768; y < 32776; ++y)
        for (unsigned z = 32768; z < 32776; ++z) pre_occupied.insert(CellKey(x, y, z));
    pre_occupied.insert(CellKey(32790, 32781, 32777));  // a lone leaf inside a later block
    for (unsigned x = 32800; x < 32804; ++x)
      for (unsigned y = 32768; y < 32772; ++y)
        for (unsigned z = 32768; z < 32772; ++z) pre_free.insert(CellKey(x, y, z));
    for (OccupancyMap* m : {&a, &b}) {
      m->applyScan(pre_free, pre_occupied);
      std::const_pointer_cast<octomap::OcTree>(m->tree())->prune();
    }
    std::vector<std::pair<std::uint64_t, ScanCell>> order;
    CellKeySet free, occupied;
    for (unsigned x = 32764; x < 32812; ++x)
      for (unsigned y = 32764; y < 32796; ++y)
        for (unsigned z = 32764; z < 32796; ++z) {
          const CellKey k(x, y, z);
          const bool occ = (x * 7 + y * 3 + z) % 97 == 0;  // a few hits break some blocks
          (occ ? occupied : free).insert(k);
          std::uint64_t m = 0;
          for (unsigned bit = 0; bit < 16; ++bit)
            m |= (std::uint64_t((x >> bit) & 1u) << (3 * bit)) |
                 (std::uint64_t((y >> bit) & 1u) << (3 * bit + 1)) |
                 (std::uint64_t((z >> bit) & 1u) << (3 * bit + 2));
          order.push_back({m, ScanCell{k, occ}});
        }
    std::sort(order.begin(), order.end(),
              [](const auto& p, const auto& q) { return p.first < q.first; });
    if (reversed) std::reverse(order.begin(), order.end());
    std::vector<ScanCell> cells;
    for (const auto& [m, c] : order) cells.push_back(c);
    EXPECT_EQ(a.applyScan(free, occupied), b.applyScanCells(cells));
    for (const auto& c : cells) ASSERT_FLOAT_EQ(a.probability(c.key), b.probability(c.key));
    for (const auto& k : pre_occupied) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
    EXPECT_EQ(a.knownCells(), b.knownCells());
    // Blocks became single nodes: far fewer leaves than cells.
    if (!reversed) {
      EXPECT_LT(b.tree()->getNumLeafNodes(), cells.size() / 4);
    }
    octomap::OcTree copy(*b.tree());
    copy.updateInnerOccupancy();
    for (auto it = b.tree()->begin_tree(), jt = copy.begin_tree(); it != b.tree()->end_tree();
         ++it, ++jt)
      ASSERT_FLOAT_EQ(it->getLogOdds(), jt->getLogOdds());
  }
}

namespace {
// Cells as the blocks of applyScanBlocks, in Morton order of the blocks.
std::vector<ScanBlock> toBlocks(const CellKeySet& free, const CellKeySet& occupied) {
  auto spread = [](unsigned v, unsigned bits) {
    std::uint64_t out = 0;
    for (unsigned b = 0; b < bits; ++b) out |= std::uint64_t((v >> b) & 1u) << (3 * b);
    return out;
  };
  std::map<std::uint64_t, ScanBlock> blocks;
  auto add = [&](const CellKey& k, bool occ) {
    const std::uint64_t code =
        spread(k[0] >> 3, 13) | (spread(k[1] >> 3, 13) << 1) | (spread(k[2] >> 3, 13) << 2);
    ScanBlock& b = blocks[code];
    b.origin = CellKey(k[0] & ~7u, k[1] & ~7u, k[2] & ~7u);
    const unsigned m = static_cast<unsigned>(spread(k[0] & 7u, 3) | (spread(k[1] & 7u, 3) << 1) |
                                             (spread(k[2] & 7u, 3) << 2));
    (occ ? b.occupied : b.free)[m >> 6] |= std::uint64_t(1) << (m & 63u);
  };
  for (const auto& k : free) add(k, false);
  for (const auto& k : occupied) add(k, true);
  std::vector<ScanBlock> out;
  for (const auto& [code, b] : blocks) out.push_back(b);
  return out;
}
void expectInnerNodesAreChildMaxima(const OccupancyMap& m) {
  octomap::OcTree copy(*m.tree());
  copy.updateInnerOccupancy();
  for (auto it = m.tree()->begin_tree(), jt = copy.begin_tree(); it != m.tree()->end_tree();
       ++it, ++jt)
    ASSERT_FLOAT_EQ(it->getLogOdds(), jt->getLogOdds());
}
}  // namespace

TEST(OccupancyMapBulk, ApplyScanBlocksEqualsApplyScan) {
  // Random cells on a tree that already holds a pruned block (exercises node expansion); a cell
  // in both sets is a hit.
  OccupancyMap a, b;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> coord(32768 - 40, 32768 + 40);
  CellKeySet pre;
  for (unsigned x = 32768; x < 32776; ++x)
    for (unsigned y = 32768; y < 32776; ++y)
      for (unsigned z = 32768; z < 32776; ++z) pre.insert(CellKey(x, y, z));
  for (OccupancyMap* m : {&a, &b}) {
    m->applyScan({}, pre);
    std::const_pointer_cast<octomap::OcTree>(m->tree())->prune();
  }
  CellKeySet free, occupied;
  for (int i = 0; i < 20000; ++i) free.insert(CellKey(coord(rng), coord(rng), coord(rng)));
  for (int i = 0; i < 3000; ++i) occupied.insert(CellKey(coord(rng), coord(rng), coord(rng)));
  free.insert(CellKey(32770, 32770, 32770));  // inside the pruned block
  occupied.insert(*free.begin());
  EXPECT_EQ(a.applyScan(free, occupied), b.applyScanBlocks(toBlocks(free, occupied)));
  for (const auto& k : free) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
  for (const auto& k : occupied) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
  EXPECT_EQ(a.knownCells(), b.knownCells());
  expectInnerNodesAreChildMaxima(b);
  EXPECT_EQ(b.applyScanBlocks({}), 0u);
}

TEST(OccupancyMapBulk, ApplyScanBlocksWritesWholeGroupsOfMissesAsOneNode) {
  // A dense region of misses, with and without a few hits, over a tree that holds a pruned
  // occupied block, a lone finer cell and an older free block; blocks in Morton order and
  // reversed, on an empty map and on one that already holds the same scan.
  for (bool hits : {false, true})
    for (bool reversed : {false, true}) {
      OccupancyMap a, b;
      CellKeySet pre_occupied, pre_free;
      for (unsigned x = 32768; x < 32776; ++x)
        for (unsigned y = 32768; y < 32776; ++y)
          for (unsigned z = 32768; z < 32776; ++z) pre_occupied.insert(CellKey(x, y, z));
      pre_occupied.insert(CellKey(32790, 32781, 32777));  // a lone leaf inside a later group
      for (unsigned x = 32800; x < 32804; ++x)
        for (unsigned y = 32768; y < 32772; ++y)
          for (unsigned z = 32768; z < 32772; ++z) pre_free.insert(CellKey(x, y, z));
      for (OccupancyMap* m : {&a, &b}) {
        m->applyScan(pre_free, pre_occupied);
        std::const_pointer_cast<octomap::OcTree>(m->tree())->prune();
      }
      CellKeySet free, occupied;
      for (unsigned x = 32764; x < 32836; ++x)
        for (unsigned y = 32764; y < 32800; ++y)
          for (unsigned z = 32764; z < 32800; ++z) {
            const bool occ = hits && (x * 7 + y * 3 + z) % 97 == 0;
            (occ ? occupied : free).insert(CellKey(x, y, z));
          }
      std::vector<ScanBlock> blocks = toBlocks(free, occupied);
      if (reversed) std::reverse(blocks.begin(), blocks.end());
      for (int frame = 0; frame < 2; ++frame) {
        EXPECT_EQ(a.applyScan(free, occupied), b.applyScanBlocks(blocks));
        for (const auto& k : free) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
        for (const auto& k : occupied) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
        for (const auto& k : pre_occupied) ASSERT_FLOAT_EQ(a.probability(k), b.probability(k));
        EXPECT_EQ(a.knownCells(), b.knownCells());
        expectInnerNodesAreChildMaxima(b);
        if (!reversed) {
          EXPECT_LT(b.tree()->getNumLeafNodes(), (free.size() + occupied.size()) / 4);
        }
      }
    }
}

TEST(KinectIntegrate, WorkspaceWalkEqualsTheWholeScanWalkInTheWorkspace) {
  // The workspace's vectorised walk against the one-cell-at-a-time walk of an uncropped scan,
  // cell by cell, with rays cut at max range inside the box (ends off the cell centres) and a
  // frame whose points are shuffled (no order between neighbouring rays).
  KinectOptions o = smallCamera();
  o.integration_max_range_m = 1.1;
  const KinectSensor s(o);
  DepthFrame f = s.render(integrationScene(), benchCameraPose(), 5);
  std::mt19937 rng(7);
  std::shuffle(f.points_camera.begin(), f.points_camera.end(), rng);
  const Box ws = benchWorkspace();
  OccupancyMap cropped, whole;
  const ScanStats st = s.integrate(f, ws, cropped);
  s.integrate(f, Box{}, whole);
  EXPECT_GT(st.free_cells, 10000u);
  const auto& a = *cropped.tree();
  const auto& b = *whole.tree();
  const auto lo = a.coordToKey(ws.min_m.x(), ws.min_m.y(), ws.min_m.z());
  const auto hi = a.coordToKey(ws.max_m.x(), ws.max_m.y(), ws.max_m.z());
  std::size_t known = 0;
  for (unsigned x = lo[0]; x <= hi[0]; ++x)
    for (unsigned y = lo[1]; y <= hi[1]; ++y)
      for (unsigned z = lo[2]; z <= hi[2]; ++z) {
        const octomap::OcTreeKey k(x, y, z);
        const auto *m = a.search(k), *n = b.search(k);
        ASSERT_EQ(m != nullptr, n != nullptr) << x << " " << y << " " << z;
        if (!m) continue;
        ASSERT_EQ(m->getLogOdds(), n->getLogOdds()) << x << " " << y << " " << z;
        ++known;
      }
  EXPECT_GT(known, 10000u);
}
