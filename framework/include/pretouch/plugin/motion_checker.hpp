#pragma once

#include <string>
#include <vector>

#include "pretouch/core/gripper.hpp"
#include "pretouch/core/table.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

struct MotionPlan {
  bool found = false;
  std::vector<Pose> waypoints;  ///< Tool poses, world frame, from start to goal.
  double planning_time_s = 0.0;
  std::string reason;  ///< Why not, when !found.
};

/// Checks and plans free gripper motions against the current map and table.
/// Contract: `setEnvironment` takes a reference to the map that stays valid and unmodified until
/// the next setEnvironment call or the checker's destruction. Not thread-safe.
class PRETOUCH_API MotionChecker : public Plugin {
 public:
  ~MotionChecker() override;
  virtual void setEnvironment(const OccupancyMap& map, const TablePlane& table,
                              const GripperModel& gripper) = 0;
  /// A collision-free path for the gripper (at `opening_m`) from `start` to `goal`.
  virtual MotionPlan planPath(const Pose& world_T_start, const Pose& world_T_goal,
                              double opening_m) = 0;
  /// Cells with p above this are obstacles (the plugin's configured value until changed). The
  /// trial raises it while a pretouch probe enters uncertain space, where only sensed cells must
  /// be avoided: hypothesised cells are what the probe is there to test.
  virtual double obstacleThreshold() const = 0;
  virtual void setObstacleThreshold(double min_p) = 0;
  /// Whether the straight segment is free; if not, `why` says where it collides.
  virtual bool segmentFree(const Pose& world_T_from, const Pose& world_T_to, double opening_m,
                           std::string* why) = 0;
};

}  // namespace pretouch
