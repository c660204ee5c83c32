// A pretouch sensor that never detects anything: every reading is a valid estimate of "no surface".
// With it the loop must give up with no_stable_grasp within its bounds and never grasp.
#include <memory>

#include "pretouch/plugin/pretouch_sensor.hpp"
#include "pretouch/plugin/register.hpp"

namespace {
class SilentSource final : public pretouch::PretouchSource {
 public:
  pretouch::RawReading read(const pretouch::GroundTruth&, const pretouch::Pose& pose,
                            double stamp_s) override {
    pretouch::RawReading r;
    r.stamp_s = stamp_s;
    r.world_T_sensor = pose;
    r.bytes = {0};
    return r;
  }
};

class DeafDecoder final : public pretouch::PretouchDecoder {
 public:
  pretouch::PretouchMeasurement push(const pretouch::RawReading& r) override {
    pretouch::PretouchMeasurement m;
    if (r.bytes.size() != 1) {
      m.status = pretouch::PretouchMeasurement::Status::malformed;
      m.detail = "expected one byte per reading";
      return m;
    }
    m.status = pretouch::PretouchMeasurement::Status::ok;
    m.world_T_sensor = r.world_T_sensor;
    m.stamp_s = r.stamp_s;
    return m;
  }
};

class DeafSensor final : public pretouch::PretouchSensor {
 public:
  explicit DeafSensor(const pretouch::ParamSet&) {}
  static pretouch::ParamSchema schema() { return {}; }
  double readingPeriod_s() const override { return 0.05; }
  double sensingRange_m() const override { return 0.004; }
  std::unique_ptr<pretouch::PretouchSource> makeSource(std::uint64_t) const override {
    return std::make_unique<SilentSource>();
  }
  std::unique_ptr<pretouch::PretouchDecoder> makeDecoder() const override {
    return std::make_unique<DeafDecoder>();
  }
  std::size_t integrate(const pretouch::PretouchMeasurement&,
                        pretouch::OccupancyMap&) const override {
    return 0;
  }
};
}  // namespace

PRETOUCH_PLUGIN(DeafSensor, pretouch::PluginKind::pretouch_sensor, "test_deaf", "0.0.1",
                "Test plugin: a pretouch sensor that never detects", &DeafSensor::schema)
