#include "surface_planner.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <utility>

#include "cluster_box.hpp"
#include "planner_geometry.hpp"
#include "pretouch/core/clock.hpp"
#include "surface_normals.hpp"

namespace pretouch::planning {
namespace {

constexpr const char* kWho = "surface_grasp planner";
constexpr double kInf = std::numeric_limits<double>::infinity();
// What a cell of the cloud does to the gripper (the values of `blocking`): stops it at the
// cell's face, or stops a side grasp's palm hypothesis_inset_m further in (a faint cell under a
// firm one).
constexpr char kBlocksAtFace = 1, kBlocksUnderFirm = 2;
// Which blocking cells a gripper box may reach hypothesis_inset_m into (OrientedCloud's modes).
constexpr int kInsetNone = 0, kInsetUnderFirm = 1, kInsetAll = 2, kModes = 3;
using Clock = SteadyClock;

// The cloud seen from one gripper orientation. Coordinates (u, v, w): u along the approach, v
// along the closing axis (left finger on +v), w = u x v; in the box frame, R's columns are those
// axes. The points are binned over (v, w) so that a gripper box's footprint (every gripper box is
// axis-aligned in this frame) is a handful of bins.
class OrientedCloud {
 public:
  OrientedCloud(const Eigen::Matrix3d& box_R, const Eigen::Matrix3d& world_R_box,
                const std::vector<Vec3>& coords, const std::vector<char>& blocking, double res,
                double hypothesis_inset_m)
      : R_(box_R), blocking_(blocking), bin_(res) {
    // The map's cells are cubes aligned with the world axes: their half extent along each of
    // this frame's axes (exact for the projection onto that axis).
    const Eigen::Matrix3d world_R = world_R_box * box_R;
    for (int k = 0; k < 3; ++k) half_[k] = 0.5 * res * world_R.col(k).cwiseAbs().sum();
    front_[0] = half_.x();
    front_[1] = std::max(0.0, half_.x() - hypothesis_inset_m);
    q_.resize(coords.size());
    double v_lo = kInf, v_hi = -kInf, w_lo = kInf, w_hi = -kInf;
    for (std::size_t i = 0; i < coords.size(); ++i) {
      q_[i] = R_.transpose() * coords[i];
      v_lo = std::min(v_lo, q_[i].y()), v_hi = std::max(v_hi, q_[i].y());
      w_lo = std::min(w_lo, q_[i].z()), w_hi = std::max(w_hi, q_[i].z());
    }
    v0_ = v_lo - bin_, w0_ = w_lo - bin_;
    nv_ = static_cast<int>(std::ceil((v_hi - v0_) / bin_)) + 2;
    nw_ = static_cast<int>(std::ceil((w_hi - w0_) / bin_)) + 2;
    const std::size_t bins = static_cast<std::size_t>(nv_) * nw_;
    start_.assign(bins + 1, 0);
    for (auto& m : min_u_) m.assign(bins, kInf);
    std::vector<int> of(q_.size());
    for (std::size_t i = 0; i < q_.size(); ++i) {
      of[i] = binOf(q_[i].y(), q_[i].z());
      ++start_[static_cast<std::size_t>(of[i]) + 1];
      if (blocking_[i])
        for (int mode = 0; mode < kModes; ++mode) {
          double& m = min_u_[mode][static_cast<std::size_t>(of[i])];
          m = std::min(m, blockingFront(i, mode));
        }
    }
    for (std::size_t b = 0; b < bins; ++b) start_[b + 1] += start_[b];
    items_.resize(q_.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < q_.size(); ++i)
      items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(of[i])]++)] =
          static_cast<int>(i);
  }

  const Eigen::Matrix3d& R() const { return R_; }
  const Vec3& half() const { return half_; }
  const Vec3& q(int i) const { return q_[static_cast<std::size_t>(i)]; }
  std::size_t size() const { return q_.size(); }

  /// Calls f(i) for every point whose centre lies in [va, vb] x [wa, wb].
  template <class F>
  void forEach(double va, double vb, double wa, double wb, F&& f) const {
    int i0, i1, j0, j1;
    if (!range(va, vb, wa, wb, &i0, &i1, &j0, &j1)) return;
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const std::size_t b = static_cast<std::size_t>(i) * nw_ + j;
        for (int k = start_[b]; k < start_[b + 1]; ++k) {
          const int p = items_[static_cast<std::size_t>(k)];
          const Vec3& x = q_[static_cast<std::size_t>(p)];
          if (x.y() >= va && x.y() <= vb && x.z() >= wa && x.z() <= wb) f(p);
        }
      }
  }

  /// The least u at which a blocking cell's cube begins, over the cells whose cube overlaps the
  /// footprint [va, vb] x [wa, wb] (infinity when none).
  /// `mode`: which cells begin hypothesis_inset_m inside their face (see blockingFront()).
  double firstBlockingU(double va0, double vb0, double wa0, double wb0, int mode) const {
    const double va = va0 - half_.y(), vb = vb0 + half_.y(), wa = wa0 - half_.z(),
                 wb = wb0 + half_.z();
    int i0, i1, j0, j1;
    if (!range(va, vb, wa, wb, &i0, &i1, &j0, &j1)) return kInf;
    double m = kInf;
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) {
        const std::size_t b = static_cast<std::size_t>(i) * nw_ + j;
        if (!(min_u_[mode][b] < m)) continue;
        const bool inside = v0_ + i * bin_ >= va && v0_ + (i + 1) * bin_ <= vb &&
                            w0_ + j * bin_ >= wa && w0_ + (j + 1) * bin_ <= wb;
        if (inside) {
          m = min_u_[mode][b];
          continue;
        }
        for (int k = start_[b]; k < start_[b + 1]; ++k) {
          const int p = items_[static_cast<std::size_t>(k)];
          if (!blocking_[static_cast<std::size_t>(p)]) continue;
          const Vec3& x = q_[static_cast<std::size_t>(p)];
          if (x.y() >= va && x.y() <= vb && x.z() >= wa && x.z() <= wb)
            m = std::min(m, blockingFront(static_cast<std::size_t>(p), mode));
        }
      }
    return m;
  }

 private:
  /// Where along u a blocking cell begins to block: at its cube's face (mode kInsetNone),
  /// hypothesis_inset_m further in if it is kBlocksUnderFirm (kInsetUnderFirm), or that far in
  /// whatever it is (kInsetAll).
  double blockingFront(std::size_t i, int mode) const {
    const bool in =
        mode == kInsetAll || (mode == kInsetUnderFirm && blocking_[i] == kBlocksUnderFirm);
    return q_[i].x() - front_[in ? 1 : 0];
  }
  int binOf(double v, double w) const {
    const int i = std::clamp(static_cast<int>(std::floor((v - v0_) / bin_)), 0, nv_ - 1);
    const int j = std::clamp(static_cast<int>(std::floor((w - w0_) / bin_)), 0, nw_ - 1);
    return i * nw_ + j;
  }
  bool range(double va, double vb, double wa, double wb, int* i0, int* i1, int* j0, int* j1) const {
    // Clamped in floating point first: an unbounded range must not overflow the cast.
    auto index = [&](double x, double x0, int n) {
      return static_cast<int>(
          std::clamp(std::floor((x - x0) / bin_), -1.0, static_cast<double>(n)));
    };
    *i0 = std::max(0, index(va, v0_, nv_));
    *i1 = std::min(nv_ - 1, index(vb, v0_, nv_));
    *j0 = std::max(0, index(wa, w0_, nw_));
    *j1 = std::min(nw_ - 1, index(wb, w0_, nw_));
    return *i0 <= *i1 && *j0 <= *j1;
  }

  Eigen::Matrix3d R_;
  const std::vector<char>& blocking_;
  double bin_;
  Vec3 half_;
  double front_[2];  // how far in front of its centre a cell blocks: at its face, inset
  std::vector<Vec3> q_;
  double v0_ = 0, w0_ = 0;
  int nv_ = 1, nw_ = 1;
  std::vector<int> start_, items_;
  std::vector<double> min_u_[kModes];  // per bin and mode, the least blockingFront()
};

// One finger's contact as the judge would find it, from the cells.
struct FingerTouch {
  bool touched = false, pad = false;
  double first = -kInf, first_pad = -kInf;  // nearness to the finger (larger: met earlier)
  double angle_rad = 0.0;                   // contact normal to the closing axis
  double coverage = 0.0;                    // fraction of the pad's area on the surface
  bool hypothesised = false;                // only hypothesised cells under the finger
  double first_any = -kInf;                 // first touch of any cell, hypothesised or sensed
  double p = 0.0;                           // mean occupancy of the cells the pad meets first
  int contact = -1;                         // the point the pad meets
};

struct Pose3 {
  double u, v, w, opening;
};

/// How sure the map is of a cell of occupancy p: 0 at p = 0.5 (nothing known), 1 at p = 1.
double certainty(double p) {
  return std::clamp((p - 0.5) / 0.5, 0.0, 1.0);
}

/// A cell's weight in a middle the centring term aims at: how far p stands above 0.5, so that a
/// hypothesis smeared behind a seen face draws it little (never quite 0: a cloud of 0.5s has a
/// middle too).
double middleWeight(double p) {
  return std::max(1e-3, p - 0.5);
}

/// A pad margin from `lead_m`, how much nearer than its pad a finger first touches: 1 at no lead,
/// 0 at `scale_m` or more; 1 whatever the lead without a scale.
double marginOver(double lead_m, double scale_m) {
  return scale_m > 0 ? 1.0 - std::clamp(lead_m / scale_m, 0.0, 1.0) : 1.0;
}

/// The pad rule on a flat face, from the cells a finger meets first along its length: `front`
/// holds, per column of cells along the finger, its position u (tool x) and how near the finger
/// its nearest cell stands. A face a few degrees off the finger's length is a staircase of 5 mm
/// steps whose treads tie the tip (or root) with the pad; the line through the steps does not.
/// Flat when a line fits the steps about as well as a parabola does (a staircase leaves about
/// res / sqrt 12 either way; a 35 - 40 mm radius over the finger's 47 mm leaves twice that about
/// a line and the staircase's about a parabola). Empty when the face is not flat or the pad
/// meets none of it.
struct FaceLine {
  double pad_lead_m, off_pad_lead_m;  ///< The line's nearest point on and off the pad.
};
std::optional<FaceLine> flatFaceLine(const std::vector<std::pair<double, double>>& front,
                                     double pad_centre_m, double pad_half_m, double res) {
  constexpr double kLineOverParabola = 1.3, kFloorCells = 0.1, kMaxCells = 0.5;
  if (front.size() < 4) return std::nullopt;
  // Least squares with u about the pad's centre: a line (2 terms) and a parabola (3).
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const auto& [u, lead] : front) {
    const double x = u - pad_centre_m;
    const Vec3 phi(1.0, x, x * x);
    a += phi * phi.transpose(), rhs += phi * lead;
  }
  const Eigen::Vector2d line = a.topLeftCorner<2, 2>().ldlt().solve(rhs.head<2>());
  const Vec3 parabola = a.ldlt().solve(rhs);
  double ss_line = 0.0, ss_parabola = 0.0, on_pad = -kInf, off_pad = -kInf;
  for (const auto& [u, lead] : front) {
    const double x = u - pad_centre_m, fit = line(0) + line(1) * x;
    ss_line += (lead - fit) * (lead - fit);
    const double q = parabola(0) + parabola(1) * x + parabola(2) * x * x;
    ss_parabola += (lead - q) * (lead - q);
    double& nearest = std::abs(x) <= pad_half_m ? on_pad : off_pad;
    nearest = std::max(nearest, fit);
  }
  const double n = static_cast<double>(front.size());
  const double rms_line = std::sqrt(ss_line / n), rms_parabola = std::sqrt(ss_parabola / n);
  const bool flat = rms_line <= kLineOverParabola * rms_parabola + kFloorCells * res &&
                    rms_line < kMaxCells * res;
  if (!flat || !std::isfinite(on_pad)) return std::nullopt;
  return FaceLine{on_pad, off_pad};
}

}  // namespace

void SurfacePlannerOptions::bind(ParamBinder& b) {
  b.real("collision_min_p", collision_min_p, "", 0.0, 1.0,
         "Cells with occupancy p at or above this block the gripper (0.5: every cell of "
         "the cloud, like the motion checker)");
  b.real("hypothesis_inset_m", hypothesis_inset_m, "m", 0.0, 0.05,
         "A side grasp's palm may reach this far past the face of a blocking cell fainter "
         "than firm_min_p that stands under a firm one (a prior's column hung from a seen "
         "part, up to a cell wider than that part); 0: every blocking cell stops it at its "
         "face. The motion checker must allow as much (ompl_fcl's palm_inset_m)");
  b.boolean("palm_outside_pads_inset", palm_outside_pads_inset,
            "A side grasp's palm above and below the fingers may reach hypothesis_inset_m into "
            "every blocking cell, firm ones too (a lid's rim cells over the glass it holds)");
  b.real("firm_min_p", firm_min_p, "", 0.5, 1.0,
         "Blocking cells at least this sure (two Kinect hits: 0.845) stop the palm at their "
         "face; fainter ones under a firm one stop a side grasp's palm hypothesis_inset_m inside "
         "it");
  b.real("sensed_min_p", sensed_min_p, "", 0.5, 1.0,
         "Cells with p at least this are sensed: the pad rule and the friction cone are "
         "checked on them; a finger meeting only hypothesised cells is left to the probes");
  b.choice("sensed_cells", sensed_needs_provenance, {{"p", false}, {"provenance", true}},
           "What makes a cell sensed: p at least sensed_min_p, or that and a sensor's "
           "sighting (the cloud's provenance; a prior raises cells near the surface it "
           "grows from to that surface's p)");
  b.real("mu", mu, "", 0.01, 5.0,
         "Pad friction coefficient; contacts need their normal within atan(mu) of the "
         "closing axis");
  b.real("friction_margin_deg", friction_margin_deg, "deg", 0.0, 45.0,
         "Contacts must lie this far inside the friction cone (normals from cells are "
         "estimates)");
  b.real("pad_tolerance_m", pad_tolerance_m, "m", 0.0, 0.02,
         "A finger's first touch may be at most this much nearer than its pad's");
  b.boolean("flat_face_fit", flat_face_fit,
            "A sensed contact on a flat face takes the pad rule from the line through the cells "
            "the finger meets first along its length, not from the cells: a face a few degrees "
            "off the finger is a staircase of cells whose steps tie its tip with its pad");
  b.real("finger_clearance_m", finger_clearance_m, "m", 0.0, 0.05,
         "Each finger opens this far beyond the segment it holds, within the gripper's "
         "range");
  b.real("hypothesis_clearance_m", hypothesis_clearance_m, "m", 0.0, 0.05,
         "Each finger opens this far beyond a segment whose end the camera did not see (its "
         "width is the hypothesis's), within the gripper's range");
  b.real("hypothesis_margin_m", hypothesis_margin_m, "m", 0.0, 0.05,
         "A hypothesised contact's pad margin is measured on the hypothesis's cells, falling "
         "to 0 where a finger meets them this much nearer than its pad, and counts as far as "
         "the map is sure of them ((p - 0.5) / 0.5; the rest is 0.5); 0: always 0.5");
  b.real("confirmed_palm_entry_m", confirmed_palm_entry_m, "m", 0.0, 1.0,
         "With both contacts on sensed cells, a side grasp's palm may reach at most this far "
         "into the believed cells (any p above 0.5) between the fingers: what the pads hold on "
         "both sides is one object, and the faint cells between are likely its body");
  b.real("top_tip_below_sensed_m", top_tip_below_sensed_m, "m", -1.0, 1.0,
         "A top grasp on a segment partly sensed reaches with its fingertips at most this far "
         "past the deepest cell of it a sensor saw (what lies below is unseen and may be "
         "wider); negative: no bound");
  b.real("yaw_step_deg", yaw_step_deg, "deg", 1.0, 90.0,
         "Spacing of the approach yaws of side grasps and the closing yaws of top grasps "
         "(world-aligned, plus the outline's axes)");
  b.real("side_height_step_m", side_height_step_m, "m", 0.002, 0.2,
         "Spacing of the heights of side grasps");
  b.real("top_lateral_step_m", top_lateral_step_m, "m", 0.002, 0.2,
         "Spacing of top grasps across the closing axis");
  b.real("depth_step_m", depth_step_m, "m", 0.001, 0.05,
         "Spacing of the depths tried behind the deepest free one");
  b.integer("depth_steps", depth_steps, 0, 20,
            "Depths tried behind the deepest free one along each approach");
  b.real("table_clearance_m", table_clearance_m, "m", -0.1, 0.5,
         "Least height above the table of every corner of the palm and fingers");
  b.real("normal_radius_m", normal_radius_m, "m", 0.003, 0.1,
         "Neighbourhood radius of the normal estimation (PCL)");
  b.real("min_planarity", min_planarity, "", 0.0, 1.0,
         "Contact normals only from cells whose neighbourhood is a sheet ((l1 - l0) / l2 "
         "of its covariance at least this; a rod a cell thick is a line)");
  b.real("weight_friction", weight_friction, "", 0.0, 100.0,
         "Weight of the friction term (1 - worst normal angle / usable cone)");
  b.real("weight_coverage", weight_coverage, "", 0.0, 100.0,
         "Weight of the pad coverage (fraction of the weaker pad's area on the surface)");
  b.real("weight_pad_margin", weight_pad_margin, "", 0.0, 100.0,
         "Weight of the pad margin (1 - how much nearer than the pad the first touch "
         "is / pad_tolerance_m)");
  b.real("weight_clearance", weight_clearance, "", 0.0, 100.0,
         "Weight of the room each finger has beside the held segment");
  b.real("weight_height", weight_height, "", 0.0, 100.0,
         "Weight of holding the object near its middle height");
  b.real("weight_certainty", weight_certainty, "", 0.0, 100.0,
         "Weight of the weaker contact's occupancy (mean p of the cells its pad meets, "
         "0 at p = 0.5, 1 at p = 1): contacts the camera saw before hypothesised ones");
  b.real("weight_centring", weight_centring, "", 0.0, 100.0,
         "Weight of centring: a side grasp's grasp point over the middle of the cells it "
         "holds along the approach (a round object is widest there), a top or rim grasp's "
         "over the middle of the cloud across its closing axis (cells weighted by p - 0.5)");
  b.choice("top_centring", centre_top_on_held, {{"cloud", false}, {"held", true}},
           "What a top grasp's centring term puts it over across its closing axis: the whole "
           "cloud's middle, or the middle of the part between its fingers within a finger's "
           "length of that part's top");
  b.real("outline_min_p", outline_min_p, "", 0.0, 1.0,
         "Cells with p at least this give the outline's axes (two Kinect hits: 0.845)");
  b.real("min_thickness_m", min_thickness_m, "m", 0.0, 0.1,
         "Clouds thinner than this (standard deviation; flat or linear) give no "
         "candidate");
  b.integer("min_cluster_points", min_cluster_points, 4, 1e9,
            "Clouds with fewer points give no candidate");
  b.real("distinct_distance_m", distinct_distance_m, "m", 0.0, 1.0,
         "A candidate whose tool lies this close to a better one's...");
  b.real("distinct_angle_deg", distinct_angle_deg, "deg", 0.0, 180.0,
         "...with approach and closing axis within this angle of it is not returned");
  b.integer("max_candidates", max_candidates, 1, 10000, "Candidates returned, best first");
}

ParamSchema SurfacePlannerOptions::schema() {
  return schemaOf<SurfacePlannerOptions>();
}

SurfaceGraspPlanner::SurfaceGraspPlanner(const ParamSet& params)
    : options_(pretouch::fromParams<SurfacePlannerOptions>(params)) {}
SurfaceGraspPlanner::~SurfaceGraspPlanner() = default;

GraspCandidates SurfaceGraspPlanner::plan(const ProbabilisticCloud& cloud, const GripperModel& g,
                                          const TablePlane& table) const {
  return plan(cloud, g, table, nullptr);
}

GraspCandidates SurfaceGraspPlanner::plan(const ProbabilisticCloud& cloud, const GripperModel& g,
                                          const TablePlane& table, SurfacePlanStats* stats) const {
  const SurfacePlannerOptions& o = options_;
  checkCloud(cloud, kWho);
  checkGripper(g, kWho);
  tableNormal(table, kWho);
  SurfacePlanStats local;
  SurfacePlanStats& st = stats ? *stats : local;
  st = SurfacePlanStats{};
  GraspCandidates out;
  if (cloud.size() < std::max<std::size_t>(o.min_cluster_points, 4)) return out;

  // The box frame: z up from the table (z = 0 on it), x along the outline's major axis.
  ClusterBoxOptions bo;
  bo.axes = ClusterBoxOptions::Axes::outline;
  bo.outline_min_p = o.outline_min_p;
  bo.min_thickness_m = o.min_thickness_m;
  bo.min_points = o.min_cluster_points;
  bo.trim_fraction = 0.0;
  std::vector<Vec3> coords;
  const ClusterBox box = computeClusterBox(cloud, table, bo, &coords);
  if (!box.valid) return out;
  const double res = cloud.resolution_m;
  const std::size_t n = coords.size();
  // `seen_by_sensor`: sensed, and where the cloud knows it, by a sensor rather than a prior raising
  // a cell next to a seen one (what a top grasp's fingertips stay above).
  std::vector<char> blocking(n), sensed(n), seen_by_sensor(n);
  double z_top = -kInf;
  for (std::size_t i = 0; i < n; ++i) {
    const bool sure = cloud.points[i].p >= o.sensed_min_p;
    const bool by_sensor = !cloud.provenance || cloud.points[i].sensed;
    sensed[i] = sure && (!o.sensed_needs_provenance || by_sensor);
    seen_by_sensor[i] = sure && by_sensor;
    z_top = std::max(z_top, coords[i].z());
  }
  z_top += 0.5 * res;
  // A blocking cell fainter than firm_min_p under a firm one is a column a prior hung from a
  // seen part (the transparency prior's, under a lid): it stands where the seen part's cells
  // stand, up to a cell wider than the part, and a side grasp's palm may reach into it by
  // hypothesis_inset_m. Any other blocking cell stops the palm at its face: a faint cell the
  // transparency prior raised over a shadow lies where the glass may well be. Columns are the
  // world's (x, y): the map's cells are world-aligned and the table level.
  std::map<std::pair<long, long>, double> firm_top;
  auto columnOf = [&](const Vec3& x) {
    return std::make_pair(std::lround(std::floor(x.x() / res)),
                          std::lround(std::floor(x.y() / res)));
  };
  for (std::size_t i = 0; i < n; ++i)
    if (cloud.points[i].p >= o.firm_min_p) {
      const Vec3& x = cloud.points[i].position_m;
      auto [it, inserted] = firm_top.emplace(columnOf(x), x.z());
      if (!inserted) it->second = std::max(it->second, x.z());
    }
  for (std::size_t i = 0; i < n; ++i) {
    const ProbabilisticPoint& pt = cloud.points[i];
    if (pt.p < o.collision_min_p) continue;
    const auto it = pt.p < o.firm_min_p ? firm_top.find(columnOf(pt.position_m)) : firm_top.end();
    blocking[i] =
        it != firm_top.end() && it->second > pt.position_m.z() ? kBlocksUnderFirm : kBlocksAtFace;
  }

  auto t0 = Clock::now();
  const std::vector<LocalPlane> planes = estimateLocalPlanes(coords, o.normal_radius_m);
  st.normals_s = secondsSince(t0);
  t0 = Clock::now();

  const Eigen::Matrix3d world_R_box = box.world_T_box.linear();
  const double box_yaw = std::atan2(world_R_box(1, 0), world_R_box(0, 0));
  // Yaws in the box frame: world-aligned steps (the cells' cubes are world-aligned, so these
  // see the thinnest cell walls) and the outline's own axes (flat faces of boxes).
  // Top grasps closing along c and along -c are the same grasp with the fingers swapped, so
  // their yaws span half a turn.
  std::vector<double> side_yaws, top_yaws;
  const double step = o.yaw_step_deg * M_PI / 180.0;
  for (double a = 0.0; a < 2.0 * M_PI - 1e-9; a += step) {
    side_yaws.push_back(a - box_yaw);
    if (a < M_PI - 1e-9) top_yaws.push_back(a - box_yaw);
  }
  for (int k = 0; k < 4; ++k) side_yaws.push_back(0.5 * M_PI * k);
  for (int k = 0; k < 2; ++k) top_yaws.push_back(0.5 * M_PI * k);

  const double tp = g.tool_point_x_m, fs = g.finger_start_x_m, fe = g.finger_end_x_m;
  const double fh = g.finger_height_m, ft = g.finger_thickness_m;
  const double cone = std::atan(o.mu) - o.friction_margin_deg * M_PI / 180.0;
  if (cone <= 0.0) return out;
  std::vector<GraspCandidate> found;

  auto orientation = [&](const Vec3& a, const Vec3& c, bool top) {
    Eigen::Matrix3d R;
    R.col(0) = a, R.col(1) = c, R.col(2) = a.cross(c);
    const OrientedCloud oc(R, world_R_box, coords, blocking, res, o.hypothesis_inset_m);
    ++st.orientations;
    const Vec3 h = oc.half();

    // Lowest gripper corner above the table, as a + b * u of the grasp point's u (box frame z
    // is the height above the table).
    auto lowest = [&](const Pose3& p, double* slope) {
      double m = kInf;
      for (const Box& b0 : gripperBoxes(g, p.opening))
        for (int k = 0; k < 8; ++k) {
          const Vec3 corner((k & 1) ? b0.max_m.x() : b0.min_m.x(),
                            (k & 2) ? b0.max_m.y() : b0.min_m.y(),
                            (k & 4) ? b0.max_m.z() : b0.min_m.z());
          const Vec3 local(corner.x() - tp, p.v + corner.y(), p.w + corner.z());
          m = std::min(m, (R * local).z());
        }
      *slope = a.z();
      return m;
    };

    // The palm as the sweep checks it. Only a side grasp's palm enters the faint cells under
    // firm ones (kInsetUnderFirm): a finger meeting one is where the probes look, and they must
    // start clear of it; a top grasp's palm comes down on what the camera saw least, the top of
    // a glass. With palm_outside_pads_inset the palm above and below the fingers' height enters
    // every cell as far (kInsetAll).
    struct Part {
      Box box;
      int mode;
    };
    std::array<Part, 3> palm{};
    std::size_t palm_parts = 1;
    palm[0] = {g.palm, top ? kInsetNone : kInsetUnderFirm};
    if (!top && o.palm_outside_pads_inset) {
      const GripperModel::PalmBands bands = g.palmBands();
      palm = {Part{bands.beside, kInsetUnderFirm}, Part{bands.above, kInsetAll},
              Part{bands.below, kInsetAll}};
      palm_parts = 3;
    }

    // The deepest u of the grasp point at which the palm and both fingers, swept in from far
    // back along the approach, are still clear of every blocking cell and of the table.
    auto deepestFree = [&](const Pose3& p) {
      double best = kInf;
      const std::array<Box, 3> boxes = gripperBoxes(g, p.opening);
      // How far the grasp point may go before box `b` meets a cell it may not enter.
      auto stop = [&](const Box& b, int mode) {
        return oc.firstBlockingU(p.v + b.min_m.y(), p.v + b.max_m.y(), p.w + b.min_m.z(),
                                 p.w + b.max_m.z(), mode) -
               (b.max_m.x() - tp) - 1e-4;
      };
      for (std::size_t k = 0; k < palm_parts; ++k)
        best = std::min(best, stop(palm[k].box, palm[k].mode));
      for (std::size_t k = 1; k < boxes.size(); ++k)
        best = std::min(best, stop(boxes[k], kInsetNone));
      double slope = 0.0;
      const double m = lowest(p, &slope);
      if (slope < -1e-9)
        best = std::min(best, (m - o.table_clearance_m) / -slope);
      else if (m < o.table_clearance_m)
        return -kInf;
      return best;
    };

    // Where a side grasp's palm front stands along the approach, for the grasp point at u.
    auto palmFront = [&](double u) { return u - tp + g.palm.max_m.x(); };
    // Where the first believed cell (any p above 0.5) begins in front of the palm, between the
    // fingers' inner faces.
    auto firstBelievedBetweenFingers = [&](const Pose3& p) {
      double first = kInf;
      oc.forEach(p.v - 0.5 * p.opening, p.v + 0.5 * p.opening, p.w + g.palm.min_m.z() - h.z(),
                 p.w + g.palm.max_m.z() + h.z(),
                 [&](int i) { first = std::min(first, oc.q(i).x() - h.x()); });
      return first;
    };

    // The judge's contact model on the cells: each finger closes until its box meets the first
    // cell; the pad must meet the surface within the tolerance of that first touch.
    struct Lead {
      int i;
      double lead;
      bool pad, sensed;
    };
    // Reused by every touch of this orientation (thousands): allocating them per touch cost
    // more than filling them.
    std::vector<Lead> leads;
    std::vector<char> covered;
    std::vector<std::pair<double, double>> front;
    auto touch = [&](const Pose3& p, Finger f) {
      FingerTouch t;
      const double sign = f == Finger::left ? 1.0 : -1.0;
      const double u_root = p.u - tp;
      leads.clear();
      oc.forEach(p.v - 0.5 * p.opening, p.v + 0.5 * p.opening, p.w - 0.5 * fh - h.z(),
                 p.w + 0.5 * fh + h.z(), [&](int i) {
                   const Vec3& x = oc.q(i);
                   const double ur = x.x() - u_root;
                   if (ur < fs - h.x() || ur > fe + h.x()) return;
                   // Where the surface is along v at this cell: its local plane, kept within
                   // the cell (a solid cloud's neighbourhood centroid lies inside the object).
                   double vs = x.y() + sign * h.y();
                   const LocalPlane& lp = planes[static_cast<std::size_t>(i)];
                   if (lp.valid) {
                     const Vec3 nq = R.transpose() * lp.normal, cq = R.transpose() * lp.centroid;
                     if (std::abs(nq.y()) > 0.35) {
                       const double on_plane =
                           cq.y() -
                           (nq.x() * (x.x() - cq.x()) + nq.z() * (x.z() - cq.z())) / nq.y();
                       vs = std::clamp(on_plane, x.y() - h.y(), x.y() + h.y());
                     }
                   }
                   const bool pad = std::abs(ur - g.pad_centre_x_m) <= 0.5 * g.pad_length_m &&
                                    std::abs(x.z() - p.w) <= 0.5 * g.pad_height_m;
                   leads.push_back({i, sign * vs, pad, sensed[static_cast<std::size_t>(i)] != 0});
                 });
      if (leads.empty()) return t;
      t.touched = true;
      // Sensed cells are the evidence; a hypothesis (the occlusion prior's smear behind a face)
      // says where something may be, not its shape. So a sensed cell the finger would meet off
      // its pad before the pad meets anything fails the grasp, a hypothesised one never does;
      // and where the pad meets the hypothesis first, the contact is left to the stability
      // metric and the probes (its normal is unknown until then).
      double first_sensed = -kInf, first_pad_sensed = -kInf, first_pad_any = -kInf;
      for (const Lead& l : leads) {
        if (l.sensed) first_sensed = std::max(first_sensed, l.lead);
        if (l.pad) first_pad_any = std::max(first_pad_any, l.lead);
        if (l.pad && l.sensed) first_pad_sensed = std::max(first_pad_sensed, l.lead);
        t.first_any = std::max(t.first_any, l.lead);
      }
      if (!std::isfinite(first_pad_any)) return t;
      t.hypothesised = first_pad_sensed < first_pad_any - o.pad_tolerance_m;
      t.first = std::isfinite(first_sensed) ? first_sensed : first_pad_any;
      t.first_pad = t.hypothesised ? first_pad_any : first_pad_sensed;
      t.pad = t.first - first_pad_any <= o.pad_tolerance_m;
      auto evidence = [&](const Lead& l) { return t.hypothesised || l.sensed; };
      // The contact: the leading pad cells (a flat face ties many). The pad may meet any of them
      // first, so the worst of their normals counts; the one nearest the pad centre is the point.
      double worst = -1.0;
      double best_d = kInf, p_sum = 0.0;
      int p_n = 0;
      const int cu = std::max(1, static_cast<int>(std::round(g.pad_length_m / res)));
      const int cw = std::max(1, static_cast<int>(std::round(g.pad_height_m / res)));
      covered.assign(static_cast<std::size_t>(cu * cw), 0);
      for (const Lead& l : leads) {
        if (!l.pad || !evidence(l)) continue;
        const Vec3& x = oc.q(l.i);
        const double ur = x.x() - u_root - g.pad_centre_x_m, wr = x.z() - p.w;
        if (l.lead >= t.first_pad - 0.5 * res) {
          const LocalPlane& lp = planes[static_cast<std::size_t>(l.i)];
          if (lp.valid && lp.planarity >= o.min_planarity) {
            const Vec3 nq = R.transpose() * lp.normal;
            worst = std::max(worst, std::acos(std::clamp(std::abs(nq.y()), 0.0, 1.0)));
          }
          const double d = std::hypot(ur, wr);
          if (d < best_d) best_d = d, t.contact = l.i;
          p_sum += cloud.points[static_cast<std::size_t>(l.i)].p;
          ++p_n;
        }
        if (l.lead >= t.first_pad - o.pad_tolerance_m - 0.5 * res) {
          const int iu = std::clamp(
              static_cast<int>(std::floor((ur + 0.5 * g.pad_length_m) / g.pad_length_m * cu)), 0,
              cu - 1);
          const int iw = std::clamp(
              static_cast<int>(std::floor((wr + 0.5 * g.pad_height_m) / g.pad_height_m * cw)), 0,
              cw - 1);
          covered[static_cast<std::size_t>(iu * cw + iw)] = 1;
        }
      }
      t.angle_rad = worst >= 0.0 ? worst : 0.5 * M_PI;
      // On a flat face the line through the cells' steps says which part of the finger meets it
      // first. A hypothesis's cells are not a face the camera saw: left to the probes.
      if (o.flat_face_fit && !t.hypothesised) {
        // Per column of cells along the finger (its centre u), the nearest lead.
        front.clear();
        for (const Lead& l : leads)
          if (evidence(l))
            front.emplace_back((std::floor((oc.q(l.i).x() - u_root) / res) + 0.5) * res, l.lead);
        std::sort(front.begin(), front.end());
        std::size_t columns = 0;
        for (const auto& [u, lead] : front)
          if (columns > 0 && front[columns - 1].first == u)
            front[columns - 1].second = lead;  // sorted: the last of a column is its nearest
          else
            front[columns++] = {u, lead};
        front.resize(columns);
        if (const auto face = flatFaceLine(front, g.pad_centre_x_m, 0.5 * g.pad_length_m, res))
          t.pad = face->off_pad_lead_m - face->pad_lead_m <= o.pad_tolerance_m;
      }
      t.p = p_n > 0 ? p_sum / p_n : 0.0;
      t.coverage = static_cast<double>(std::count(covered.begin(), covered.end(), 1)) /
                   static_cast<double>(covered.size());
      return t;
    };

    // The cloud across the closing axis of a top grasp: its extent, and its middle weighted by
    // how sure the map is of each cell (a hypothesis smeared behind a seen face counts little).
    double w_lo = kInf, w_hi = -kInf, w_sum = 0.0, w_weight = 0.0;
    for (std::size_t i = 0; i < oc.size(); ++i) {
      const double wi = oc.q(static_cast<int>(i)).z();
      const double sure = middleWeight(cloud.points[i].p);
      w_lo = std::min(w_lo, wi), w_hi = std::max(w_hi, wi);
      w_sum += sure * wi, w_weight += sure;
    }
    const double w_mid = w_sum / w_weight, w_half = std::max(res, 0.5 * (w_hi - w_lo));

    // Lateral positions (w): heights for side grasps, offsets across the closing axis for top
    // grasps.
    std::vector<double> ws;
    if (!top) {
      double slope = 0.0;
      const double low = lowest(Pose3{0, 0, 0, g.max_opening_m}, &slope);
      const double w_min = o.table_clearance_m - low + 1e-4;
      for (double w = w_min; w <= z_top - 0.25 * fh; w += o.side_height_step_m) ws.push_back(w);
    } else {
      for (double w = w_lo; w <= w_hi + 1e-9; w += o.top_lateral_step_m) ws.push_back(w);
    }

    for (const double w : ws) {
      // The cells the fingers would pass along: the band of the finger's height, from the first
      // cell along the approach to a finger's length beyond it.
      double u_first = kInf;
      std::vector<int> band;
      oc.forEach(-kInf, kInf, w - 0.5 * fh - h.z(), w + 0.5 * fh + h.z(), [&](int i) {
        band.push_back(i);
        u_first = std::min(u_first, oc.q(i).x());
      });
      if (band.empty()) continue;
      // Two reaches: a finger's length (what the fingers pass along when the palm stops at the
      // first cell) and half of it, so that a part standing out in front (a handle) is not merged
      // with what lies behind it, out of the fingers' reach once the palm meets the part.
      struct Span {
        double a, b, u;
        bool sensed, seen;
      };
      struct Run {
        double a, b;
        bool sensed_a, sensed_b;  ///< the cells that end the run are sensed
      };
      std::vector<std::pair<double, double>> tried;
      for (const double reach : {fe - fs + res, 0.5 * (fe - fs)}) {
        std::vector<Span> iv;
        for (int i : band) {
          const Vec3& x = oc.q(i);
          if (x.x() <= u_first + reach)
            iv.push_back({x.y() - h.y(), x.y() + h.y(), x.x(),
                          sensed[static_cast<std::size_t>(i)] != 0,
                          seen_by_sensor[static_cast<std::size_t>(i)] != 0});
        }
        std::sort(iv.begin(), iv.end(), [](const Span& l, const Span& r) { return l.a < r.a; });
        // Runs of cells along v; a gap a finger cannot enter belongs to the run around it.
        std::vector<Run> runs;
        for (const Span& r : iv)
          if (!runs.empty() && r.a < runs.back().b + ft + o.finger_clearance_m) {
            Run& last = runs.back();
            if (r.b > last.b)
              last.b = r.b, last.sensed_b = r.sensed;
            else if (r.b == last.b)
              last.sensed_b = last.sensed_b || r.sensed;
          } else {
            runs.push_back({r.a, r.b, r.sensed, r.sensed});
          }
        for (std::size_t i = 0; i < runs.size(); ++i)
          for (std::size_t j = i; j < runs.size(); ++j) {
            const double a0 = runs[i].a, b0 = runs[j].b, width = b0 - a0;
            // Where the camera did not see an end of the segment, its width is a guess: open
            // wider there, within the gripper's range. Not for a rim grasp: its finger inside
            // the container has the room the opening gives, whatever the wall's width.
            const bool whole = i == 0 && j + 1 == runs.size(), rim = top && !whole;
            const double clearance = (runs[i].sensed_a && runs[j].sensed_b) || rim
                                         ? o.finger_clearance_m
                                         : std::max(o.finger_clearance_m, o.hypothesis_clearance_m);
            if (width > g.max_opening_m - 0.002) break;
            bool seen = false;
            for (const auto& t : tried)
              seen = seen || (std::abs(t.first - a0) < 1e-3 && std::abs(t.second - b0) < 1e-3);
            if (seen) continue;
            tried.push_back({a0, b0});
            // The segment's cells along the approach, and the deepest of them a sensor saw.
            double u_lo = kInf, u_hi = -kInf, seen_hi = -kInf;
            for (const Span& r : iv)
              if (r.a >= a0 - 1e-9 && r.b <= b0 + 1e-9) {
                u_lo = std::min(u_lo, r.u), u_hi = std::max(u_hi, r.u);
                if (r.seen) seen_hi = std::max(seen_hi, r.u);
              }
            // Everything the band holds between the fingers, however far back it reaches: its
            // middle along the approach is where a round object is widest.
            double all_lo = kInf, all_hi = -kInf;
            for (int b : band) {
              const Vec3& x = oc.q(b);
              if (x.y() >= a0 && x.y() <= b0)
                all_lo = std::min(all_lo, x.x()), all_hi = std::max(all_hi, x.x());
            }
            // What a top grasp holds across its closing axis: the cells between its fingers
            // within a finger's length of the segment's top, wherever they lie across.
            double held_mid = w_mid, held_half = w_half;
            if (top && !rim && o.centre_top_on_held) {
              double lo = kInf, hi = -kInf, sum = 0.0, weight = 0.0;
              oc.forEach(a0, b0, -kInf, kInf, [&](int i) {
                const Vec3& x = oc.q(i);
                if (x.x() > u_lo + (fe - fs)) return;
                const double sure = middleWeight(cloud.points[static_cast<std::size_t>(i)].p);
                lo = std::min(lo, x.z()), hi = std::max(hi, x.z());
                sum += sure * x.z(), weight += sure;
              });
              if (weight > 0.0) held_mid = sum / weight, held_half = std::max(res, 0.5 * (hi - lo));
            }
            const double opening =
                std::clamp(width + 2.0 * clearance, g.min_opening_m, g.max_opening_m);
            ++st.segments;
            const char* family = !top ? "side" : (rim ? "rim" : "top");
            Pose3 p{0.0, 0.5 * (a0 + b0), w, opening};
            double deepest = deepestFree(p);
            if (!std::isfinite(deepest)) continue;
            if (top && !rim && o.top_tip_below_sensed_m >= 0.0 && std::isfinite(seen_hi))
              deepest = std::min(deepest, seen_hi + o.top_tip_below_sensed_m - (fe - tp));
            // Depths: the deepest free one and a few behind it, and the one that centres the pads
            // on the band's cells along the approach (the widest point of a round object).
            std::vector<double> us;
            for (int k = 0; k <= o.depth_steps; ++k) us.push_back(deepest - k * o.depth_step_m);
            const double centred = 0.5 * (u_lo + u_hi) + tp - g.pad_centre_x_m;
            if (centred < deepest) us.push_back(centred);
            double best_score = -kInf;
            GraspCandidate best;
            for (const double u : us) {
              p.u = u;
              ++st.poses;
              const FingerTouch L = touch(p, Finger::left), Rt = touch(p, Finger::right);
              if (!L.touched || !Rt.touched) {
                ++st.rejected_touch;
                continue;
              }
              if (!L.pad || !Rt.pad || L.contact < 0 || Rt.contact < 0) {
                ++st.rejected_pad;
                continue;
              }
              if (!top && !L.hypothesised && !Rt.hypothesised &&
                  palmFront(u) > firstBelievedBetweenFingers(p) + o.confirmed_palm_entry_m) {
                ++st.rejected_touch;
                continue;
              }
              // A hypothesised contact's normal and pad margin are unknown until a probe: it
              // is not refused on them. Its normal counts half. Its pad margin is the
              // hypothesis's own (where a finger would meet those cells first) as far as the map
              // is sure of them, and half otherwise: under a seen lid the hypothesis has the
              // jug's shape within a few millimetres, and a palm held 9 mm off by it leaves the
              // fingertips, not the pads, on the glass.
              auto fric = [&](const FingerTouch& t) {
                return t.hypothesised ? 0.5 : 1.0 - t.angle_rad / cone;
              };
              auto padMargin = [&](const FingerTouch& t) {
                if (t.hypothesised) {
                  if (!(o.hypothesis_margin_m > 0)) return 0.5;
                  const double sure = certainty(t.p);
                  return (1.0 - sure) * 0.5 +
                         sure * marginOver(t.first_any - t.first_pad, o.hypothesis_margin_m);
                }
                return marginOver(t.first - t.first_pad, o.pad_tolerance_m);
              };
              if ((!L.hypothesised && L.angle_rad > cone) ||
                  (!Rt.hypothesised && Rt.angle_rad > cone)) {
                ++st.rejected_friction;
                continue;
              }
              const double q_fric = std::min(fric(L), fric(Rt));
              const double q_cov = std::min(L.coverage, Rt.coverage);
              const double q_margin = std::min(padMargin(L), padMargin(Rt));
              const double slack = 0.5 * (opening - width);
              const double q_clear = o.finger_clearance_m > 0
                                         ? std::clamp(slack / o.finger_clearance_m, 0.0, 1.0)
                                         : 1.0;
              const Vec3 cl = R * oc.q(L.contact), cr = R * oc.q(Rt.contact);
              const double mid = 0.5 * z_top, hc = 0.5 * (cl.z() + cr.z());
              const double q_height = 1.0 - std::clamp(std::abs(hc - mid) / mid, 0.0, 1.0);
              // How sure the map is of the surface each pad meets: 0 at p = 0.5 (nothing known),
              // 1 at p = 1. A contact on the occlusion prior's smear far behind a face, where
              // the object may well not reach, ranks below one on cells the camera saw.
              const double q_cert = certainty(std::min(L.p, Rt.p));
              const double half_depth = 0.5 * (all_hi - all_lo) + 0.5 * res;
              // Centring: a side grasp's grasp point over the middle of what it holds along the
              // approach, a top or rim grasp over the middle of the cloud across its closing axis
              // (a top grasp over that of the part it holds, with top_centring: held).
              const double q_centre =
                  top ? 1.0 - std::clamp(std::abs(w - held_mid) / held_half, 0.0, 1.0)
                      : 1.0 - std::clamp(std::abs(u - 0.5 * (all_lo + all_hi)) / half_depth, 0.0,
                                         1.0);
              const double wsum = o.weight_friction + o.weight_coverage + o.weight_pad_margin +
                                  o.weight_clearance + o.weight_height + o.weight_certainty +
                                  o.weight_centring;
              const double score =
                  wsum > 0 ? (o.weight_friction * q_fric + o.weight_coverage * q_cov +
                              o.weight_pad_margin * q_margin + o.weight_clearance * q_clear +
                              o.weight_height * q_height + o.weight_certainty * q_cert +
                              o.weight_centring * q_centre) /
                                 wsum
                           : 0.0;
              ++st.valid;
              if (score <= best_score) continue;
              best_score = score;
              Pose box_T_tool = Pose::Identity();
              box_T_tool.linear() = R;
              box_T_tool.translation() = R * Vec3(u - tp, p.v, p.w);
              const Pose world_T_tool = box.world_T_box * box_T_tool;
              best = makeCandidate(world_T_tool, g, opening, score, family,
                                   {box.world_T_box * cl, box.world_T_box * cr});
            }
            if (std::isfinite(best_score)) found.push_back(best);
          }
      }
    }
  };

  for (const double y : side_yaws) {
    const Vec3 a(std::cos(y), std::sin(y), 0.0);
    orientation(a, Vec3::UnitZ().cross(a), false);
  }
  for (const double y : top_yaws)
    orientation(-Vec3::UnitZ(), Vec3(std::cos(y), std::sin(y), 0.0), true);
  // Best first, and no two alike: the loop tries candidates in order and passes over one whose
  // approach is blocked or whose weak contact cannot be probed; its near twins (the next yaw
  // step, a depth 5 mm back) would be passed over for the same reason.
  rankCandidates(found, found.size());
  GraspCandidates distinct;
  const double cos_alike = std::cos(o.distinct_angle_deg * M_PI / 180.0);
  for (const GraspCandidate& c : found) {
    if (distinct.size() >= o.max_candidates) break;
    bool alike = false;
    for (const GraspCandidate& d : distinct)
      alike = alike || ((c.world_T_tool.translation() - d.world_T_tool.translation()).norm() <
                            o.distinct_distance_m &&
                        c.approach_dir.dot(d.approach_dir) > cos_alike &&
                        std::abs(c.closing_axis.dot(d.closing_axis)) > cos_alike);
    if (!alike) distinct.push_back(c);
  }
  found.swap(distinct);
  st.search_s = secondsSince(t0);
  return found;
}

}  // namespace pretouch::planning
