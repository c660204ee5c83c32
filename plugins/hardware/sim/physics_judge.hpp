#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/core/grasp.hpp"
#include "pretouch/core/gripper.hpp"
#include "scene.hpp"

namespace pretouch::sim {

/// The lift test of the physics judge (MuJoCo; see docs/simulation.md). PR2-like defaults.
struct PhysicsJudgeParams {
  double grip_force_n = 20.0;  ///< Squeeze of each pad once closed (force-limited grip).
  double lift_height_m = 0.10;
  double lift_time_s = 1.0;
  double hold_time_s = 0.5;
  double close_time_s = 0.4;  ///< Closing and settling before the lift starts.
  double tilt_limit_deg = 15.0;
  /// How far the object's centre of mass may fall behind the hand (relative to it) and still
  /// count as lifted with it.
  double slip_limit_m = 0.01;
  double timestep_s = 0.002;
};

/// What the lift test found. Every number comes from the simulation, which is deterministic:
/// the same scene, poses and grasp give the same numbers bit for bit.
struct PhysicsJudgement {
  bool success = false;
  std::string reason;
  double object_rise_m = 0.0;  ///< Of the object's centre of mass, start of lift to end of hold.
  double hand_rise_m = 0.0;
  /// How far the centre of mass fell behind the hand's rise (what the slip limit bounds).
  double slip_m = 0.0;
  /// How far the centre of mass moved relative to the hand, in all directions (swinging
  /// included).
  double drift_m = 0.0;
  double tilt_deg = 0.0;  ///< The object's z axis, end of hold against before the close.
  std::array<bool, 2> pad_contact{false, false};  ///< At the end of the hold; left, right.
  std::array<double, 2> pad_force_n{0.0, 0.0};    ///< Normal force on the object, per finger.
  double final_opening_m = 0.0;
  int steps = 0;
};

/// The scene (table, its objects as convex pieces with their materials' mass and friction, the
/// floating gripper with two force-controlled fingers) as a MuJoCo model, compiled once from an
/// MJCF built in memory (the compiled model is shared by every judge of the same scene and
/// gripper in the process). Not thread-safe (one simulation state); build one per thread.
class PhysicsJudge {
 public:
  /// Throws pretouch::Error when MuJoCo refuses the model (its message included).
  PhysicsJudge(const Scene& scene, const GripperModel& gripper, const PhysicsJudgeParams& params);
  ~PhysicsJudge();
  PhysicsJudge(const PhysicsJudge&) = delete;
  PhysicsJudge& operator=(const PhysicsJudge&) = delete;

  /// Closes the gripper at the grasp pose (the approach is the geometric judge's business),
  /// lifts and holds. `world_T_object` holds each scene object's pose. Throws pretouch::Error if
  /// MuJoCo raised a warning (a blow-up or an overflow is a fault of the judge, not a verdict).
  PhysicsJudgement judge(const std::vector<Pose>& world_T_object, const GraspCandidate& grasp);

  /// The MJCF text the model was compiled from (for tests and debugging).
  const std::string& mjcf() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pretouch::sim
