#pragma once

#include <cstdint>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/abi.hpp"
#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch {

struct ScanStats {
  std::size_t points_in = 0;       ///< Pixels in the frame.
  std::size_t points_used = 0;     ///< Finite returns inside range and workspace.
  std::size_t free_cells = 0;      ///< Distinct cells the rays passed through.
  std::size_t occupied_cells = 0;  ///< Distinct endpoint cells.
  std::size_t cells_updated = 0;
};

/// A depth camera's models (Kinect, ...): the forward model renders what the camera would see
/// of a ground truth (simulation); the inverse model integrates a frame into the map.
/// Contract: const and thread-safe; `render` is deterministic for a given seed; `integrate`
/// updates each cell at most once per frame, ignores non-finite points and points beyond range.
class PRETOUCH_API DepthSensor : public Plugin {
 public:
  ~DepthSensor() override;
  virtual DepthFrame render(const GroundTruth& world, const Pose& world_T_camera,
                            std::uint64_t seed) const = 0;
  /// `workspace_world`: rays are cropped to this box (world frame); an empty box (min == max)
  /// means no crop.
  virtual ScanStats integrate(const DepthFrame& frame, const Box& workspace_world,
                              OccupancyMap& map) const = 0;
};

}  // namespace pretouch
