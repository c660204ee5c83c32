#include "grasp_judge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace pretouch::sim {

namespace {

// Ray distances within this of the nearest are the same first touch.
constexpr double kTouchTie_m = 1e-4;

std::string mm(double m) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << m * 1000.0 << " mm";
  return s.str();
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  Pose p = Pose::Identity();
  p.linear() =
      Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  p.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return p;
}

struct FingerContact {
  bool touched = false;   ///< The finger box met an object before reaching the middle.
  double travel_m = 0.0;  ///< How far the inner face moved inward.
  bool pad = false;
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::Zero();
  int object = -1;
  int body = -1;  ///< Of the contact point.
  /// Where on the finger the first touch was, in the finger's x (along the approach) and z, and
  /// how much nearer it was than the pad's (a finger touching off its pad says where).
  double first_x_m = 0.0, first_z_m = 0.0, pad_gap_m = 0.0;
  bool face_hit = false;  ///< A ray from the inner face met the object within reach.
  /// Every body of `object` the pad touches within the pad tolerance (what the pad would carry).
  std::vector<int> pad_bodies;
};

FingerContact closeFinger(const SimWorld& world, const GripperModel& g, const Pose& world_T_tool,
                          Finger f, double opening_m, const GraspJudgeParams& p) {
  FingerContact c;
  const double half = 0.5 * opening_m;
  double travel = 0.0;
  for (;; travel = std::min(half, travel + p.close_step_m)) {
    const Box box = g.fingerBox(f, opening_m - 2.0 * travel);
    if (world.boxHitObject(world_T_tool, box) >= 0) {
      c.touched = true;
      break;
    }
    if (travel >= half) break;
  }
  c.travel_m = travel;
  if (!c.touched) return c;
  // Rays from the inner face at the last free position, along the closing direction.
  const double start = std::max(0.0, travel - p.close_step_m);
  const double y_face = (half - start) * (f == Finger::left ? 1.0 : -1.0);
  const Vec3 dir = world_T_tool.linear() * GripperModel::closingDirection(f);
  const double reach = p.close_step_m + 2.0 * p.pad_tolerance_m + 1e-4;
  constexpr int kNx = 13, kNz = 7;
  double nearest = std::numeric_limits<double>::infinity(), nearest_pad = nearest;
  struct PadHit {
    double distance_m;
    int object, body;
  };
  std::vector<PadHit> pad_hits;
  struct FaceHit {
    double distance_m, x_m, z_m;
  };
  std::vector<FaceHit> face_hits;
  for (int i = 0; i < kNx; ++i)
    for (int k = 0; k < kNz; ++k) {
      const double x =
          g.finger_start_x_m + (g.finger_end_x_m - g.finger_start_x_m) * (i + 0.5) / kNx;
      const double z = g.finger_height_m * ((k + 0.5) / kNz - 0.5);
      // Start a hair behind the face so that a surface touching the face is still found.
      const Vec3 origin = world_T_tool * Vec3(x, y_face, z) - 1e-4 * dir;
      const SimWorld::BodyHit bh = world.castRayToBody(origin, dir, reach);
      const RayHit& h = bh.ray;
      if (!h.hit || h.object_id < 0) continue;
      face_hits.push_back({h.distance_m, x, z});
      nearest = std::min(nearest, h.distance_m);
      const bool on_pad = std::abs(x - g.pad_centre_x_m) <= 0.5 * g.pad_length_m &&
                          std::abs(z) <= 0.5 * g.pad_height_m;
      if (!on_pad) continue;
      pad_hits.push_back({h.distance_m, h.object_id, bh.body});
      if (h.distance_m < nearest_pad) {
        nearest_pad = h.distance_m;
        c.point = h.point_m;
        c.normal = h.normal;
        c.object = h.object_id;
        c.body = bh.body;
      }
    }
  // Where the first touch was: a face parallel to the finger along one of its axes touches it
  // along a line (ties to rounding), and of that line the part nearest the pad says how far off
  // the pad the finger met the object.
  double least_off = std::numeric_limits<double>::infinity();
  for (const FaceHit& h : face_hits) {
    if (h.distance_m > nearest + kTouchTie_m) continue;
    const double off = std::max(std::abs(h.x_m - g.pad_centre_x_m) - 0.5 * g.pad_length_m,
                                std::abs(h.z_m) - 0.5 * g.pad_height_m);
    if (off < least_off) least_off = off, c.first_x_m = h.x_m, c.first_z_m = h.z_m;
    c.face_hit = true;
  }
  c.pad = std::isfinite(nearest_pad) && nearest_pad <= nearest + p.pad_tolerance_m;
  c.pad_gap_m = std::isfinite(nearest_pad) ? nearest_pad - nearest : -1.0;
  // The pad carries what it touches by the same rule that puts it in contact at all.
  for (const PadHit& h : pad_hits)
    if (h.object == c.object && h.distance_m <= nearest + p.pad_tolerance_m &&
        std::find(c.pad_bodies.begin(), c.pad_bodies.end(), h.body) == c.pad_bodies.end())
      c.pad_bodies.push_back(h.body);
  return c;
}

/// " (toward its tip, 4.0 mm beyond the pad; the pad 2.5 mm short of the surface)": where the first
/// touch of a finger that touched off its pad was.
std::string offPadWhere(const GripperModel& g, const FingerContact& c) {
  // The finger's box met the object but nothing lies ahead of its inner face: its edge or tip
  // struck it.
  if (!c.face_hit) return " (with an edge of the finger, not its inner face)";
  const double x = c.first_x_m - g.pad_centre_x_m, z = c.first_z_m;
  const double beyond_x = std::abs(x) - 0.5 * g.pad_length_m,
               beyond_z = std::abs(z) - 0.5 * g.pad_height_m;
  std::string where;
  if (beyond_x >= beyond_z)
    where = std::string(x > 0 ? "toward its tip, " : "toward its root, ") + mm(beyond_x) +
            (x > 0 ? " beyond" : " behind") + " the pad";
  else
    where = "at its side, " + mm(beyond_z) + " beside the pad";
  const std::string gap = c.pad_gap_m >= 0
                              ? "; the pad " + mm(c.pad_gap_m) + " short of the surface"
                              : "; the pad over nothing";
  return " (" + where + gap + ")";
}

}  // namespace

GripperHit gripperHitsObject(const SimWorld& world, const GripperModel& g, const Pose& world_T_tool,
                             double opening_m) {
  if (const int hit = world.boxHitObject(world_T_tool, g.palm); hit >= 0) return {hit, "palm"};
  for (const Finger f : {Finger::left, Finger::right})
    for (const Box& part : g.fingerParts(f, opening_m))
      if (const int hit = world.boxHitObject(world_T_tool, part); hit >= 0)
        return {hit, f == Finger::left ? "left finger" : "right finger"};
  return {};
}

GraspJudgement judgeGrasp(const SimWorld& world, const GripperModel& g, const GraspCandidate& grasp,
                          const GraspJudgeParams& p) {
  GraspJudgement j;
  GraspOutcome& out = j.outcome;
  const double opening = grasp.opening_m;
  if (!(opening >= g.min_opening_m && opening <= g.max_opening_m + 1e-9)) {
    out.reason = "opening " + mm(opening) + " is outside the gripper's range " +
                 mm(g.min_opening_m) + " - " + mm(g.max_opening_m);
    return j;
  }
  // 2. Approach.
  const double length =
      (grasp.world_T_tool.translation() - grasp.world_T_pregrasp.translation()).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / p.approach_step_m)));
  const std::array<std::pair<const char*, Box>, 3> parts{
      {{"palm", g.palm},
       {"left finger", g.fingerBox(Finger::left, opening)},
       {"right finger", g.fingerBox(Finger::right, opening)}}};
  for (int s = 0; s <= steps; ++s) {
    const double u = static_cast<double>(s) / steps;
    const Pose T = interpolate(grasp.world_T_pregrasp, grasp.world_T_tool, u);
    if (const GripperHit hit = gripperHitsObject(world, g, T, opening); hit.object >= 0) {
      out.disturbed = true;
      out.reason = std::string("the ") + hit.part + " touched " +
                   world.objects()[static_cast<std::size_t>(hit.object)].name +
                   " during the approach, " + mm((1.0 - u) * length) + " before the grasp pose";
      return j;
    }
    for (const auto& [name, box] : parts)
      if (world.boxHitsTable(T, box)) {
        out.reason = std::string("the ") + name + " reaches into the table during the approach";
        return j;
      }
  }
  j.approach_clear = true;
  // 3-4. Closing.
  std::array<FingerContact, 2> c{
      closeFinger(world, g, grasp.world_T_tool, Finger::left, opening, p),
      closeFinger(world, g, grasp.world_T_tool, Finger::right, opening, p)};
  j.final_opening_m = opening - c[0].travel_m - c[1].travel_m;
  const Vec3 closing_axis = grasp.world_T_tool.linear() * Vec3::UnitY();  // left finger on +
  const double cone = std::atan(p.mu);
  for (int f = 0; f < 2; ++f) {
    j.pad_contact[f] = c[f].touched && c[f].pad;
    j.contact_point_m[f] = c[f].point;
    j.contact_normal[f] = c[f].normal;
    j.contact_body[f] = c[f].body;
    // A good contact's normal points back at its finger: +axis for the left, -axis for the right.
    const Vec3 facing = f == 0 ? closing_axis : Vec3(-closing_axis);
    j.normal_angle_rad[f] = std::acos(std::clamp(c[f].normal.dot(facing), -1.0, 1.0));
  }
  if (!c[0].touched && !c[1].touched) {
    out.reason = "the fingers closed on nothing";
    return j;
  }
  for (int f = 0; f < 2; ++f) {
    const char* name = f == 0 ? "left" : "right";
    if (!c[f].touched) {
      out.reason = std::string("the ") + name + " finger closed without touching the object";
      return j;
    }
    if (!c[f].pad) {
      out.reason = std::string("the ") + name + " finger touched the object off its pad" +
                   offPadWhere(g, c[f]);
      return j;
    }
    if (j.normal_angle_rad[f] > cone) {
      std::ostringstream s;
      s.precision(1);
      s << std::fixed << "the " << name << " contact normal is "
        << j.normal_angle_rad[f] * 180.0 / M_PI
        << " deg off the closing axis, outside the friction cone of " << cone * 180.0 / M_PI
        << " deg (mu " << p.mu << ")";
      out.reason = s.str();
      return j;
    }
  }
  if (c[0].object != c[1].object) {
    out.reason = "the fingers closed on two different objects";
    return j;
  }
  if (j.final_opening_m < g.min_opening_m) {
    out.reason = "the object is thinner than the gripper's minimum opening";
    return j;
  }
  // 6. What the grasp lifts: a pinch carries what its pads hold. A pad that touches only bodies
  // which detach (a plunger that slides out of its lid) pulls them away and the object stays.
  const std::vector<Body>& bodies = world.objects()[static_cast<std::size_t>(c[0].object)].bodies;
  auto holdsTheObject = [&](const FingerContact& fc) {
    for (const int b : fc.pad_bodies)
      if (!bodies[static_cast<std::size_t>(b)].detaches) return true;
    return false;
  };
  const bool holds[2] = {holdsTheObject(c[0]), holdsTheObject(c[1])};
  if (!holds[0] || !holds[1]) {
    std::vector<int> loose;
    for (int f = 0; f < 2; ++f)
      if (!holds[f])
        for (const int b : c[f].pad_bodies)
          if (std::find(loose.begin(), loose.end(), b) == loose.end()) loose.push_back(b);
    std::string what;
    for (std::size_t i = 0; i < loose.size(); ++i) {
      const Body& b = bodies[static_cast<std::size_t>(loose[i])];
      what += (i == 0                  ? ""
               : i + 1 == loose.size() ? " and "
                                       : ", ") +
              std::string("the ") + b.name + (loose.size() == 1 ? ", which " : " (which ") +
              b.when_lifted + " when lifted" + (loose.size() == 1 ? "" : ")");
    }
    const std::string who = holds[0] || holds[1]
                                ? std::string("the ") + (holds[0] ? "right" : "left") + " pad"
                                : std::string("the grasp");
    out.reason = who + " holds only " + what;
    return j;
  }
  out.success = true;
  out.reason =
      "both pads in contact within the friction cone at an opening of " + mm(j.final_opening_m);
  return j;
}

}  // namespace pretouch::sim
