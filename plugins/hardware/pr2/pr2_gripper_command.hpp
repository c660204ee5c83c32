#pragma once

// pr2_controllers_msgs/Pr2GripperCommand, defined here by hand: Debian packages no PR2 message
// packages. The definition text and md5sum are those of the PR2's own package (a publisher whose
// md5 differs from the controller's is dropped without a word), so the real gripper controller
// accepts these messages. Include only in translation units that already use roscpp.

#include <ros/message_traits.h>
#include <ros/serialization.h>

#include <boost/shared_ptr.hpp>

namespace pr2_controllers_msgs {

struct Pr2GripperCommand {
  double position = 0.0;    ///< Gap between the fingers to go to, m.
  double max_effort = 0.0;  ///< Force limit, N; negative: unlimited.
  using Ptr = boost::shared_ptr<Pr2GripperCommand>;
  using ConstPtr = boost::shared_ptr<const Pr2GripperCommand>;
};
using Pr2GripperCommandPtr = Pr2GripperCommand::Ptr;
using Pr2GripperCommandConstPtr = Pr2GripperCommand::ConstPtr;

}  // namespace pr2_controllers_msgs

namespace ros::message_traits {

template <>
struct IsMessage<pr2_controllers_msgs::Pr2GripperCommand> : TrueType {};
template <>
struct IsMessage<const pr2_controllers_msgs::Pr2GripperCommand> : TrueType {};
template <>
struct IsFixedSize<pr2_controllers_msgs::Pr2GripperCommand> : TrueType {};
template <>
struct HasHeader<pr2_controllers_msgs::Pr2GripperCommand> : FalseType {};

template <>
struct MD5Sum<pr2_controllers_msgs::Pr2GripperCommand> {
  static const char* value() { return "680acaff79486f017132a7f198d40f08"; }
  static const char* value(const pr2_controllers_msgs::Pr2GripperCommand&) { return value(); }
};
template <>
struct DataType<pr2_controllers_msgs::Pr2GripperCommand> {
  static const char* value() { return "pr2_controllers_msgs/Pr2GripperCommand"; }
  static const char* value(const pr2_controllers_msgs::Pr2GripperCommand&) { return value(); }
};
template <>
struct Definition<pr2_controllers_msgs::Pr2GripperCommand> {
  static const char* value() { return "float64 position\nfloat64 max_effort\n"; }
  static const char* value(const pr2_controllers_msgs::Pr2GripperCommand&) { return value(); }
};

}  // namespace ros::message_traits

namespace ros::serialization {

template <>
struct Serializer<pr2_controllers_msgs::Pr2GripperCommand> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.position);
    stream.next(m.max_effort);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};

}  // namespace ros::serialization
