#include "occlusion.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::plugins::OcclusionPrior, pretouch::PluginKind::shape_prior, "occlusion",
                "1.0.0",
                "Unseen object behind each sensed surface cell, p = p0 exp(-lambda x) along the "
                "ray, stopping at the table",
                &pretouch::plugins::OcclusionPrior::schema)
