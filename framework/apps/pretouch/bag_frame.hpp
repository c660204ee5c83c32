#pragma once

// A depth frame from a ROS 1 bag (sensor_msgs/PointCloud2 and its tf). The implementation is the
// only part of the command that includes ROS headers; without ROS 1 it says how to get it.

#include <string>

#include "pretouch/core/depth_frame.hpp"

namespace pretouch::cli {

/// The `index`-th PointCloud2 on `topic` (0 the first), placed in `base_frame` by the bag's /tf
/// and /tf_static at the cloud's stamp. Throws pretouch::Error naming the bag and what is missing
/// (no such topic: the bag's topics are listed; too few clouds; no transform at the stamp; a
/// compressed or damaged bag).
DepthFrame loadBagFrame(const std::string& bag, const std::string& topic, int index,
                        const std::string& base_frame);

}  // namespace pretouch::cli
