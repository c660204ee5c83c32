#pragma once

#include <cstdint>
#include <memory>

#include "pretouch/core/probe.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/abi.hpp"
#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch {

/// Forward model state for one probe (simulation): produces the raw readings the real sensor
/// would deliver. Stateful (noise continuity), so one per probe; not thread-safe.
class PRETOUCH_API PretouchSource {
 public:
  virtual ~PretouchSource();
  virtual RawReading read(const GroundTruth& world, const Pose& world_T_sensor, double stamp_s) = 0;
};

/// Signal processing state for one probe: turns raw readings into measurements. Stateful
/// (filters, buffering), so one per probe; not thread-safe.
class PRETOUCH_API PretouchDecoder {
 public:
  virtual ~PretouchDecoder();
  /// Status warming_up until enough readings arrived for an estimate; malformed input gives
  /// Status::malformed with a detail, never a detection.
  virtual PretouchMeasurement push(const RawReading& reading) = 0;
};

/// A pretouch modality (seashell, electric field, ...). The hardware delivers raw readings; this
/// model interprets them and updates the map. Objects made by makeSource/makeDecoder must not
/// outlive the plugin that made them.
class PRETOUCH_API PretouchSensor : public Plugin {
 public:
  ~PretouchSensor() override;
  /// Time between raw readings (a seashell gripper buffer: 254 samples at 28 us = 7.1 ms).
  virtual double readingPeriod_s() const = 0;
  /// Distance in front of the opening within which the sensor reports a surface.
  virtual double sensingRange_m() const = 0;
  virtual std::unique_ptr<PretouchSource> makeSource(std::uint64_t seed) const = 0;
  virtual std::unique_ptr<PretouchDecoder> makeDecoder() const = 0;
  /// Inverse model: updates the cells in front of the opening. Returns cells updated.
  virtual std::size_t integrate(const PretouchMeasurement& m, OccupancyMap& map) const = 0;
};

}  // namespace pretouch
