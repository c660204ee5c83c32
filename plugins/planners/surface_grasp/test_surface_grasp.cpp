// The surface grasp planner on clouds of cells made by hand: a box, a bowl too wide for the hand
// and a flat plate, and PCL's local planes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "planner_geometry.hpp"
#include "surface_normals.hpp"
#include "surface_planner.hpp"

using namespace pretouch;
using namespace pretouch::planning;

namespace {

constexpr double kRes = 0.005, kTable = 0.75;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Cells (5 mm lattice, world-aligned, centres at odd multiples of 2.5 mm) whose cube the
// predicate's surface passes through, sampled finely.
template <class F>
ProbabilisticCloud cellsWhere(F&& on_surface, const Vec3& lo, const Vec3& hi) {
  std::set<std::array<long, 3>> keys;
  const double s = 0.001;
  for (double x = lo.x(); x <= hi.x(); x += s)
    for (double y = lo.y(); y <= hi.y(); y += s)
      for (double z = lo.z(); z <= hi.z(); z += s)
        if (on_surface(Vec3(x, y, z)))
          keys.insert({static_cast<long>(std::floor(x / kRes)),
                       static_cast<long>(std::floor(y / kRes)),
                       static_cast<long>(std::floor(z / kRes))});
  ProbabilisticCloud c;
  c.resolution_m = kRes;
  for (const auto& k : keys) {
    const Vec3 p((k[0] + 0.5) * kRes, (k[1] + 0.5) * kRes, (k[2] + 0.5) * kRes);
    if (p.z() - kTable >= 1.5 * kRes) c.points.push_back({p, 0.971});
  }
  return c;
}

// A box 60 x 80 x 120 mm turned by `yaw` about z, standing on the table at (0.7, 0): its faces'
// cells, or with `solid` every cell inside it too (as the occlusion prior fills an object).
ProbabilisticCloud boxShell(double yaw, bool solid = false) {
  const Vec3 c(0.7, 0.0, kTable);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 half(0.03, 0.04, 0.06);
  return cellsWhere(
      [&](const Vec3& x) {
        const Vec3 q = r.transpose() * (x - c - Vec3(0, 0, 0.06));
        const Vec3 d = q.cwiseAbs() - half;
        return d.maxCoeff() <= 0.0 && (solid || d.maxCoeff() > -0.001);
      },
      c + Vec3(-0.06, -0.06, 0.0), c + Vec3(0.06, 0.06, 0.125));
}

// An open round container, `radius` outside, walls and bottom 4 mm, `height` tall.
ProbabilisticCloud openContainer(double radius, double height) {
  const Vec3 c(0.7, 0.0, kTable);
  return cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        if (z < 0 || z > height || r > radius) return false;
        return r >= radius - 0.004 || z <= 0.004;
      },
      c + Vec3(-radius - 0.002, -radius - 0.002, 0.0),
      c + Vec3(radius + 0.002, radius + 0.002, height));
}

SurfaceGraspPlanner planner() {
  return SurfaceGraspPlanner(SurfacePlannerOptions{});
}

}  // namespace

TEST(LocalPlanes, FitTheFaceOfAPlateOfCells) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) pts.emplace_back(0.005 * i, 0.005 * j, 0.3);
  const auto planes = estimateLocalPlanes(pts, 0.0125);
  ASSERT_EQ(planes.size(), pts.size());
  for (const auto& p : planes) {
    ASSERT_TRUE(p.valid);
    EXPECT_NEAR(std::abs(p.normal.z()), 1.0, 1e-6);
    EXPECT_NEAR(p.centroid.z(), 0.3, 1e-6);
    EXPECT_GT(p.planarity, 0.2);
  }
  // Along a rod of cells the normal is any direction across it: planarity says so.
  std::vector<Vec3> rod;
  for (int i = 0; i < 20; ++i) rod.emplace_back(0.0, 0.0, 0.005 * i);
  const auto along = estimateLocalPlanes(rod, 0.0125);
  for (const auto& p : along) EXPECT_LT(p.planarity, 0.05);
  // An isolated point has no plane.
  EXPECT_FALSE(estimateLocalPlanes({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)}, 0.01)[0].valid);
}

TEST(SurfaceGrasp, BoxIsHeldAcrossTwoOppositeFacesAtAnyYaw) {
  const GripperModel g;
  for (const double yaw : {0.0, 0.35, 0.8, 1.2}) {
    SCOPED_TRACE("yaw " + std::to_string(yaw));
    const auto cloud = boxShell(yaw);
    SurfacePlanStats st;
    const auto cands = planner().plan(cloud, g, TablePlane::horizontal(kTable), &st);
    ASSERT_FALSE(cands.empty()) << "poses " << st.poses << " touch " << st.rejected_touch << " pad "
                                << st.rejected_pad << " friction " << st.rejected_friction;
    const GraspCandidate& best = cands.front();
    // Closing across a face: the axis along one of the box's horizontal axes, within the cone.
    const Vec3 ax(std::cos(yaw), std::sin(yaw), 0.0), ay(-std::sin(yaw), std::cos(yaw), 0.0);
    const double along =
        std::max(std::abs(best.closing_axis.dot(ax)), std::abs(best.closing_axis.dot(ay)));
    EXPECT_GT(along, std::cos(10.0 * M_PI / 180.0)) << best.family;
    EXPECT_FALSE(gripperHitsCloud(g, best.opening_m, best.world_T_tool, cloud, 0.5));
    // The two contacts lie on opposite faces (the 60 mm or the 80 mm width apart).
    const double width =
        std::abs((best.contacts_world[0] - best.contacts_world[1]).dot(best.closing_axis));
    EXPECT_TRUE(std::abs(width - 0.06) < 0.008 || std::abs(width - 0.08) < 0.008) << width;
  }
}

TEST(SurfaceGrasp, AContainerTooWideForTheHandIsHeldByItsWall) {
  const GripperModel g;
  const auto cloud = openContainer(0.06, 0.08);  // 120 mm across: wider than the 90 mm opening
  SurfacePlanStats st;
  const auto cands = planner().plan(cloud, g, TablePlane::horizontal(kTable), &st);
  ASSERT_FALSE(cands.empty()) << "poses " << st.poses << " touch " << st.rejected_touch << " pad "
                              << st.rejected_pad << " friction " << st.rejected_friction;
  const GraspCandidate& best = cands.front();
  EXPECT_EQ(best.family, "rim");
  EXPECT_LT(best.opening_m, 0.05);
  // One contact inside the wall, one outside.
  const Vec3 axis(0.7, 0.0, 0.0);
  auto r = [&](const Vec3& p) { return std::hypot(p.x() - axis.x(), p.y() - axis.y()); };
  const double r0 = r(best.contacts_world[0]), r1 = r(best.contacts_world[1]);
  EXPECT_GT(std::max(r0, r1), 0.056);
  EXPECT_LT(std::min(r0, r1), 0.058);
  EXPECT_FALSE(gripperHitsCloud(g, best.opening_m, best.world_T_tool, cloud, 0.5));
}

TEST(SurfaceGrasp, AFlatPlateOnTheTableGivesNoCandidate) {
  const auto cloud = cellsWhere([](const Vec3& x) { return x.z() < kTable + 0.0105; },
                                Vec3(0.65, -0.05, kTable), Vec3(0.75, 0.05, kTable + 0.0105));
  EXPECT_TRUE(planner().plan(cloud, GripperModel{}, TablePlane::horizontal(kTable)).empty());
}

TEST(SurfaceGrasp, AContactOnTheHypothesisIsPlannedForTheProbesAndRanksBelowASensedOne) {
  // The box with its +x face as the occlusion prior would leave it (p 0.55, a guess): a grasp
  // closing across x is still planned, with its +x contact on the hypothesis for the stability
  // metric to find weak, and ranks below the same grasp on a sensed face (its friction and pad
  // margin are unknown until a probe).
  const GripperModel g;
  auto bestAcrossX = [&](double p_face, double* far_p) {
    ProbabilisticCloud cloud = boxShell(0.0);
    for (auto& pt : cloud.points)
      if (pt.position_m.x() > 0.7 + 0.027) pt.p = p_face;
    SurfacePlannerOptions o;
    o.max_candidates = 1000;
    const auto cands = SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable));
    for (const auto& k : cands) {
      if (std::abs(k.closing_axis.x()) < 0.99) continue;
      const Vec3& far = k.contacts_world[0].x() > k.contacts_world[1].x() ? k.contacts_world[0]
                                                                          : k.contacts_world[1];
      *far_p = 0.0;
      for (const auto& pt : cloud.points)
        if ((pt.position_m - far).norm() < 1e-6) *far_p = pt.p;
      return k.score;
    }
    return -1.0;
  };
  double p_sensed = 0, p_hyp = 0;
  const double sensed = bestAcrossX(0.971, &p_sensed), hypothesised = bestAcrossX(0.55, &p_hyp);
  ASSERT_GT(sensed, 0.0);
  ASSERT_GT(hypothesised, 0.0);
  EXPECT_DOUBLE_EQ(p_hyp, 0.55) << "the +x contact stands on the hypothesis";
  EXPECT_LT(hypothesised, sensed);
}

TEST(SurfaceGrasp, AnEndTheCameraDidNotSeeGetsTheWiderClearance) {
  // Across the box's 60 mm (x), the fingers open finger_clearance_m beyond each seen face, and
  // hypothesis_clearance_m beyond both when the +x face is a guess (p 0.6, below
  // sensed_min_p): the segment's width is then the hypothesis's, and a narrower real object
  // would meet a finger on the way in.
  const GripperModel g;
  auto openingAcrossX = [&](double p_face) {
    ProbabilisticCloud cloud = boxShell(0.0);
    for (auto& pt : cloud.points)
      if (pt.position_m.x() > 0.7 + 0.027) pt.p = p_face;
    SurfacePlannerOptions o;
    o.max_candidates = 1000;
    o.finger_clearance_m = 0.008;
    o.hypothesis_clearance_m = 0.012;
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable)))
      if (std::abs(k.closing_axis.x()) > 0.99 && k.family == "side") return k.opening_m;
    return -1.0;
  };
  const double seen = openingAcrossX(0.971), guessed = openingAcrossX(0.6);
  ASSERT_GT(seen, 0.0);
  ASSERT_GT(guessed, 0.0);
  EXPECT_NEAR(seen, 0.060 + 2 * 0.008, 1e-6);
  EXPECT_NEAR(guessed, 0.060 + 2 * 0.012, 1e-6);
}

TEST(SurfaceGrasp, WithProvenanceACellAPriorRaisedIsAHypothesisWhateverItsP) {
  // The box's +x face at the p of a seen face, but not seen (a prior raised it): with
  // sensed_cells = provenance the grasp across x stands on a hypothesis there and ranks below
  // the same grasp on the seen box; by p alone (the default) the flags change nothing.
  const GripperModel g;
  auto bestAcrossX = [&](bool flag_far_face, bool needs_provenance) {
    ProbabilisticCloud cloud = boxShell(0.0);
    cloud.provenance = true;
    for (auto& pt : cloud.points) pt.sensed = !(flag_far_face && pt.position_m.x() > 0.7 + 0.027);
    SurfacePlannerOptions o;
    o.max_candidates = 1000;
    o.sensed_needs_provenance = needs_provenance;
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable)))
      if (std::abs(k.closing_axis.x()) > 0.99) return k.score;
    return -1.0;
  };
  const double seen = bestAcrossX(false, true), raised = bestAcrossX(true, true);
  ASSERT_GT(seen, 0.0);
  ASSERT_GT(raised, 0.0);
  EXPECT_LT(raised, seen - 0.01);
  EXPECT_DOUBLE_EQ(bestAcrossX(true, false), bestAcrossX(false, false));
  EXPECT_DOUBLE_EQ(bestAcrossX(false, false), seen);
}

TEST(SurfaceGrasp, SideGraspsOnARoundObjectAreCentredOverItsWidestPart) {
  // A closed 70 mm cylinder shell: along any approach it is widest over its axis, where the pads
  // must be; a grasp point in front of it meets the object with the fingertips first. The
  // centring term moves the side grasps there; without it they sit where the palm first stops.
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  const auto cloud = cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        return z >= 0 && z <= 0.1 && r <= 0.035 && (r >= 0.031 || z >= 0.096);
      },
      c + Vec3(-0.037, -0.037, 0.0), c + Vec3(0.037, 0.037, 0.1));
  auto meanOffset = [&](double weight) {
    SurfacePlannerOptions o;
    o.weight_centring = weight;
    const auto cands = SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable));
    double sum = 0.0;
    int n = 0;
    for (const auto& k : cands) {
      if (k.family != "side") continue;
      const Vec3 tool = k.world_T_tool * Vec3(g.tool_point_x_m, 0.0, 0.0);
      sum += std::abs((tool - c).dot(k.approach_dir));
      ++n;
    }
    EXPECT_GT(n, 0);
    return n > 0 ? sum / n : 1.0;
  };
  const double centred = meanOffset(SurfacePlannerOptions{}.weight_centring), plain = meanOffset(0);
  EXPECT_GT(SurfacePlannerOptions{}.weight_centring, 0.0);
  EXPECT_LT(centred, 0.008) << "grasp point over the axis, within the judge's window";
  EXPECT_LE(centred, plain);
}

TEST(SurfaceGrasp, AHypothesisIsWeighedByTheShapeOfItsOwnCells) {
  // Two objects the camera did not see, each a hypothesis the map is fairly sure of (p 0.78,
  // below sensed_min_p 0.8): the box's flat faces meet the pads flush, the 76 mm cylinder's widest
  // part lies past the pads once the palm meets its front, so its fingertips touch first. With
  // hypothesis_margin_m the box's side grasps gain on the neutral 0.5 and the cylinder's gain
  // less; with 0 the margin cannot tell the two apart.
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  ProbabilisticCloud box = boxShell(0.0);
  ProbabilisticCloud round = cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        return z >= 0 && z <= 0.1 && r <= 0.038 && (r >= 0.034 || z >= 0.096);
      },
      c + Vec3(-0.040, -0.040, 0.0), c + Vec3(0.040, 0.040, 0.1));
  for (ProbabilisticCloud* cloud : {&box, &round})
    for (auto& pt : cloud->points) pt.p = 0.78;
  auto bestSide = [&](const ProbabilisticCloud& cloud, double margin_m) {
    SurfacePlannerOptions o;
    o.sensed_min_p = 0.8;
    o.hypothesis_margin_m = margin_m;
    double best = -1.0;
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable)))
      if (k.family == "side") best = std::max(best, k.score);
    return best;
  };
  const double margin = SurfacePlannerOptions{}.hypothesis_margin_m;
  ASSERT_GT(margin, 0.0);
  const double box_gain = bestSide(box, margin) - bestSide(box, 0.0);
  const double round_gain = bestSide(round, margin) - bestSide(round, 0.0);
  ASSERT_GT(bestSide(box, 0.0), 0.0);
  ASSERT_GT(bestSide(round, 0.0), 0.0);
  EXPECT_GT(box_gain, 0.005);
  EXPECT_LT(round_gain, box_gain - 0.005);
}

TEST(SurfaceGrasp, APalmBetweenTwoSensedContactsStaysOutOfTheBodyBetweenThem) {
  // A 70 mm cylinder seen only at its sides (within 30 degrees of x), its front and back a faint
  // hypothesis (p 0.6) that does not block the gripper: a side grasp closing near x holds two
  // sensed contacts, and its palm, approaching near y, passes through the faint front into the
  // body. confirmed_palm_entry_m keeps it within that distance of the first faint cell's front
  // (itself up to 6 mm proud of the surface).
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  const double radius = 0.035;
  ProbabilisticCloud cloud = cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        return z >= 0 && z <= 0.1 && r <= radius && (r >= radius - 0.004 || z >= 0.096);
      },
      c + Vec3(-0.037, -0.037, 0.0), c + Vec3(0.037, 0.037, 0.1));
  for (auto& pt : cloud.points) {
    const Vec3 d = pt.position_m - c;
    const bool side = std::abs(d.y()) <= std::tan(M_PI / 6) * std::abs(d.x());
    pt.p = side && d.z() < 0.094 ? 0.971 : 0.6;
  }
  auto deepestEntry = [&](double entry_m) {
    SurfacePlannerOptions o;
    o.collision_min_p = 0.66;
    o.confirmed_palm_entry_m = entry_m;
    o.max_candidates = 1000;
    double deepest = -1.0;
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable))) {
      if (k.family != "side" || std::abs(k.closing_axis.x()) < 0.8) continue;
      const Vec3 palm_front = k.world_T_tool.translation() + g.palm.max_m.x() * k.approach_dir;
      // How far past the cylinder's front (the faint cells) along the approach.
      deepest = std::max(deepest, (palm_front - c).dot(k.approach_dir) + radius);
    }
    return deepest;
  };
  const double limited = deepestEntry(SurfacePlannerOptions{}.confirmed_palm_entry_m);
  const double free = deepestEntry(1.0);
  ASSERT_GT(limited, -1.0) << "a grasp across x is still planned";
  ASSERT_GT(free, 0.0) << "without the limit the palm passes the front";
  EXPECT_LE(limited, SurfacePlannerOptions{}.confirmed_palm_entry_m + 0.5 * kRes);
  EXPECT_GT(free, limited + 0.003);
}

TEST(SurfaceGrasp, ASideGraspsPalmReachesIntoAColumnUnderASeenTopByTheInsetOnly) {
  // A 70 mm cylinder of cells that block the gripper, its top seen (p 0.97) and its wall below
  // a column hung from it (faint: p 0.75), or the whole of it faint (a column raised over a
  // shadow), or the whole of it firm (0.9). With hypothesis_inset_m a side grasp's palm stands
  // that much further into the hung column's cubes, never into the others'.
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  const double radius = 0.035, inset = 0.0025;
  auto nearest = [&](double p_wall, double p_top, double inset_m) {
    ProbabilisticCloud cloud = cellsWhere(
        [&](const Vec3& x) {
          const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
          return z >= 0 && z <= 0.1 && r <= radius && (r >= radius - 0.004 || z >= 0.096);
        },
        c + Vec3(-0.037, -0.037, 0.0), c + Vec3(0.037, 0.037, 0.1));
    for (auto& pt : cloud.points) pt.p = pt.position_m.z() - kTable >= 0.095 ? p_top : p_wall;
    SurfacePlannerOptions o;
    o.collision_min_p = 0.66;
    o.hypothesis_inset_m = inset_m;
    o.max_candidates = 1000;
    double least = kInf;  // the palm front's least distance from the axis, of the low side grasps
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable))) {
      if (k.family != "side" || k.world_T_tool.translation().z() - kTable > 0.06) continue;
      const Vec3 palm_front = k.world_T_tool.translation() + g.palm.max_m.x() * k.approach_dir;
      least = std::min(least, (c - palm_front).dot(k.approach_dir));
    }
    return least;
  };
  const double at_face = nearest(0.75, 0.97, 0.0), inset_in = nearest(0.75, 0.97, inset);
  ASSERT_LT(at_face, 0.05) << "side grasps are planned";
  EXPECT_GT(at_face - inset_in, 0.5 * inset);
  EXPECT_LT(at_face - inset_in, inset + 1e-3);
  EXPECT_NEAR(nearest(0.75, 0.75, inset), nearest(0.75, 0.75, 0.0), 1e-9);  // nothing seen above
  EXPECT_NEAR(nearest(0.9, 0.97, inset), nearest(0.9, 0.97, 0.0), 1e-9);    // firm: at the face
}

TEST(SurfaceGrasp, ASideGraspsPalmAboveTheFingersReachesIntoALidByTheInset) {
  // A 60 mm cylinder under a 72 mm lid 10 mm thick, all seen (p 0.97). A side grasp just under
  // the lid has its palm (52 mm tall) in the lid's height and its fingers (23 mm) below: the lid
  // stops the palm. With palm_outside_pads_inset the palm above the fingers reaches
  // hypothesis_inset_m into the lid's cells; beside the fingers it still stops at every face.
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  const double body = 0.030, lid = 0.036, lid_z = 0.1, inset = 0.0035;
  const ProbabilisticCloud cloud = cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        if (z < 0 || z > lid_z + 0.01) return false;
        if (z >= lid_z) return r <= lid;
        return r <= body && r >= body - 0.004;
      },
      c + Vec3(-0.038, -0.038, 0.0), c + Vec3(0.038, 0.038, lid_z + 0.01));
  auto nearest = [&](bool outside, double z_lo, double z_hi) {
    SurfacePlannerOptions o;
    o.collision_min_p = 0.66;
    o.hypothesis_inset_m = inset;
    o.palm_outside_pads_inset = outside;
    o.max_candidates = 1000;
    double least = kInf;  // the palm front's least distance from the axis, side grasps in [lo, hi]
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable))) {
      const double z = k.world_T_tool.translation().z() - kTable;
      if (k.family != "side" || z < z_lo || z > z_hi) continue;
      const Vec3 palm_front = k.world_T_tool.translation() + g.palm.max_m.x() * k.approach_dir;
      least = std::min(least, (c - palm_front).dot(k.approach_dir));
    }
    return least;
  };
  // Palm in the lid's height, fingers below it.
  const double lo = lid_z - g.palm.max_m.z() + 0.003, hi = lid_z - 0.5 * g.finger_height_m - 0.003;
  const double at_face = nearest(false, lo, hi), inset_in = nearest(true, lo, hi);
  ASSERT_LT(at_face, 0.06) << "side grasps under the lid are planned";
  EXPECT_GT(at_face - inset_in, 0.5 * inset);
  // Never past the middle of the lid's outermost cells (within half a cell's diagonal of it).
  EXPECT_GT(inset_in, lid - 0.5 * std::sqrt(2.0) * kRes - 1e-4);
  // Low grasps, the palm below the lid: the body's seen wall stops it at its face either way.
  EXPECT_NEAR(nearest(true, 0.03, 0.05), nearest(false, 0.03, 0.05), 1e-9);
}

TEST(SurfaceGrasp, ATopGraspsFingertipsStayAboveTheUnseenBodyUnderASensedTop) {
  // Of a 60 x 80 x 120 mm box the camera saw only the top 30 mm (an opaque band over clear
  // plastic); below stands the column the transparency prior raises, where the real object may
  // be wider than the part seen (a bottle's shoulder under its cap): for 15 mm as sure as a
  // sensed cell by p (0.81) but raised by the prior, then faint (p 0.6, not blocking). Top grasps
  // keep their fingertips above the deepest cell a sensor saw with top_tip_below_sensed_m;
  // without the bound they reach down into the column.
  const GripperModel g;
  ProbabilisticCloud cloud = boxShell(0.0);
  cloud.provenance = true;
  double lowest_sensed = kInf;
  for (auto& pt : cloud.points) {
    const double z = pt.position_m.z() - kTable;
    pt.sensed = z >= 0.09;
    pt.p = pt.sensed ? 0.971 : z >= 0.075 ? 0.81 : 0.6;
    if (pt.sensed) lowest_sensed = std::min(lowest_sensed, pt.position_m.z());
  }
  auto lowestTip = [&](double bound_m) {
    SurfacePlannerOptions o;
    o.collision_min_p = 0.66;
    o.top_tip_below_sensed_m = bound_m;
    o.mu = 2.0;  // the pads then hold the band's top edge, where the cells' normals turn
    o.max_candidates = 1000;
    double lowest = kInf;
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable)))
      if (k.family == "top")
        lowest = std::min(lowest,
                          (k.world_T_tool.translation() + g.finger_end_x_m * k.approach_dir).z());
    return lowest;
  };
  const double bound = SurfacePlannerOptions{}.top_tip_below_sensed_m;
  ASSERT_GE(bound, 0.0) << "the bound is on by default";
  // Bounded, no fingertip goes below the band (the prior's sure cells under it do not count).
  const double bounded = lowestTip(bound);
  ASSERT_LT(bounded, kInf) << "top grasps on the band are still planned";
  EXPECT_GE(bounded, lowest_sensed + bound - 1e-6);
  EXPECT_LT(lowestTip(-1.0), lowest_sensed - 0.01);
  // Seen whole, the box keeps its top grasps: the bound takes only the unseen part's.
  for (auto& pt : cloud.points) pt.p = 0.971, pt.sensed = true;
  EXPECT_LT(lowestTip(bound), kInf);
}

TEST(SurfaceGrasp, ATopGraspIsCentredOverThePartItHoldsNotOverTheCloud) {
  // A bottle: a body 60 mm across and 100 mm tall under a neck 22 mm across and 40 mm tall, and
  // behind the body (toward +x, away from the camera) the occlusion prior's faint smear, which
  // pulls the whole cloud's middle 20 - 30 mm off the neck. A top grasp holds the neck; centred
  // over the cloud it leans so far toward the smear that the neck's axis leaves the strip under
  // its pads, centred over what it holds it keeps the axis under them.
  const GripperModel g;
  const Vec3 c(0.7, 0.0, kTable);
  ProbabilisticCloud cloud = cellsWhere(
      [&](const Vec3& x) {
        const double r = std::hypot(x.x() - c.x(), x.y() - c.y()), z = x.z() - kTable;
        if (z < 0.1) return r <= 0.03 && (r > 0.029 || z > 0.099);
        return z <= 0.14 && r <= 0.011 && (r > 0.010 || z > 0.139);
      },
      c + Vec3(-0.032, -0.032, 0.0), c + Vec3(0.032, 0.032, 0.141));
  for (double x = c.x() + 0.0325; x <= c.x() + 0.09; x += kRes)
    for (double y = -0.0275; y <= 0.0275 + 1e-9; y += kRes)
      for (double z = kTable + 0.0125; z <= kTable + 0.0975 + 1e-9; z += kRes)
        cloud.points.push_back({Vec3(x, y, z), 0.6});
  auto neckOffset = [&](bool held) {
    SurfacePlannerOptions o;
    o.centre_top_on_held = held;
    o.mu = 2.0;  // the pads then hold the neck's top edge, where the cells' normals turn
    o.max_candidates = 1000;
    o.top_lateral_step_m = 0.002;  // fine enough that both can stand where they would
    o.distinct_distance_m = 0.0;   // the ranking itself, not its first of each kind
    for (const auto& k : SurfaceGraspPlanner(o).plan(cloud, g, TablePlane::horizontal(kTable)))
      if (k.family == "top" && k.opening_m < 0.05) {
        const Vec3 d = k.world_T_tool.translation() + g.tool_point_x_m * k.approach_dir - c;
        return std::abs(d.cross(k.closing_axis).z());  // across the closing axis, horizontally
      }
    return kInf;
  };
  // Under the pad (17 mm tall) or not: beside it the finger's edge meets the neck's widest part
  // first (the judge's "at its side, beside the pad").
  const double on_cloud = neckOffset(false), on_held = neckOffset(true);
  ASSERT_LT(on_held, kInf) << "the neck is held from above";
  EXPECT_LT(on_held, 0.5 * g.pad_height_m);
  EXPECT_GT(on_cloud, 0.5 * g.pad_height_m);
}

TEST(SurfaceGrasp, OnASolidBoxTurnedAFewDegreesTheFingersLieAlongItsFaces) {
  // A solid cloud (as the occlusion prior fills one), every cell sensed. Fingers 9 deg or more off
  // a face meet it with the tip (or root) 1.5 mm before the pad (9.5 mm x tan 9 deg): the judge's
  // "off its pad". On the cells such a grasp looks perfect when it runs along the lattice, the
  // steps of the turned face tying with the pad; the line through the steps does not.
  const GripperModel g;
  auto offFaceSideGrasps = [&](const GraspCandidates& cands, double yaw) {
    const Vec3 ax(std::cos(yaw), std::sin(yaw), 0.0), ay(-std::sin(yaw), std::cos(yaw), 0.0);
    int n = 0;
    for (const GraspCandidate& c : cands) {
      const double along =
          std::max(std::abs(c.closing_axis.dot(ax)), std::abs(c.closing_axis.dot(ay)));
      if (c.family == "side" && along < std::cos(9.0 * M_PI / 180.0)) ++n;
    }
    return n;
  };
  SurfacePlannerOptions fit;
  fit.flat_face_fit = true;
  int off_without = 0;
  for (const double yaw : {0.2, 0.25}) {
    SCOPED_TRACE("yaw " + std::to_string(yaw));
    const auto cloud = boxShell(yaw, /*solid=*/true);
    const auto with = SurfaceGraspPlanner(fit).plan(cloud, g, TablePlane::horizontal(kTable));
    ASSERT_FALSE(with.empty());
    EXPECT_EQ(offFaceSideGrasps(with, yaw), 0);
    off_without += offFaceSideGrasps(planner().plan(cloud, g, TablePlane::horizontal(kTable)), yaw);
  }
  EXPECT_GT(off_without, 0) << "the cells alone no longer tie a turned face's steps with the pad";
}
