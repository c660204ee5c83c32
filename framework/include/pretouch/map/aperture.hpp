#pragma once

#include "pretouch/core/probe.hpp"
#include "pretouch/map/occupancy_map.hpp"

namespace pretouch {

/// The inverse model shared by short-range pretouch sensors with a round opening (seashell,
/// electric field, ...): the cells under the aperture footprint (a disc of `aperture_radius_m` at
/// right angles to the sensor's z) in front of the opening. A detection raises the cells at the
/// estimated distance to `p_hit`; no detection lowers every cell out to `range_m` to `p_miss`.
/// Each cell is updated once per measurement. Returns the cells updated (0 for a measurement that
/// is not Status::ok or has a non-finite pose).
PRETOUCH_API std::size_t integrateApertureMeasurement(const PretouchMeasurement& m,
                                                      double aperture_radius_m, double range_m,
                                                      double p_hit, double p_miss,
                                                      OccupancyMap& map);

/// As above, and a detection also supports the hypothesis around it: cells the map already holds
/// as possibly occupied (p > 0.5) within `support_radius_m` of the detected point, not in front
/// of it, are raised by logodds(p_hit) scaled down linearly to 0 at that radius. A surface found
/// where the priors put one makes their surface nearby likelier too; a fingertip-wide patch
/// (the authors' code spreads a hit over a 1.5 cm sphere) is what a grasp's contact area needs.
/// `support_radius_m` 0 is the plain model.
PRETOUCH_API std::size_t integrateApertureMeasurement(const PretouchMeasurement& m,
                                                      double aperture_radius_m, double range_m,
                                                      double p_hit, double p_miss,
                                                      double support_radius_m, OccupancyMap& map);

}  // namespace pretouch
