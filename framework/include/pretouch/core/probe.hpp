#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pretouch/core/gripper.hpp"

namespace pretouch {

/// A straight pretouch probe: the sensor starts at `world_T_sensor_start` and moves along
/// `direction` (unit, world frame, the sensor's z axis) at constant speed for `travel_m`. The
/// whole gripper moves with it, rigidly, at `opening_m`; where it is follows from the sensor's
/// pose and GripperModel::toolTSensor.
struct ProbeMotion {
  Finger finger = Finger::left;  ///< Whose sensor probes.
  double opening_m = 0.0;        ///< Gripper opening during the probe.
  Pose world_T_sensor_start = Pose::Identity();
  Vec3 direction = Vec3::UnitZ();
  double travel_m = 0.0;
  double speed_m_per_s = 0.0047;  ///< About 0.2 mm per sensor update at 23 Hz.
  Vec3 target_m = Vec3::Zero();   ///< The contact area the probe aims at.
};

/// One raw reading as hardware hands it over: the modality's own bytes (for the seashell sensor a
/// gripper buffer: 4-byte timestamp + 254 x 2 samples), when, and where the sensor was.
struct RawReading {
  double stamp_s = 0.0;
  Pose world_T_sensor = Pose::Identity();
  std::vector<std::uint8_t> bytes;
};

/// What a pretouch sensor model made of its raw readings at one update.
struct PretouchMeasurement {
  enum class Status {
    ok,          ///< A valid estimate.
    warming_up,  ///< Not enough data yet for an estimate (not an error).
    malformed,   ///< Input rejected (wrong size, repeated timestamp, ...); see `detail`.
    no_signal,   ///< Input well-formed but carries no usable signal (all zero, clipped, ...).
  };
  Status status = Status::warming_up;
  bool detected = false;    ///< A surface within the detection range.
  double distance_m = 0.0;  ///< Estimated distance to the surface along the sensor z.
  double signal = 0.0;      ///< The modality's raw figure (Hz for seashell), for logs.
  Pose world_T_sensor = Pose::Identity();
  double stamp_s = 0.0;
  std::string detail;  ///< Why, for statuses other than ok.
};

/// What a probe motion ended with.
struct ProbeResult {
  bool completed = false;  ///< The motion ran (to detection or to the end of travel).
  bool detected = false;   ///< The sensor reported a surface.
  bool disturbed = false;  ///< The fingertip touched the object (must never happen).
  double travelled_m = 0.0;
  Vec3 detection_point_m = Vec3::Zero();  ///< Sensor opening at detection, world frame.
  int readings = 0;
  std::string detail;
};

}  // namespace pretouch
