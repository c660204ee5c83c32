#pragma once

#include <array>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/grasp.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

/// How well one finger's contact stands on evidence.
struct FingerStability {
  double s = 0.0;                          ///< In [0, 1]; >= the loop's threshold means "stable".
  Vec3 contact_centroid_m = Vec3::Zero();  ///< Where to probe if unstable (world frame).
  std::size_t support_points = 0;          ///< Points that contributed.
};

struct StabilityResult {
  std::array<FingerStability, 2> finger;  ///< Indexed by Finger (left, right).
  const FingerStability& operator[](Finger f) const { return finger[static_cast<int>(f)]; }
};

/// Judges whether a grasp's contacts stand on sensed cells or on hypotheses (Subroutine 1 of the
/// paper). Contract: const and reentrant; an empty cloud gives s = 0 for both fingers.
class PRETOUCH_API StabilityMetric : public Plugin {
 public:
  ~StabilityMetric() override;
  virtual StabilityResult evaluate(const GraspCandidate& grasp, const GripperModel& gripper,
                                   const ProbabilisticCloud& cloud) const = 0;
};

}  // namespace pretouch
