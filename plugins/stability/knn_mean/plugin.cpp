#include "knn_mean.hpp"
#include "pretouch/plugin/register.hpp"

PRETOUCH_PLUGIN(pretouch::plugins::KnnMeanStability, pretouch::PluginKind::stability_metric,
                "knn_mean", "1.0.0",
                "Mean occupancy of the k nearest cloud points to each fingertip contact (the "
                "paper's Subroutine 1)",
                &pretouch::plugins::KnnMeanStability::schema)
