#pragma once

#include <string>

namespace pretouch {

/// How executing a grasp went, as the hardware judges it.
struct GraspOutcome {
  bool success = false;    ///< Both pads in contact, antipodal within friction, lifted.
  bool disturbed = false;  ///< Something touched the object before the fingers closed.
  std::string reason;      ///< One sentence, for logs and reports.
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
