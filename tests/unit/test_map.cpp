#include <gtest/gtest.h>

#include <fstream>

#include "pretouch/core/error.hpp"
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
