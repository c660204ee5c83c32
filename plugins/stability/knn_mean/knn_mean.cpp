#include "knn_mean.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pretouch::plugins {

ParamSchema KnnMeanStability::schema() {
  return {
      intParam("k", 40, 1, 10000, "Nearest points per finger (the paper's k = 40)"),
      realParam(
          "max_distance_m", std::numeric_limits<double>::infinity(), "m", 0.0,
          std::numeric_limits<double>::infinity(),
          "Neighbours farther than this count as unsupported (p = 0); .inf follows the paper"),
      stringParam(
          "query", "contact", {"contact", "pad_centre"},
          "Query point: the planned contact point, or the pad centre at the planned opening"),
  };
}

KnnMeanStability::KnnMeanStability(const ParamSet& params)
    : k_(static_cast<std::size_t>(params.integer("k"))),
      max_distance_m_(params.real("max_distance_m")),
      use_pad_centre_(params.string("query") == "pad_centre") {}

FingerStability KnnMeanStability::evaluateAt(const Vec3& query_m,
                                             const ProbabilisticCloud& cloud) const {
  FingerStability out;
  out.contact_centroid_m = query_m;
  if (cloud.empty() || !query_m.allFinite()) return out;
  // Squared distance with index; a partial selection is O(n), cheaper than a k-d tree build
  // for the one or two queries a decision step makes.
  std::vector<std::pair<double, std::size_t>> d;
  d.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3& x = cloud.points[i].position_m;
    if (x.allFinite()) d.emplace_back((x - query_m).squaredNorm(), i);
  }
  const std::size_t k = std::min(k_, d.size());
  if (k == 0) return out;
  std::nth_element(d.begin(), d.begin() + (k - 1), d.end());
  const double max_sq = max_distance_m_ * max_distance_m_;
  double sum_p = 0.0;
  Vec3 centroid = Vec3::Zero();
  for (std::size_t j = 0; j < k; ++j) {
    const auto& pt = cloud.points[d[j].second];
    centroid += pt.position_m;
    if (d[j].first <= max_sq) {
      sum_p += std::clamp(pt.p, 0.0, 1.0);
      ++out.support_points;
    }
  }
  // Dividing by k (not by the points found) makes a sparse neighbourhood count as weak support.
  out.s = sum_p / static_cast<double>(k_);
  out.contact_centroid_m = centroid / static_cast<double>(k);
  return out;
}

StabilityResult KnnMeanStability::evaluate(const GraspCandidate& grasp, const GripperModel& gripper,
                                           const ProbabilisticCloud& cloud) const {
  StabilityResult r;
  for (Finger f : {Finger::left, Finger::right}) {
    const int i = static_cast<int>(f);
    const Vec3 q = use_pad_centre_ ? grasp.padCentreWorld(gripper, f) : grasp.contacts_world[i];
    r.finger[i] = evaluateAt(q, cloud);
  }
  return r;
}

}  // namespace pretouch::plugins
