#pragma once

// Helpers both shape priors use: the combination rule parameter and reads of what the sensor
// left in the map.

#include <string>

#include "pretouch/config/params.hpp"
#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/map/occupancy_map.hpp"

namespace pretouch::priors {

/// The `rule` parameter: how an inferred probability meets the map (see PriorRule).
inline ParamSpec ruleParam() {
  return stringParam("rule", "set", {"set", "add_log_odds"},
                     "set: the cell takes the inferred p unless the sensor said more (the paper); "
                     "add_log_odds: l += logit(p), clamped (the authors' later code)");
}
inline PriorRule parseRule(const std::string& s) {
  if (s == "set") return PriorRule::set;
  if (s == "add_log_odds") return PriorRule::add_log_odds;
  throw Error("rule '" + s + "' is not one of: set, add_log_odds");
}

/// What the sensor said about a cell before the prior ran.
enum class Sensed { unknown, free, occupied };
struct CellState {
  Sensed sensed = Sensed::unknown;
  double p = 0.5;
};
inline CellState cellState(const octomap::OcTree& tree, const CellKey& key) {
  const octomap::OcTreeNode* n = tree.search(key);
  if (!n) return {};
  const double p = n->getOccupancy();
  return {p > 0.5 ? Sensed::occupied : (p < 0.5 ? Sensed::free : Sensed::unknown), p};
}

/// World position of pixel `i`, or false when it has no usable return (non-finite, behind the
/// camera, or an index outside the frame).
inline bool pixelWorld(const DepthFrame& frame, long i, Vec3* out) {
  if (i < 0 || i >= static_cast<long>(frame.points_camera.size())) return false;
  const Vec3f& p = frame.points_camera[static_cast<std::size_t>(i)];
  if (!p.allFinite() || p.z() <= 0.0f) return false;
  *out = frame.world_T_camera * p.cast<double>();
  return out->allFinite();
}

inline octomap::point3d toOcto(const Vec3& v) {
  return octomap::point3d(static_cast<float>(v.x()), static_cast<float>(v.y()),
                          static_cast<float>(v.z()));
}

}  // namespace pretouch::priors
