// A planner that crashes the process when asked to plan, as a plugin with a memory bug would.
// `pretouch bench` must record that trial as a fault and go on with the others.
#include <cstdlib>

#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/register.hpp"

namespace {
class AbortingPlanner final : public pretouch::GraspPlanner {
 public:
  explicit AbortingPlanner(const pretouch::ParamSet&) {}
  static pretouch::ParamSchema schema() { return {}; }
  pretouch::GraspCandidates plan(const pretouch::ProbabilisticCloud&, const pretouch::GripperModel&,
                                 const pretouch::TablePlane&) const override {
    std::abort();
  }
};
}  // namespace

PRETOUCH_PLUGIN(AbortingPlanner, pretouch::PluginKind::grasp_planner, "test_abort", "0.0.1",
                "Test plugin: plan() aborts the process", &AbortingPlanner::schema)
