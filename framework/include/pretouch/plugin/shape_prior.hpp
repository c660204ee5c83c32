#pragma once

#include <string>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/table.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

struct PriorStats {
  std::size_t rays = 0;           ///< Rays the prior cast.
  std::size_t cells_written = 0;  ///< Cells whose probability it changed.
};

/// Infers unseen shape after a depth scan (occlusion, transparency, ...). Called once per scan,
/// after the depth model has integrated the frame, in the configured order.
/// Contract: reads the frame and segmentation, writes only through OccupancyMap::applyPrior with
/// the rule it was configured with; never raises a cell the sensor observed as free above 0.5.
class PRETOUCH_API ShapePrior : public Plugin {
 public:
  ~ShapePrior() override;
  virtual PriorStats apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                           OccupancyMap& map) const = 0;
};

}  // namespace pretouch
