#include "pretouch/engine/probe_planner.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace pretouch {
namespace {

std::string mmText(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", 1e3 * m);
  return b;
}

/// Sets a motion checker's obstacle threshold for a scope.
class ThresholdScope {
 public:
  ThresholdScope(MotionChecker& m, double min_p) : m_(m), saved_(m.obstacleThreshold()) {
    m_.setObstacleThreshold(min_p);
  }
  ~ThresholdScope() { m_.setObstacleThreshold(saved_); }
  double saved() const { return saved_; }

 private:
  MotionChecker& m_;
  double saved_;
};

}  // namespace

ProbePlanner::ProbePlanner(const LoopConfig& loop, const GripperModel& gripper, double resolution_m,
                           const Vec3& up)
    : loop_(loop), gripper_(gripper), resolution_m_(resolution_m), up_(up.normalized()) {}

FaceContact ProbePlanner::faceContact(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                                      double other_sign, double travel_m) const {
  const Vec3 o = world_T_sensor.translation();
  const Eigen::Matrix3d R = world_T_sensor.linear();
  const double cell = resolution_m_, t = gripper_.finger_thickness_m;
  const double half_y = 0.5 * gripper_.finger_height_m + 0.5 * cell;
  FaceContact out{travel_m + cell, travel_m + cell, 0.0};
  std::vector<Vec3> own;  // sensor frame
  for (const auto& p : cloud.points) {
    const Vec3 v = R.transpose() * (p.position_m - o);
    if (v.z() < -cell || v.z() > travel_m + cell || std::abs(v.y()) > half_y) continue;
    const double x = other_sign * v.x();  // positive toward the other finger
    if (std::abs(x) <= 0.5 * t + 0.5 * cell) {
      own.push_back(v);
      out.own_first_m = std::min(out.own_first_m, v.z());
    } else if (x > 0.0 && x <= 1.5 * t + 0.5 * cell) {
      out.other_first_m = std::min(out.other_first_m, v.z());
    }
  }
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const Vec3& v : own)
    if (v.z() < out.own_first_m + 0.5 * cell) sum += v, ++n;
  if (n > 0) out.lateral_m = sum.y() / n, out.across_m = sum.x() / n;
  return out;
}

Vec3 ProbePlanner::firstTouch(const GraspCandidate& g, Finger f,
                              const ProbabilisticCloud& cloud) const {
  const Pose tool_T_world = g.world_T_tool.inverse();
  const Box sweep = gripper_.closingRegion(g.opening_m);
  const double sign = f == Finger::left ? 1.0 : -1.0, tie = 0.25 * resolution_m_;
  double best = -std::numeric_limits<double>::infinity(), best_d = best;
  Vec3 out = g.contacts_world[f == Finger::left ? 0 : 1];
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& p : cloud.points) {
      const Vec3 q = tool_T_world * p.position_m;
      if (!sweep.contains(q)) continue;
      const double y = sign * q.y();
      if (pass == 0) {
        best = std::max(best, y);
      } else if (y >= best - tie) {
        const double d = -std::hypot(q.x() - gripper_.pad_centre_x_m, q.z());
        if (d > best_d) best_d = d, out = p.position_m;
      }
    }
  return out;
}

bool ProbePlanner::sensedCellOnAxis(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                                    double blocked_m) const {
  const Vec3 o = world_T_sensor.translation();
  const Eigen::Matrix3d R = world_T_sensor.linear();
  const double cell = resolution_m_;
  for (const auto& p : cloud.points) {
    if (p.p < loop_.probe_obstacle_min_p) continue;
    const Vec3 v = R.transpose() * (p.position_m - o);
    if (v.z() > blocked_m - cell && v.z() < blocked_m + 2 * cell &&
        std::hypot(v.x(), v.y()) <= 0.75 * cell)
      return true;
  }
  return false;
}

std::vector<ProbePlan> ProbePlanner::aimings(const GraspCandidate& g, Finger f,
                                             const FingerStability& fs,
                                             const ProbabilisticCloud& cloud) const {
  const Eigen::Matrix3d R = g.world_T_tool.linear();
  const Vec3 dir = (R * GripperModel::closingDirection(f)).normalized();
  using Target = LoopConfig::ProbeTarget;
  const Vec3 target = loop_.probe_target == Target::knn_centroid ? fs.contact_centroid_m
                      : loop_.probe_target == Target::contact
                          ? g.contacts_world[f == Finger::left ? 0 : 1]
                          : firstTouch(g, f, cloud);
  // The closed fingers side by side across the line of travel: along the table normal (the other
  // finger above or below the probing one) or across it (beside it, the palm lying flat). Stacked
  // along the normal the palm's width stands upright, which near the table it cannot; beside each
  // other the other fingertip comes as near a flat face as the sensor does.
  Vec3 up = up_ - up_.dot(dir) * dir;
  if (up.norm() < 0.2) up = -g.approach_dir - (-g.approach_dir).dot(dir) * dir;
  up.normalize();
  const Vec3 across = dir.cross(up).normalized();
  // The left finger is on tool +y, the right on -y: seen from the probing finger's sensor
  // (sensor x = tool y), the other finger lies toward sensor -x (left probing) or +x (right).
  const double other_sign = f == Finger::left ? -1.0 : 1.0;
  // Stacked along the normal first: the fingertip's narrow side then lies across an upright
  // round object, whose surface falls away least over it, so the sensor's 4 mm range is reached
  // before the face's edge meets the glass. Of each pair, the other finger furthest behind the
  // believed surface first.
  std::vector<ProbePlan> out;
  for (const Vec3& axis : {up, across}) {
    ProbePlan pair[2];
    double margin[2];
    for (int k = 0; k < 2; ++k) {
      pair[k] = aimWith(f, dir, target, other_sign * (k == 0 ? axis : Vec3(-axis)), cloud);
      const FaceContact fc = faceContact(cloud, pair[k].motion.world_T_sensor_start, other_sign,
                                         pair[k].motion.travel_m);
      margin[k] = fc.other_first_m - fc.own_first_m;
    }
    const int first = margin[1] > margin[0] + 1e-9 ? 1 : 0;
    out.push_back(pair[first]);
    out.push_back(pair[1 - first]);
  }
  return out;
}

ProbePlan ProbePlanner::aim(const GraspCandidate& g, Finger f, const FingerStability& fs,
                            const ProbabilisticCloud& cloud) const {
  return aimings(g, f, fs, cloud).front();
}

ProbePlan ProbePlanner::aimWith(Finger f, const Vec3& dir, const Vec3& target, const Vec3& tool_y,
                                const ProbabilisticCloud& cloud) const {
  const double opening = gripper_.min_opening_m;
  const Pose tool_T_sensor = gripper_.toolTSensor(f, opening);
  const double start_dist = loop_.probe_backoff_m;
  const double travel = start_dist + loop_.probe_overshoot_m;
  const double other_sign = f == Finger::left ? -1.0 : 1.0;
  Pose world_T_tool = Pose::Identity();
  world_T_tool.linear().col(0) = dir;
  world_T_tool.linear().col(1) = tool_y;
  world_T_tool.linear().col(2) = dir.cross(tool_y);
  Pose world_T_sensor = world_T_tool * tool_T_sensor;
  // The sensor stays at the contact's height and moves across its face onto the middle of the
  // cells that face would meet first, so it is the first part of the gripper near the surface.
  Vec3 aim = target;
  for (int k = 0; k < 3; ++k) {  // the leading cells shift as the face moves across
    world_T_sensor.translation() = aim - start_dist * dir;
    const FaceContact fc = faceContact(cloud, world_T_sensor, other_sign, travel);
    aim += fc.lateral_m * world_T_sensor.linear().col(1) +
           fc.across_m * world_T_sensor.linear().col(0);
  }
  world_T_sensor.translation() = aim - start_dist * dir;
  ProbePlan plan;
  plan.ok = true;
  plan.world_T_tool = world_T_sensor * tool_T_sensor.inverse();
  plan.motion.finger = f;
  plan.motion.opening_m = opening;
  plan.motion.direction = dir;
  plan.motion.target_m = world_T_sensor.translation() + start_dist * dir;
  plan.motion.travel_m = travel;
  plan.motion.speed_m_per_s = loop_.probe_speed_m_per_s;
  plan.motion.world_T_sensor_start = world_T_sensor;
  return plan;
}

ProbePlan ProbePlanner::choose(const GraspCandidate& g, Finger f, const FingerStability& fs,
                               const ProbabilisticCloud& cloud,
                               const std::vector<ProbeMotion>& done, MotionChecker* motion,
                               const Pose& home) const {
  ProbePlan first;
  for (ProbePlan plan : aimings(g, f, fs, cloud)) {
    plan = unlessRepeated(plan, done);
    if (plan.repeat) return plan;  // every way aims at the same place
    if (plan.ok && motion) plan = clear(plan, *motion, home, cloud);
    // The first way that clears, not the one that travels furthest: every way stops half a cell
    // short of what its unsensed parts would meet, and one that travels further does so past
    // cells the others stopped at (on the glass scenes over 50 seeds that touched the object in
    // 8 to 13 trials of 50 instead of 2).
    if (plan.ok) return plan;
    if (first.why_not.empty()) first = plan;
  }
  return first;
}

ProbePlan ProbePlanner::unlessRepeated(ProbePlan plan, const std::vector<ProbeMotion>& done) const {
  if (!plan.ok) return plan;
  const double same_m = 1.5 * resolution_m_;
  for (const ProbeMotion& d : done)
    if ((d.target_m - plan.motion.target_m).norm() < same_m &&
        d.direction.dot(plan.motion.direction) > 0.95) {
      plan.ok = false;
      plan.repeat = true;
      plan.why_not = "already probed there (within " + mmText(same_m) + " mm)";
      return plan;
    }
  return plan;
}

ProbePlan ProbePlanner::clear(ProbePlan plan, MotionChecker& m, const Pose& home,
                              const ProbabilisticCloud& cloud) const {
  if (!plan.ok) return plan;
  const double opening = plan.motion.opening_m, start_dist = loop_.probe_backoff_m;
  const Vec3 dir = plan.motion.direction;
  // To the probe start the gripper keeps clear of hypothesised cells too.
  const MotionPlan path = m.planPath(home, plan.world_T_tool, opening);
  if (!path.found) {
    plan.ok = false;
    plan.why_not = "no free path to the probe start: " + path.reason;
    return plan;
  }
  // The probe is meant to enter cells that are only hypothesised: while it travels, only sensed
  // cells block. Travel as far as the gripper stays clear of those (the free extent, found by
  // bisection), and give up if that does not bring the sensor near the contact area.
  const ThresholdScope sensed_only(m, loop_.probe_obstacle_min_p);
  std::string seg;
  auto freeTo = [&](double d) {
    Pose end = plan.world_T_tool;
    end.translation() += d * dir;
    return m.segmentFree(plan.world_T_tool, end, opening, &seg);
  };
  double free_m = plan.motion.travel_m;
  if (!freeTo(free_m)) {
    double lo = 0.0, hi = free_m;
    for (int k = 0; k < 10; ++k) (freeTo(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
    // A sensed cell can stand up to a cell in front of the surface it saw (depth noise). When the
    // cell in the way lies on the sensor's axis, the sensor will report that surface before the
    // fingertip reaches it: go on into it by the allowance. Off the axis, another part of the
    // fingertip would meet it first: stop.
    if (sensedCellOnAxis(cloud, plan.motion.world_T_sensor_start, lo))
      free_m = std::min(free_m, lo + loop_.probe_sensed_allowance_m);
    else
      free_m = lo;
    plan.limited_by = "a sensed cell";
  }
  auto limit = [&](double d, const char* by) {
    if (d < free_m) free_m = d, plan.limited_by = by;
  };
  // Only the probing fingertip carries the sensor: the palm and the other finger must not reach
  // even a hypothesised cell (it may be glass), or they would touch unannounced. Half a cell more
  // than the cells' own extent: a cell's p says little about where in the cell the surface is.
  const Finger other = plan.motion.finger == Finger::left ? Finger::right : Finger::left;
  const Vec3 margin = Vec3::Constant(0.5 * resolution_m_);
  limit(sweepClearance(cloud, plan.world_T_tool,
                       Box{gripper_.palm.min_m - margin, gripper_.palm.max_m + margin}, dir,
                       sensed_only.saved()),
        "the palm at a hypothesised cell");
  const Box other_box = gripper_.fingerBox(other, opening);
  limit(sweepClearance(cloud, plan.world_T_tool,
                       Box{other_box.min_m - margin, other_box.max_m + margin}, dir,
                       sensed_only.saved()),
        "the other finger at a hypothesised cell");
  // The probing fingertip itself enters a hypothesised cell only where its sensor looks: on the
  // sensor's axis the sensor reports a surface there within its range before the face reaches
  // it, but a cell elsewhere under the face (glass beside the line of travel, a rim under the
  // face's edge while the sensor looks into the opening) would be met unannounced.
  ProbabilisticCloud off_axis;
  off_axis.resolution_m = cloud.resolution_m;
  const Pose sensor_T_world = plan.motion.world_T_sensor_start.inverse();
  const double face_min_p = std::max(sensed_only.saved(), loop_.probe_face_min_p);
  for (const auto& pt : cloud.points) {
    if (pt.p < face_min_p) continue;
    const Vec3 v = sensor_T_world * pt.position_m;
    if (std::hypot(v.x(), v.y()) > 0.75 * resolution_m_) off_axis.points.push_back(pt);
  }
  limit(sweepClearance(off_axis, plan.world_T_tool, gripper_.fingerBox(plan.motion.finger, opening),
                       dir, face_min_p),
        "a hypothesised cell off the sensor's axis");
  if (free_m < 0.5 * start_dist) {
    freeTo(plan.motion.travel_m);
    plan.ok = false;
    plan.why_not = "probe travel blocked after " + mmText(free_m) + " of " + mmText(start_dist) +
                   " mm: " + seg;
    return plan;
  }
  plan.motion.travel_m = free_m;
  return plan;
}

}  // namespace pretouch
