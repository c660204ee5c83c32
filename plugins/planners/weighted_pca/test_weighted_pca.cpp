#include <gtest/gtest.h>

#include <iostream>

#include "built_plugins.hpp"
#include "cluster_planner.hpp"
#include "planner_geometry.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/plugin/stability_metric.hpp"
#include "test_clouds.hpp"

using namespace pretouch;
using namespace pretouch::planning;
using namespace pretouch::planning::test;

namespace {

const TablePlane kTable = TablePlane::horizontal(0.75);

ClusterGraspPlanner planner(bool weighted, double collision_min_p = 0.5) {
  ParamSet p = ParamSet::defaults(ClusterPlannerOptions::schema());
  p.set("collision_min_p", collision_min_p);
  return ClusterGraspPlanner(p, weighted);
}

// The grasp point (between the fingertips) of a candidate, world frame.
Vec3 graspPoint(const GraspCandidate& c, const GripperModel& g) {
  return c.world_T_tool * Vec3(g.tool_point_x_m, 0, 0);
}

bool boxCovers(const ClusterBox& b, const ProbabilisticCloud& cloud, double tol = 1e-9) {
  const Pose box_T_world = b.world_T_box.inverse();
  for (const auto& pt : cloud.points) {
    const Vec3 q = box_T_world * pt.position_m;
    if ((q.array() < b.min_m.array() - tol).any() || (q.array() > b.max_m.array() + tol).any())
      return false;
  }
  return true;
}

// An 8 x 5 x 12 cm box whose +x half was seen by the camera (p = 0.97) and whose -x half only a
// prior supports (p = 0.55).
ProbabilisticCloud halfSensedBox() {
  return boxCloud(0.6, 0.0, 0.75, Vec3(0.08, 0.05, 0.12), false,
                  [](const Vec3& x) { return x.x() > 0.6 ? 0.97 : 0.55; });
}

// The two stability metrics as the build ships them, at their defaults.
PluginInstance<StabilityMetric> knnMean() {
  return pretouch::test::makeBuiltPlugin<StabilityMetric>(PluginKind::stability_metric, "knn_mean");
}
PluginInstance<StabilityMetric> padMass() {
  return pretouch::test::makeBuiltPlugin<StabilityMetric>(PluginKind::stability_metric, "pad_mass");
}

}  // namespace

TEST(WeightedPca, WeightedBoxLeansTowardSensedHalfAndStillCoversBoth) {
  const auto cloud = halfSensedBox();
  ClusterBoxOptions on, off;
  off.weighted = false;
  const ClusterBox w = computeClusterBox(cloud, kTable, on),
                   u = computeClusterBox(cloud, kTable, off);
  ASSERT_TRUE(w.valid) << w.why_invalid;
  ASSERT_TRUE(u.valid) << u.why_invalid;
  // Both boxes cover every cell, sensed or hypothesised...
  EXPECT_TRUE(boxCovers(w, cloud));
  EXPECT_TRUE(boxCovers(u, cloud));
  EXPECT_NEAR(w.centreWorld().x(), 0.6, 1e-6);
  EXPECT_NEAR((w.size() - u.size()).norm(), 0.0, 1e-6);
  // ...and the major axis is the object's long side either way.
  EXPECT_GT(std::abs(w.world_T_box.linear().col(0).x()), 0.999);
  // The weighted centre sits where the evidence is: the p-weighted mean of the cells.
  double sp = 0.0, spx = 0.0;
  for (const auto& pt : cloud.points) sp += pt.p, spx += pt.p * pt.position_m.x();
  const double expected_lean = spx / sp - 0.6;
  const double lean_w = w.massCentreWorld().x() - 0.6, lean_u = u.massCentreWorld().x() - 0.6;
  std::cout << "[ quantify ] half-sensed 8 cm box: weighted centre leans " << lean_w * 1000.0
            << " mm toward the sensed half (unweighted " << lean_u * 1000.0 << " mm); box length "
            << w.size().x() * 1000.0 << " mm in both\n";
  RecordProperty("weighted_lean_mm", std::to_string(lean_w * 1000.0));
  EXPECT_NEAR(lean_w, expected_lean, 1e-6);
  EXPECT_GT(lean_w, 0.005);
  EXPECT_LT(std::abs(lean_u), 1e-6);
  // The lean stays inside the box: the hypothesised half is still part of the object.
  EXPECT_LT(lean_w, 0.5 * w.size().x());
}

TEST(WeightedPca, BestGraspLeansTowardTheSensedHalf) {
  const auto cloud = halfSensedBox();
  const GripperModel g;
  const auto weighted = planner(true).plan(cloud, g, kTable),
             plain = planner(false).plan(cloud, g, kTable);
  ASSERT_FALSE(weighted.empty());
  ASSERT_FALSE(plain.empty());
  const double xw = graspPoint(weighted.front(), g).x(), xu = graspPoint(plain.front(), g).x();
  std::cout << "[ quantify ] best grasp point x: weighted " << (xw - 0.6) * 1000.0
            << " mm, unweighted " << (xu - 0.6) * 1000.0 << " mm from the box centre ("
            << weighted.front().family << " / " << plain.front().family << ")\n";
  EXPECT_GT(xw, xu + 0.003);
  EXPECT_GT(xw, 0.6);
}

TEST(WeightedPca, NoCandidateCollidesWithOccupiedCells) {
  const GripperModel g;
  const std::vector<std::pair<std::string, ProbabilisticCloud>> clouds = {
      {"shell box", boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(0.97))},
      {"solid box", boxCloud(0.6, 0.1, 0.75, Vec3(0.06, 0.04, 0.10), true, constantP(0.8))},
      {"half-sensed box", halfSensedBox()},
      {"solid cylinder", cylinderCloud(0.7, -0.1, 0.75, 0.03, 0.15, true, constantP(0.7))},
      {"shell cylinder", cylinderCloud(0.7, -0.1, 0.75, 0.035, 0.20, false, constantP(0.97))},
      {"tall thin box", boxCloud(0.5, 0.0, 0.75, Vec3(0.03, 0.03, 0.20), true, constantP(0.97))},
  };
  for (const auto& [name, cloud] : clouds) {
    SCOPED_TRACE(name);
    for (bool weighted : {true, false}) {
      const auto cands = planner(weighted).plan(cloud, g, kTable);
      EXPECT_FALSE(cands.empty());
      EXPECT_FALSE(anyCandidateCollides(cands, cloud, g, kTable, 0.5));
      for (std::size_t i = 1; i < cands.size(); ++i) EXPECT_LE(cands[i].score, cands[i - 1].score);
    }
  }
}

TEST(WeightedPca, CollisionThresholdLetsTheGripperIntoHypothesisedCells) {
  // A box whose near faces are sensed and whose interior only a prior fills (p = 0.55): with the
  // threshold above 0.55 the interior does not block, with the default it does.
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.06, 0.06), true, [](const Vec3& x) {
    return std::abs(x.x() - 0.6) > 0.027 || std::abs(x.y()) > 0.027 || x.z() > 0.75 + 0.057 ? 0.97
                                                                                            : 0.55;
  });
  const GripperModel g;
  const auto strict = planner(true, 0.5).plan(cloud, g, kTable);
  const auto loose = planner(true, 0.9).plan(cloud, g, kTable);
  EXPECT_FALSE(anyCandidateCollides(strict, cloud, g, kTable, 0.5));
  EXPECT_FALSE(anyCandidateCollides(loose, cloud, g, kTable, 0.9));
}

TEST(WeightedPca, EmptyAndDegenerateCloudsGiveNoCandidate) {
  const GripperModel g;
  const auto p = planner(true);
  ProbabilisticCloud empty, one, line, vertical, disk;
  one.points = {{Vec3(0.6, 0, 0.8), 0.97}};
  for (int i = 0; i < 20; ++i) line.points.push_back({Vec3(0.55 + 0.005 * i, 0.0, 0.7525), 0.97});
  for (int i = 0; i < 30; ++i)
    vertical.points.push_back({Vec3(0.6, 0.0, 0.7525 + 0.005 * i), 0.97});
  disk = cylinderCloud(0.6, 0.0, 0.75, 0.04, 0.005, true, constantP(0.97));
  ASSERT_GT(disk.size(), 100u);
  for (const auto* c : {&empty, &one, &line, &vertical, &disk})
    EXPECT_TRUE(p.plan(*c, g, kTable).empty());
  ClusterPlanStats st;
  p.plan(disk, g, kTable, &st);
  EXPECT_FALSE(st.box.valid);
  EXPECT_NE(st.box.why_invalid.find("flat"), std::string::npos) << st.box.why_invalid;
}

TEST(WeightedPca, ObjectWiderThanTheHandGivesNoCandidate) {
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.12, 0.12, 0.08), true, constantP(0.97));
  EXPECT_TRUE(planner(true).plan(cloud, GripperModel{}, kTable).empty());
}

TEST(WeightedPca, ContactsLieOnTheFacesAcrossTheClosingAxis) {
  const GripperModel g;
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(0.97));
  const auto cands = planner(true).plan(cloud, g, kTable);
  ASSERT_FALSE(cands.empty());
  const auto& best = cands.front();
  const Vec3 span = best.contacts_world[0] - best.contacts_world[1];
  // Across the box, from the centre of one boundary cell to the other's: width - one cell.
  const double width = std::abs(best.closing_axis.x()) > 0.9 ? 0.06 : 0.04;
  EXPECT_NEAR(span.dot(best.closing_axis), width - 0.005, 1e-6) << best.family;
  EXPECT_NEAR((best.world_T_tool.translation() - best.world_T_pregrasp.translation()).norm(),
              g.pregrasp_backoff_m, 1e-9);
  EXPECT_NEAR(best.approach_dir.dot(best.world_T_tool.linear().col(0)), 1.0, 1e-9);
  EXPECT_NEAR(best.opening_m, 0.083, 1e-12);
}

TEST(WeightedPca, BoxAxesFollowARotatedObject) {
  ProbabilisticCloud cloud =
      boxCloud(0.0, 0.0, 0.75, Vec3(0.09, 0.04, 0.10), false, constantP(0.97));
  const double yaw = 30.0 * M_PI / 180.0;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  for (auto& pt : cloud.points) pt.position_m = Vec3(0.6, 0.0, 0.0) + r * pt.position_m;
  const GripperModel g;
  ClusterPlanStats st;
  const auto cands = planner(true).plan(cloud, g, kTable, &st);
  ASSERT_TRUE(st.box.valid);
  EXPECT_GT(std::abs(st.box.world_T_box.linear().col(0).dot(r.col(0))), 0.999);
  ASSERT_FALSE(cands.empty());
  EXPECT_FALSE(anyCandidateCollides(cands, cloud, g, kTable));
  // The 9 cm side does not fit an 8.3 cm opening: the best grasp closes across the 4 cm side.
  EXPECT_GT(std::abs(cands.front().closing_axis.dot(r.col(1))), 0.999) << cands.front().family;
}

TEST(WeightedPca, GraspOnSensedCellsIsStableOnHypothesisedItIsNot) {
  const GripperModel g;
  const auto knn = knnMean();
  const auto pad = padMass();
  for (double p : {0.97, 0.55}) {
    SCOPED_TRACE(p);
    const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(p));
    const auto cands = planner(true).plan(cloud, g, kTable);
    ASSERT_FALSE(cands.empty());
    const auto a = knn->evaluate(cands.front(), g, cloud),
               b = pad->evaluate(cands.front(), g, cloud);
    for (int f = 0; f < 2; ++f) {
      std::cout << "[ quantify ] p=" << p << " finger " << f << ": knn_mean " << a.finger[f].s
                << ", pad_mass " << b.finger[f].s << "\n";
      if (p > 0.9) {
        EXPECT_GE(a.finger[f].s, 0.7);
        EXPECT_GE(b.finger[f].s, 0.7);
      } else {
        EXPECT_LT(a.finger[f].s, 0.7);
        EXPECT_LT(b.finger[f].s, 0.7);
      }
    }
  }
}

TEST(WeightedPca, OneFingerOnEvidenceTheOtherOnAPrior) {
  // The +y half sensed, the -y half hypothesised: a grasp closing along y has one stable finger.
  const GripperModel g;
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.04, 0.06, 0.10), false,
                              [](const Vec3& x) { return x.y() > 0.0 ? 0.97 : 0.55; });
  const auto cands = planner(true).plan(cloud, g, kTable);
  ASSERT_FALSE(cands.empty());
  const GraspCandidate* across_y = nullptr;
  for (const auto& c : cands)
    if (!across_y && std::abs(c.closing_axis.y()) > 0.999) across_y = &c;
  ASSERT_NE(across_y, nullptr);
  const int sensed = across_y->closing_axis.y() > 0 ? 0 : 1;  // the left finger sits on +closing
  for (const StabilityResult& r :
       {knnMean()->evaluate(*across_y, g, cloud), padMass()->evaluate(*across_y, g, cloud)}) {
    EXPECT_GE(r.finger[sensed].s, 0.7);
    EXPECT_LT(r.finger[1 - sensed].s, 0.7);
  }
}

TEST(WeightedPca, BadInputIsAClearError) {
  const GripperModel g;
  auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.06, 0.04, 0.10), false, constantP(0.97));
  TablePlane tilted_to_nothing;
  tilted_to_nothing.normal = Vec3::Zero();
  EXPECT_THROW(planner(true).plan(cloud, g, tilted_to_nothing), Error);
  cloud.points[3].position_m.x() = std::numeric_limits<double>::quiet_NaN();
  try {
    planner(true).plan(cloud, g, kTable);
    FAIL() << "a NaN point must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("point 3"), std::string::npos) << e.what();
  }
  ParamSet p = ParamSet::defaults(ClusterPlannerOptions::schema());
  p.set("feature_weights", std::vector<double>{1, 2, 3});
  EXPECT_THROW(ClusterGraspPlanner(p, true), Error);
}

namespace {
// A solid 6 x 8 x 12 cm box turned by `yaw` about the vertical, as two Kinect frames see it
// (p 0.845), and behind it what the occlusion prior adds along the camera's rays (world +x and
// down): cells up to 12 cm further with p falling from 0.8 to 0.5.
ProbabilisticCloud smearedBox(double yaw) {
  const double cx = 0.68, cy = 0.0;
  ProbabilisticCloud box = boxCloud(0.0, 0.0, 0.75, Vec3(0.06, 0.08, 0.12), true, constantP(0.845));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  ProbabilisticCloud out = box;
  out.points.clear();
  for (auto pt : box.points) {
    pt.position_m =
        R * Vec3(pt.position_m.x(), pt.position_m.y(), 0.0) + Vec3(cx, cy, pt.position_m.z());
    out.points.push_back(pt);
    if (pt.position_m.z() < 0.86) continue;  // the smear starts at the top face
    for (int k = 1; k <= 24; ++k) {
      const double d = k * 0.005;
      const Vec3 x = pt.position_m + d * Vec3(0.7071, 0.0, -0.7071);
      if (x.z() < 0.75) break;
      out.points.push_back({x, 0.8 * std::exp(-4.0 * d)});
    }
  }
  return out;
}

// The angle between the box's x axis and `yaw`, folded to [0, 45] degrees (a rectangle's axes
// repeat every 90).
double axisErrorDeg(const ClusterBox& b, double yaw) {
  const Vec3 x = b.world_T_box.linear().col(0);
  double e = std::fmod(std::abs(std::atan2(x.y(), x.x()) - yaw) * 180.0 / M_PI, 90.0);
  return std::min(e, 90.0 - e);
}
}  // namespace

TEST(WeightedPca, OutlineAxesFollowTheSensedBoxNotTheOcclusionSmear) {
  for (const double yaw_deg : {20.0, 35.0, 60.0}) {
    SCOPED_TRACE(yaw_deg);
    const double yaw = yaw_deg * M_PI / 180.0;
    const ProbabilisticCloud cloud = smearedBox(yaw);
    ClusterBoxOptions outline, pca;
    pca.axes = ClusterBoxOptions::Axes::pca;
    const ClusterBox a = computeClusterBox(cloud, kTable, outline),
                     b = computeClusterBox(cloud, kTable, pca);
    ASSERT_TRUE(a.valid && b.valid);
    std::cout << "[ quantify ] box turned " << yaw_deg << " deg: outline axes off by "
              << axisErrorDeg(a, yaw) << " deg, weighted PCA axes off by " << axisErrorDeg(b, yaw)
              << " deg\n";
    EXPECT_LT(axisErrorDeg(a, yaw), 2.0);
    EXPECT_GT(axisErrorDeg(b, yaw), 8.0) << "the smear no longer turns the principal axes";
  }
}

TEST(WeightedPca, AGraspWhoseFingertipsAloneReachTheObjectHasNoContacts) {
  const GripperModel g;
  const auto cloud = boxCloud(0.6, 0.0, 0.75, Vec3(0.08, 0.06, 0.12), false, constantP(0.845));
  const double top = 0.87;
  Pose T = Pose::Identity();  // from above, closing along world y
  T.linear().col(0) = -Vec3::UnitZ();
  T.linear().col(1) = Vec3::UnitY();
  T.linear().col(2) = Vec3::UnitX();
  std::array<Vec3, 2> contacts;
  // Fingertips 6 mm below the top: the pads (which end 9.5 mm short of the tip) meet nothing.
  T.translation() = Vec3(0.6, 0.0, top + g.finger_end_x_m - 0.006);
  EXPECT_FALSE(findContacts(cloud, nullptr, g, 0.083, T, &contacts));
  // Pad centre 2 cm below the top: both pads lie on the box's sides.
  T.translation() = Vec3(0.6, 0.0, top + g.pad_centre_x_m - 0.02);
  ASSERT_TRUE(findContacts(cloud, nullptr, g, 0.083, T, &contacts));
  EXPECT_NEAR(contacts[0].y(), 0.0275, 1e-9);
  EXPECT_NEAR(contacts[1].y(), -0.0275, 1e-9);
  // Nothing between the fingers at all.
  T.translation() = Vec3(0.3, 0.0, top + g.pad_centre_x_m - 0.02);
  EXPECT_FALSE(findContacts(cloud, nullptr, g, 0.083, T, &contacts));
}
