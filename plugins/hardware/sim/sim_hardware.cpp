#include "sim_hardware.hpp"

#include <dlfcn.h>

#include <cmath>
#include <filesystem>

#include <cstdio>

#include "pretouch/core/error.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

namespace {
std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t x = a ^ (b + 0x9E3779B97F4A7C15ull + (a << 6) + (a >> 2));
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
}  // namespace

std::string SimHardware::defaultScenePath() {
  const fs::path rel = fs::path("scenes") / "coffee_press.yaml";
  std::vector<fs::path> tried;
#ifdef PRETOUCH_SIM_SOURCE_CONFIG_DIR
  tried.push_back(fs::path(PRETOUCH_SIM_SOURCE_CONFIG_DIR) / rel);
#endif
  // Installed: <prefix>/lib[/<arch>]/pretouch/plugins/lib<name>.so and
  // <prefix>/share/pretouch/configs/scenes.
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&SimHardware::defaultScenePath), &info) && info.dli_fname) {
    fs::path dir = fs::absolute(info.dli_fname).parent_path();
    for (int up = 0; up < 5 && !dir.empty(); ++up, dir = dir.parent_path())
      tried.push_back(dir / "share" / "pretouch" / "configs" / rel);
  }
  for (const auto& p : tried)
    if (fs::is_regular_file(p)) return p.string();
  std::string list;
  for (const auto& p : tried) list += "\n  " + p.string();
  throw Error("the built-in scene scenes/coffee_press.yaml was not found; looked in:" + list +
              "\nset the sim hardware's 'scene' parameter to a scene file");
}

void SimHardware::Settings::bind(ParamBinder& b) {
  b.path("scene", scene,
         "Scene file (configs/scenes/*.yaml); empty: the built-in coffee press scene");
  b.real("mu", judge.mu, "", 0.0, 10.0,
         "Coulomb friction coefficient of the pads (friction cone half angle atan(mu))");
  b.real("approach_step_m", judge.approach_step_m, "m", 1e-4, 0.05,
         "Step along the approach at which the gripper is checked for contact");
  b.real("close_step_m", judge.close_step_m, "m", 1e-5, 0.01, "Step of each finger while closing");
  b.real("pad_tolerance_m", judge.pad_tolerance_m, "m", 0.0, 0.02,
         "How much farther than the finger's nearest contact the pad may be and still count "
         "as touching");
  b.choice("judge", mode,
           {{"geometric", JudgeMode::geometric},
            {"physics", JudgeMode::physics},
            {"both", JudgeMode::both}},
           "Who judges a grasp: the geometric checks alone, or a lift test in MuJoCo after "
           "them (physics), or both recorded with physics deciding");
  b.real("grip_force_n", physics.grip_force_n, "N", 0.1, 500.0,
         "Physics judge: squeeze of each pad (force-limited close; the PR2's about 20 N)");
  b.real("lift_height_m", physics.lift_height_m, "m", 0.005, 1.0,
         "Physics judge: how high the hand lifts");
  b.real("lift_time_s", physics.lift_time_s, "s", 0.05, 10.0,
         "Physics judge: how long the lift takes");
  b.real("hold_time_s", physics.hold_time_s, "s", 0.0, 10.0,
         "Physics judge: how long the hand holds");
  b.real("tilt_limit_deg", physics.tilt_limit_deg, "deg", 0.0, 180.0,
         "Physics judge: how far the object may tilt in the hand and still count");
  b.real("slip_limit_m", physics.slip_limit_m, "m", 0.0, 1.0,
         "Physics judge: how far the object's centre of mass may fall behind the hand's "
         "rise");
  b.real("physics_timestep_s", physics.timestep_s, "s", 1e-4, 0.01,
         "Physics judge: MuJoCo's time step");
}

ParamSchema SimHardware::schema() {
  return schemaOf<Settings>();
}

SimHardware::SimHardware(const ParamSet& params) : s_(fromParams<Settings>(params)) {
  scene_ = loadScene(s_.scene.empty() ? defaultScenePath() : s_.scene);
#ifndef PRETOUCH_SIM_HAS_PHYSICS
  if (s_.mode != JudgeMode::geometric)
    throw Error(std::string("sim hardware: judge '") +
                (s_.mode == JudgeMode::both ? "both" : "physics") +
                "' needs the physics judge, which this build lacks (MuJoCo was not found when it "
                "was configured); install libmujoco-dev and reconfigure, or use judge: geometric");
#endif
  poses_ = scene_.nominalPoses();
  world_ = SimWorld::fromScene(scene_, poses_);
}

HardwareStatus SimHardware::refuse(const std::string& why) {
  last_error_ = why;
  return HardwareStatus::not_ready;
}

HardwareStatus SimHardware::configure(const HardwareContext& context) {
  if (state_ == State::active) return refuse("configure() while active; call deactivate() first");
  if (!(context.gripper.max_opening_m > context.gripper.min_opening_m) ||
      !(context.gripper.finger_end_x_m > context.gripper.finger_start_x_m)) {
    last_error_ = "the gripper model is inconsistent (opening range or finger length)";
    return HardwareStatus::fault;
  }
  context_ = context;
  // Only a warning: a scene may be meant to test what happens to what the map cannot hold.
  for (const std::string& w : workspaceWarnings(scene_, context.workspace))
    std::fprintf(stderr, "warning: %s\n", w.c_str());
#ifdef PRETOUCH_SIM_HAS_PHYSICS
  if (s_.mode != JudgeMode::geometric) {
    try {
      physics_ = std::make_unique<PhysicsJudge>(scene_, context.gripper, s_.physics);
    } catch (const Error& e) {
      last_error_ = e.what();
      return HardwareStatus::fault;
    }
  }
#endif
  state_ = State::configured;
  last_error_.clear();
  return HardwareStatus::ok;
}

HardwareStatus SimHardware::activate() {
  if (state_ == State::created) return refuse("activate() before configure()");
  state_ = State::active;
  return HardwareStatus::ok;
}

void SimHardware::deactivate() {
  if (state_ == State::active) state_ = State::configured;
  in_trial_ = false;
}

HardwareStatus SimHardware::beginTrial(std::uint64_t seed) {
  if (state_ != State::active) return refuse("beginTrial() before activate()");
  trial_seed_ = seed;
  captures_ = probes_ = 0;
  disturbances_ = 0;
  poses_ = scene_.samplePoses(seed);
  world_ = SimWorld::fromScene(scene_, poses_);
  in_trial_ = true;
  return HardwareStatus::ok;
}

void SimHardware::requireTrial(const char* call) const {
  if (state_ != State::active)
    throw Error(std::string("sim hardware: ") + call + " before configure() and activate()");
  if (!in_trial_) throw Error(std::string("sim hardware: ") + call + " before beginTrial()");
}

DepthFrame SimHardware::captureDepth() {
  requireTrial("captureDepth()");
  if (!context_.depth)
    throw Error(
        "sim hardware: captureDepth() needs a depth sensor model to render the camera, and none is "
        "configured; add a 'depth_sensor:' section (e.g. {name: kinect}) to the config");
  return context_.depth->render(*world_, scene_.world_T_camera,
                                mix(mix(context_.seed, trial_seed_), captures_++));
}

ProbeResult SimHardware::probe(const ProbeMotion& motion,
                               const std::function<bool(const RawReading&)>& on_reading) {
  requireTrial("probe()");
  if (!context_.pretouch)
    throw Error(
        "sim hardware: probe() needs a pretouch sensor model to produce readings, and none is "
        "configured; "
        "add a 'pretouch_sensor:' section (e.g. {name: seashell}) to the config");
  if (!(motion.direction.norm() > 1e-9) || !(motion.travel_m >= 0.0) ||
      !(motion.speed_m_per_s > 0.0) || !std::isfinite(motion.travel_m))
    throw Error(
        "sim hardware: probe(): the motion needs a non-zero direction, a finite travel >= 0 and a "
        "speed > 0");
  if (!(motion.opening_m >= context_.gripper.min_opening_m &&
        motion.opening_m <= context_.gripper.max_opening_m + 1e-9))
    throw Error("sim hardware: probe(): opening " + std::to_string(motion.opening_m) +
                " m is outside the gripper's range");
  const double period = context_.pretouch->readingPeriod_s();
  if (!(period > 0.0))
    throw Error("sim hardware: probe(): the pretouch sensor's reading period must be positive");
  const double step = motion.speed_m_per_s * period;
  constexpr double kMaxReadings = 2e6;
  if (motion.travel_m / step > kMaxReadings)
    throw Error("sim hardware: probe(): " + std::to_string(motion.travel_m / step) +
                " readings for one motion; shorten the travel or raise the speed");

  auto source = context_.pretouch->makeSource(
      mix(mix(context_.seed, trial_seed_), 0x70726f6265ull + probes_++));
  const Vec3 dir = motion.direction.normalized();
  const Pose sensor_T_tool =
      context_.gripper.toolTSensor(motion.finger, motion.opening_m).inverse();
  ProbeResult r;
  for (long k = 0;; ++k) {
    const double t = k * period;
    const double s = std::min(motion.travel_m, motion.speed_m_per_s * t);
    Pose pose = motion.world_T_sensor_start;
    pose.translation() += s * dir;
    r.travelled_m = s;
    const GripperHit hit =
        gripperHitsObject(*world_, context_.gripper, pose * sensor_T_tool, motion.opening_m);
    if (hit.object >= 0) {
      // The gripper has run into the object: a real probe would have pushed it. Say how far the
      // surface in front of the sensor still was (another part may have met it first).
      r.disturbed = true;
      ++disturbances_;
      const RayHit ahead = world_->castRay(pose.translation(), dir, 0.1);
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "the %s (probing with the %s sensor) touched %s after %.1f mm of travel; the "
                    "surface on the sensor's axis was %s",
                    hit.part, toString(motion.finger),
                    world_->objects()[static_cast<std::size_t>(hit.object)].name.c_str(), 1e3 * s,
                    ahead.hit
                        ? (std::to_string(ahead.distance_m * 1e3).substr(0, 4) + " mm away").c_str()
                        : "more than 100 mm away");
      r.detail = buf;
      break;
    }
    const RawReading reading = source->read(*world_, pose, t);
    ++r.readings;
    if (on_reading(reading)) {
      r.detected = true;
      r.detection_point_m = pose.translation();
      r.detail = "surface reported after " + std::to_string(s * 1000.0) + " mm of travel";
      break;
    }
    if (s >= motion.travel_m) {
      r.detail = "end of travel without detection";
      break;
    }
  }
  r.completed = true;
  return r;
}

GraspOutcome SimHardware::executeGrasp(const GraspCandidate& grasp) {
  requireTrial("executeGrasp()");
  last_judgement_ = judgeGrasp(*world_, context_.gripper, grasp, s_.judge);
  last_physics_.reset();
  if (last_judgement_.outcome.disturbed) ++disturbances_;
  // The physics judge lifts what the geometric checks let reach the close: the approach is
  // theirs (a disturbance or the table ends the grasp before any lift).
  if (s_.mode == JudgeMode::geometric || !physics_ || !last_judgement_.approach_clear)
    return last_judgement_.outcome;
  std::vector<Pose> poses;
  for (const auto& o : world_->objects()) poses.push_back(o.world_T_object);
  last_physics_ = physics_->judge(poses, grasp);
  const PhysicsJudgement& pj = *last_physics_;
  GraspOutcome out;
  out.success = pj.success;
  out.reason = pj.reason;
  JudgeVerdict phys{"physics", pj.success, pj.reason, {}};
  phys.numbers = {{"lift_mm", 1e3 * pj.object_rise_m}, {"slip_mm", 1e3 * pj.slip_m},
                  {"drift_mm", 1e3 * pj.drift_m},      {"tilt_deg", pj.tilt_deg},
                  {"force_left_n", pj.pad_force_n[0]}, {"force_right_n", pj.pad_force_n[1]}};
  if (s_.mode == JudgeMode::both)
    out.verdicts.push_back(
        {"geometric", last_judgement_.outcome.success, last_judgement_.outcome.reason, {}});
  out.verdicts.push_back(std::move(phys));
  return out;
}

}  // namespace pretouch::sim
