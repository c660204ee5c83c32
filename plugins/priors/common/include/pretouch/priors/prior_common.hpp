#pragma once

// Helpers both shape priors use: the combination rule parameter and reads of what the sensor
// left in the map.

#include <string>

#include "pretouch/config/params.hpp"
#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/parallel.hpp"
#include "pretouch/map/occupancy_map.hpp"

namespace pretouch::priors {

/// The `rule` parameter: how an inferred probability meets the map (see PriorRule).
inline void bindRule(ParamBinder& b, PriorRule& rule) {
  b.choice("rule", rule, {{"set", PriorRule::set}, {"add_log_odds", PriorRule::add_log_odds}},
           "set: the cell takes the inferred p unless the sensor said more (the paper); "
           "add_log_odds: l += logit(p), clamped (the authors' later code)");
}

/// What the sensor said about a cell before the prior ran.
enum class Sensed { unknown, free, occupied };
struct CellState {
  Sensed sensed = Sensed::unknown;
  double p = 0.5;
};
inline CellState cellState(const octomap::OcTreeNode* n) {
  if (!n) return {};
  const double p = n->getOccupancy();
  return {p > 0.5 ? Sensed::occupied : (p < 0.5 ? Sensed::free : Sensed::unknown), p};
}
inline CellState cellState(const octomap::OcTree& tree, const CellKey& key) {
  return cellState(tree.search(key));
}
/// The same through a CellSearch (cheaper for neighbouring keys, as along a ray).
inline CellState cellState(CellSearch& search, const CellKey& key) {
  return cellState(search.find(key));
}

/// World position of pixel `i`, or false when it has no usable return (non-finite, behind the
/// camera, or an index outside the frame).
[[gnu::always_inline]] inline bool pixelWorld(const DepthFrame& frame, long i, Vec3* out) {
  if (i < 0 || i >= static_cast<long>(frame.points_camera.size())) return false;
  const Vec3f& p = frame.points_camera[static_cast<std::size_t>(i)];
  if (!p.allFinite() || p.z() <= 0.0f) return false;
  // world_T_camera * p with the operations of Eigen's Transform * vector in the same order (the
  // same bits), inline: the out-of-line call cost more than the rest of a prior's pixel loop.
  const Eigen::Matrix4d& m = frame.world_T_camera.matrix();
  const double x = p.x(), y = p.y(), z = p.z();
  *out = Vec3(((m(0, 0) * x + m(0, 1) * y) + m(0, 2) * z) + m(0, 3),
              ((m(1, 0) * x + m(1, 1) * y) + m(1, 2) * z) + m(1, 3),
              ((m(2, 0) * x + m(2, 1) * y) + m(2, 2) * z) + m(2, 3));
  return out->allFinite();
}

/// fn(0) and fn(1), on two threads when the process's thread budget allows: the priors' loops
/// split in two halves whose outputs are joined in order, which gives the single loop's result.
template <class Fn>
void inTwoHalves(Fn&& fn) {
  parallelFor(2, fn);
}

inline octomap::point3d toOcto(const Vec3& v) {
  return octomap::point3d(static_cast<float>(v.x()), static_cast<float>(v.y()),
                          static_cast<float>(v.z()));
}

}  // namespace pretouch::priors
