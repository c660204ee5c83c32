#pragma once

// Geometry every grasp planner of this folder shares: input checks, the gripper's volumes, the
// table test, the pads' contact points and candidate assembly. Plain Eigen, no PCL or CGAL.

#include <array>
#include <string>
#include <vector>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/grasp.hpp"
#include "pretouch/core/table.hpp"

namespace pretouch::planning {

/// Throws pretouch::Error (naming `who`) when the cloud has a non-finite position or
/// probability, or a non-positive resolution.
void checkCloud(const ProbabilisticCloud& cloud, const std::string& who);
/// Throws pretouch::Error when the gripper's boxes or opening range make no sense.
void checkGripper(const GripperModel& gripper, const std::string& who);
/// The table's unit normal; throws pretouch::Error when the normal is zero or not finite.
Vec3 tableNormal(const TablePlane& table, const std::string& who);

/// The volumes that must stay clear of occupied cells, tool frame: palm, left finger, right finger.
std::array<Box, 3> gripperBoxes(const GripperModel& gripper, double opening_m);

/// Lowest height above the table over every corner of the gripper's boxes at a tool pose (world).
double lowestGripperHeight(const GripperModel& gripper, double opening_m, const Pose& world_T_tool,
                           const TablePlane& table);

/// True when a point with p >= min_p lies inside the palm or a finger at the pose (brute force;
/// the reference check tests use and the hull planner's last word on a candidate).
bool gripperHitsCloud(const GripperModel& gripper, double opening_m, const Pose& world_T_tool,
                      const ProbabilisticCloud& cloud, double min_p);

/// Where each pad meets the object: among the points between the pads (tool frame: inside the
/// closing region), the extreme one along the closing axis (largest y for the left pad, smallest
/// for the right) of the cells lying wholly under the pad's footprint. Of the cells tied at the
/// extreme (a flat face), the one nearest the pad centre is the contact. Returns false when a
/// finger would meet the object first off its pad (a cell outside the footprint lies more than
/// one cell further out), which includes nothing under a pad: closing would then push or pinch
/// the object with the fingertip or the finger's root. `indices` restricts the search (nullptr:
/// every point).
bool findContacts(const ProbabilisticCloud& cloud, const std::vector<int>* indices,
                  const GripperModel& gripper, double opening_m, const Pose& world_T_tool,
                  std::array<Vec3, 2>* contacts_world);

/// A candidate with its pregrasp (gripper.pregrasp_backoff_m back along the approach), approach
/// direction (tool x) and closing axis (tool y) filled in from the pose.
GraspCandidate makeCandidate(const Pose& world_T_tool, const GripperModel& gripper,
                             double opening_m, double score, std::string family,
                             const std::array<Vec3, 2>& contacts_world);

/// The points of the largest group of cells that touch (26-connected on the cloud's lattice:
/// cells whose centres are at most one cell apart along each axis), in cloud order. The object
/// cloud the loop hands a planner holds every cell above the table, so a few stray cells (a
/// prior's seed on the table, a speck of depth noise) can lie far from the object; a planner
/// that takes the cloud's hull or extent as the object's shape must drop them first.
ProbabilisticCloud largestComponent(const ProbabilisticCloud& cloud);

/// Sorts best first (stable, so equal scores keep their generation order) and keeps `max_count`.
void rankCandidates(GraspCandidates& candidates, std::size_t max_count);

}  // namespace pretouch::planning
