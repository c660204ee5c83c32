// The PR2 hardware over roscpp: the head Kinect's cloud with tf2 at its stamp, the wrist through
// the Cartesian controller, the gripper controller, and the fingertips' raw pretouch buffers.
#include "pr2_hardware.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/ByteMultiArray.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>

#include "pr2_gripper_command.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/interrupt.hpp"
#include "pretouch/perception/recorded_frame.hpp"

namespace pretouch::pr2 {

namespace {

std::string orDefault(const std::string& v, const std::string& def) {
  return v.empty() ? def : v;
}

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

Pose toPose(const geometry_msgs::Transform& t) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  p.translation() = Vec3(t.translation.x, t.translation.y, t.translation.z);
  return p;
}

/// A fault: the trial ends as `fault` with this message (runTrial catches it).
[[noreturn]] void faultOut(const std::string& why) {
  throw Error("pr2 fault: " + why);
}

}  // namespace

void Pr2Params::bind(ParamBinder& b) {
  b.string("side", side, {"r", "l"}, "Which arm probes and grasps (r or l)");
  b.string("node_name", node_name, {}, "ROS node name (made unique per process)");
  b.string("base_frame", base_frame, {}, "The world frame of the framework (tf)");
  b.string("tool_frame", tool_frame, {}, "Wrist frame; empty: <side>_wrist_roll_link");
  b.string("cloud_topic", cloud_topic, {},
           "Organised sensor_msgs/PointCloud2 in the camera's optical frame");
  b.string("arm_command_topic", arm_command_topic, {},
           "geometry_msgs/PoseStamped goals of the Cartesian controller; empty: "
           "<side>_cart/command_pose");
  b.string("gripper_command_topic", gripper_command_topic, {},
           "pr2_controllers_msgs/Pr2GripperCommand; empty: <side>_gripper_controller/command");
  b.string("joint_states_topic", joint_states_topic, {},
           "sensor_msgs/JointState with the gripper's gap joint");
  b.string("gripper_joint", gripper_joint, {}, "Gap joint; empty: <side>_gripper_joint");
  b.string("pretouch_topic", pretouch_topic, {},
           "std_msgs/ByteMultiArray raw buffers (left finger's then right's); empty: "
           "raw_pressure/<side>_gripper_motor");
  b.real("master_timeout_s", master_timeout_s, "s", 0.1, 60, "Wait for the ROS master");
  b.real("connect_timeout_s", connect_timeout_s, "s", 0, 60,
         "Extra wait for the first message after subscribing (connection set-up)");
  b.real("cloud_timeout_s", cloud_timeout_s, "s", 0.1, 60, "Wait for a fresh cloud");
  b.real("tf_timeout_s", tf_timeout_s, "s", 0.01, 10,
         "Wait for the camera's transform at the cloud's stamp");
  b.real("tf_max_age_s", tf_max_age_s, "s", 0.01, 10, "A wrist transform older than this is stale");
  b.real("move_speed_m_per_s", move_speed_m_per_s, "m/s", 0.001, 1, "Free wrist moves");
  b.real("approach_speed_m_per_s", approach_speed_m_per_s, "m/s", 0.001, 1, "Pregrasp to grasp");
  b.real("command_rate_hz", command_rate_hz, "Hz", 1, 500, "Cartesian goals per second");
  b.real("position_tolerance_m", position_tolerance_m, "m", 1e-4, 0.1,
         "A move has arrived within this distance of its goal");
  b.real("motion_timeout_s", motion_timeout_s, "s", 0.1, 600,
         "Beyond the move's nominal duration, wait this long for arrival");
  b.real("reading_timeout_s", reading_timeout_s, "s", 0.01, 60,
         "Longest gap between raw pretouch buffers during a probe");
  b.real("gripper_max_effort_n", gripper_max_effort_n, "N", -1, 1000,
         "Gripper force limit (negative: unlimited)");
  b.real("gripper_tolerance_m", gripper_tolerance_m, "m", 1e-4, 0.05,
         "An opening command has arrived within this gap");
  b.real("gripper_timeout_s", gripper_timeout_s, "s", 0.1, 60, "Wait for the gripper");
  b.real("hold_min_gap_m", hold_min_gap_m, "m", 0, 0.05,
         "After the lift, a gap wider than this means the object is held");
  b.real("lift_m", lift_m, "m", 0, 0.5, "Lift after closing");
}

ParamSchema Pr2Hardware::schema() {
  return schemaOf<Pr2Params>();
}

/// The roscpp side: one node, one spinner thread feeding the latest messages to the caller.
struct Pr2Hardware::Ros {
  const Pr2Params& p;
  std::string tool_frame, arm_topic, gripper_topic, gripper_joint, pretouch_topic;
  std::unique_ptr<ros::NodeHandle> nh;
  std::unique_ptr<ros::AsyncSpinner> spinner;
  std::unique_ptr<tf2_ros::Buffer> tf;
  std::unique_ptr<tf2_ros::TransformListener> listener;
  ros::Subscriber cloud_sub, joints_sub, raw_sub;
  ros::Publisher arm_pub, gripper_pub;

  std::mutex m;
  std::condition_variable cv;
  sensor_msgs::PointCloud2ConstPtr cloud;
  std::uint64_t cloud_count = 0;
  double gap_m = std::numeric_limits<double>::quiet_NaN();
  ros::Time gap_stamp;
  std::deque<std::pair<double, std::vector<std::uint8_t>>> raw;
  bool stopped = false;          ///< After a fault nothing more is sent.
  Pose held = Pose::Identity();  ///< The hold goal halt() sent.

  explicit Ros(const Pr2Params& params) : p(params) {
    tool_frame = orDefault(p.tool_frame, p.side + "_wrist_roll_link");
    arm_topic = orDefault(p.arm_command_topic, p.side + "_cart/command_pose");
    gripper_topic = orDefault(p.gripper_command_topic, p.side + "_gripper_controller/command");
    gripper_joint = orDefault(p.gripper_joint, p.side + "_gripper_joint");
    pretouch_topic = orDefault(p.pretouch_topic, "raw_pressure/" + p.side + "_gripper_motor");
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(m);
    cloud = msg;
    ++cloud_count;
    cv.notify_all();
  }
  void onJoints(const sensor_msgs::JointStateConstPtr& msg) {
    for (std::size_t i = 0; i < msg->name.size() && i < msg->position.size(); ++i)
      if (msg->name[i] == gripper_joint) {
        std::lock_guard<std::mutex> lock(m);
        gap_m = msg->position[i];
        gap_stamp = msg->header.stamp;
        cv.notify_all();
      }
  }
  void onRaw(const std_msgs::ByteMultiArrayConstPtr& msg) {
    std::vector<std::uint8_t> bytes(msg->data.begin(), msg->data.end());
    std::lock_guard<std::mutex> lock(m);
    raw.emplace_back(ros::Time::now().toSec(), std::move(bytes));
    if (raw.size() > 1000) raw.pop_front();  // Nobody is probing: keep the newest only.
    cv.notify_all();
  }

  void start() {
    // Without a master, NodeHandle would block forever: ask first, within the timeout.
    ros::master::setRetryTimeout(ros::WallDuration(p.master_timeout_s));
    if (!ros::isInitialized()) {
      int argc = 0;
      ros::init(argc, nullptr, p.node_name,
                ros::init_options::AnonymousName | ros::init_options::NoSigintHandler);
    }
    if (!ros::master::check())
      faultOut("no ROS master at " + ros::master::getURI() + " within " +
               fmt("%.1f s", p.master_timeout_s) + " (is roscore running? ROS_MASTER_URI?)");
    nh = std::make_unique<ros::NodeHandle>();
    tf = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
    tf->setUsingDedicatedThread(true);  // The spinner below fills it while lookups wait.
    listener = std::make_unique<tf2_ros::TransformListener>(*tf, *nh, false);
    cloud_sub = nh->subscribe(p.cloud_topic, 2, &Ros::onCloud, this);
    joints_sub = nh->subscribe(p.joint_states_topic, 50, &Ros::onJoints, this);
    raw_sub = nh->subscribe(pretouch_topic, 200, &Ros::onRaw, this);
    arm_pub = nh->advertise<geometry_msgs::PoseStamped>(arm_topic, 10);
    gripper_pub = nh->advertise<pr2_controllers_msgs::Pr2GripperCommand>(gripper_topic, 10);
    spinner = std::make_unique<ros::AsyncSpinner>(1);
    spinner->start();
  }

  void stop() {
    if (spinner) spinner->stop();
    cloud_sub.shutdown(), joints_sub.shutdown(), raw_sub.shutdown();
    arm_pub.shutdown(), gripper_pub.shutdown();
    listener.reset();
    tf.reset();
    spinner.reset();
    nh.reset();
  }

  /// Where the wrist is now, from tf; a missing or stale transform is a fault.
  Pose wrist() {
    geometry_msgs::TransformStamped t;
    try {
      t = tf->lookupTransform(p.base_frame, tool_frame, ros::Time(0),
                              ros::Duration(p.tf_timeout_s));
    } catch (const tf2::TransformException& e) {
      halt();
      faultOut("no transform " + p.base_frame + " <- " + tool_frame + ": " + e.what());
    }
    const double age = (ros::Time::now() - t.header.stamp).toSec();
    if (age > p.tf_max_age_s) {
      halt();
      faultOut("stale tf: " + p.base_frame + " <- " + tool_frame + " is " + fmt("%.2f s", age) +
               " old (tf_max_age_s " + fmt("%.2f", p.tf_max_age_s) + ")");
    }
    return toPose(t.transform);
  }

  void sendWrist(const Pose& goal) {
    if (stopped) return;
    geometry_msgs::PoseStamped g;
    g.header.stamp = ros::Time::now();
    g.header.frame_id = p.base_frame;
    const Eigen::Quaterniond q(goal.linear());
    g.pose.position.x = goal.translation().x();
    g.pose.position.y = goal.translation().y();
    g.pose.position.z = goal.translation().z();
    g.pose.orientation.x = q.x(), g.pose.orientation.y = q.y();
    g.pose.orientation.z = q.z(), g.pose.orientation.w = q.w();
    arm_pub.publish(g);
  }

  /// On a fault: hold the arm where tf last saw it, then send nothing more.
  void halt() {
    if (stopped || !tf) return;
    try {
      const auto t = tf->lookupTransform(p.base_frame, tool_frame, ros::Time(0));
      held = toPose(t.transform);
      sendWrist(held);
    } catch (const tf2::TransformException&) {
    }
    stopped = true;
  }

  /// A stop the host asked for (Ctrl-C): hold the arm where it is now and end the trial.
  void stopIfInterrupted(const char* during) {
    if (!interruptRequested()) return;
    halt();
    const Vec3 at = 1e3 * held.translation();
    faultOut(std::string("interrupted (") + interruptName() + ") during " + during +
             fmt("; the arm holds at (%.1f, %.1f, %.1f) mm, where tf last saw ", at.x(), at.y(),
                 at.z()) +
             tool_frame + ", and nothing more is sent");
  }

  /// Streams goals from where the wrist is to `goal` at `speed`, then waits for arrival. Each
  /// tick calls `tick(travelled_m)`; a true return ends the move early (a probe's detection).
  double moveTo(const Pose& goal, double speed, const std::function<bool(double)>& tick = {}) {
    const Pose start = wrist();
    const Vec3 d = goal.translation() - start.translation();
    const double length = d.norm();
    const Eigen::Quaterniond q0(start.linear()), q1(goal.linear());
    const double duration = length / speed;
    ros::WallRate rate(p.command_rate_hz);
    const ros::WallTime t0 = ros::WallTime::now();
    for (;;) {
      stopIfInterrupted("a move");
      const double s =
          std::min(1.0, duration > 0 ? (ros::WallTime::now() - t0).toSec() / duration : 1.0);
      Pose g = Pose::Identity();
      g.linear() = q0.slerp(s, q1).toRotationMatrix();
      g.translation() = start.translation() + s * d;
      sendWrist(g);
      const Pose now = wrist();
      const double travelled = (now.translation() - start.translation())
                                   .dot(length > 1e-9 ? Vec3(d / length) : Vec3::Zero());
      if (tick && tick(travelled)) return travelled;
      if (s >= 1.0 && (now.translation() - goal.translation()).norm() <= p.position_tolerance_m)
        return travelled;
      if ((ros::WallTime::now() - t0).toSec() > duration + p.motion_timeout_s) {
        halt();
        faultOut("the Cartesian controller (" + arm_topic + ") did not bring " + tool_frame +
                 fmt(" within %.1f mm of its goal in %.1f s (still %.1f mm away)",
                     1e3 * p.position_tolerance_m, duration + p.motion_timeout_s,
                     1e3 * (now.translation() - goal.translation()).norm()));
      }
      if (!ros::ok()) {
        halt();
        faultOut("ROS shut down during a move");
      }
      rate.sleep();
    }
  }

  /// Commands the gap and waits until the joint reports it (or, closing on an object, stops).
  double gripper(double target_m, bool closing) {
    if (stopped) faultOut("the arm was stopped after a fault; nothing more is sent");
    pr2_controllers_msgs::Pr2GripperCommand c;
    c.position = target_m;
    c.max_effort = p.gripper_max_effort_n;
    const ros::WallTime t0 = ros::WallTime::now();
    double last = std::numeric_limits<double>::quiet_NaN();
    int still = 0;
    ros::WallRate rate(20.0);
    for (;;) {
      stopIfInterrupted("a gripper command");
      gripper_pub.publish(c);
      double now;
      {
        std::lock_guard<std::mutex> lock(m);
        now = gap_m_now();
      }
      if (std::isfinite(now)) {
        if (std::abs(now - target_m) <= p.gripper_tolerance_m) return now;
        // Closing on an object: the gap stops short of the command and stays.
        still = std::isfinite(last) && std::abs(now - last) < 1e-4 ? still + 1 : 0;
        if (closing && still >= 5) return now;
        last = now;
      }
      if ((ros::WallTime::now() - t0).toSec() > p.gripper_timeout_s) {
        halt();
        faultOut("the gripper controller (" + gripper_topic + ") did not reach " +
                 fmt("%.1f mm in %.1f s", 1e3 * target_m, p.gripper_timeout_s) +
                 (std::isfinite(now)
                      ? fmt(" (gap %.1f mm)", 1e3 * now)
                      : " (no " + gripper_joint + " on " + p.joint_states_topic + ")"));
      }
      rate.sleep();
    }
  }
  double gap_m_now() const { return gap_m; }
};

Pr2Hardware::Pr2Hardware(const ParamSet& params)
    : Pr2Hardware(pretouch::fromParams<Pr2Params>(params)) {}
Pr2Hardware::Pr2Hardware(Pr2Params params) : p_(std::move(params)) {}
Pr2Hardware::~Pr2Hardware() {
  deactivate();
}

HardwareStatus Pr2Hardware::fault(const std::string& why) {
  last_error_ = why;
  return HardwareStatus::fault;
}

HardwareStatus Pr2Hardware::configure(const HardwareContext& context) {
  if (ros_) {
    last_error_ = "configure() while active; call deactivate() first";
    return HardwareStatus::not_ready;
  }
  context_ = context;
  configured_ = true;
  return HardwareStatus::ok;
}

HardwareStatus Pr2Hardware::activate() {
  if (!configured_) {
    last_error_ = "activate() before configure()";
    return HardwareStatus::not_ready;
  }
  if (ros_) return HardwareStatus::ok;
  auto ros = std::make_unique<Ros>(p_);
  try {
    ros->start();
  } catch (const std::exception& e) {
    ros->stop();
    return fault(e.what());
  }
  ros_ = std::move(ros);
  return HardwareStatus::ok;
}

void Pr2Hardware::deactivate() {
  if (ros_) ros_->stop();
  ros_.reset();
}

HardwareStatus Pr2Hardware::beginTrial(std::uint64_t) {
  if (!ros_) {
    last_error_ = "beginTrial() before activate()";
    return HardwareStatus::not_ready;
  }
  if (ros_->stopped)
    return fault("the arm was stopped after a fault; deactivate and activate again");
  if (!context_.pretouch) return HardwareStatus::ok;
  // Ready means the fingertips stream buffers the configured model accepts: found now, not in
  // the middle of the first probe.
  Ros& r = *ros_;
  std::vector<std::uint8_t> bytes;
  {
    std::unique_lock<std::mutex> lock(r.m);
    r.raw.clear();
    // The first buffer also waits for the subscription to connect.
    const double wait_s = p_.reading_timeout_s + p_.connect_timeout_s;
    if (!r.cv.wait_for(lock, std::chrono::duration<double>(wait_s), [&] { return !r.raw.empty(); }))
      return fault("pr2 fault: no raw pretouch buffer on " + r.pretouch_topic + " within " +
                   fmt("%.2f s", wait_s) + " (silent topic)");
    bytes = r.raw.back().second;
  }
  if (bytes.empty() || bytes.size() % 2 != 0)
    return fault("pr2 fault: malformed raw buffer on " + r.pretouch_topic + ": " +
                 std::to_string(bytes.size()) + " bytes, not two equal finger buffers");
  auto screen = context_.pretouch->makeDecoder();
  RawReading reading;
  reading.bytes.assign(bytes.begin(), bytes.begin() + std::ptrdiff_t(bytes.size() / 2));
  const PretouchMeasurement m = screen->push(reading);
  if (m.status == PretouchMeasurement::Status::malformed)
    return fault("pr2 fault: malformed raw buffer on " + r.pretouch_topic + ": " + m.detail);
  return HardwareStatus::ok;
}

DepthFrame Pr2Hardware::captureDepth() {
  if (!ros_) throw Error("pr2 hardware: captureDepth() before activate()");
  Ros& r = *ros_;
  sensor_msgs::PointCloud2ConstPtr msg;
  geometry_msgs::TransformStamped t;
  // A cloud that arrives after the call: the camera's view of the scene as it is now. Just after
  // start-up a cloud can be older than the first transform the tf listener heard (it subscribed
  // to /tf after the cloud's transform went out): that cloud is dropped for the next one, as
  // long as the cloud timeout allows.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(p_.cloud_timeout_s));
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(r.m);
      const std::uint64_t seen = r.cloud_count;
      if (!r.cv.wait_until(lock, deadline, [&] { return r.cloud_count > seen; }))
        faultOut("no sensor_msgs/PointCloud2 on " + p_.cloud_topic + " within " +
                 fmt("%.1f s", p_.cloud_timeout_s) + " (silent topic)");
      msg = r.cloud;
    }
    try {
      t = r.tf->lookupTransform(p_.base_frame, msg->header.frame_id, msg->header.stamp,
                                ros::Duration(p_.tf_timeout_s));
      break;
    } catch (const tf2::TransformException& e) {
      const bool before_tf = dynamic_cast<const tf2::ExtrapolationException*>(&e) &&
                             std::string(e.what()).find("into the past") != std::string::npos;
      if (before_tf && std::chrono::steady_clock::now() < deadline) continue;
      faultOut("stale or missing tf " + p_.base_frame + " <- " + msg->header.frame_id +
               " at the cloud's stamp " + fmt("%.3f", msg->header.stamp.toSec()) + ": " + e.what());
    }
  }
  bool has[3] = {false, false, false};
  for (const auto& f : msg->fields)
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a]) && f.datatype == sensor_msgs::PointField::FLOAT32)
        has[a] = true;
  if (!(has[0] && has[1] && has[2]))
    faultOut("the cloud on " + p_.cloud_topic + " has no float32 x, y, z fields");
  if (std::size_t(msg->row_step) * msg->height > msg->data.size() ||
      std::size_t(msg->point_step) * msg->width > msg->row_step)
    faultOut("the cloud on " + p_.cloud_topic + " is shorter than its width x height");
  std::vector<Vec3f> pts;
  pts.reserve(std::size_t(msg->width) * msg->height);
  sensor_msgs::PointCloud2ConstIterator<float> x(*msg, "x"), y(*msg, "y"), z(*msg, "z");
  for (; x != x.end(); ++x, ++y, ++z) pts.emplace_back(*x, *y, *z);
  try {
    return depthFrameFromOrganised(std::move(pts), int(msg->width), int(msg->height),
                                   toPose(t.transform), msg->header.stamp.toSec());
  } catch (const Error& e) {
    faultOut(std::string("the cloud on ") + p_.cloud_topic + ": " + e.what());
  }
}

ProbeResult Pr2Hardware::probe(const ProbeMotion& motion,
                               const std::function<bool(const RawReading&)>& on_reading) {
  if (!ros_) throw Error("pr2 hardware: probe() before activate()");
  if (!context_.pretouch)
    throw Error("pr2 hardware: probe() needs the configured pretouch sensor model");
  Ros& r = *ros_;
  const Pose tool_T_sensor = context_.gripper.toolTSensor(motion.finger, motion.opening_m);
  const Pose sensor_T_tool = tool_T_sensor.inverse();
  const Vec3 dir = motion.direction.normalized();
  Pose start = motion.world_T_sensor_start * sensor_T_tool;
  Pose end = motion.world_T_sensor_start;
  end.translation() += motion.travel_m * dir;
  end = end * sensor_T_tool;
  r.gripper(motion.opening_m, false);
  r.moveTo(start, p_.move_speed_m_per_s);
  {
    std::lock_guard<std::mutex> lock(r.m);
    r.raw.clear();
  }
  // The configured model's own decoder only screens the buffers (its verdict "malformed" ends the
  // trial here); the engine's decoder makes the measurements.
  auto screen = context_.pretouch->makeDecoder();
  ProbeResult res;
  double last_reading = ros::WallTime::now().toSec();
  const bool left = motion.finger == Finger::left;
  res.travelled_m = r.moveTo(end, motion.speed_m_per_s, [&](double travelled) {
    std::deque<std::pair<double, std::vector<std::uint8_t>>> got;
    {
      std::lock_guard<std::mutex> lock(r.m);
      got.swap(r.raw);
    }
    const double now = ros::WallTime::now().toSec();
    if (got.empty() && now - last_reading > p_.reading_timeout_s) {
      r.halt();
      faultOut("no raw pretouch buffer on " + r.pretouch_topic + " for " +
               fmt("%.2f s", now - last_reading) + " during a probe (silent topic)");
    }
    const Pose world_T_sensor = r.wrist() * tool_T_sensor;
    for (auto& [stamp, bytes] : got) {
      last_reading = now;
      if (bytes.empty() || bytes.size() % 2 != 0) {
        r.halt();
        faultOut("malformed raw buffer on " + r.pretouch_topic + ": " +
                 std::to_string(bytes.size()) + " bytes, not two equal finger buffers");
      }
      RawReading reading;
      reading.stamp_s = stamp;
      reading.world_T_sensor = world_T_sensor;
      const std::size_t half = bytes.size() / 2;
      reading.bytes.assign(bytes.begin() + (left ? 0 : std::ptrdiff_t(half)),
                           bytes.begin() + std::ptrdiff_t(left ? half : bytes.size()));
      const PretouchMeasurement m = screen->push(reading);
      if (m.status == PretouchMeasurement::Status::malformed) {
        r.halt();
        faultOut("malformed raw buffer on " + r.pretouch_topic + ": " + m.detail);
      }
      ++res.readings;
      if (on_reading(reading)) {
        res.detected = true;
        res.detection_point_m = world_T_sensor.translation();
        res.detail = "surface reported after " + fmt("%.1f mm of travel", 1e3 * travelled);
        return true;
      }
    }
    return false;
  });
  res.completed = true;
  if (!res.detected) res.detail = "end of travel without detection";
  // Hold where the probe ended (a detection stops the fingertip short of the surface).
  r.sendWrist(r.wrist());
  return res;
}

GraspOutcome Pr2Hardware::executeGrasp(const GraspCandidate& g) {
  if (!ros_) throw Error("pr2 hardware: executeGrasp() before activate()");
  Ros& r = *ros_;
  r.gripper(std::min(g.opening_m, context_.gripper.max_opening_m), false);
  r.moveTo(g.world_T_pregrasp, p_.move_speed_m_per_s);
  r.moveTo(g.world_T_tool, p_.approach_speed_m_per_s);
  const double closed = r.gripper(0.0, true);
  Pose lifted = g.world_T_tool;
  lifted.translation() += Vec3(0, 0, p_.lift_m);
  r.moveTo(lifted, p_.approach_speed_m_per_s);
  double held;
  {
    std::lock_guard<std::mutex> lock(r.m);
    held = r.gap_m_now();
  }
  GraspOutcome out;
  out.success = std::isfinite(held) && held > p_.hold_min_gap_m;
  out.reason = out.success
                   ? fmt("held after the %.0f mm lift: gap %.1f mm (closed to %.1f mm)",
                         1e3 * p_.lift_m, 1e3 * held, 1e3 * closed)
                   : fmt("gap %.1f mm after the %.0f mm lift (closed to %.1f mm): nothing held",
                         1e3 * held, 1e3 * p_.lift_m, 1e3 * closed);
  return out;
}

}  // namespace pretouch::pr2
