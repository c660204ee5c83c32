#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/export.hpp"
#include "pretouch/core/pose.hpp"

namespace pretouch {

enum class Finger { left = 0, right = 1 };
inline const char* toString(Finger f) {
  return f == Finger::left ? "left" : "right";
}

/// An axis-aligned box in some frame (the frame is stated where a box is used).
struct Box {
  Vec3 min_m = Vec3::Zero();
  Vec3 max_m = Vec3::Zero();
  Vec3 centre() const { return 0.5 * (min_m + max_m); }
  Vec3 size() const { return max_m - min_m; }
  bool contains(const Vec3& x) const {
    return (x.array() >= min_m.array()).all() && (x.array() <= max_m.array()).all();
  }
};

/// A parallel-jaw gripper described in its tool frame (the PR2 wrist roll link: x the approach
/// axis, y the closing axis with the left finger on +y). Defaults are the PR2 gripper as the
/// cluster planner of Hsiao et al. models it. Copyable value.
struct GripperModel {
  Box palm{Vec3(0.040, -0.0755, -0.026), Vec3(0.138, 0.0755, 0.026)};
  double finger_start_x_m = 0.138;    ///< Where the fingers leave the palm.
  double finger_end_x_m = 0.185;      ///< Fingertip.
  double finger_thickness_m = 0.033;  ///< Along y, outward from the inner (pad) face.
  double finger_height_m = 0.023;     ///< Along z.
  /// The fingertip's end is rounded across the finger's height: seen facing the pad, the last
  /// `fingertip_radius_m` of the finger is a half disc (PR2 fingertips are rounded; 0: square).
  /// Only the exact shape (fingerParts) knows it; fingerBox is its bounding box.
  double fingertip_radius_m = 0.0115;
  double pad_centre_x_m = 0.1615;  ///< Pad centre along the finger (the k-NN query point).
  double pad_length_m = 0.028;     ///< Pad size along x.
  double pad_height_m = 0.017;     ///< Pad size along z.
  double min_opening_m = 0.0;
  double max_opening_m = 0.09;       ///< PR2 gap joint range 0 - 0.09 m.
  double tool_point_x_m = 0.18;      ///< The grasp point (tool frame origin of the fingers).
  double pregrasp_backoff_m = 0.10;  ///< Pregrasp stands this far back along the approach.

  static GripperModel pr2() { return GripperModel{}; }

  /// Inner-face centre of a finger's pad at a given opening, tool frame.
  Vec3 padCentre(Finger f, double opening_m) const {
    const double y = 0.5 * opening_m * (f == Finger::left ? 1.0 : -1.0);
    return Vec3(pad_centre_x_m, y, 0.0);
  }
  /// A finger's pretouch sensor in the tool frame at a given opening: its opening is in the
  /// middle of the fingertip's end face and it looks forward (sensor z = tool x, sensor x = tool
  /// y, sensor y = tool z). Probing fingertip first, the sensor is the gripper's leading point:
  /// nothing else on the gripper can meet a surface before the sensor has come near it.
  Pose toolTSensor(Finger f, double opening_m) const {
    const double y = (0.5 * opening_m + 0.5 * finger_thickness_m) * (f == Finger::left ? 1 : -1);
    Pose t = Pose::Identity();
    t.linear().col(0) = Vec3::UnitY();
    t.linear().col(1) = Vec3::UnitZ();
    t.linear().col(2) = Vec3::UnitX();
    t.translation() = Vec3(finger_end_x_m, y, 0.0);
    return t;
  }
  /// Volume of one finger at a given opening, tool frame.
  Box fingerBox(Finger f, double opening_m) const {
    const double inner = 0.5 * opening_m, outer = inner + finger_thickness_m;
    const double h = 0.5 * finger_height_m;
    if (f == Finger::left)
      return Box{Vec3(finger_start_x_m, inner, -h), Vec3(finger_end_x_m, outer, h)};
    return Box{Vec3(finger_start_x_m, -outer, -h), Vec3(finger_end_x_m, -inner, h)};
  }
  /// One finger as boxes whose union covers its exact shape: the straight part, then slabs
  /// along the rounded end, each as tall as the arc at its inner edge (so the union never misses
  /// the real fingertip). Slab edges at equal angles on the arc keep the excess within about
  /// 0.07 of the radius (0.8 mm on the PR2).
  std::vector<Box> fingerParts(Finger f, double opening_m) const {
    const Box b = fingerBox(f, opening_m);
    const double r = std::clamp(fingertip_radius_m, 0.0, 0.5 * finger_height_m);
    if (!(r > 0.0)) return {b};
    constexpr int kSlabs = 12;
    std::vector<Box> out;
    Box straight = b;
    straight.max_m.x() = finger_end_x_m - r;
    out.push_back(straight);
    const double flat_z = 0.5 * finger_height_m - r;  // straight top and bottom beside the arc
    for (int k = 0; k < kSlabs; ++k) {
      const double a0 = 0.5 * M_PI * k / kSlabs, a1 = 0.5 * M_PI * (k + 1) / kSlabs;
      Box slab = b;
      slab.min_m.x() = finger_end_x_m - r + r * std::sin(a0);
      slab.max_m.x() = finger_end_x_m - r + r * std::sin(a1);
      slab.min_m.z() = -(flat_z + r * std::cos(a0));
      slab.max_m.z() = flat_z + r * std::cos(a0);
      out.push_back(slab);
    }
    return out;
  }
  /// The palm cut at the fingers' height: the part beside the fingers and the parts above and
  /// below them (empty, zero height, where the palm is no taller than the fingers). A palm
  /// stopping short of a lid's rim cells above the fingers is one the planner and the motion
  /// checker treat apart from the part beside what the pads hold.
  struct PalmBands {
    Box beside, above, below;
  };
  PalmBands palmBands() const {
    PalmBands b{palm, palm, palm};
    b.beside.min_m.z() = std::max(palm.min_m.z(), -0.5 * finger_height_m);
    b.beside.max_m.z() = std::min(palm.max_m.z(), 0.5 * finger_height_m);
    b.above.min_m.z() = b.beside.max_m.z();
    b.below.max_m.z() = b.beside.min_m.z();
    return b;
  }
  /// The free space between the fingers at a given opening, tool frame.
  Box closingRegion(double opening_m) const {
    const double inner = 0.5 * opening_m, h = 0.5 * finger_height_m;
    return Box{Vec3(finger_start_x_m, -inner, -h), Vec3(finger_end_x_m, inner, h)};
  }
  /// Inward direction of a finger's motion when closing, tool frame.
  static Vec3 closingDirection(Finger f) { return Vec3(0.0, f == Finger::left ? -1.0 : 1.0, 0.0); }
};

/// How far `part` (a box in the frame `world_T_frame`) can move along the unit world direction
/// `dir_world` before a cell of `cloud` with p >= min_p meets it. A cell is a cube of the cloud's
/// resolution: the part meets it when it reaches the cube, not its centre. 0 when a cell already
/// touches the part; infinity when none is ever met.
PRETOUCH_API double sweepClearance(const ProbabilisticCloud& cloud, const Pose& world_T_frame,
                                   const Box& part, const Vec3& dir_world, double min_p);

}  // namespace pretouch
