#pragma once

#include <memory>
#include <optional>
#include <string>

#include "grasp_judge.hpp"
#include "physics_judge.hpp"
#include "pretouch/plugin/hardware.hpp"
#include "scene.hpp"
#include "sim_world.hpp"

namespace pretouch::sim {

/// The simulated tabletop: a scene file's table and objects, the head Kinect (rendered by the
/// configured depth sensor's forward model), a floating PR2 gripper whose fingertip pretouch
/// readings come from the configured pretouch sensor's forward model, and grasps judged against
/// the true shape (see GraspJudgeParams for the criterion). Lifecycle as in Hardware; not
/// thread-safe (the engine drives it from one thread), while groundTruth() is thread-safe to
/// query between calls.
class SimHardware final : public Hardware {
 public:
  /// Loads the scene at once, so a bad scene file fails when the plugin is created.
  explicit SimHardware(const ParamSet& params);
  static ParamSchema schema();

  HardwareStatus configure(const HardwareContext& context) override;
  HardwareStatus activate() override;
  void deactivate() override;
  HardwareStatus beginTrial(std::uint64_t seed) override;
  DepthFrame captureDepth() override;
  ProbeResult probe(const ProbeMotion& motion,
                    const std::function<bool(const RawReading&)>& on_reading) override;
  GraspOutcome executeGrasp(const GraspCandidate& grasp) override;
  const GroundTruth* groundTruth() const override { return world_.get(); }
  /// Contacts with the object before a grasp closed (approaches and probes) since beginTrial.
  int disturbances() const override { return disturbances_; }
  std::string lastError() const override { return last_error_; }

  const Scene& scene() const { return scene_; }
  const SimWorld& world() const { return *world_; }
  /// The object poses of the current trial.
  const std::vector<TablePose>& poses() const { return poses_; }
  /// The last grasp's judgement in detail.
  const GraspJudgement& lastJudgement() const { return last_judgement_; }
  /// The last grasp's lift test, when the physics judge ran on it.
  const std::optional<PhysicsJudgement>& lastPhysics() const { return last_physics_; }

  /// The built-in scene: `configs/scenes/coffee_press.yaml` of the source tree, else of the
  /// installed share directory. Throws pretouch::Error if neither exists.
  static std::string defaultScenePath();

 private:
  enum class State { created, configured, active };
  void requireTrial(const char* call) const;
  HardwareStatus refuse(const std::string& why);

  Scene scene_;
  enum class JudgeMode { geometric, physics, both };
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    std::string scene;
    GraspJudgeParams judge;
    JudgeMode mode = JudgeMode::geometric;
    PhysicsJudgeParams physics;
    void bind(ParamBinder& b);
  };
  Settings s_;
  std::unique_ptr<PhysicsJudge> physics_;  ///< Built at configure() (it needs the gripper).
  std::optional<PhysicsJudgement> last_physics_;
  HardwareContext context_;
  State state_ = State::created;
  bool in_trial_ = false;
  std::uint64_t trial_seed_ = 0;
  std::uint64_t captures_ = 0, probes_ = 0;
  int disturbances_ = 0;
  std::vector<TablePose> poses_;
  std::unique_ptr<SimWorld> world_;
  GraspJudgement last_judgement_;
  std::string last_error_;
};

}  // namespace pretouch::sim
