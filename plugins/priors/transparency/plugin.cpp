#include "pretouch/plugin/register.hpp"
#include "transparency.hpp"

PRETOUCH_PLUGIN(pretouch::plugins::TransparencyPrior, pretouch::PluginKind::shape_prior,
                "transparency", "1.0.0",
                "Transparent parts where sensor rays to table shadows cross columns rising from "
                "opaque object cells",
                &pretouch::plugins::TransparencyPrior::schema)
