#pragma once

// How far behind what the sensor saw an object can reach, for the priors that fill the space
// the sensor could not see.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pretouch/core/pose.hpp"
#include "pretouch/core/table.hpp"

namespace pretouch::priors {

/// The part of the table-plane footprint an object seen from one side may cover: the shape prior
/// of round and boxy household objects (cups, jugs, bottles, boxes) that completion from one view
/// relies on. Seen from the sensor's foot on the table along `h` (toward the object), with `a`
/// across, the footprint runs along `a` over the points' extent and along `h` from the nearest
/// point back to one of two backs, both grown by `margin_m`:
///  - Shape::box: the nearest point plus `depth_per_width` times the width (about as deep as
///    wide);
///  - Shape::mirror: the front reflected through the object's centre. Boxes, cylinders and
///    ellipses are point-symmetric about their axis: the back at `a` is the front at the
///    mirrored `a`, as far behind the centre as that is in front of it. The centre lies midway
///    between the two points farthest apart across the line of sight (a box's opposite corners,
///    a cylinder's silhouette). A box turned 45 degrees is a diamond, not the square around it;
///    a box whose lid was seen ends where the lid does. The centre is never nearer than half of
///    Shape::box's depth behind the nearest point: a cylinder is as deep as wide, and a flat
///    face seen head-on gives no depth of its own. So a face seen head-on gets Shape::box's
///    rectangle, and a turned box that rectangle without the corners behind it.
/// With `points_on_object` (points the sensor saw on the object, not a shadow on the table), never
/// short of the farthest point (Shape::box) or of the farthest point at each `a` (Shape::mirror):
/// what it saw of the top (a box's lid, a jug's rim) reaches as far back as the object does. An
/// empty bound contains everything. Copyable value.
class DepthBound {
 public:
  enum class Shape { box, mirror };

  DepthBound() = default;
  DepthBound(const std::vector<Vec3>& points, const Vec3& sensor_origin, const TablePlane& table,
             double depth_per_width, double margin_m, bool points_on_object,
             Shape shape = Shape::box) {
    if (points.empty() || !(depth_per_width > 0) || !(margin_m > 0)) return;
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
    double h_lo = kInf, a_lo = kInf, a_hi = -kInf;
    for (const Vec3& p : points) {
      const Vec3 d = p - origin_;
      h_lo = std::min(h_lo, d.dot(h_));
      a_lo = std::min(a_lo, d.dot(a_)), a_hi = std::max(a_hi, d.dot(a_));
    }
    const double width = a_hi - a_lo;
    if (!std::isfinite(width) || !std::isfinite(h_lo)) return;
    // Per strip across the line of sight, one margin wide (at most kMaxStrips of them): the
    // nearest and farthest point.
    bin_m_ = std::max(margin_m, width / kMaxStrips);
    a_lo_ = a_lo;
    const std::size_t bins = static_cast<std::size_t>((a_hi - a_lo) / bin_m_) + 1;
    std::vector<double> near(bins, kInf), far(bins, -kInf);
    for (const Vec3& p : points) {
      const Vec3 d = p - origin_;
      const std::size_t i = binOf(d.dot(a_), bins);
      near[i] = std::min(near[i], d.dot(h_)), far[i] = std::max(far[i], d.dot(h_));
    }
    fillGaps(near), fillGaps(far);
    back_.assign(bins, h_lo + depth_per_width * width);
    if (shape == Shape::mirror) {
      // The centre: midway between the outermost strips (each the middle of its near and far).
      // Never nearer than half the bound's own depth: a cylinder's outermost strips lie in front
      // of its silhouette (the surface turns away), and a flat face seen head-on gives no depth.
      const double h_c = std::max(0.25 * (near.front() + far.front() + near.back() + far.back()),
                                  h_lo + 0.5 * depth_per_width * width);
      for (std::size_t i = 0; i < bins; ++i) back_[i] = 2.0 * h_c - near[bins - 1 - i];
    }
    // A box reaches back to the farthest point anywhere; a mirrored front, strip by strip.
    const double far_all = *std::max_element(far.begin(), far.end());
    for (std::size_t i = 0; i < bins; ++i) {
      if (points_on_object) back_[i] = std::max(back_[i], shape == Shape::box ? far_all : far[i]);
      back_[i] += margin_m;
    }
    h_lo_ = h_lo - margin_m;
    a_lo_m_ = a_lo - margin_m, a_hi_m_ = a_hi + margin_m;
    valid_ = true;
  }

  /// False when no bound applies (no points, no prior, or the object right under the sensor).
  bool valid() const { return valid_; }

  bool contains(const Vec3& p) const {
    if (!valid_) return true;
    const Vec3 d = p - origin_;
    const double h = d.dot(h_), a = d.dot(a_);
    return a >= a_lo_m_ && a <= a_hi_m_ && h >= h_lo_ && h <= back_[binOf(a, back_.size())];
  }

  /// How far the bound reaches along the line of sight from its nearest point, at its deepest
  /// (metres).
  double depth_m() const {
    return valid_ ? *std::max_element(back_.begin(), back_.end()) - h_lo_ : kInf;
  }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr double kMaxStrips = 4096;

  std::size_t binOf(double a, std::size_t bins) const {
    const double i = std::floor((a - a_lo_) / bin_m_);
    return static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(bins - 1)));
  }
  /// Strips no point fell in (a thin handle's gap, a pixel column lost to noise) take the mean
  /// of the nearest filled strips on either side.
  static void fillGaps(std::vector<double>& v) {
    std::vector<double> left(v.size()), right(v.size());
    double last = kNaN;
    for (std::size_t i = 0; i < v.size(); ++i) left[i] = last = std::isfinite(v[i]) ? v[i] : last;
    last = kNaN;
    for (std::size_t i = v.size(); i-- > 0;) right[i] = last = std::isfinite(v[i]) ? v[i] : last;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        v[i] = std::isnan(left[i])    ? right[i]
               : std::isnan(right[i]) ? left[i]
                                      : 0.5 * (left[i] + right[i]);
  }
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  bool valid_ = false;
  Vec3 origin_ = Vec3::Zero(), h_ = Vec3::UnitX(), a_ = Vec3::UnitY();
  double h_lo_ = 0, a_lo_ = 0, bin_m_ = 1, a_lo_m_ = 0, a_hi_m_ = 0;
  std::vector<double> back_;  ///< per strip: the farthest h the object can reach
};

}  // namespace pretouch::priors
