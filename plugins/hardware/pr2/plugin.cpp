#include "pr2_hardware.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::pr2::Pr2Hardware, pretouch::PluginKind::hardware, "pr2", "1.0.0",
                "The PR2 over ROS 1: head Kinect PointCloud2 with tf2, Cartesian wrist moves, the "
                "gripper controller, raw fingertip pretouch buffers",
                &pretouch::pr2::Pr2Hardware::schema)
