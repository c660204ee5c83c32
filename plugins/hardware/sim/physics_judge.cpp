// The physics judge: the grasp closed, lifted and held in MuJoCo. MuJoCo's headers stay in this
// translation unit.

#include "physics_judge.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>

#include "pretouch/core/error.hpp"

namespace pretouch::sim {

namespace {

// Collision filter bits: the hand touches objects only, the table touches objects only, objects
// touch everything (MuJoCo collides two geoms when either's contype meets the other's
// conaffinity).
constexpr int kHandType = 1, kObjectType = 2, kTableType = 4;
constexpr int kHandAffinity = kObjectType, kTableAffinity = kObjectType;
constexpr int kObjectAffinity = kHandType | kObjectType | kTableType;

// The floating hand: light fingers whose closing is damped (a free finger closes at about
// grip force / damping = 0.2 m/s), on a palm that slides freely along the closing axis, so the
// first finger to touch does not shove the object (the geometric judge's compliant hand).
constexpr double kFingerMass_kg = 0.05, kPalmMass_kg = 0.3, kHandMass_kg = 1.0;
constexpr double kFingerDamping_Ns_m = 100.0, kPalmDamping_Ns_m = 5.0;
// Torsional friction of the pads (MuJoCo's length: the contact patch's effective radius times
// mu, about 4 mm x 0.5 on a rubber pad) so a pinch resists turning about its axis as a patch does.
constexpr double kPadTorsion_m = 0.002;
// A finger still holds the object while the object presses back on it with at least this share
// of the grip force.
constexpr double kHoldingShare = 0.25;
// The geometric judge's pad tolerance (GraspJudgeParams::pad_tolerance_m's default).
constexpr double kPadTolerance_m = 0.002;
// Geom groups: mj_ray looks at the objects' only.
constexpr int kObjectGroup = 0, kHandGroup = 1, kTableGroup = 2;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
std::string vec(const Vec3& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}
std::string quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

const char* warningName(int i) {
  static const char* names[] = {"near-singular inertia", "contact list full",
                                "constraint list full",  "visual geom list full",
                                "bad number in qpos",    "bad number in qvel",
                                "bad number in qacc",    "bad number in ctrl"};
  return i >= 0 && i < static_cast<int>(sizeof names / sizeof *names) ? names[i] : "unknown";
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::shared_ptr<const mjModel>;

/// Compiled models by the hash of their MJCF: every judge of the same scene and gripper in the
/// process shares one (a bench builds a hardware per trial; compiling once keeps each lift test
/// to the simulation itself).
ModelPtr compileCached(const std::string& xml) {
  static std::mutex mutex;
  static std::map<std::size_t, std::pair<std::string, ModelPtr>> cache;
  const std::size_t key = std::hash<std::string>{}(xml);
  std::lock_guard<std::mutex> lock(mutex);
  if (const auto it = cache.find(key); it != cache.end() && it->second.first == xml)
    return it->second.second;
  // The MJCF goes to MuJoCo through its virtual file system: nothing touches the disk.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "pretouch_lift.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw Error("physics judge: MuJoCo's virtual file system refused the model");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw Error(std::string("physics judge: MuJoCo refused the scene model: ") + error);
  ModelPtr shared(m, ModelDeleter{});
  cache[key] = {xml, shared};
  return shared;
}

}  // namespace

struct PhysicsJudge::Impl {
  PhysicsJudgeParams params;
  GripperModel gripper;
  std::string xml;
  ModelPtr model;
  mjData* data = nullptr;
  struct ObjectIds {
    std::string name;
    int body = -1;                  ///< The object itself (its non-detaching bodies included).
    int qpos_adr = -1;              ///< Of its free joint.
    std::vector<int> loose_bodies;  ///< MuJoCo body of each detaching body.
    std::vector<std::string> loose_names, loose_what;
  };
  std::vector<ObjectIds> objects;
  int hand_mocap = -1, hand_body = -1, hand_qpos = -1, palm_body = -1, left_body = -1,
      right_body = -1;
  int left_geom = -1, right_geom = -1;
  int left_qpos = -1, right_qpos = -1;
  std::vector<int> hand_bodies;

  ~Impl() {
    if (data) mj_deleteData(data);
  }

  std::string buildXml(const Scene& scene) const {
    std::ostringstream x;
    x << "<mujoco model=\"pretouch_lift\">\n"
      << "<compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n"
      << "<option timestep=\"" << num(params.timestep_s)
      << "\" gravity=\"0 0 -9.81\" cone=\"elliptic\" impratio=\"10\"/>\n"
      << "<size nconmax=\"400\" njmax=\"2400\" nstack=\"2000000\"/>\n"
      // Stiff contacts (a time constant of two steps, MuJoCo's least): at 20 N a pad sinks
      // about 0.1 mm into the object instead of the default's 1.5 mm.
      << "<default><geom solref=\"" << num(2.0 * params.timestep_s)
      << " 1\" solimp=\"0.95 0.99 0.001\"/></default>\n<asset>\n";
    std::ostringstream bodies;
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const ObjectModel& om = scene.objects[i].model;
      std::vector<std::ostringstream> per_body(om.bodies.size());
      for (std::size_t k = 0; k < om.pieces.size(); ++k) {
        const ConvexPiece& p = om.pieces[k];
        const bool loose = om.bodies[static_cast<std::size_t>(p.body)].detaches;
        std::ostringstream& g = per_body[loose ? static_cast<std::size_t>(p.body) : 0];
        const std::string common = " density=\"" + num(p.physics.density_kg_m3) + "\" friction=\"" +
                                   num(p.physics.friction) + " 0 0\" condim=\"3\" group=\"" +
                                   std::to_string(kObjectGroup) + "\" contype=\"" +
                                   std::to_string(kObjectType) + "\" conaffinity=\"" +
                                   std::to_string(kObjectAffinity) + "\"";
        if (p.shape == ConvexPiece::Shape::hull) {
          const std::string mesh = "o" + std::to_string(i) + "p" + std::to_string(k);
          x << "<mesh name=\"" << mesh << "\" vertex=\"";
          for (const Vec3& v : p.vertices_m) x << vec(v) << " ";
          x << "\"/>\n";
          g << "<geom type=\"mesh\" mesh=\"" << mesh << "\"" << common << "/>\n";
        } else {
          const Vec3& h = p.half_size_m;
          g << "<geom type=\"" << (p.shape == ConvexPiece::Shape::box ? "box" : "cylinder")
            << "\" size=\""
            << (p.shape == ConvexPiece::Shape::box ? vec(h) : num(h.x()) + " " + num(h.z()))
            << "\" pos=\"" << vec(p.object_T_shape.translation()) << "\" quat=\""
            << quat(p.object_T_shape.linear()) << "\"" << common << "/>\n";
        }
      }
      bodies << "<body name=\"object" << i << "\">\n<freejoint name=\"object" << i << "\"/>\n"
             << per_body[0].str();
      // A detaching body slides along the object's z out of the rest (a plunger out of its lid,
      // a lid off its pot): a slide joint from where it sits upwards. MuJoCo does not collide a
      // child body with its parent, so the joint's lower limit is what it rests on.
      for (std::size_t b = 1; b < om.bodies.size(); ++b) {
        if (!om.bodies[b].detaches) continue;
        bodies << "<body name=\"object" << i << "_" << om.bodies[b].name << "\">\n"
               << "<joint type=\"slide\" axis=\"0 0 1\" limited=\"true\" range=\"0 1\"/>\n"
               << per_body[b].str() << "</body>\n";
      }
      bodies << "</body>\n";
    }
    x << "</asset>\n<worldbody>\n";
    // The table top as a plane (MuJoCo gives a plane several contacts with a convex piece, so
    // objects stand steadily); its friction is zero so that the object's material decides
    // (MuJoCo takes the larger coefficient of the two geoms).
    x << "<geom name=\"table\" type=\"plane\" size=\"0 0 1\" pos=\"0 0 "
      << num(scene.table.height_m) << "\" friction=\"0 0 0\" group=\"" << kTableGroup
      << "\" contype=\"" << kTableType << "\" conaffinity=\"" << kTableAffinity << "\"/>\n";
    x << bodies.str();
    const GripperModel& g = gripper;
    const double half_max = 0.5 * g.max_opening_m;
    const std::string hand_geom = " friction=\"0 " + num(kPadTorsion_m) +
                                  " 0\" condim=\"4\" group=\"" + std::to_string(kHandGroup) +
                                  "\" contype=\"" + std::to_string(kHandType) +
                                  "\" conaffinity=\"" + std::to_string(kHandAffinity) + "\"";
    auto box = [&](const Box& b, const std::string& name, double mass) {
      return "<geom name=\"" + name + "\" type=\"box\" pos=\"" + vec(b.centre()) + "\" size=\"" +
             vec(0.5 * b.size()) + "\" mass=\"" + num(mass) + "\"" + hand_geom + "/>\n";
    };
    // The hand is a dynamic body welded to a kinematic target that the lift moves: a target moved
    // directly would teleport the hand, and friction (which MuJoCo resolves on velocities) would
    // never see the pads move against the object.
    x << "<body name=\"target\" mocap=\"true\"/>\n"
      << "<body name=\"hand\">\n<freejoint name=\"hand\"/>\n<inertial pos=\"0.1 0 0\" mass=\""
      << num(kHandMass_kg) << "\" diaginertia=\"0.002 0.002 0.002\"/>\n<body name=\"palm\">\n"
      << "<joint name=\"shift\" type=\"slide\" axis=\"0 1 0\" damping=\"" << num(kPalmDamping_Ns_m)
      << "\"/>\n"
      << box(g.palm, "palm", kPalmMass_kg);
    for (const Finger f : {Finger::left, Finger::right}) {
      const std::string name = f == Finger::left ? "left" : "right";
      x << "<body name=\"" << name << "\">\n<joint name=\"" << name << "\" type=\"slide\" axis=\""
        << vec(GripperModel::closingDirection(f)) << "\" limited=\"true\" range=\"0 "
        << num(half_max) << "\" damping=\"" << num(kFingerDamping_Ns_m) << "\"/>\n"
        << box(g.fingerBox(f, g.max_opening_m), name + "_finger", kFingerMass_kg) << "</body>\n";
    }
    x << "</body>\n</body>\n</worldbody>\n"
      // The two fingers move together (the PR2's gripper is one mechanism).
      << "<equality><joint joint1=\"right\" joint2=\"left\" polycoef=\"0 1 0 0 0\"/>"
      << "<weld body1=\"hand\" body2=\"target\" solref=\"0.01 1\"/></equality>\n"
      << "<actuator><motor joint=\"left\" ctrllimited=\"true\" ctrlrange=\"0 1000\"/>"
      << "<motor joint=\"right\" ctrllimited=\"true\" ctrlrange=\"0 1000\"/></actuator>\n"
      << "</mujoco>\n";
    return x.str();
  }
};

PhysicsJudge::PhysicsJudge(const Scene& scene, const GripperModel& gripper,
                           const PhysicsJudgeParams& params)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.params = params;
  s.gripper = gripper;
  s.xml = s.buildXml(scene);
  s.model = compileCached(s.xml);
  const mjModel* m = s.model.get();
  s.data = mj_makeData(m);
  if (!s.data) throw Error("physics judge: MuJoCo could not allocate the simulation state");
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectModel& om = scene.objects[i].model;
    Impl::ObjectIds ids;
    ids.name = om.name;
    const std::string base = "object" + std::to_string(i);
    ids.body = mj_name2id(m, mjOBJ_BODY, base.c_str());
    ids.qpos_adr = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, base.c_str())];
    for (std::size_t b = 1; b < om.bodies.size(); ++b) {
      if (!om.bodies[b].detaches) continue;
      ids.loose_bodies.push_back(
          mj_name2id(m, mjOBJ_BODY, (base + "_" + om.bodies[b].name).c_str()));
      ids.loose_names.push_back(om.bodies[b].name);
      ids.loose_what.push_back(om.bodies[b].when_lifted);
    }
    s.objects.push_back(ids);
  }
  s.hand_mocap = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "target")];
  s.hand_body = mj_name2id(m, mjOBJ_BODY, "hand");
  s.hand_qpos = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "hand")];
  s.palm_body = mj_name2id(m, mjOBJ_BODY, "palm");
  s.left_body = mj_name2id(m, mjOBJ_BODY, "left");
  s.right_body = mj_name2id(m, mjOBJ_BODY, "right");
  s.hand_bodies = {s.hand_body, s.palm_body, s.left_body, s.right_body};
  s.left_geom = mj_name2id(m, mjOBJ_GEOM, "left_finger");
  s.right_geom = mj_name2id(m, mjOBJ_GEOM, "right_finger");
  s.left_qpos = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "left")];
  s.right_qpos = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "right")];
}

PhysicsJudge::~PhysicsJudge() = default;

const std::string& PhysicsJudge::mjcf() const {
  return impl_->xml;
}

PhysicsJudgement PhysicsJudge::judge(const std::vector<Pose>& world_T_object,
                                     const GraspCandidate& grasp) {
  Impl& s = *impl_;
  const mjModel* m = s.model.get();
  mjData* d = s.data;
  const PhysicsJudgeParams& p = s.params;
  if (world_T_object.size() != s.objects.size())
    throw Error("physics judge: " + std::to_string(world_T_object.size()) + " poses for " +
                std::to_string(s.objects.size()) + " objects");
  mj_resetData(m, d);
  for (std::size_t i = 0; i < s.objects.size(); ++i) {
    mjtNum* q = d->qpos + s.objects[i].qpos_adr;
    const Pose& T = world_T_object[i];
    const Eigen::Quaterniond r(T.linear());
    for (int k = 0; k < 3; ++k) q[k] = T.translation()[k];
    q[3] = r.w(), q[4] = r.x(), q[5] = r.y(), q[6] = r.z();
  }
  const Pose& tool = grasp.world_T_tool;
  const Eigen::Quaterniond hand_q(tool.linear());
  const Vec3 hand0 = tool.translation();
  auto placeHand = [&](double rise_m) {
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * s.hand_mocap + k] = hand0[k];
    d->mocap_pos[3 * s.hand_mocap + 2] += rise_m;
    d->mocap_quat[4 * s.hand_mocap + 0] = hand_q.w();
    d->mocap_quat[4 * s.hand_mocap + 1] = hand_q.x();
    d->mocap_quat[4 * s.hand_mocap + 2] = hand_q.y();
    d->mocap_quat[4 * s.hand_mocap + 3] = hand_q.z();
  };
  placeHand(0.0);
  {
    mjtNum* q = d->qpos + s.hand_qpos;
    for (int k = 0; k < 3; ++k) q[k] = hand0[k];
    q[3] = hand_q.w(), q[4] = hand_q.x(), q[5] = hand_q.y(), q[6] = hand_q.z();
  }
  const double travel0 = 0.5 * (s.gripper.max_opening_m - grasp.opening_m);
  d->qpos[s.left_qpos] = d->qpos[s.right_qpos] = std::max(0.0, travel0);
  // The hand holds itself up: its own weight neither drags the palm along the closing axis nor
  // loads the object.
  for (const int b : s.hand_bodies) d->xfrc_applied[6 * b + 2] = m->body_mass[b] * 9.81;
  mj_forward(m, d);
  // The grasped object: the one whose centre of mass is nearest the grasp point.
  int target = 0;
  {
    double best = 1e300;
    const Vec3 grasp_point = tool * Vec3(s.gripper.tool_point_x_m, 0, 0);
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
      const Vec3 c(d->xipos + 3 * s.objects[i].body);
      if ((c - grasp_point).norm() < best)
        best = (c - grasp_point).norm(), target = static_cast<int>(i);
    }
  }
  const Impl::ObjectIds& obj = s.objects[static_cast<std::size_t>(target)];
  const Vec3 z_before =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * obj.body).col(2);

  auto checkWarnings = [&](const char* phase) {
    for (int w = 0; w < mjNWARNING; ++w)
      if (d->warning[w].number > 0)
        throw Error(std::string("physics judge: MuJoCo warned '") + warningName(w) + "' (info " +
                    std::to_string(d->warning[w].lastinfo) + ") during the " + phase +
                    " at t = " + num(d->time) +
                    " s; the simulation is not trustworthy (try a smaller physics_timestep_s)");
  };
  PhysicsJudgement j;
  auto run = [&](double duration_s, const std::function<void(double)>& before_step,
                 const char* phase) {
    const int n = static_cast<int>(std::lround(duration_s / p.timestep_s));
    for (int k = 0; k < n; ++k) {
      if (before_step) before_step((k + 1) * p.timestep_s);
      mj_step(m, d);

      ++j.steps;
    }
    checkWarnings(phase);
  };
  d->ctrl[0] = d->ctrl[1] = p.grip_force_n;
  run(p.close_time_s, nullptr, "close");
  mj_forward(m, d);

  const Vec3 com0(d->xipos + 3 * obj.body);
  const Vec3 hand_start(d->xpos + 3 * s.hand_body);
  // Lift along a smooth (minimum-jerk) profile, then hold.
  run(
      p.lift_time_s,
      [&](double t) {
        const double u = std::clamp(t / p.lift_time_s, 0.0, 1.0);
        placeHand(p.lift_height_m * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u));
      },
      "lift");
  placeHand(p.lift_height_m);
  run(p.hold_time_s, nullptr, "hold");
  mj_forward(m, d);
  checkWarnings("hold");

  const Vec3 com1(d->xipos + 3 * obj.body);
  const Vec3 z_after =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * obj.body).col(2);
  const Vec3 hand_end(d->xpos + 3 * s.hand_body);
  j.hand_rise_m = hand_end.z() - hand_start.z();
  j.object_rise_m = com1.z() - com0.z();
  j.slip_m = j.hand_rise_m - j.object_rise_m;
  j.drift_m = ((com1 - com0) - (hand_end - hand_start)).norm();
  j.tilt_deg = std::acos(std::clamp(z_before.dot(z_after), -1.0, 1.0)) * 180.0 / M_PI;
  j.final_opening_m = s.gripper.max_opening_m - d->qpos[s.left_qpos] - d->qpos[s.right_qpos];

  // What each pad touches at the end of the hold.
  std::array<bool, 2> on_loose{false, false};

  std::array<int, 2> loose_index{-1, -1};
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    int finger = -1, other = -1;
    if (con.geom1 == s.left_geom || con.geom2 == s.left_geom) finger = 0;
    if (con.geom1 == s.right_geom || con.geom2 == s.right_geom) finger = 1;
    if (finger < 0) continue;
    other = con.geom1 == (finger == 0 ? s.left_geom : s.right_geom) ? con.geom2 : con.geom1;
    const int body = m->geom_bodyid[other];
    mjtNum force[6];
    mj_contactForce(m, d, c, force);

    if (body == obj.body) {
      j.pad_force_n[static_cast<std::size_t>(finger)] += force[0];
    } else {
      for (std::size_t l = 0; l < obj.loose_bodies.size(); ++l)
        if (body == obj.loose_bodies[l]) {
          on_loose[static_cast<std::size_t>(finger)] = true;
          loose_index[static_cast<std::size_t>(finger)] = static_cast<int>(l);
        }
    }
  }

  // Where each finger holds it: the geometric judge's pad rule in the lifted state. Rays from a
  // grid over the finger's inner face along its closing direction find the object; the pad
  // touches it when a ray from the pad's area meets the object itself within the pad tolerance of
  // the finger's nearest contact (MuJoCo's own contacts, one per pair of convex pieces at the
  // deepest point, do not say which part of a finger touches a curved surface).
  for (int f = 0; f < 2; ++f) {
    const GripperModel& g = s.gripper;
    const int geom = f == 0 ? s.left_geom : s.right_geom;
    const Vec3 centre(d->geom_xpos + 3 * geom);
    const Eigen::Matrix3d R =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->geom_xmat + 9 * geom);
    const Vec3 inward = GripperModel::closingDirection(f == 0 ? Finger::left : Finger::right);
    const double half_length = 0.5 * (g.finger_end_x_m - g.finger_start_x_m);
    // The inner face lies half a thickness from the box's centre, towards the other finger.
    const Vec3 face_offset = 0.5 * g.finger_thickness_m * inward;
    constexpr int kNx = 13, kNz = 7;
    constexpr double kBehind_m = 0.001;  // start inside the finger (its geoms are not looked at)
    const mjtByte groups[mjNGROUP] = {1, 0, 0, 0, 0, 0};
    double nearest = 1e9, nearest_pad = 1e9;
    for (int a = 0; a < kNx; ++a)
      for (int b = 0; b < kNz; ++b) {
        const double lx = -half_length + 2.0 * half_length * (a + 0.5) / kNx;
        const double lz = g.finger_height_m * ((b + 0.5) / kNz - 0.5);
        const Vec3 origin = centre + R * (Vec3(lx, 0.0, lz) + face_offset - kBehind_m * inward);
        const Vec3 dir = R * inward;
        int hit = -1;
        const double t = mj_ray(m, d, origin.data(), dir.data(), groups, 1, -1, &hit);
        if (t < 0.0 || hit < 0) continue;
        const int body = m->geom_bodyid[hit];
        bool of_object = body == obj.body;
        for (const int l : obj.loose_bodies) of_object = of_object || body == l;
        if (!of_object) continue;
        const double gap = t - kBehind_m;
        nearest = std::min(nearest, gap);
        const double pad_x = g.finger_start_x_m + half_length + lx - g.pad_centre_x_m;
        if (body == obj.body && std::abs(pad_x) <= 0.5 * g.pad_length_m &&
            std::abs(lz) <= 0.5 * g.pad_height_m)
          nearest_pad = std::min(nearest_pad, gap);
      }
    j.pad_contact[static_cast<std::size_t>(f)] =
        j.pad_force_n[static_cast<std::size_t>(f)] >= kHoldingShare * p.grip_force_n &&
        nearest <= kPadTolerance_m && nearest_pad <= nearest + kPadTolerance_m;
  }
  auto mm = [](double v_m) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f mm", v_m * 1e3);
    return std::string(b);
  };
  auto deg = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f deg", v);
    return std::string(b);
  };
  char forces[64];
  std::snprintf(forces, sizeof forces, "pad forces %.1f / %.1f N", j.pad_force_n[0],
                j.pad_force_n[1]);
  const std::string numbers = "its centre of mass rose " + mm(j.object_rise_m) + " of the hand's " +
                              mm(j.hand_rise_m) + ", tilt " + deg(j.tilt_deg) + ", " + forces;
  if (j.slip_m > p.slip_limit_m) {
    const int l = loose_index[0] >= 0 ? loose_index[0] : loose_index[1];
    if ((on_loose[0] || on_loose[1]) && l >= 0 && !(j.pad_contact[0] && j.pad_contact[1]))
      j.reason = "the grasp lifted only the " + obj.loose_names[static_cast<std::size_t>(l)] +
                 ", which " + obj.loose_what[static_cast<std::size_t>(l)] + "; the " + obj.name +
                 " stayed behind (" + numbers + ")";
    else if (j.object_rise_m < 0.5 * j.hand_rise_m)
      j.reason = "the " + obj.name + " stayed behind (" + numbers + ")";
    else
      j.reason =
          "the " + obj.name + " slipped " + mm(j.slip_m) + " down in the hand (" + numbers + ")";
    return j;
  }
  for (int f = 0; f < 2; ++f)
    if (!j.pad_contact[static_cast<std::size_t>(f)]) {
      j.reason = std::string("the ") + (f == 0 ? "left" : "right") + " pad no longer holds the " +
                 obj.name + " at the end of the hold (" + numbers + ")";
      return j;
    }
  if (j.tilt_deg > p.tilt_limit_deg) {
    j.reason = "the " + obj.name + " tilted " + deg(j.tilt_deg) +
               " in the hand, over the limit of " + deg(p.tilt_limit_deg) + " (" + numbers + ")";
    return j;
  }
  j.success = true;
  j.reason = "lifted with the hand: " + numbers + ", slip " + mm(j.slip_m);
  return j;
}

}  // namespace pretouch::sim
