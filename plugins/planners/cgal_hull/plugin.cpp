#include "hull_planner.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::planning::HullGraspPlanner, pretouch::PluginKind::grasp_planner,
                "cgal_hull", "1.0.0",
                "Antipodal face pairs of the cloud's convex hull (CGAL), scored by the probability "
                "mass under each pad",
                &pretouch::planning::HullGraspPlanner::schema)
