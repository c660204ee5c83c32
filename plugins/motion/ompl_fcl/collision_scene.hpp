#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "pretouch/core/gripper.hpp"
#include "pretouch/core/table.hpp"
#include "pretouch/map/occupancy_map.hpp"

namespace pretouch::plugins {

/// What the gripper is checked against and how. Copyable value.
struct CollisionSceneOptions {
  /// Map cells with p above this are obstacles (0.5: hypothesised prior cells too).
  double obstacle_min_p = 0.5;
  /// The palm may reach this far past the face of an obstacle cell fainter than
  /// `palm_firm_min_p` (a hypothesis, whose surface lies somewhere in its cell); cells at least
  /// that sure stop it at their face, as they stop the fingers. 0: every cell stops it.
  double palm_inset_m = 0.0;
  double palm_firm_min_p = 0.84;
  /// With palm_inset_m, the palm above and below the fingers' height may reach that far into
  /// every obstacle cell, firm ones too.
  bool palm_outside_pads_inset = false;
  double table_thickness_m = 0.05;
  /// Table size used along an axis whose extent the segmentation left at 0 (unknown).
  double table_default_extent_m = 4.0;
  /// Every gripper box grows by this on each side.
  double clearance_m = 0.0;
  /// Straight segments are checked at poses this far apart in translation and in rotation.
  double step_m = 0.002;
  double step_rad = 2.0 * 3.14159265358979323846 / 180.0;
};

/// Result of checking a straight segment.
struct SegmentCheck {
  bool free = true;
  std::size_t steps = 0;            ///< Intervals the segment was cut into.
  std::size_t first_hit = 0;        ///< Index (0 = from, steps = to) of the first colliding pose.
  double last_free_fraction = 1.0;  ///< Fraction of the segment up to the last free pose.
};

/// The gripper (palm and two finger boxes, tool frame = PR2 wrist roll link) against FCL's OcTree
/// over the live map and a box for the table. The octree reads the map's tree in place: the map
/// must stay valid and unmodified until the next setEnvironment. Not thread-safe (it reuses its
/// collision objects between calls); not copyable.
class CollisionScene {
 public:
  explicit CollisionScene(const CollisionSceneOptions& options);
  ~CollisionScene();
  CollisionScene(const CollisionScene&) = delete;
  CollisionScene& operator=(const CollisionScene&) = delete;

  void setEnvironment(const OccupancyMap& map, const TablePlane& table,
                      const GripperModel& gripper);
  bool ready() const;
  /// Cells with p above `min_p` are obstacles from now on (the map stays as set).
  void setObstacleThreshold(double min_p);
  const CollisionSceneOptions& options() const;
  const GripperModel& gripper() const;

  /// Throws pretouch::Error unless the opening is finite and within the gripper's range.
  void checkOpening(double opening_m) const;

  /// Whether the gripper at `world_T_tool` with fingers `opening_m` apart touches nothing.
  bool poseFree(const Pose& world_T_tool, double opening_m);
  /// What the gripper at this pose touches, as a sentence ("left finger hits map cell at (x, y, z)
  /// mm with p = 0.55"); empty if it touches nothing. Slower than poseFree: for messages only.
  std::string explain(const Pose& world_T_tool, double opening_m);

  /// In which order a segment's poses are checked: `along` from the start (so `first_hit` is the
  /// first collision on the way), or `bisect` (the end, then midpoints of ever smaller intervals:
  /// a blocked segment is usually rejected after a few checks; `first_hit` is then just some hit).
  enum class Order { along, bisect };
  /// Checks the straight segment (linear in translation, slerp in rotation) at the configured step.
  /// With `check_from` false the first pose is taken as known free.
  SegmentCheck checkSegment(const Pose& from, const Pose& to, double opening_m,
                            bool check_from = true, Order order = Order::along);

  /// How many pose checks ran since construction (for benchmarks and tests).
  std::size_t poseChecks() const;
  /// Map cells above the obstacle threshold when setEnvironment ran.
  std::size_t obstacleCells() const;

  struct Impl;  ///< Implementation detail (FCL objects stay out of this header).

 private:
  std::unique_ptr<Impl> impl_;
};

/// The pose a fraction `t` in [0, 1] along the straight segment from `a` to `b`.
Pose interpolatePose(const Pose& a, const Pose& b, double t);

}  // namespace pretouch::plugins
