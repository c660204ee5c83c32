#pragma once

#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch {

/// One cell of the occupancy map handed to planners: its centre and occupancy probability.
struct ProbabilisticPoint {
  Vec3 position_m = Vec3::Zero();  ///< Cell centre, world frame.
  double p = 0.5;                  ///< Occupancy probability in [0, 1].
  /// A sensor saw the cell occupied (the depth camera before the priors, or a probe's detected
  /// surface) rather than a prior inferring it; meaningful only where the cloud's `provenance`
  /// says so.
  bool sensed = false;
};

/// The cells of the map whose probability reached a threshold (0.5 by default: "possibly
/// occupied"), each with its probability. Planners weight points by `p`, so sensed cells (p near
/// the clamp, 0.97) count more than hypothesised ones (priors, p just above 0.5). Copyable value.
struct ProbabilisticCloud {
  std::vector<ProbabilisticPoint> points;
  double resolution_m = 0.005;  ///< Cell size the points came from.
  /// The points' `sensed` flags are set. A prior raises the cells next to the surface it grows
  /// from to about that surface's p (behind a lid seen twice, 0.845 * exp(-4 x)), so p alone
  /// cannot tell a hypothesis from a seen surface; without provenance (a cloud read from a
  /// file, one built by hand) consumers tell them apart by p.
  bool provenance = false;

  bool empty() const { return points.empty(); }
  std::size_t size() const { return points.size(); }
  /// Sum of p over all points: the "probability mass" of the cloud.
  double mass() const;
};

}  // namespace pretouch
