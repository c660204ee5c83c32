#pragma once

#include <string>
#include <utility>
#include <vector>

namespace pretouch {

/// One judge's verdict on an executed grasp, where a hardware judges it more than one way (the
/// sim's geometric and physics judges): which judge, its verdict and reason, and the numbers it
/// measured, each named with its unit ("slip_mm", "tilt_deg", ...).
struct JudgeVerdict {
  std::string judge;
  bool success = false;
  std::string reason;
  std::vector<std::pair<std::string, double>> numbers;
};

/// How executing a grasp went, as the hardware judges it.
struct GraspOutcome {
  bool success = false;    ///< Both pads in contact, antipodal within friction, lifted.
  bool disturbed = false;  ///< Something touched the object before the fingers closed.
  std::string reason;      ///< One sentence, for logs and reports.
  /// Every judge's own verdict when the hardware ran more than one (success and reason above
  /// are the deciding judge's); empty when one judge decided alone.
  std::vector<JudgeVerdict> verdicts;
};

/// Every trial ends in exactly one of these.
enum class TrialOutcome {
  grasped,
  failed_grasp,
  object_disturbed,
  no_stable_grasp,
  no_reachable_probe,
  fault,
};

inline const char* toString(TrialOutcome o) {
  switch (o) {
    case TrialOutcome::grasped:
      return "grasped";
    case TrialOutcome::failed_grasp:
      return "failed_grasp";
    case TrialOutcome::object_disturbed:
      return "object_disturbed";
    case TrialOutcome::no_stable_grasp:
      return "no_stable_grasp";
    case TrialOutcome::no_reachable_probe:
      return "no_reachable_probe";
    case TrialOutcome::fault:
      return "fault";
  }
  return "unknown";
}

}  // namespace pretouch
