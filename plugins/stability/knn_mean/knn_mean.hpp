#pragma once

#include <limits>

#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch::plugins {

/// Subroutine 1 of the paper: for each finger, the k nearest points of the probabilistic cloud
/// to the finger's contact point; s = their mean occupancy probability, and their centroid is
/// where a probe should aim. Immutable after construction; evaluate() is const and reentrant.
class KnnMeanStability final : public StabilityMetric {
 public:
  explicit KnnMeanStability(const ParamSet& params);
  static ParamSchema schema();

  StabilityResult evaluate(const GraspCandidate& grasp, const GripperModel& gripper,
                           const ProbabilisticCloud& cloud) const override;

  /// One finger, from an explicit query point (world frame).
  FingerStability evaluateAt(const Vec3& query_m, const ProbabilisticCloud& cloud) const;

 private:
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    std::size_t k = 40;
    double max_distance_m = std::numeric_limits<double>::infinity();
    bool use_pad_centre = false;
    void bind(ParamBinder& b);
  };
  Settings s_;
};

}  // namespace pretouch::plugins
