#pragma once

#include <array>
#include <string>

#include "pretouch/core/grasp.hpp"
#include "pretouch/core/outcome.hpp"
#include "sim_world.hpp"

namespace pretouch::sim {

/// How a grasp is judged against the true shape. The criterion, in order:
///  1. The candidate's opening lies within the gripper's range.
///  2. Approach: the gripper moves in a straight line from the pregrasp to the grasp pose with the
///     fingers at that opening; at every step of `approach_step_m` the palm box and both finger
///     boxes are tested against the objects. Any contact is a disturbance (the object would have
///     been pushed before the fingers closed): the grasp fails and `disturbed` is set. Reaching
///     below the table top fails the grasp too (no disturbance).
///  3. Closing: each finger moves inward along the closing axis in steps of `close_step_m` until
///     its box touches an object (or it reaches the middle). The floating gripper is compliant
///     along that axis: each finger stops at its own first contact and the object does not move.
///  4. The contact of each finger is found by rays from a grid on the finger's inner face along
///     the closing direction; the pad is in contact if a ray from the pad area meets the surface
///     within `pad_tolerance_m` of the finger's nearest contact.
///  5. Success needs both pads in contact, each contact normal within the friction cone
///     (half angle atan(mu)) of the closing axis (facing the finger), and the two contacts on
///     the same object.
///  6. And it must lift the object: each pad must touch (by the rule of 4) a body of the object
///     that does not detach. A pad on only a plunger, a loose lid or the like pulls that away
///     and leaves the object on the table; the reason names the body and what it does.
/// Limits: no dynamics, gravity, mass or lift (a stable pinch high on a tall object counts),
/// single-point contacts with face normals of the tessellation, no pushing while closing, and
/// the gripper sweep is sampled (a feature thinner than a step along the approach can be missed).
struct GraspJudgeParams {
  double mu = 0.5;
  double approach_step_m = 0.002;
  double close_step_m = 0.0005;
  double pad_tolerance_m = 0.002;
};

/// What the judge found, beyond the outcome (for tests and logs).
struct GraspJudgement {
  GraspOutcome outcome;
  std::array<bool, 2> pad_contact{false, false};  ///< left, right
  std::array<Vec3, 2> contact_point_m{Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 2> contact_normal{Vec3::Zero(), Vec3::Zero()};  ///< Out of the object.
  std::array<double, 2> normal_angle_rad{0.0, 0.0};  ///< To the closing axis, per finger.
  /// The body (SimWorld::Placed::bodies) of each finger's contact point; -1 without contact.
  std::array<int, 2> contact_body{-1, -1};
  double final_opening_m = 0.0;
  /// The opening was in range and the approach touched nothing: the grasp reached the close
  /// (what a physics lift test starts from).
  bool approach_clear = false;
};

GraspJudgement judgeGrasp(const SimWorld& world, const GripperModel& gripper,
                          const GraspCandidate& grasp, const GraspJudgeParams& params);

/// Which part of the gripper (palm, left finger, right finger; in that order) meets which object
/// at a tool pose; object -1: none.
struct GripperHit {
  int object = -1;
  const char* part = "";
};
GripperHit gripperHitsObject(const SimWorld& world, const GripperModel& gripper,
                             const Pose& world_T_tool, double opening_m);

}  // namespace pretouch::sim
