#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/grasp.hpp"
#include "pretouch/core/outcome.hpp"
#include "pretouch/core/probe.hpp"
#include "pretouch/plugin/abi.hpp"
#include "pretouch/plugin/depth_sensor.hpp"
#include "pretouch/plugin/pretouch_sensor.hpp"

namespace pretouch {

/// Status codes of the control cycle (in the manner of ros2_control's return types).
enum class HardwareStatus { ok, not_ready, unreachable, fault };
PRETOUCH_API const char* toString(HardwareStatus s);

/// What the engine hands a hardware plugin: the configured sensor models (so simulation can run
/// their forward models and a robot needs no modality code), the gripper and a seed.
struct HardwareContext {
  const DepthSensor* depth = nullptr;
  const PretouchSensor* pretouch = nullptr;
  GripperModel gripper;
  std::uint64_t seed = 0;
  /// The config's workspace (world frame; min == max: no crop): what the map keeps of the
  /// camera's view. A simulator warns when its objects can lie outside it.
  Box workspace;
};

/// A robot or a simulator. Lifecycle: created -> configure() -> activate() -> (beginTrial(),
/// captureDepth(), probe(), executeGrasp())* -> deactivate(). Calls out of order return
/// HardwareStatus::not_ready (or throw pretouch::Error for value-returning calls).
/// Not thread-safe: the engine calls it from one thread.
class PRETOUCH_API Hardware : public Plugin {
 public:
  ~Hardware() override;
  virtual HardwareStatus configure(const HardwareContext& context) = 0;
  virtual HardwareStatus activate() = 0;
  virtual void deactivate() = 0;
  /// Starts a trial: a simulator samples the scene from `seed`; a robot checks it is ready.
  virtual HardwareStatus beginTrial(std::uint64_t seed) = 0;
  virtual DepthFrame captureDepth() = 0;
  /// Moves the pretouch sensor along `motion` at constant speed, calling `on_reading` for each raw
  /// reading as it arrives; stops early when `on_reading` returns true ("surface found").
  virtual ProbeResult probe(const ProbeMotion& motion,
                            const std::function<bool(const RawReading&)>& on_reading) = 0;
  /// Approaches from the pregrasp, closes, lifts; judged by the hardware (or the simulator).
  virtual GraspOutcome executeGrasp(const GraspCandidate& grasp) = 0;
  /// The simulator's true world (nullptr on a robot); for judging and tests only.
  virtual const GroundTruth* groundTruth() const { return nullptr; }
  /// Count of contacts with the object that happened before a grasp closed (simulation).
  virtual int disturbances() const { return 0; }
  /// Last error, for logs, when a call returned a status other than ok.
  virtual std::string lastError() const { return {}; }
};

}  // namespace pretouch
