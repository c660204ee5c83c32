#include "pretouch/plugin/register.hpp"
#include "surface_planner.hpp"

PRETOUCH_PLUGIN(pretouch::planning::SurfaceGraspPlanner, pretouch::PluginKind::grasp_planner,
                "surface_grasp", "1.0.0",
                "Side, top and rim grasps checked with the judge's contact model (sweep, first "
                "touch on the pad, friction cone on PCL normals), ranked by geometric quality",
                &pretouch::planning::SurfaceGraspPlanner::schema)
