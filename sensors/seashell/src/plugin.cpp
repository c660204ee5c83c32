#include "pretouch/plugin/register.hpp"
#include "pretouch/seashell/seashell_sensor.hpp"

PRETOUCH_PLUGIN(
    pretouch::seashell::SeashellSensor, pretouch::PluginKind::pretouch_sensor, "seashell", "1.0.0",
    "Seashell acoustic pretouch: cavity resonance from two microphones (Welch PSD, Kalman, "
    "calibration); sees glass; forward model synthesises the gripper's raw buffers",
    &pretouch::seashell::SeashellSensor::schema)
