#pragma once

#include <array>
#include <string>
#include <vector>

#include "pretouch/core/gripper.hpp"

namespace pretouch {

/// One planned grasp. Copyable value; all poses in the world frame.
struct GraspCandidate {
  Pose world_T_tool = Pose::Identity();      ///< Tool (wrist roll link) pose at the grasp.
  Pose world_T_pregrasp = Pose::Identity();  ///< Same orientation, backed off along -approach.
  Vec3 approach_dir = Vec3::UnitX();         ///< Unit; tool x in world.
  Vec3 closing_axis = Vec3::UnitY();         ///< Unit; tool y in world (left finger on +).
  double opening_m = 0.0;                    ///< Gap to open to before the approach.
  double score = 0.0;                        ///< Planner's quality; higher is better.
  std::string family;                        ///< e.g. "overhead_x", "side", "high_point".
  /// Where each pad is expected to meet the object (left, right), world frame.
  std::array<Vec3, 2> contacts_world{Vec3::Zero(), Vec3::Zero()};

  /// World position of a finger's pad centre at the candidate's opening.
  Vec3 padCentreWorld(const GripperModel& g, Finger f) const {
    return world_T_tool * g.padCentre(f, opening_m);
  }
};

using GraspCandidates = std::vector<GraspCandidate>;

}  // namespace pretouch
