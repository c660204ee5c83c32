#pragma once

#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch::plugins {

/// An alternative to the k-NN mean: for each finger, the probability mass of the cloud points
/// inside the pad's footprint at the contact (a box of pad_length x pad_height across the pad
/// face and `depth_m` into the object along the finger's closing direction, tool-frame aligned),
/// divided by the mass a fully sensed pad would have there: every cell of the cloud's lattice
/// inside that box at `full_p` (the map's clamp, 0.971). s is clamped to [0, 1]. The
/// p-weighted centroid of those points is the probe target. Immutable after construction;
/// evaluate() is const and reentrant.
class PadMassStability final : public StabilityMetric {
 public:
  explicit PadMassStability(const ParamSet& params);
  static ParamSchema schema();

  StabilityResult evaluate(const GraspCandidate& grasp, const GripperModel& gripper,
                           const ProbabilisticCloud& cloud) const override;

  /// One finger: `face_centre_m` is the contact, `world_R_pad` has x along the pad length, y the
  /// finger's closing direction (into the object) and z along the pad height.
  FingerStability evaluateAt(const Vec3& face_centre_m, const Eigen::Matrix3d& world_R_pad,
                             const GripperModel& gripper, const ProbabilisticCloud& cloud) const;

  /// Cells of the cloud's lattice inside the footprint (what a fully sensed pad would cover).
  static double latticeCells(const Vec3& face_centre_m, const Eigen::Matrix3d& world_R_pad,
                             const Vec3& half_size, double depth_offset_m,
                             const ProbabilisticCloud& cloud);

 private:
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    double depth_m = 0.005;
    double full_p = 0.971;
    bool use_pad_centre = false;
    void bind(ParamBinder& b);
  };
  Settings s_;
};

}  // namespace pretouch::plugins
