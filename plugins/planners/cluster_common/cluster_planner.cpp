#include "cluster_planner.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>

#include "planner_geometry.hpp"
#include "pretouch/core/clock.hpp"
#include "pretouch/core/error.hpp"

namespace pretouch::planning {
namespace {

constexpr const char* kWho = "cluster grasp planner";
using Clock = SteadyClock;

// The points binned on a regular grid in the box frame, with 3-D prefix sums so that the mass,
// first moments and blocking count inside any axis-aligned box of cells cost eight lookups. Every
// gripper pose the planner tries is aligned with the box axes, so each gripper box is such a box.
// Queries take every cell the box touches: a blocking point is never missed (the check is
// conservative by at most one cell).
// Single precision halves the grid's memory traffic; prefix sums of a few thousand unit
// weights stay exact to about 1e-3, far below the point-count thresholds they are compared with.
struct GridCell {
  float mass = 0, mass_u = 0, mass_v = 0, low_mass = 0;
};
struct GridSums {
  double mass = 0, mass_u = 0, mass_v = 0, low_mass = 0;
  int blocking = 0;
};

// Buffers reused from call to call, so a plan does not fault in fresh pages for its grid every
// time. Each concurrent plan() takes its own from the planner's pool.
struct Workspace {
  std::vector<Vec3> coords;
  std::vector<GridCell> sums;
  std::vector<int> block, start, points, cell_of, fill, top, near;
};

class BoxGrid {
 public:
  using Sums = GridSums;

  BoxGrid(Workspace& ws, const std::vector<Vec3>& coords, const ProbabilisticCloud& cloud,
          bool weighted, double min_p, double cell_m, const Vec3& lo, const Vec3& hi)
      : lo_(lo),
        cell_(cell_m),
        sums_(ws.sums),
        block_(ws.block),
        start_(ws.start),
        points_(ws.points),
        top_(ws.top) {
    for (int d = 0; d < 3; ++d) n_[d] = static_cast<int>(std::floor((hi[d] - lo[d]) / cell_m)) + 1;
    const std::size_t cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
    const std::size_t pn = static_cast<std::size_t>(n_[0] + 1) * (n_[1] + 1) * (n_[2] + 1);
    sums_.assign(pn, GridCell{});
    block_.assign(pn, 0);
    std::vector<int>& cell_of = ws.cell_of;
    cell_of.resize(coords.size());
    start_.assign(cells + 1, 0);
    top_.assign(static_cast<std::size_t>(n_[0]) * n_[1], -1);
    for (std::size_t i = 0; i < coords.size(); ++i) {
      int ijk[3];
      for (int d = 0; d < 3; ++d)
        ijk[d] =
            std::clamp(static_cast<int>(std::floor((coords[i][d] - lo_[d]) / cell_)), 0, n_[d] - 1);
      const int c = cellIndex(ijk[0], ijk[1], ijk[2]);
      cell_of[i] = c;
      ++start_[static_cast<std::size_t>(c) + 1];
      const double p = cloud.points[i].p, w = weighted ? std::clamp(p, 0.0, 1.0) : 1.0;
      GridCell& s = sums_[prefixIndex(ijk[0] + 1, ijk[1] + 1, ijk[2] + 1)];
      s.mass += static_cast<float>(w);
      s.mass_u += static_cast<float>(w * coords[i].x());
      s.mass_v += w * coords[i].y();
      if (p >= min_p)
        ++block_[prefixIndex(ijk[0] + 1, ijk[1] + 1, ijk[2] + 1)];
      else
        s.low_mass += w;
      int& top = top_[static_cast<std::size_t>(ijk[0]) * n_[1] + ijk[1]];
      if (top < 0 || coords[i].z() > coords[static_cast<std::size_t>(top)].z())
        top = static_cast<int>(i);
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    points_.resize(coords.size());
    std::vector<int>& fill = ws.fill;
    fill.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < coords.size(); ++i)
      points_[static_cast<std::size_t>(fill[cell_of[i]]++)] = static_cast<int>(i);
    // Running sums along each axis turn the cell values into prefix sums.
    for (int d = 0; d < 3; ++d)
      for (int i = 1; i <= n_[0]; ++i)
        for (int j = 1; j <= n_[1]; ++j)
          for (int k = 1; k <= n_[2]; ++k) {
            const std::size_t at = prefixIndex(i, j, k);
            const std::size_t prev = d == 0   ? prefixIndex(i - 1, j, k)
                                     : d == 1 ? prefixIndex(i, j - 1, k)
                                              : prefixIndex(i, j, k - 1);
            GridCell& s = sums_[at];
            const GridCell& q = sums_[prev];
            s.mass += q.mass, s.mass_u += q.mass_u, s.mass_v += q.mass_v, s.low_mass += q.low_mass;
            block_[at] += block_[prev];
          }
  }

  /// Sums over the cells touched by the box-frame box [a, b].
  Sums query(const Vec3& a, const Vec3& b) const {
    int r[3][2];
    if (!range(a, b, r)) return {};
    Sums out;
    for (int c = 0; c < 8; ++c) {
      const int i = (c & 1) ? r[0][1] + 1 : r[0][0], j = (c & 2) ? r[1][1] + 1 : r[1][0],
                k = (c & 4) ? r[2][1] + 1 : r[2][0];
      const double sg = ((c & 1) ? 1 : -1) * ((c & 2) ? 1 : -1) * ((c & 4) ? 1 : -1);
      const GridCell& s = sums_[prefixIndex(i, j, k)];
      out.mass += sg * s.mass, out.mass_u += sg * s.mass_u, out.mass_v += sg * s.mass_v,
          out.low_mass += sg * s.low_mass;
      out.blocking += static_cast<int>(sg) * block_[prefixIndex(i, j, k)];
    }
    return out;
  }

  /// Blocking points whose cells (cubes of the grid's size, not points) overlap [a, b]: the
  /// box grows by half a cell, and by a further 0.2 cell across, where the box frame's yaw turns
  /// a world cube's extent up to 0.71 cell. The motion checker tests cell cubes too, so the two
  /// agree on what collides.
  int blocking(const Vec3& a0, const Vec3& b0) const {
    const Vec3 grow(0.75 * cell_, 0.75 * cell_, 0.5 * cell_);
    const Vec3 a = a0 - grow, b = b0 + grow;
    int r[3][2];
    if (!range(a, b, r)) return 0;
    int out = 0;
    for (int c = 0; c < 8; ++c) {
      const int i = (c & 1) ? r[0][1] + 1 : r[0][0], j = (c & 2) ? r[1][1] + 1 : r[1][0],
                k = (c & 4) ? r[2][1] + 1 : r[2][0];
      const int sg = ((c & 1) ? 1 : -1) * ((c & 2) ? 1 : -1) * ((c & 4) ? 1 : -1);
      out += sg * block_[prefixIndex(i, j, k)];
    }
    return out;
  }

  /// Indices of the points in the cells touched by [a, b].
  void collect(const Vec3& a, const Vec3& b, std::vector<int>* out) const {
    out->clear();
    int r[3][2];
    if (!range(a, b, r)) return;
    for (int i = r[0][0]; i <= r[0][1]; ++i)
      for (int j = r[1][0]; j <= r[1][1]; ++j)
        for (int k = r[2][0]; k <= r[2][1]; ++k) {
          const int c = cellIndex(i, j, k);
          out->insert(out->end(), points_.begin() + start_[c], points_.begin() + start_[c + 1]);
        }
  }

  /// Index of the highest point of each (x, y) column, -1 for empty columns.
  const std::vector<int>& columnTops() const { return top_; }

 private:
  bool range(const Vec3& a, const Vec3& b, int r[3][2]) const {
    for (int d = 0; d < 3; ++d) {
      int i0 = static_cast<int>(std::floor((a[d] - lo_[d]) / cell_));
      int i1 = static_cast<int>(std::floor((b[d] - lo_[d]) / cell_));
      if (i1 < 0 || i0 > n_[d] - 1 || i0 > i1) return false;
      r[d][0] = std::max(i0, 0);
      r[d][1] = std::min(i1, n_[d] - 1);
    }
    return true;
  }
  int cellIndex(int i, int j, int k) const { return (i * n_[1] + j) * n_[2] + k; }
  std::size_t prefixIndex(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * (n_[1] + 1) + j) * (n_[2] + 1) + k;
  }

  Vec3 lo_;
  double cell_;
  int n_[3];
  std::vector<GridCell>& sums_;
  std::vector<int>& block_;
  std::vector<int>&start_, &points_, &top_;
};

// One straight approach: the grasp point G = lateral + s * approach for growing s, tool axes
// x = approach, y = closing (both box-frame unit axes).
struct ApproachLine {
  Vec3 approach, closing, lateral;
  const char* family;
  bool overhead;
};

struct ScoredPose {
  double q;
  std::size_t line;
  double s;
};

// Box-frame axis-aligned bounds of a tool-frame box when the tool's rotation is a signed
// permutation.
void toBoxFrame(const Eigen::Matrix3d& r, const Vec3& origin, const Box& b, Vec3* lo, Vec3* hi) {
  const Vec3 p = r * b.min_m, q = r * b.max_m;
  *lo = origin + p.cwiseMin(q);
  *hi = origin + p.cwiseMax(q);
}

// Range of a·x over the box [lo, hi] for a unit axis a.
void axisRange(const Vec3& a, const Vec3& lo, const Vec3& hi, double* mn, double* mx) {
  *mn = 0, *mx = 0;
  for (int d = 0; d < 3; ++d) {
    const double x0 = a[d] * lo[d], x1 = a[d] * hi[d];
    *mn += std::min(x0, x1);
    *mx += std::max(x0, x1);
  }
}

}  // namespace

struct ClusterWorkspacePool {
  std::mutex mutex;
  std::vector<std::unique_ptr<Workspace>> idle;

  // A workspace for the duration of one call, returned to the pool when the lease ends.
  struct Lease {
    ClusterWorkspacePool& pool;
    std::unique_ptr<Workspace> ws;
    explicit Lease(ClusterWorkspacePool& p) : pool(p) {
      std::lock_guard<std::mutex> lock(pool.mutex);
      if (!pool.idle.empty()) {
        ws = std::move(pool.idle.back());
        pool.idle.pop_back();
      } else {
        ws = std::make_unique<Workspace>();
      }
    }
    ~Lease() {
      std::lock_guard<std::mutex> lock(pool.mutex);
      pool.idle.push_back(std::move(ws));
    }
  };
};

ParamSchema ClusterPlannerOptions::schema() {
  return schemaFor(true);
}
ParamSchema ClusterPlannerOptions::baselineSchema() {
  return schemaFor(false);
}

void ClusterPlannerOptions::bind(ParamBinder& b) {
  b.real("opening_m", opening_m, "m", 0.0, 0.5,
         "Gripper opening for every candidate, clamped to the gripper's range (0.083 in "
         "Hsiao et al.)");
  b.real("step_m", step_m, "m", 0.0005, 0.05, "Inward step of the palm along the approach");
  b.integer("keep_last_poses", keep_last_poses, 1, 100,
            "Collision-free poses kept per approach before the one that would collide");
  b.real("min_points_between_fingers", min_points_between_fingers, "points", 0.0, 1e6,
         "Least (p-weighted when weighted) number of cloud points between the fingers of a "
         "valid pose");
  b.real("side_min_height_m", side_min_height_m, "m", 0.0, 2.0,
         "Side grasps only for boxes taller than this");
  b.real("slide_step_m", slide_step_m, "m", 0.001, 0.5,
         "Spacing of the along-axis grasps out to the box edge");
  b.integer("max_high_points", max_high_points, 0, 1000,
            "Number of high-point grasp positions (highest columns of the cloud)");
  b.real("high_point_spacing_m", high_point_spacing_m, "m", 0.0, 1.0,
         "Least distance in the table plane between two high-point grasp positions");
  b.real("approach_margin_m", approach_margin_m, "m", 0.0, 0.5,
         "Each approach starts with the fingertips this far outside the box");
  b.real("table_clearance_m", table_clearance_m, "m", -0.1, 0.5,
         "Least height above the table of every corner of the palm and fingers");
  b.realList("feature_weights", feature_weights, "",
             "Weights of [point_count per cm^2 of cells, palm_dist_m, side_dist_m, "
             "overhead, fits_in_hand, "
             "not_edge, orthogonality, centered_dist_m, collision_points] (9 numbers)");
  b.real("sigmoid_offset", sigmoid_offset, "", -1e6, 1e6,
         "Score = sigmoid((q - sigmoid_offset) / sigmoid_scale)");
  b.real("sigmoid_scale", sigmoid_scale, "", 1e-6, 1e6, "Scale of the score's sigmoid");
  b.integer("max_candidates", max_candidates, 1, 10000, "Candidates returned, best first");
  b.real("trim_fraction", box.trim_fraction, "", 0.0, 0.5,
         "Weight fraction at each end of a box dimension that outlier trimming may drop");
  b.real("trim_span_m", box.trim_span_m, "m", 0.0, 1.0,
         "A tail is trimmed only when it spans more than this");
  b.real("trim_margin_m", box.trim_margin_m, "m", 0.0, 0.1,
         "Margin a trimmed bound keeps beyond the tail");
  b.real("min_thickness_m", box.min_thickness_m, "m", 0.0, 0.1,
         "Clouds whose thinnest standard deviation is below this (flat or linear) give no "
         "candidate");
  b.integer("min_cluster_points", box.min_points, 2, 1e9,
            "Clouds with fewer points give no candidate");
  // The unweighted baseline never looks at p: every point blocks, the axes are the principal ones.
  if (!box.weighted) return;
  b.real("collision_min_p", collision_min_p, "", 0.0, 1.0,
         "Cells with occupancy p at or above this block the gripper (below it "
         "a finger may go where the map is unsure; the loop probes it)");
  b.choice("axes", box.axes,
           {{"outline", ClusterBoxOptions::Axes::outline}, {"pca", ClusterBoxOptions::Axes::pca}},
           "Box axes in the table plane: the smallest rectangle around the "
           "sensed cells (outline), or the principal axes of all points (pca, "
           "the paper's)");
  b.real("outline_min_p", box.outline_min_p, "", 0.0, 1.0,
         "Cells with p at least this are the sensed outline (two Kinect hits "
         "give 0.845)");
  b.real("outline_top_fraction", box.outline_top_fraction, "", 0.001, 1.0,
         "When fewer cells reach outline_min_p, the outline is this top "
         "fraction by p");
}

ParamSchema ClusterPlannerOptions::schemaFor(bool weighted) {
  ClusterPlannerOptions d;
  d.box.weighted = weighted;
  return schemaOf(d);
}

ClusterPlannerOptions ClusterPlannerOptions::fromParams(const ParamSet& p, bool weighted) {
  ClusterPlannerOptions o;
  o.box.weighted = weighted;
  ParamBinder b = ParamBinder::reading(p);
  o.bind(b);
  if (o.feature_weights.size() != 9)
    throw Error("feature_weights has " + std::to_string(o.feature_weights.size()) +
                " numbers; it needs 9 (point_count, palm_dist, side_dist, overhead, fits_in_hand, "
                "not_edge, "
                "orthogonality, centered_dist, collision_points)");
  if (!weighted) {
    o.collision_min_p = 0.0;  // every point of the cloud is an obstacle
    o.box.axes = ClusterBoxOptions::Axes::pca;
  }
  return o;
}

ClusterGraspPlanner::ClusterGraspPlanner(const ParamSet& params, bool weighted)
    : options_(ClusterPlannerOptions::fromParams(params, weighted)),
      pool_(std::make_unique<ClusterWorkspacePool>()) {}
ClusterGraspPlanner::ClusterGraspPlanner(ClusterPlannerOptions options)
    : options_(std::move(options)), pool_(std::make_unique<ClusterWorkspacePool>()) {
  if (options_.feature_weights.size() != 9)
    throw Error("cluster grasp planner: feature_weights needs 9 numbers");
}
ClusterGraspPlanner::~ClusterGraspPlanner() = default;

GraspCandidates ClusterGraspPlanner::plan(const ProbabilisticCloud& cloud,
                                          const GripperModel& gripper,
                                          const TablePlane& table) const {
  return plan(cloud, gripper, table, nullptr);
}

GraspCandidates ClusterGraspPlanner::plan(const ProbabilisticCloud& cloud, const GripperModel& g,
                                          const TablePlane& table, ClusterPlanStats* stats) const {
  const ClusterPlannerOptions& o = options_;
  checkCloud(cloud, kWho);
  checkGripper(g, kWho);
  tableNormal(table, kWho);
  ClusterPlanStats local;
  ClusterPlanStats& st = stats ? *stats : local;
  st = ClusterPlanStats{};
  GraspCandidates out;

  auto t0 = Clock::now();
  const ClusterWorkspacePool::Lease lease(*pool_);
  Workspace& ws = *lease.ws;
  std::vector<Vec3>& coords = ws.coords;
  st.box = computeClusterBox(cloud, table, o.box, &coords);
  st.box_s = secondsSince(t0);
  if (!st.box.valid) return out;
  const ClusterBox& box = st.box;
  const double opening = std::clamp(o.opening_m, g.min_opening_m, g.max_opening_m);
  if (opening <= 0.0) return out;

  t0 = Clock::now();
  const double res = cloud.resolution_m;
  const BoxGrid grid(ws, coords, cloud, o.box.weighted, o.collision_min_p, res, box.all_min_m,
                     box.all_max_m);
  st.grid_s = secondsSince(t0);

  t0 = Clock::now();
  // ---- approach lines, box frame
  const Vec3 X = Vec3::UnitX(), Y = Vec3::UnitY(), Z = Vec3::UnitZ();
  const Vec3 mass_centre(0, 0, box.mass_centre_height_m);
  std::vector<ApproachLine> lines;
  lines.push_back({-Z, X, Vec3::Zero(), "overhead_x", true});
  lines.push_back({-Z, Y, Vec3::Zero(), "overhead_y", true});
  if (box.max_m.z() > o.side_min_height_m) {
    // Palm and fingers must clear the table; aim at the mass centre's height where possible.
    const double min_h = std::max(-g.palm.min_m.z(), 0.5 * g.finger_height_m) + o.table_clearance_m;
    const double h = std::max(
        min_h, std::min(box.mass_centre_height_m, box.max_m.z() - 0.5 * g.finger_height_m));
    for (const Vec3& a : {X, Vec3(-X), Y, Vec3(-Y)})
      lines.push_back({a, Z.cross(a), Vec3(0, 0, h), "side", false});
  }
  // Along-axis grasps: from above, closing across one axis, slid along the other out to the edge.
  for (int axis = 0; axis < 2; ++axis) {
    const Vec3 slide = axis == 0 ? X : Y, closing = axis == 0 ? Y : X;
    const double lo = box.min_m[axis], hi = box.max_m[axis], half = 0.5 * g.finger_height_m;
    std::vector<double> at;
    for (int j = 1; j * o.slide_step_m < std::max(hi, -lo); ++j)
      for (double t : {j * o.slide_step_m, -j * o.slide_step_m})
        if (t - half >= lo && t + half <= hi) at.push_back(t);
    if (hi - half > half) at.push_back(hi - half);
    if (lo + half < -half) at.push_back(lo + half);
    for (double t : at)
      lines.push_back({-Z, closing, t * slide, axis == 0 ? "along_x" : "along_y", true});
  }
  // High points: the highest column tops, spaced apart, each grasped from above along both axes.
  if (o.max_high_points > 0) {
    std::vector<int> tops;
    for (int i : grid.columnTops())
      if (i >= 0) tops.push_back(i);
    std::sort(tops.begin(), tops.end(), [&](int a, int b) {
      return coords[static_cast<std::size_t>(a)].z() > coords[static_cast<std::size_t>(b)].z() ||
             (coords[static_cast<std::size_t>(a)].z() == coords[static_cast<std::size_t>(b)].z() &&
              a < b);
    });
    std::vector<Vec3> chosen;
    const double sp2 = o.high_point_spacing_m * o.high_point_spacing_m;
    for (int i : tops) {
      if (chosen.size() >= o.max_high_points) break;
      const Vec3 c(coords[static_cast<std::size_t>(i)].x(), coords[static_cast<std::size_t>(i)].y(),
                   0.0);
      bool near = false;
      for (const Vec3& q : chosen) near = near || (q - c).squaredNorm() < sp2;
      if (near) continue;
      chosen.push_back(c);
      lines.push_back({-Z, X, c, "high_point", true});
      lines.push_back({-Z, Y, c, "high_point", true});
    }
  }
  st.approach_lines = lines.size();

  // ---- step each line inward; score the last poses before the gripper would collide
  const auto& w = o.feature_weights;
  const double pts_per_cm2 = (0.01 / res) * (0.01 / res);
  const Box region = g.closingRegion(opening);
  const auto gboxes = gripperBoxes(g, opening);
  const Vec3 bmin = box.all_min_m, bmax = box.all_max_m;
  std::vector<ScoredPose> scored;
  std::vector<double> ring(o.keep_last_poses);
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const ApproachLine& L = lines[li];
    Eigen::Matrix3d r;
    r.col(0) = L.approach, r.col(1) = L.closing, r.col(2) = L.approach.cross(L.closing);
    const Vec3 tool_from_g = -g.tool_point_x_m * L.approach;  // tool origin = G + this
    Vec3 glo[3], ghi[3], rlo, rhi, plo, phi;
    for (int b = 0; b < 3; ++b) toBoxFrame(r, tool_from_g, gboxes[b], &glo[b], &ghi[b]);
    toBoxFrame(r, tool_from_g, region, &rlo, &rhi);
    double lo_a, hi_a;
    axisRange(L.approach, bmin, bmax, &lo_a, &hi_a);
    const double tip = g.finger_end_x_m - g.tool_point_x_m;
    const double s0 = lo_a - o.approach_margin_m - tip;
    const int steps = static_cast<int>(
        std::ceil((hi_a - lo_a + 2 * o.approach_margin_m + tip + g.finger_end_x_m) / o.step_m));
    std::size_t kept = 0;
    for (int k = 0; k <= steps; ++k) {
      const double s = s0 + k * o.step_m;
      const Vec3 G = L.lateral + s * L.approach;
      ++st.poses_checked;
      bool hit = false;
      for (int b = 0; b < 3 && !hit; ++b)
        hit = (glo[b] + G).z() < o.table_clearance_m || grid.blocking(glo[b] + G, ghi[b] + G) > 0;
      if (hit) break;
      ring[kept % ring.size()] = s;
      ++kept;
    }
    const std::size_t n_keep = std::min(kept, ring.size());
    const Vec3 t_axis = L.approach.cross(L.closing);
    double lo_c, hi_c, lo_t, hi_t;
    axisRange(L.closing, box.min_m, box.max_m, &lo_c, &hi_c);
    axisRange(t_axis, box.min_m, box.max_m, &lo_t, &hi_t);
    for (std::size_t m = 0; m < n_keep; ++m) {
      const double s = ring[(kept - 1 - m) % ring.size()];
      const Vec3 G = L.lateral + s * L.approach;
      const BoxGrid::Sums between = grid.query(rlo + G, rhi + G);
      if (between.mass < o.min_points_between_fingers || between.mass <= 0.0) continue;
      ++st.poses_scored;
      // Free distance ahead of the palm face, within the palm's cross-section (capped at 5 cm).
      double palm_dist = 0.0;
      for (int k = 1; k <= 10; ++k) {
        Box ahead = g.palm;
        ahead.min_m.x() = g.palm.max_m.x();
        ahead.max_m.x() = g.palm.max_m.x() + k * o.step_m;
        Vec3 alo, ahi;
        toBoxFrame(r, tool_from_g + G, ahead, &alo, &ahi);
        if (grid.query(alo, ahi).mass > 0.01) break;  // above the float sums' noise
        palm_dist = k * o.step_m;
      }
      const double centroid_c =
          (between.mass_u * L.closing.x() + between.mass_v * L.closing.y()) / between.mass;
      const double side_dist = std::abs(centroid_c - L.closing.dot(G));
      const double extent_c = hi_c - lo_c;
      const double fits = extent_c <= opening ? 1.0 : 0.0;
      const double gt = t_axis.dot(G), half = 0.5 * g.finger_height_m;
      const double not_edge = (gt - half >= lo_t - 1e-9 && gt + half <= hi_t + 1e-9) ? 1.0 : 0.0;
      const double orth =
          std::max({std::abs(L.closing.x()), std::abs(L.closing.y()), std::abs(L.closing.z())});
      const Vec3 d = mass_centre - G;
      const double centered = (d - d.dot(L.approach) * L.approach).norm();
      double low = 0.0;
      for (int b = 0; b < 3; ++b) low += grid.query(glo[b] + G, ghi[b] + G).low_mass;
      const double f[9] = {between.mass / pts_per_cm2,
                           palm_dist,
                           side_dist,
                           L.overhead ? 1.0 : 0.0,
                           fits,
                           not_edge,
                           orth,
                           centered,
                           low};
      double q = 0.0;
      for (int i = 0; i < 9; ++i) q += w[i] * f[i];
      scored.push_back({q, li, s});
    }
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const ScoredPose& a, const ScoredPose& b) { return a.q > b.q; });
  st.search_s = secondsSince(t0);

  // ---- contacts for the best poses, then world poses
  t0 = Clock::now();
  std::vector<int>& near = ws.near;
  for (const ScoredPose& sp : scored) {
    if (out.size() >= o.max_candidates) break;
    const ApproachLine& L = lines[sp.line];
    Eigen::Matrix3d r;
    r.col(0) = L.approach, r.col(1) = L.closing, r.col(2) = L.approach.cross(L.closing);
    const Vec3 G = L.lateral + sp.s * L.approach;
    Pose box_T_tool = Pose::Identity();
    box_T_tool.linear() = r;
    box_T_tool.translation() = G - g.tool_point_x_m * L.approach;
    const Pose world_T_tool = box.world_T_box * box_T_tool;
    Vec3 rlo, rhi;
    toBoxFrame(r, box_T_tool.translation(), region, &rlo, &rhi);
    grid.collect(rlo, rhi, &near);
    std::array<Vec3, 2> contacts;
    if (!findContacts(cloud, &near, g, opening, world_T_tool, &contacts)) continue;
    const double score = 1.0 / (1.0 + std::exp(-(sp.q - o.sigmoid_offset) / o.sigmoid_scale));
    out.push_back(makeCandidate(world_T_tool, g, opening, score, L.family, contacts));
  }
  st.contacts_s = secondsSince(t0);
  return out;
}

}  // namespace pretouch::planning
