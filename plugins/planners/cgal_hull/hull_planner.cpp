#include "hull_planner.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "hull_geometry.hpp"
#include "planner_geometry.hpp"
#include "pretouch/core/clock.hpp"

namespace pretouch::planning {
namespace {

constexpr const char* kWho = "cgal_hull planner";
using Clock = SteadyClock;

// A planar face of the hull: coplanar triangles with nearly the same outward normal.
struct Face {
  Vec3 normal = Vec3::Zero(), normal_sum = Vec3::Zero(), centroid_sum = Vec3::Zero();
  double area = 0.0, offset = 0.0;
  Vec3 centroid() const { return centroid_sum / area; }
};

std::vector<Face> mergeFaces(const HullMesh& hull, double merge_deg, double plane_tol_m) {
  struct Tri {
    Vec3 n, c;
    double area;
  };
  std::vector<Tri> tris;
  for (const auto& t : hull.triangles) {
    const Vec3 &a = hull.vertices[t[0]], &b = hull.vertices[t[1]], &c = hull.vertices[t[2]];
    const Vec3 n = (b - a).cross(c - a);
    const double two_area = n.norm();
    if (two_area < 1e-14) continue;
    tris.push_back({n / two_area, (a + b + c) / 3.0, 0.5 * two_area});
  }
  std::stable_sort(tris.begin(), tris.end(),
                   [](const Tri& x, const Tri& y) { return x.area > y.area; });
  const double cos_merge = std::cos(merge_deg * M_PI / 180.0);
  std::vector<Face> faces;
  for (const Tri& t : tris) {
    Face* into = nullptr;
    for (Face& f : faces)
      if (f.normal.dot(t.n) > cos_merge && std::abs(f.normal.dot(t.c) - f.offset) < plane_tol_m) {
        into = &f;
        break;
      }
    if (!into) {
      faces.emplace_back();
      into = &faces.back();
      into->offset = t.n.dot(t.c);
    }
    into->normal_sum += t.area * t.n;
    into->centroid_sum += t.area * t.c;
    into->area += t.area;
    into->normal = into->normal_sum.normalized();
  }
  return faces;
}

// Probability mass under a pad's footprint at a contact: |x| <= length/2 along the approach,
// |z| <= height/2, and from half a cell outside the contact cell to `depth` into the object.
double padMass(const ProbabilisticCloud& cloud, const std::vector<int>& near, const Vec3& contact,
               const Eigen::Matrix3d& world_R_pad, const GripperModel& g, double depth_m) {
  const double y0 = -0.5 * cloud.resolution_m, y1 = y0 + depth_m;
  double mass = 0.0;
  for (int i : near) {
    const auto& pt = cloud.points[static_cast<std::size_t>(i)];
    const Vec3 q = world_R_pad.transpose() * (pt.position_m - contact);
    if (std::abs(q.x()) <= 0.5 * g.pad_length_m && std::abs(q.z()) <= 0.5 * g.pad_height_m &&
        q.y() >= y0 && q.y() < y1)
      mass += std::clamp(pt.p, 0.0, 1.0);
  }
  return mass;
}

// Points that can be hull vertices. A cell strictly between two others on a lattice line (along
// x, y or z) lies inside a segment of the cloud and so inside the hull; dropping those keeps the
// hull (to within the lattice rounding for off-lattice clouds) and leaves CGAL a fraction of the
// points of a solid object.
std::vector<Vec3> hullCandidates(const std::vector<Vec3>& pos, double res) {
  const std::size_t n = pos.size();
  std::vector<Eigen::Vector3i> idx(n);
  for (std::size_t i = 0; i < n; ++i)
    idx[i] = ((pos[i] - pos[0]) / res).array().round().cast<int>();
  std::vector<char> keep(n, 1);
  std::unordered_map<std::int64_t, std::pair<int, int>> line;
  line.reserve(n);
  for (int d = 0; d < 3; ++d) {
    const int a = (d + 1) % 3, b = (d + 2) % 3;
    auto key = [&](std::size_t i) {
      return (static_cast<std::int64_t>(idx[i][a]) + (1 << 20)) << 22 |
             (static_cast<std::int64_t>(idx[i][b]) + (1 << 20));
    };
    line.clear();
    for (std::size_t i = 0; i < n; ++i) {
      auto [it, fresh] = line.try_emplace(key(i), idx[i][d], idx[i][d]);
      if (!fresh)
        it->second = {std::min(it->second.first, idx[i][d]),
                      std::max(it->second.second, idx[i][d])};
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto& mm = line.at(key(i));
      if (idx[i][d] != mm.first && idx[i][d] != mm.second) keep[i] = 0;
    }
  }
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(pos[i]);
  return out;
}

}  // namespace

void HullPlannerOptions::bind(ParamBinder& b) {
  b.real("collision_min_p", collision_min_p, "", 0.0, 1.0,
         "Cells with occupancy p at or above this block the gripper");
  b.real("antipodal_tolerance_deg", antipodal_tolerance_deg, "deg", 0.0, 45.0,
         "Largest angle by which two hull faces' outward normals may miss being opposite");
  b.real("face_merge_deg", face_merge_deg, "deg", 0.0, 30.0,
         "Coplanar hull triangles whose normals differ by less than this form one face");
  b.real("finger_clearance_m", finger_clearance_m, "m", 0.0, 0.1,
         "Opening = distance between the faces + 2 x this, within the gripper's range");
  b.real("step_m", step_m, "m", 0.0005, 0.05, "Inward step of the palm along the approach");
  b.real("approach_margin_m", approach_margin_m, "m", 0.0, 0.5,
         "Each approach starts with the fingertips this far outside the cloud");
  b.real("table_clearance_m", table_clearance_m, "m", -0.1, 0.5,
         "Least height above the table of every corner of the palm and fingers");
  b.real("support_depth_m", support_depth_m, "m", 1e-4, 0.1,
         "Depth of each pad's footprint into the object when summing the supporting "
         "probability mass");
  b.real("full_p", full_p, "", 0.5, 1.0,
         "Occupancy of a fully sensed cell, which normalises the support");
  b.real("min_thickness_m", min_thickness_m, "m", 0.0, 0.1,
         "Clouds thinner than this (standard deviation; flat or linear) give no candidate");
  b.integer("min_cluster_points", min_cluster_points, 4, 1e9,
            "Clouds with fewer points give no candidate");
  b.integer("max_candidates", max_candidates, 1, 10000, "Candidates returned, best first");
}

ParamSchema HullPlannerOptions::schema() {
  return schemaOf<HullPlannerOptions>();
}

HullGraspPlanner::HullGraspPlanner(const ParamSet& params)
    : options_(pretouch::fromParams<HullPlannerOptions>(params)) {}
HullGraspPlanner::~HullGraspPlanner() = default;

GraspCandidates HullGraspPlanner::plan(const ProbabilisticCloud& cloud, const GripperModel& g,
                                       const TablePlane& table) const {
  return plan(cloud, g, table, nullptr);
}

GraspCandidates HullGraspPlanner::plan(const ProbabilisticCloud& all, const GripperModel& g,
                                       const TablePlane& table, HullPlanStats* stats) const {
  const HullPlannerOptions& o = options_;
  checkCloud(all, kWho);
  // The hull is the object's shape only without the stray cells around it: one cell of a prior's
  // seed 30 cm away on the table made every hull face a sliver between it and the object, and
  // left no antipodal pair (0 candidates on juice_bottle seeds 1-3).
  const ProbabilisticCloud cloud = largestComponent(all);
  checkGripper(g, kWho);
  const Vec3 up = tableNormal(table, kWho);
  HullPlanStats local;
  HullPlanStats& st = stats ? *stats : local;
  st = HullPlanStats{};
  GraspCandidates out;
  const std::size_t n = cloud.size();
  if (n < std::max<std::size_t>(o.min_cluster_points, 4)) return out;

  // Flat and linear clouds have no volume to close on; test before CGAL sees them.
  std::vector<Vec3> pos(n);
  Vec3 mean = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) mean += (pos[i] = cloud.points[i].position_m);
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& p : pos) cov += (p - mean) * (p - mean).transpose();
  cov /= static_cast<double>(n);
  if (std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues()(
                                  0))) < o.min_thickness_m)
    return out;

  auto t0 = Clock::now();
  const HullMesh hull = convexHull(hullCandidates(pos, cloud.resolution_m));
  st.hull_s = secondsSince(t0);
  st.hull_triangles = hull.triangles.size();
  if (hull.triangles.empty()) return out;
  t0 = Clock::now();
  const OrientedBox obb = orientedBoundingBox(hull.vertices);
  st.obb_s = secondsSince(t0);
  if (obb.size().minCoeff() < 2.0 * o.min_thickness_m) return out;

  t0 = Clock::now();
  const double res = cloud.resolution_m;
  const std::vector<Face> faces = mergeFaces(hull, o.face_merge_deg, 0.5 * res);
  st.faces = faces.size();
  struct Line {
    Vec3 g0, approach, closing;
    double opening, misalignment;
    const char* family;
  };
  std::vector<Line> lines;
  const double cos_tol = std::cos(o.antipodal_tolerance_deg * M_PI / 180.0);
  const double min_h =
      std::max(-g.palm.min_m.z(), 0.5 * g.finger_height_m) + o.table_clearance_m + 1e-3;
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (std::size_t j = i + 1; j < faces.size(); ++j) {
      const double dot = faces[i].normal.dot(faces[j].normal);
      if (dot > -cos_tol) continue;
      const Vec3 c =
          (faces[i].normal - faces[j].normal).normalized();  // face i meets the left (+y) pad
      const double width = (faces[i].centroid() - faces[j].centroid()).dot(c);
      const double opening = std::min(g.max_opening_m, width + 2.0 * o.finger_clearance_m);
      if (width <= 0.0 || width > opening - res || opening < g.min_opening_m) continue;
      if (std::abs(c.dot(up)) > 0.5)
        continue;  // closing vertically would put a finger into the table
      ++st.antipodal_pairs;
      const Vec3 mid = 0.5 * (faces[i].centroid() + faces[j].centroid());
      const Vec3 down = -(up - up.dot(c) * c).normalized();
      lines.push_back({mid, down, c, opening, 1.0 + dot, "antipodal_top"});
      const Vec3 h = up.cross(c).normalized();
      Vec3 side_mid = mid;
      const double height = table.height(mid);
      if (height < min_h) side_mid += (min_h - height) * up;
      for (const Vec3& a : {h, Vec3(-h)})
        lines.push_back({side_mid, a, c, opening, 1.0 + dot, "antipodal_side"});
    }
  st.approach_lines = lines.size();
  st.pairs_s = secondsSince(t0);

  t0 = Clock::now();
  std::vector<int> near;
  std::vector<GraspCandidate> found;
  const double tip = g.finger_end_x_m - g.tool_point_x_m, tp = g.tool_point_x_m;
  for (const Line& L : lines) {
    Eigen::Matrix3d r;
    r.col(0) = L.approach, r.col(1) = L.closing, r.col(2) = L.approach.cross(L.closing);
    const Vec3 b = r.col(2);
    const double half_a = 0.5 * res * L.approach.cwiseAbs().sum(),
                 half_c = 0.5 * res * L.closing.cwiseAbs().sum(),
                 half_b = 0.5 * res * b.cwiseAbs().sum();
    const auto boxes = gripperBoxes(g, L.opening);
    double min_ax = std::numeric_limits<double>::infinity(), max_ax = -min_ax;
    for (const Vec3& p : pos) {
      const double ax = L.approach.dot(p - L.g0);
      min_ax = std::min(min_ax, ax), max_ax = std::max(max_ax, ax);
    }
    const double s0 = min_ax - o.approach_margin_m - tip;
    // The first s at which any blocking point enters a gripper box (exact).
    double s_stop = std::numeric_limits<double>::infinity();
    near.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 rel = pos[i] - L.g0;
      const double ax = L.approach.dot(rel), y = L.closing.dot(rel), z = b.dot(rel);
      if (std::abs(y) <= 0.5 * L.opening + 0.01 && std::abs(z) <= 0.05)
        near.push_back(static_cast<int>(i));
      if (cloud.points[i].p < o.collision_min_p) continue;
      // A cell is a cube (world-aligned), not its centre: the surface it stands for may lie
      // anywhere in it, so the gripper stops where it would meet the cube (the palm stopped at
      // the centres met the true surface of juice_bottle in 43 of 50 oracle-map trials).
      for (const Box& B : boxes)
        if (y >= B.min_m.y() - half_c && y <= B.max_m.y() + half_c && z >= B.min_m.z() - half_b &&
            z <= B.max_m.z() + half_b)
          s_stop = std::min(s_stop, ax - half_a + tp - B.max_m.x());
    }
    Pose at0 = Pose::Identity();
    at0.linear() = r;
    at0.translation() = L.g0 - tp * L.approach;
    const double h0 = lowestGripperHeight(g, L.opening, at0, table), dh = L.approach.dot(up);
    auto free = [&](double s) { return s < s_stop - 1e-9 && h0 + s * dh >= o.table_clearance_m; };
    double s_last = std::numeric_limits<double>::quiet_NaN();
    for (double s = s0; s <= max_ax + o.approach_margin_m && free(s); s += o.step_m) s_last = s;
    if (std::isnan(s_last)) continue;
    // The deepest pose, and the one with the pads centred on the faces if the hand gets there.
    std::vector<double> poses{s_last};
    const double s_centred = tp - g.pad_centre_x_m;
    if (s_centred < s_last - 0.5 * o.step_m && s_centred >= s0 && free(s_centred))
      poses.push_back(s_centred);
    for (double s : poses) {
      Pose world_T_tool = at0;
      world_T_tool.translation() += s * L.approach;
      std::array<Vec3, 2> contacts;
      if (!findContacts(cloud, &near, g, L.opening, world_T_tool, &contacts)) continue;
      double support[2];
      for (Finger f : {Finger::left, Finger::right}) {
        Eigen::Matrix3d rp;
        rp.col(0) = L.approach;
        rp.col(1) = r * GripperModel::closingDirection(f);
        rp.col(2) = rp.col(0).cross(rp.col(1));
        const double full =
            (g.pad_length_m / res) * (g.pad_height_m / res) * (o.support_depth_m / res) * o.full_p;
        support[static_cast<int>(f)] = std::min(
            1.0,
            padMass(cloud, near, contacts[static_cast<int>(f)], rp, g, o.support_depth_m) / full);
      }
      // The weaker contact decides whether the grasp holds; opposite normals matter less.
      const double score = 0.75 * std::min(support[0], support[1]) +
                           0.25 * 0.5 * (support[0] + support[1]) - 0.1 * L.misalignment;
      found.push_back(makeCandidate(world_T_tool, g, L.opening, score, L.family, contacts));
    }
  }
  rankCandidates(found, o.max_candidates);
  st.search_s = secondsSince(t0);
  return found;
}

}  // namespace pretouch::planning
