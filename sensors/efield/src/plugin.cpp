#include "efield_sensor.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::efield::EfieldSensor, pretouch::PluginKind::pretouch_sensor, "efield",
                "0.1.0",
                "Electric-field pretouch, a stub by design: capacitive coupling falling over about "
                "1 cm, strong "
                "for conductors and people, weak for dielectrics, so it misses glass",
                &pretouch::efield::EfieldSensor::schema)
