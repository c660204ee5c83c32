#pragma once

// How far behind what the sensor saw an object can reach, for the priors that fill the space
// the sensor could not see.

#include <algorithm>
#include <limits>
#include <vector>

#include "pretouch/core/pose.hpp"
#include "pretouch/core/table.hpp"

namespace pretouch::priors {

/// The part of the table-plane footprint an object seen from one side may cover if it is about
/// as deep, along the line of sight, as it is wide across it: the shape prior of round and
/// boxy household objects (cups, jugs, bottles, boxes) that completion from one view relies on
/// (the back mirrors the front). Seen from the sensor's foot on the table along `h` (toward the
/// object), with `a` across: along `a`, the points' extent; along `h`, from the nearest point to
/// the nearest plus `depth_per_width` times the width, both grown by `margin_m`. With
/// `points_on_object` (points the sensor saw on the object, not a shadow on the table), never
/// short of the farthest point: what it saw of the top (a box's lid, a jug's rim) reaches as far
/// back as the object does. An empty bound contains everything. Copyable value.
class DepthBound {
 public:
  DepthBound() = default;
  DepthBound(const std::vector<Vec3>& points, const Vec3& sensor_origin, const TablePlane& table,
             double depth_per_width, double margin_m, bool points_on_object) {
    if (points.empty() || !(depth_per_width > 0)) return;
    const Vec3 n = table.normal.normalized();
    origin_ = sensor_origin;
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Vec3 h = mean - origin_;
    h -= h.dot(n) * n;
    if (!(h.norm() > 1e-6)) return;  // right under the sensor: no side faces it
    h_ = h.normalized();
    a_ = n.cross(h_);
    double h_lo = kInf, h_hi = -kInf, a_lo = kInf, a_hi = -kInf;
    for (const Vec3& p : points) {
      const Vec3 d = p - origin_;
      h_lo = std::min(h_lo, d.dot(h_)), h_hi = std::max(h_hi, d.dot(h_));
      a_lo = std::min(a_lo, d.dot(a_)), a_hi = std::max(a_hi, d.dot(a_));
    }
    h_lo_ = h_lo - margin_m;
    h_hi_ = h_lo + depth_per_width * (a_hi - a_lo);
    if (points_on_object) h_hi_ = std::max(h_hi_, h_hi);
    h_hi_ += margin_m;
    a_lo_ = a_lo - margin_m, a_hi_ = a_hi + margin_m;
    valid_ = true;
  }

  /// False when no bound applies (no points, no prior, or the object right under the sensor).
  bool valid() const { return valid_; }

  bool contains(const Vec3& p) const {
    if (!valid_) return true;
    const Vec3 d = p - origin_;
    const double h = d.dot(h_), a = d.dot(a_);
    return h >= h_lo_ && h <= h_hi_ && a >= a_lo_ && a <= a_hi_;
  }

  /// How far the bound reaches along the line of sight from its nearest point (metres).
  double depth_m() const { return valid_ ? h_hi_ - h_lo_ : kInf; }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  bool valid_ = false;
  Vec3 origin_ = Vec3::Zero(), h_ = Vec3::UnitX(), a_ = Vec3::UnitY();
  double h_lo_ = 0, h_hi_ = 0, a_lo_ = 0, a_hi_ = 0;
};

}  // namespace pretouch::priors
