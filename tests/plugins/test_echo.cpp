// A stability metric for tests: reports a configured value, and throws on request, so the
// host's boundary handling can be checked without depending on a real plugin's behaviour.
#include <stdexcept>

#include "pretouch/plugin/register.hpp"
#include "pretouch/plugin/stability_metric.hpp"

namespace {
class EchoStability final : public pretouch::StabilityMetric {
 public:
  explicit EchoStability(const pretouch::ParamSet& p)
      : value_(p.real("value")), throw_(p.boolean("throw_on_evaluate")) {}
  static pretouch::ParamSchema schema() {
    return {pretouch::realParam("value", 0.5, "", 0.0, 1.0, "The s reported for both fingers"),
            pretouch::boolParam("throw_on_evaluate", false, "Throw from evaluate()"),
            pretouch::intParam("count", 3, 1, 10, "An integer for type checks"),
            pretouch::stringParam("mode", "fast", {"fast", "slow"}, "A choice for checks")};
  }
  pretouch::StabilityResult evaluate(const pretouch::GraspCandidate&, const pretouch::GripperModel&,
                                     const pretouch::ProbabilisticCloud&) const override {
    if (throw_) throw std::runtime_error("boom from evaluate");
    pretouch::StabilityResult r;
    r.finger[0].s = r.finger[1].s = value_;
    return r;
  }

 private:
  double value_;
  bool throw_;
};
}  // namespace

PRETOUCH_PLUGIN(EchoStability, pretouch::PluginKind::stability_metric, "test_echo", "0.0.1",
                "Test plugin: reports a configured stability", &EchoStability::schema)
