#pragma once

#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch {

/// One cell of the occupancy map handed to planners: its centre and occupancy probability.
struct ProbabilisticPoint {
  Vec3 position_m = Vec3::Zero();  ///< Cell centre, world frame.
  double p = 0.5;                  ///< Occupancy probability in [0, 1].
};

/// The cells of the map whose probability reached a threshold (0.5 by default: "possibly
/// occupied"), each with its probability. Planners weight points by `p`, so sensed cells (p near
/// the clamp, 0.97) count more than hypothesised ones (priors, p just above 0.5). Copyable value.
struct ProbabilisticCloud {
  std::vector<ProbabilisticPoint> points;
  double resolution_m = 0.005;  ///< Cell size the points came from.

  bool empty() const { return points.empty(); }
  std::size_t size() const { return points.size(); }
  /// Sum of p over all points: the "probability mass" of the cloud.
  double mass() const;
};

}  // namespace pretouch
