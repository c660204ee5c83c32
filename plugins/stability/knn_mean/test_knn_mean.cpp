#include <gtest/gtest.h>

#include "knn_mean.hpp"

using namespace pretouch;

namespace {

// A 2 cm x 2 cm x 2 cm block of cells at 5 mm spacing centred on `c`, all with probability p.
void addBlock(ProbabilisticCloud& cloud, const Vec3& c, double p) {
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int k = -2; k <= 2; ++k) cloud.points.push_back({c + 0.005 * Vec3(i, j, k), p});
}

GraspCandidate graspWithContacts(const Vec3& left, const Vec3& right) {
  GraspCandidate g;
  g.contacts_world = {left, right};
  g.opening_m = (left - right).norm();
  return g;
}

plugins::KnnMeanStability metric(int k = 40) {
  ParamSet p = ParamSet::defaults(plugins::KnnMeanStability::schema());
  p.set("k", std::int64_t{k});
  return plugins::KnnMeanStability(p);
}

}  // namespace

TEST(KnnMean, SensedContactsAreStableHypothesisedAreNot) {
  ProbabilisticCloud cloud;
  addBlock(cloud, Vec3(0, 0.04, 0), 0.97);   // left contact on Kinect-sensed cells
  addBlock(cloud, Vec3(0, -0.04, 0), 0.55);  // right contact on prior-inferred cells
  const auto r = metric().evaluate(graspWithContacts(Vec3(0, 0.04, 0), Vec3(0, -0.04, 0)),
                                   GripperModel{}, cloud);
  EXPECT_GE(r[Finger::left].s, 0.7);
  EXPECT_NEAR(r[Finger::left].s, 0.97, 1e-9);
  EXPECT_LT(r[Finger::right].s, 0.7);
  EXPECT_NEAR(r[Finger::right].s, 0.55, 1e-9);
  EXPECT_EQ(r[Finger::left].support_points, 40u);
  // The probe target is the centroid of the neighbours: inside the right block.
  EXPECT_LT((r[Finger::right].contact_centroid_m - Vec3(0, -0.04, 0)).norm(), 0.006);
}

TEST(KnnMean, UsesOnlyTheKNearest) {
  ProbabilisticCloud cloud;
  addBlock(cloud, Vec3(0, 0, 0), 0.9);     // 125 points near the query
  addBlock(cloud, Vec3(0.2, 0, 0), 0.51);  // far away, must not count
  const auto f = metric(40).evaluateAt(Vec3::Zero(), cloud);
  EXPECT_NEAR(f.s, 0.9, 1e-9);
}

TEST(KnnMean, EmptyCloudGivesZero) {
  ProbabilisticCloud cloud;
  const auto r = metric().evaluate(graspWithContacts(Vec3(0, 0.04, 0), Vec3(0, -0.04, 0)),
                                   GripperModel{}, cloud);
  EXPECT_EQ(r[Finger::left].s, 0.0);
  EXPECT_EQ(r[Finger::right].s, 0.0);
}

TEST(KnnMean, SparseNeighbourhoodIsWeakSupport) {
  ProbabilisticCloud cloud;
  for (int i = 0; i < 10; ++i) cloud.points.push_back({Vec3(0.005 * i, 0, 0), 1.0});
  const auto f = metric(40).evaluateAt(Vec3::Zero(), cloud);
  EXPECT_NEAR(f.s, 10.0 / 40.0, 1e-9);  // 10 points of the 40 asked for
}

TEST(KnnMean, MaxDistanceDiscountsFarNeighbours) {
  ProbabilisticCloud cloud;
  addBlock(cloud, Vec3(0.1, 0, 0), 1.0);
  ParamSet p = ParamSet::defaults(plugins::KnnMeanStability::schema());
  p.set("max_distance_m", 0.03);
  const auto f = plugins::KnnMeanStability(p).evaluateAt(Vec3::Zero(), cloud);
  EXPECT_EQ(f.s, 0.0);
  EXPECT_EQ(f.support_points, 0u);
}
