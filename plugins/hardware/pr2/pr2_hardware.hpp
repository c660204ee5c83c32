#pragma once

// The PR2 over ROS 1. This header includes no ROS header: the roscpp side lives in
// pr2_hardware.cpp behind a pointer.

#include <memory>
#include <string>

#include "pretouch/config/params.hpp"
#include "pretouch/plugin/hardware.hpp"

namespace pretouch::pr2 {

/// Topics, frames, speeds and timeouts; the defaults are the PR2's (right arm, head Kinect).
struct Pr2Params {
  std::string side = "r";
  std::string node_name = "pretouch_pr2";
  std::string base_frame = "base_link";
  std::string tool_frame;  ///< Empty: <side>_wrist_roll_link.
  std::string cloud_topic = "/head_mount_kinect/depth_registered/points";
  std::string arm_command_topic;      ///< Empty: <side>_cart/command_pose (Cartesian controller).
  std::string gripper_command_topic;  ///< Empty: <side>_gripper_controller/command.
  std::string joint_states_topic = "/joint_states";
  std::string gripper_joint;   ///< Empty: <side>_gripper_joint.
  std::string pretouch_topic;  ///< Empty: raw_pressure/<side>_gripper_motor.
  double master_timeout_s = 3.0;
  double cloud_timeout_s = 3.0;
  double connect_timeout_s = 2.0;
  double tf_timeout_s = 0.5;
  double tf_max_age_s = 0.5;
  double move_speed_m_per_s = 0.10;
  double approach_speed_m_per_s = 0.03;
  double command_rate_hz = 20.0;
  double position_tolerance_m = 0.005;
  double motion_timeout_s = 10.0;
  double reading_timeout_s = 1.0;
  double gripper_max_effort_n = 50.0;
  double gripper_tolerance_m = 0.003;
  double gripper_timeout_s = 4.0;
  double hold_min_gap_m = 0.003;
  double lift_m = 0.10;

  /// Every parameter, bound to its field (the schema and the reading; see ParamBinder).
  void bind(ParamBinder& b);
};

class Pr2Hardware final : public Hardware {
 public:
  static ParamSchema schema();
  explicit Pr2Hardware(const ParamSet& params);
  explicit Pr2Hardware(Pr2Params params);
  ~Pr2Hardware() override;

  HardwareStatus configure(const HardwareContext& context) override;
  HardwareStatus activate() override;
  void deactivate() override;
  HardwareStatus beginTrial(std::uint64_t seed) override;
  DepthFrame captureDepth() override;
  ProbeResult probe(const ProbeMotion& motion,
                    const std::function<bool(const RawReading&)>& on_reading) override;
  GraspOutcome executeGrasp(const GraspCandidate& grasp) override;
  std::string lastError() const override { return last_error_; }

  struct Ros;

 private:
  HardwareStatus fault(const std::string& why);
  Pr2Params p_;
  HardwareContext context_;
  std::unique_ptr<Ros> ros_;
  std::string last_error_;
  bool configured_ = false;
};

}  // namespace pretouch::pr2
