#pragma once

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/grasp.hpp"
#include "pretouch/core/table.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

/// Plans grasps on the probabilistic cloud of one object.
/// Contract: returns candidates ranked best first (possibly none: an empty or degenerate cloud
/// gives none, never a guess); every candidate's gripper at its opening is clear of the cloud's
/// points with p >= the planner's collision threshold; poses in the world frame; const and
/// reentrant (no state kept between calls).
class PRETOUCH_API GraspPlanner : public Plugin {
 public:
  ~GraspPlanner() override;
  virtual GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                               const TablePlane& table) const = 0;
};

}  // namespace pretouch
