#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>

#include <octomap/OcTree.h>

#include "pretouch/core/error.hpp"
#include "pretouch/engine/trial.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "test_helpers.hpp"

using namespace pretouch;

namespace {
CellKey keyAt(const OccupancyMap& m, const Vec3& x) {
  CellKey k;
  EXPECT_TRUE(m.keyOf(x, &k));
  return k;
}
}  // namespace

TEST(OccupancyMap, UnknownCellsAreHalf) {
  OccupancyMap m;
  EXPECT_DOUBLE_EQ(m.probability(Vec3(0.1, 0.2, 0.3)), 0.5);
  EXPECT_TRUE(m.probabilisticCloud().empty());
}

TEST(OccupancyMap, ScanUpdatesEachCellOnceAndOccupiedWins) {
  OccupancyMap m;
  const CellKey a = keyAt(m, Vec3(0, 0, 0)), b = keyAt(m, Vec3(0.1, 0, 0));
  CellKeySet free{a, b}, occupied{b};
  EXPECT_EQ(m.applyScan(free, occupied), 2u);
  EXPECT_NEAR(m.probability(a), 0.4, 1e-6);  // one miss
  EXPECT_NEAR(m.probability(b), 0.7, 1e-6);  // one hit, the miss ignored
  m.applyScan(free, occupied);
  EXPECT_NEAR(m.probability(b), sigmoid(2 * logit(0.7)), 1e-5);
}

TEST(OccupancyMap, ClampingFromParams) {
  OccupancyMap m;
  const CellKey a = keyAt(m, Vec3(0, 0, 0));
  for (int i = 0; i < 50; ++i) m.applyScan({}, CellKeySet{a});
  EXPECT_NEAR(m.probability(a), 0.971, 1e-3);
}

TEST(OccupancyMap, PriorSetFollowsThePaperAndKeepsStrongerEvidence) {
  OccupancyMap m;
  const CellKey unknown = keyAt(m, Vec3(0, 0, 0)), sensed_free = keyAt(m, Vec3(0.05, 0, 0)),
                sensed_occ = keyAt(m, Vec3(0.1, 0, 0));
  m.applyScan(CellKeySet{sensed_free}, CellKeySet{sensed_occ});
  // The same cell twice in one batch: the larger inferred p is taken.
  std::vector<std::pair<CellKey, double>> prior{
      {unknown, 0.6}, {unknown, 0.8}, {sensed_free, 0.55}, {sensed_occ, 0.6}};
  EXPECT_EQ(m.applyPrior(prior, PriorRule::set), 1u);
  EXPECT_NEAR(m.probability(unknown), 0.8, 1e-6);
  EXPECT_NEAR(m.probability(sensed_free), 0.4, 1e-6);  // evidence |logit 0.4| > |logit 0.55|
  EXPECT_NEAR(m.probability(sensed_occ), 0.7, 1e-6);
}

TEST(OccupancyMap, PriorAddLogOddsAccumulates) {
  OccupancyMap m;
  const CellKey c = keyAt(m, Vec3(0, 0, 0));
  m.applyScan({}, CellKeySet{c});
  m.applyPrior({{c, 0.6}}, PriorRule::add_log_odds);
  EXPECT_NEAR(m.probability(c), sigmoid(logit(0.7) + logit(0.6)), 1e-5);
}

TEST(OccupancyMap, ExplicitProbabilities) {
  OccupancyMap m;
  const CellKey c = keyAt(m, Vec3(0, 0, 0));
  m.applyProbabilities({{c, 0.95}, {c, 0.6}});  // the more informative one wins
  EXPECT_NEAR(m.probability(c), 0.95 > 0.971 ? 0.971 : 0.95, 1e-5);
}

TEST(OccupancyMap, CloudHasCellCentresAndThreshold) {
  OccupancyMap m;
  const CellKey a = keyAt(m, Vec3(0.0012, 0.0, 0.0)), b = keyAt(m, Vec3(0.2, 0, 0));
  m.applyScan(CellKeySet{b}, CellKeySet{a});
  const auto cloud = m.probabilisticCloud(0.5);
  ASSERT_EQ(cloud.size(), 1u);
  EXPECT_NEAR((cloud.points[0].position_m - m.centreOf(a)).norm(), 0, 1e-9);
  EXPECT_NEAR(cloud.points[0].p, 0.7, 1e-6);
  EXPECT_EQ(m.probabilisticCloud(0.0).size(), 2u);
}

TEST(OccupancyMap, SaveAndLoadBothFormats) {
  test::TempDir t;
  OccupancyMap m;
  const CellKey a = keyAt(m, Vec3(0.01, 0.02, 0.03));
  m.applyScan({}, CellKeySet{a});
  m.save(t.path() + "/m.ot");
  m.save(t.path() + "/m.bt");
  EXPECT_NEAR(m.probability(Vec3(0.01, 0.02, 0.03)), 0.7, 1e-5) << "saving must not change the map";
  const auto full = OccupancyMap::load(t.path() + "/m.ot");
  EXPECT_NEAR(full.probability(Vec3(0.01, 0.02, 0.03)), 0.7, 1e-5);
  const auto binary = OccupancyMap::load(t.path() + "/m.bt");
  EXPECT_GT(binary.probability(Vec3(0.01, 0.02, 0.03)), 0.5);  // .bt keeps max-likelihood state
  EXPECT_THROW(m.save(t.path() + "/m.txt"), Error);
  EXPECT_THROW(m.save("/nonexistent/dir/m.bt"), Error);
  EXPECT_THROW(OccupancyMap::load(t.file("junk.bt", "not a tree")), Error);
}

TEST(OccupancyMap, PcdExport) {
  test::TempDir t;
  ProbabilisticCloud c;
  c.points = {{Vec3(1, 2, 3), 0.75}};
  savePcd(c, t.path() + "/c.pcd");
  std::ifstream in(t.path() + "/c.pcd");
  std::string all((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(all.find("FIELDS x y z intensity"), std::string::npos);
  EXPECT_NE(all.find("1.00000 2.00000 3.00000 0.7500"), std::string::npos);
}

TEST(OccupancyMap, NonFiniteCoordinatesHaveNoKey) {
  OccupancyMap m;
  CellKey k;
  EXPECT_FALSE(m.keyOf(Vec3(NAN, 0, 0), &k));
  EXPECT_FALSE(m.keyOf(Vec3(1e6, 0, 0), &k));
}

TEST(OccupancyMap, ProbabilitiesWriteTheSameTreeAsOctomapsUpdateNode) {
  // A map with scanned and pruned regions, then probe-like writes (hit 0.95, miss 0.48) in and
  // around it: every leaf and every inner node must equal octomap's updateNode per cell followed
  // by its whole-tree refresh.
  OccupancyMap m;
  CellKeySet free, occupied;
  const CellKey c0 = keyAt(m, Vec3(0.6, 0.0, 0.8));
  for (int dx = -12; dx < 12; ++dx)
    for (int dy = -12; dy < 12; ++dy)
      for (int dz = 0; dz < 8; ++dz) {
        CellKey k = c0;
        k[0] += dx, k[1] += dy, k[2] += dz;
        (dz == 4 && std::abs(dx) < 6 ? occupied : free).insert(k);
      }
  m.applyScan(free, occupied);
  octomap::OcTree reference(*m.tree());
  std::vector<std::pair<CellKey, double>> cells;
  for (int i = 0; i < 300; ++i) {
    CellKey k = c0;
    k[0] += (i * 7) % 31 - 15, k[1] += (i * 13) % 29 - 14, k[2] += (i * 5) % 11;
    cells.push_back({k, i % 3 ? 0.48 : 0.95});
  }
  m.applyProbabilities(cells);
  // octomap's way, with the same rule for a key given twice (the most informative wins).
  std::map<std::array<unsigned, 3>, double> best;
  for (const auto& [k, p] : cells) {
    auto& b = best.try_emplace({k[0], k[1], k[2]}, p).first->second;
    if (std::abs(p - 0.5) > std::abs(b - 0.5)) b = p;
  }
  for (const auto& [k, p] : best)
    reference.updateNode(octomap::OcTreeKey(k[0], k[1], k[2]), static_cast<float>(logit(p)), true);
  reference.updateInnerOccupancy();
  const octomap::OcTree& ours = *m.tree();
  ASSERT_EQ(ours.size(), reference.size());
  auto a = ours.begin_tree(), b = reference.begin_tree();
  for (; a != ours.end_tree() && b != reference.end_tree(); ++a, ++b) {
    ASSERT_EQ(a.getKey(), b.getKey());
    ASSERT_EQ(a.getDepth(), b.getDepth());
    ASSERT_FLOAT_EQ(a->getLogOdds(), b->getLogOdds()) << "depth " << a.getDepth();
  }
  EXPECT_TRUE(a == ours.end_tree() && b == reference.end_tree());
}

TEST(ObjectCloud, SaysWhichCellsASensorSawWhenGivenThem) {
  OccupancyMap m;
  const CellKey seen = keyAt(m, Vec3(0.70, 0.0, 0.85)), inferred = keyAt(m, Vec3(0.72, 0.0, 0.85));
  m.applyScan({}, CellKeySet{seen});
  const CellKeySet sensed = occupiedCells(m);
  ASSERT_EQ(sensed.size(), 1u);
  EXPECT_EQ(sensed.count(seen), 1u);
  // A prior then raises a cell beyond the seen one's p: still not seen.
  m.applyPrior({{inferred, 0.9}}, PriorRule::set);
  const TablePlane table = TablePlane::horizontal(0.75);
  const Box everywhere{Vec3::Zero(), Vec3::Zero()};  // min == max: no crop
  const ProbabilisticCloud with = objectCloud(m, table, everywhere, &sensed);
  ASSERT_EQ(with.size(), 2u);
  EXPECT_TRUE(with.provenance);
  for (const auto& p : with.points) {
    CellKey k;
    ASSERT_TRUE(m.keyOf(p.position_m, &k));
    EXPECT_EQ(p.sensed, k == seen) << "p = " << p.p;
  }
  const ProbabilisticCloud without = objectCloud(m, table, everywhere);
  EXPECT_FALSE(without.provenance);
  for (const auto& p : without.points) EXPECT_FALSE(p.sensed);
}
