#include "cluster_planner.hpp"
#include "pretouch/plugin/register.hpp"

namespace {
/// The unweighted original: every point of the cloud counts 1, whatever its probability.
class PcaBaselinePlanner final : public pretouch::planning::ClusterGraspPlanner {
 public:
  explicit PcaBaselinePlanner(const pretouch::ParamSet& p)
      : ClusterGraspPlanner(p, /*weighted=*/false) {}
};
}  // namespace

PRETOUCH_PLUGIN(
    PcaBaselinePlanner, pretouch::PluginKind::grasp_planner, "pca_baseline", "1.0.0",
    "Cluster bounding-box grasps (Hsiao et al. 2010) on the unweighted cloud, for comparisons",
    &pretouch::planning::ClusterPlannerOptions::baselineSchema)
