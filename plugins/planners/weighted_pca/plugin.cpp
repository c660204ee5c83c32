#include "cluster_planner.hpp"
#include "pretouch/plugin/register.hpp"

namespace {
/// The cluster bounding-box planner with every point weighted by its occupancy probability.
class WeightedPcaPlanner final : public pretouch::planning::ClusterGraspPlanner {
 public:
  explicit WeightedPcaPlanner(const pretouch::ParamSet& p)
      : ClusterGraspPlanner(p, /*weighted=*/true) {}
};
}  // namespace

PRETOUCH_PLUGIN(
    WeightedPcaPlanner, pretouch::PluginKind::grasp_planner, "weighted_pca", "1.0.0",
    "Cluster bounding-box grasps (Hsiao et al. 2010) with points weighted by occupancy probability",
    &pretouch::planning::ClusterPlannerOptions::schema)
