#include "pretouch/kinect/kinect_sensor.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(
    pretouch::kinect::KinectSensor, pretouch::PluginKind::depth_sensor, "kinect", "1.0.0",
    "Kinect v1: ray-cast depth with published noise and disparity quantisation; OctoMap beam model "
    "cropped to the workspace",
    &pretouch::kinect::KinectSensor::schema)
