// A fake PR2 for the pr2 plugin's tests: a ROS node that stands in for the robot. It runs the
// simulated world (the `sim` hardware plugin of a config) and answers as the PR2 would:
//  - the head Kinect: the sim's rendered frames as an organised PointCloud2 in
//    head_mount_kinect_rgb_optical_frame, with tf base_link -> that frame at the cloud's stamp;
//  - the Cartesian controller: PoseStamped goals on <side>_cart/command_pose move a virtual wrist
//    (at most 0.5 m/s), published as tf base_link -> <side>_wrist_roll_link at 100 Hz;
//  - the gripper controller: Pr2GripperCommand sets the gap (/joint_states); closing is judged
//    by the simulator's grasp judge on the approach the wrist just made;
//  - the fingertips: raw buffers from the configured pretouch model's forward model at each
//    sensor's true pose, left finger's then right's, as ByteMultiArray at the model's rate.
// --fault makes it misbehave in one named way. Usage:
//   fake_pr2 CONFIG --seed N [--fault silent_cloud|stale_tf|no_controller|malformed_buffer]
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/ByteMultiArray.h>
#include <tf2_ros/transform_broadcaster.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <mutex>
#include <string>

#include "pr2_gripper_command.hpp"
#include "pretouch/engine/engine.hpp"
#include "pretouch/engine/trial.hpp"

using namespace pretouch;

namespace {

std::string g_fault = "none";
std::mutex g_m;
Pose g_wrist = Pose::Identity(), g_goal = Pose::Identity();
bool g_has_goal = false;
std::size_t g_goals = 0;  ///< Wrist goals received.
double g_gap_m = 0.08;
// Where the wrist's current straight-line motion began: the pregrasp, when the gripper closes
// (the plugin streams many goals along one line, so "the last goal" would not do).
Pose g_segment_start = Pose::Identity();
Vec3 g_segment_dir = Vec3::Zero();
double g_opening_before_close = 0.08;
Engine* g_engine = nullptr;
bool g_closed = false;  ///< Closed since the last opening command (judged once).

geometry_msgs::TransformStamped toTf(const Pose& p, const std::string& parent,
                                     const std::string& child, ros::Time stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  const Eigen::Quaterniond q(p.linear());
  t.transform.translation.x = p.translation().x();
  t.transform.translation.y = p.translation().y();
  t.transform.translation.z = p.translation().z();
  t.transform.rotation.x = q.x(), t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z(), t.transform.rotation.w = q.w();
  return t;
}

void onGoal(const geometry_msgs::PoseStampedConstPtr& msg) {
  std::lock_guard<std::mutex> lock(g_m);
  const auto& o = msg->pose.orientation;
  g_goal = Pose::Identity();
  g_goal.linear() = Eigen::Quaterniond(o.w, o.x, o.y, o.z).normalized().toRotationMatrix();
  g_goal.translation() = Vec3(msg->pose.position.x, msg->pose.position.y, msg->pose.position.z);
  g_has_goal = true;
  ++g_goals;
}

void onGripper(const pr2_controllers_msgs::Pr2GripperCommandConstPtr& msg) {
  std::lock_guard<std::mutex> lock(g_m);
  const double target = std::max(0.0, std::min(0.09, msg->position));
  if (target >= 0.005) g_closed = false;
  if (target < 0.005 && !g_closed) {
    g_closed = true;
    // The controller hears the command again every cycle: only the first close is judged.
    // Closing: the simulator judges the grasp the wrist just made from where its last straight line
    // began.
    GraspCandidate g;
    g.world_T_tool = g_wrist;
    g.world_T_pregrasp = g_segment_start;
    g.approach_dir = g_wrist.linear().col(0);
    g.closing_axis = g_wrist.linear().col(1);
    g.opening_m = g_gap_m;
    const GraspOutcome out =
        g_engine->hardware.call([&](Hardware& h) { return h.executeGrasp(g); });
    std::fprintf(stderr, "fake_pr2: closing at %s from %s: %s (%s)\n",
                 describe(g.world_T_tool).c_str(), describe(g.world_T_pregrasp).c_str(),
                 out.success ? "held" : "not held", out.reason.c_str());
    g_opening_before_close = g_gap_m;
    g_gap_m = out.success ? 0.02 : 0.0;
  } else if (target >= 0.005 && std::abs(target - g_gap_m) > 1e-4) {
    g_gap_m = target;
  }
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "fake_pr2", ros::init_options::NoSigintHandler);
  std::string config;
  std::uint64_t seed = 1;
  std::string side = "r";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seed" && i + 1 < argc)
      seed = std::stoull(argv[++i]);
    else if (a == "--fault" && i + 1 < argc)
      g_fault = argv[++i];
    else if (a == "--side" && i + 1 < argc)
      side = argv[++i];
    else
      config = a;
  }
  if (config.empty()) {
    std::fprintf(stderr, "usage: fake_pr2 CONFIG --seed N [--fault KIND]\n");
    return 2;
  }
  try {
    LoadedConfig loaded = loadConfigWithPlugins(config, PluginPolicy{});
    Engine engine(loaded.config, *loaded.registry);
    g_engine = &engine;
    const Config& c = engine.config();
    HardwareContext ctx;
    ctx.depth = &engine.depth_sensor.get();
    ctx.pretouch = &engine.pretouch_sensor.get();
    ctx.gripper = c.gripper;
    ctx.seed = hardwareSeedFor(seed);
    // The frames a sim trial with this seed captures, in its order.
    std::vector<DepthFrame> frames;
    engine.hardware.call([&](Hardware& h) {
      if (h.configure(ctx) != HardwareStatus::ok || h.activate() != HardwareStatus::ok ||
          h.beginTrial(seed) != HardwareStatus::ok)
        throw Error("the sim hardware would not start: " + h.lastError());
      for (int k = 0; k < c.loop.depth_frames; ++k) frames.push_back(h.captureDepth());
      return 0;
    });
    const GroundTruth* world = engine.hardware->groundTruth();
    auto left = engine.pretouch_sensor->makeSource(seed * 2 + 1);
    auto right = engine.pretouch_sensor->makeSource(seed * 2 + 2);
    const double period = engine.pretouch_sensor->readingPeriod_s();

    ros::NodeHandle nh;
    tf2_ros::TransformBroadcaster tf;
    ros::Publisher cloud_pub =
        nh.advertise<sensor_msgs::PointCloud2>("/head_mount_kinect/depth_registered/points", 2);
    ros::Publisher joints_pub = nh.advertise<sensor_msgs::JointState>("/joint_states", 10);
    ros::Publisher raw_pub =
        nh.advertise<std_msgs::ByteMultiArray>("raw_pressure/" + side + "_gripper_motor", 100);
    ros::Subscriber goal_sub, grip_sub;
    if (g_fault != "no_controller")
      goal_sub = nh.subscribe(side + "_cart/command_pose", 10, onGoal);
    grip_sub = nh.subscribe(side + "_gripper_controller/command", 10, onGripper);
    ros::AsyncSpinner spinner(1);
    spinner.start();

    g_wrist.translation() = Vec3(0.40, -0.40, 1.05);
    g_segment_start = g_wrist;
    const std::string optical = "head_mount_kinect_rgb_optical_frame";
    const std::string wrist_frame = side + "_wrist_roll_link";
    const ros::WallTime t0 = ros::WallTime::now();
    double next_cloud = 0, next_raw = 0, next_tf = 0;
    std::size_t frame_index = 0;
    std::fprintf(stderr, "fake_pr2: up (seed %llu, fault %s)\n", (unsigned long long)seed,
                 g_fault.c_str());
    ros::WallRate rate(1000.0);
    double last = 0, next_goal_log = 0;
    std::size_t goals_logged = 0;
    while (ros::ok()) {
      const double t = (ros::WallTime::now() - t0).toSec();
      // Twice a second, the last wrist goal if goals came since: what a test checks a stopped
      // trial left the arm with.
      if (t >= next_goal_log) {
        next_goal_log = t + 0.5;
        std::lock_guard<std::mutex> lock(g_m);
        if (g_goals != goals_logged) {
          goals_logged = g_goals;
          const Vec3 at = 1e3 * g_goal.translation();
          std::fprintf(stderr, "fake_pr2: %zu goals, the last at (%.1f, %.1f, %.1f) mm\n", g_goals,
                       at.x(), at.y(), at.z());
        }
      }
      const double dt = t - last;
      last = t;
      const ros::Time now = ros::Time::now();
      const ros::Time tf_stamp = g_fault == "stale_tf" ? now - ros::Duration(5.0) : now;
      Pose wrist;
      double gap;
      {
        std::lock_guard<std::mutex> lock(g_m);
        if (g_has_goal) {
          const Vec3 d = g_goal.translation() - g_wrist.translation();
          const double step = 0.5 * dt;
          const bool arrive = d.norm() <= step;
          if (d.norm() > 1e-6) {
            const Vec3 dir = d.normalized();
            // A turn of more than 10 degrees starts a new segment.
            if (g_segment_dir.dot(dir) < std::cos(10.0 * M_PI / 180.0))
              g_segment_start = g_wrist, g_segment_dir = dir;
          }
          g_wrist.translation() += arrive ? d : Vec3(d.normalized() * step);
          g_wrist.linear() = g_goal.linear();
        }
        wrist = g_wrist;
        gap = g_gap_m;
      }
      if (t >= next_tf) {
        next_tf = t + 0.01;
        tf.sendTransform(toTf(wrist, "base_link", wrist_frame, tf_stamp));
        // The head camera's frame with the arm's, as robot_state_publisher sends both.
        tf.sendTransform(toTf(frames[frame_index % frames.size()].world_T_camera, "base_link",
                              optical, tf_stamp));
        sensor_msgs::JointState js;
        js.header.stamp = now;
        js.name = {side + "_gripper_joint"};
        js.position = {gap};
        joints_pub.publish(js);
      }
      if (t >= next_cloud && g_fault != "silent_cloud") {
        next_cloud = t + 0.1;
        const DepthFrame& f = frames[frame_index++ % frames.size()];
        tf.sendTransform(toTf(f.world_T_camera, "base_link", optical, tf_stamp));
        sensor_msgs::PointCloud2 msg;
        msg.header.stamp = now;
        msg.header.frame_id = optical;
        sensor_msgs::PointCloud2Modifier mod(msg);
        mod.setPointCloud2FieldsByString(1, "xyz");
        msg.height = f.intrinsics.height_px;
        msg.width = f.intrinsics.width_px;
        mod.resize(f.points_camera.size());
        msg.height = f.intrinsics.height_px;
        msg.width = f.intrinsics.width_px;
        msg.row_step = msg.width * msg.point_step;
        msg.is_dense = false;
        sensor_msgs::PointCloud2Iterator<float> x(msg, "x"), y(msg, "y"), z(msg, "z");
        for (const auto& p : f.points_camera) *x = p.x(), *y = p.y(), *z = p.z(), ++x, ++y, ++z;
        cloud_pub.publish(msg);
      }
      if (t >= next_raw) {
        next_raw += period;
        std_msgs::ByteMultiArray raw;
        if (g_fault == "malformed_buffer") {
          // Two equal halves of the wrong size: the seashell model itself must refuse them.
          raw.data.assign(200, 0);
        } else {
          const double opening = std::max(gap, c.gripper.min_opening_m);
          const RawReading a =
              left->read(*world, wrist * c.gripper.toolTSensor(Finger::left, opening), t);
          const RawReading b =
              right->read(*world, wrist * c.gripper.toolTSensor(Finger::right, opening), t);
          raw.data.reserve(a.bytes.size() + b.bytes.size());
          for (auto v : a.bytes) raw.data.push_back(static_cast<std::int8_t>(v));
          for (auto v : b.bytes) raw.data.push_back(static_cast<std::int8_t>(v));
        }
        raw_pub.publish(raw);
      }
      rate.sleep();
    }
    spinner.stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fake_pr2: %s\n", e.what());
    return 1;
  }
  return 0;
}
