// Out-of-line destructors: they anchor each interface's vtable and typeinfo in libpretouch, so
// dynamic_cast and exceptions work the same in every plugin library.
#include "pretouch/plugin/depth_sensor.hpp"
#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/ground_truth.hpp"
#include "pretouch/plugin/hardware.hpp"
#include "pretouch/plugin/motion_checker.hpp"
#include "pretouch/plugin/pretouch_sensor.hpp"
#include "pretouch/plugin/shape_prior.hpp"
#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch {

GroundTruth::~GroundTruth() = default;
ShapePrior::~ShapePrior() = default;
GraspPlanner::~GraspPlanner() = default;
StabilityMetric::~StabilityMetric() = default;
DepthSensor::~DepthSensor() = default;
PretouchSource::~PretouchSource() = default;
PretouchDecoder::~PretouchDecoder() = default;
PretouchSensor::~PretouchSensor() = default;
Hardware::~Hardware() = default;
MotionChecker::~MotionChecker() = default;

const char* toString(HardwareStatus s) {
  switch (s) {
    case HardwareStatus::ok:
      return "ok";
    case HardwareStatus::not_ready:
      return "not_ready";
    case HardwareStatus::unreachable:
      return "unreachable";
    case HardwareStatus::fault:
      return "fault";
  }
  return "unknown";
}

}  // namespace pretouch
