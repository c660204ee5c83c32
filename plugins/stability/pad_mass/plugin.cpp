#include "pad_mass.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::plugins::PadMassStability, pretouch::PluginKind::stability_metric,
                "pad_mass", "1.0.0",
                "Probability mass inside each pad's footprint, relative to a fully sensed pad",
                &pretouch::plugins::PadMassStability::schema)
