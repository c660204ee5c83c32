// The one file of the plugin library: its descriptor (name, kind, schema, factory).
#include "optical_sensor.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(optical_proximity::OpticalSensor, pretouch::PluginKind::pretouch_sensor,
                "optical_proximity", "0.1.0",
                "Infrared reflective proximity (an example modality built out of tree): about 2 cm "
                "on opaque surfaces, glass only within about 2 mm",
                &optical_proximity::OpticalSensor::schema)
