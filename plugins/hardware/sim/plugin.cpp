#include "pretouch/plugin/register.hpp"
#include "sim_hardware.hpp"

PRETOUCH_PLUGIN(pretouch::sim::SimHardware, pretouch::PluginKind::hardware, "sim", "1.0.0",
                "Simulated tabletop: scene objects with transparent parts, head Kinect, floating "
                "PR2 gripper, grasps judged on the true shape",
                &pretouch::sim::SimHardware::schema)
