#pragma once

#include "pretouch/plugin/shape_prior.hpp"
#include "pretouch/priors/depth_bound.hpp"

namespace pretouch::plugins {

/// The occlusion prior (the paper's Section IV-B): an object seen from one side most likely
/// continues behind its visible surface. Behind each sensed object cell, along the ray from the
/// sensor, a cell at distance x gets p = p0 exp(-decay_per_m x), p0 the occupancy the sensor
/// gave the surface cell. A ray stops at the table plane, at `max_depth_m`, where p falls to
/// `min_p`, and at a cell the sensor saw free more than `free_tolerance_m` behind the surface
/// (the object does not extend there). When a ray meets another sensed occupied cell, x and p0
/// restart there. A ray also stops where it leaves the footprint the object can cover if it is
/// about as deep as it is wide (`depth_per_width`, see priors::DepthBound): without that bound
/// the hypothesis runs on behind a jug for as far as the decay allows (13 cm from a surface
/// seen twice), and a grasp planned on it closes on the back of a smear instead of the jug.
/// `depth_shape: mirror` (the default) reflects the seen front through the object's centre:
/// the line-of-sight rectangle (`box`) around a box turned 45 degrees filled the corners behind
/// it with hypothesis that side and top grasps then closed on (the box scene's 20 failed
/// grasps of 50 went to 7; docs/architecture.md).
///
/// How it combines with the sensor (`rule`):
///  - `set` (default, the paper): a cell takes p unless the sensor's value is further from 0.5.
///    Unknown cells become p; sensed occupied cells keep theirs.
///  - `add_log_odds` (the authors' later code): l += logit(p), clamped; repeated frames add up.
/// Under both rules cells the sensor saw free are never written, so a prior never raises a free
/// cell above 0.5 (the ShapePrior contract), even where sensor noise scattered free cells just
/// behind the surface.
///
/// One ray per sensed surface cell (through the mean of its points), not one per pixel.
/// Immutable after construction; apply() is const and reentrant.
class OcclusionPrior final : public ShapePrior {
 public:
  explicit OcclusionPrior(const ParamSet& params);
  static ParamSchema schema();

  PriorStats apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                   OccupancyMap& map) const override;

  /// p0 exp(-decay x): with the paper's p0 = 1 and 4 /m, p = 0.5 at x = ln 2 / 4 = 0.173 m.
  static double decay(double p0, double decay_per_m, double x_m);

 private:
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    double decay_per_m = 4.0;
    double max_depth_m = 0.30;
    double depth_per_width = 1.0;
    priors::DepthBound::Shape depth_shape = priors::DepthBound::Shape::mirror;
    double min_p = 0.5;
    double free_tolerance_m = 0.01;
    PriorRule rule = PriorRule::set;
    void bind(ParamBinder& b);
  };
  Settings s_;
};

}  // namespace pretouch::plugins
