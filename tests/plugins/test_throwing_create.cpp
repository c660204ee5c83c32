// A planner whose construction fails, as a plugin with a missing resource would.
#include <stdexcept>

#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/register.hpp"

namespace {
class ThrowingPlanner final : public pretouch::GraspPlanner {
 public:
  explicit ThrowingPlanner(const pretouch::ParamSet&) {
    throw std::runtime_error("cannot open calibration file");
  }
  static pretouch::ParamSchema schema() { return {}; }
  pretouch::GraspCandidates plan(const pretouch::ProbabilisticCloud&, const pretouch::GripperModel&,
                                 const pretouch::TablePlane&) const override {
    return {};
  }
};
}  // namespace

PRETOUCH_PLUGIN(ThrowingPlanner, pretouch::PluginKind::grasp_planner, "test_throwing_create",
                "0.0.1", "Test plugin: create throws", &ThrowingPlanner::schema)
