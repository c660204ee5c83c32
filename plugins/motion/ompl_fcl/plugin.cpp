#include "ompl_fcl.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::plugins::OmplFclMotionChecker, pretouch::PluginKind::motion_checker,
                "ompl_fcl", "1.0.0",
                "Gripper paths planned with OMPL in SE(3), checked with FCL against the map's "
                "octree and the table",
                &pretouch::plugins::OmplFclMotionChecker::schema)
