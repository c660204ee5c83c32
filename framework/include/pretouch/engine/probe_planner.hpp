#pragma once

#include <string>
#include <vector>

#include "pretouch/config/config.hpp"
#include "pretouch/core/cloud.hpp"
#include "pretouch/core/grasp.hpp"
#include "pretouch/core/probe.hpp"
#include "pretouch/plugin/motion_checker.hpp"
#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch {

/// A probe of one finger's contact area, or why there is none. Copyable value.
struct ProbePlan {
  bool ok = false;
  ProbeMotion motion;
  Pose world_T_tool = Pose::Identity();  ///< The gripper at the probe's start.
  std::string why_not;                   ///< When !ok: why the probe cannot run.
  bool repeat = false;                   ///< !ok because a probe already ran there.
  /// What ends the travel short of backoff + overshoot ("" when nothing does): a sensed cell,
  /// the palm or the other finger at a hypothesised cell, or one off the sensor's axis.
  std::string limited_by;
};

/// How the closed fingertips' end faces, moving from a sensor pose along the sensor's z, would
/// meet a cloud: the distance at which the probing finger's face meets its first cell, the
/// distance at which the other finger's face meets its first (travel + a cell when none), and
/// the mean offset of the probing finger's leading cells from its sensor along sensor y
/// (`lateral_m`) and sensor x (`across_m`, across the finger's thickness).
struct FaceContact {
  double own_first_m = 0, other_first_m = 0, lateral_m = 0, across_m = 0;
};

/// Plans pretouch probes (Section V of the paper): a straight, slow motion of the closed gripper,
/// fingertip first, along a candidate's closing direction toward one finger's contact area, from
/// `loop.probe_backoff_m` before it to `loop.probe_overshoot_m` past it. Immutable; const methods
/// are safe to call from several threads (the motion checker passed to `clear` is not).
class PRETOUCH_API ProbePlanner {
 public:
  /// `up`: the table's normal (world frame).
  ProbePlanner(const LoopConfig& loop, const GripperModel& gripper, double resolution_m,
               const Vec3& up);

  /// The probe's start poses, direction and nominal travel toward finger `f`'s contact area of
  /// `g` (`loop.probe_target` says which point: first_touch, contact or knn_centroid), one per
  /// way of holding the closed gripper: the other finger beside the probing one along the table
  /// normal (above, below) or across it (to either side), in that order, each pair with the other
  /// finger furthest behind the believed surface first. In each the sensor is the gripper's
  /// leading point and the aim slides across the fingertip's face onto the cells it would meet
  /// first. choose() takes the first that `clear` lets through.
  std::vector<ProbePlan> aimings(const GraspCandidate& g, Finger f, const FingerStability& fs,
                                 const ProbabilisticCloud& cloud) const;

  /// The first of aimings().
  ProbePlan aim(const GraspCandidate& g, Finger f, const FingerStability& fs,
                const ProbabilisticCloud& cloud) const;

  /// The probe of finger `f`'s contact to run: the first of aimings() that, passed through
  /// unlessRepeated(`done`) and, with a motion checker, clear() from `home`, can run; without
  /// one, the first one's reason why not (`repeat` when a probe already ran there).
  ProbePlan choose(const GraspCandidate& g, Finger f, const FingerStability& fs,
                   const ProbabilisticCloud& cloud, const std::vector<ProbeMotion>& done,
                   MotionChecker* motion, const Pose& home) const;

  /// `plan`, unless a probe in `done` already ran at the same place in the same direction (the
  /// map there already holds what the sensor said): then !ok with `repeat`.
  ProbePlan unlessRepeated(ProbePlan plan, const std::vector<ProbeMotion>& done) const;

  /// `plan` with its travel cleared by the motion checker: a free path from `home` to the start
  /// (every believed cell blocks), then the travel, on which only sensed cells
  /// (p >= loop.probe_obstacle_min_p) stop the probing fingertip while the palm and the other
  /// finger stay clear of every believed cell; !ok when that leaves less than half the backoff.
  ProbePlan clear(ProbePlan plan, MotionChecker& motion, const Pose& home,
                  const ProbabilisticCloud& cloud) const;

  /// Where finger `f` of `g`, closing, would first meet the believed surface: of the cells in the
  /// finger's sweep, the outermost along the closing direction, ties broken toward the pad centre
  /// (on a rounded object the tangent point, met face on). Without a cell in the sweep, the
  /// planner's contact.
  Vec3 firstTouch(const GraspCandidate& g, Finger f, const ProbabilisticCloud& cloud) const;

  /// How the closed fingertips' faces meet `cloud` moving from `world_T_sensor` for `travel_m`;
  /// the other finger lies toward sensor x of sign `other_sign`.
  FaceContact faceContact(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                          double other_sign, double travel_m) const;

 private:
  ProbePlan aimWith(Finger f, const Vec3& dir, const Vec3& target, const Vec3& tool_y,
                    const ProbabilisticCloud& cloud) const;
  bool sensedCellOnAxis(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                        double blocked_m) const;

  LoopConfig loop_;
  GripperModel gripper_;
  double resolution_m_;
  Vec3 up_;
};

}  // namespace pretouch
