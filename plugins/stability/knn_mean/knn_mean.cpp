#include "knn_mean.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pretouch::plugins {

void KnnMeanStability::Settings::bind(ParamBinder& b) {
  b.integer("k", k, 1, 10000, "Nearest points per finger (the paper's k = 40)");
  b.real("max_distance_m", max_distance_m, "m", 0.0, std::numeric_limits<double>::infinity(),
         "Neighbours farther than this count as unsupported (p = 0); .inf follows the paper");
  b.choice("query", use_pad_centre, {{"contact", false}, {"pad_centre", true}},
           "Query point: the planned contact point, or the pad centre at the planned opening");
}

ParamSchema KnnMeanStability::schema() {
  return schemaOf<Settings>();
}

KnnMeanStability::KnnMeanStability(const ParamSet& params) : s_(fromParams<Settings>(params)) {}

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
  const std::size_t k = std::min(s_.k, d.size());
  if (k == 0) return out;
  std::nth_element(d.begin(), d.begin() + (k - 1), d.end());
  const double max_sq = s_.max_distance_m * s_.max_distance_m;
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
  out.s = sum_p / static_cast<double>(s_.k);
  out.contact_centroid_m = centroid / static_cast<double>(k);
  return out;
}

StabilityResult KnnMeanStability::evaluate(const GraspCandidate& grasp, const GripperModel& gripper,
                                           const ProbabilisticCloud& cloud) const {
  StabilityResult r;
  for (Finger f : {Finger::left, Finger::right}) {
    const int i = static_cast<int>(f);
    const Vec3 q = s_.use_pad_centre ? grasp.padCentreWorld(gripper, f) : grasp.contacts_world[i];
    r.finger[i] = evaluateAt(q, cloud);
  }
  return r;
}

}  // namespace pretouch::plugins
