#include "pad_mass.hpp"

#include <algorithm>
#include <cmath>

namespace pretouch::plugins {

void PadMassStability::Settings::bind(ParamBinder& b) {
  b.real("depth_m", depth_m, "m", 1e-4, 0.1,
         "Thickness of the footprint box into the object from the contact surface (one 5 mm "
         "cell by default)");
  b.real("full_p", full_p, "", 0.5, 1.0,
         "Occupancy of a fully sensed cell (the map's upper clamp); the normaliser's cell value");
  b.choice("query", use_pad_centre, {{"contact", false}, {"pad_centre", true}},
           "Footprint centre: the planned contact point, or the pad centre at the planned opening");
}

ParamSchema PadMassStability::schema() {
  return schemaOf<Settings>();
}

PadMassStability::PadMassStability(const ParamSet& params) : s_(fromParams<Settings>(params)) {}

namespace {
// The footprint in pad coordinates: |x| <= half.x, |z| <= half.z and, along y (into the object),
// from half a cell outside the contact cell's centre to depth_m beyond that.
bool inFootprint(const Vec3& q, const Vec3& half, double y0, double y1) {
  return std::abs(q.x()) <= half.x() && std::abs(q.z()) <= half.z() && q.y() >= y0 && q.y() < y1;
}
}  // namespace

double PadMassStability::latticeCells(const Vec3& c, const Eigen::Matrix3d& r, const Vec3& half,
                                      double y0, const ProbabilisticCloud& cloud) {
  // The map's cells sit on a lattice of the cloud's resolution; take its phase from the first
  // point and count the lattice sites inside the footprint.
  const double res = cloud.resolution_m;
  const Vec3 ref = cloud.points.front().position_m;
  const double y1 = y0 + half.y() * 2.0;
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner((k & 1) ? half.x() : -half.x(), (k & 2) ? y1 : y0,
                      (k & 4) ? half.z() : -half.z());
    const Vec3 w = c + r * corner;
    lo = lo.cwiseMin(w), hi = hi.cwiseMax(w);
  }
  Eigen::Vector3i i0, i1;
  for (int d = 0; d < 3; ++d) {
    i0[d] = static_cast<int>(std::ceil((lo[d] - ref[d]) / res));
    i1[d] = static_cast<int>(std::floor((hi[d] - ref[d]) / res));
  }
  double n = 0.0;
  for (int i = i0.x(); i <= i1.x(); ++i)
    for (int j = i0.y(); j <= i1.y(); ++j)
      for (int k = i0.z(); k <= i1.z(); ++k) {
        const Vec3 site = ref + res * Vec3(i, j, k);
        if (inFootprint(r.transpose() * (site - c), half, y0, y1)) n += 1.0;
      }
  return n;
}

FingerStability PadMassStability::evaluateAt(const Vec3& c, const Eigen::Matrix3d& r,
                                             const GripperModel& g,
                                             const ProbabilisticCloud& cloud) const {
  FingerStability out;
  out.contact_centroid_m = c;
  if (cloud.empty() || !c.allFinite() || !r.allFinite() || !(cloud.resolution_m > 0.0)) return out;
  const double res = cloud.resolution_m;
  const Vec3 half(0.5 * g.pad_length_m, 0.5 * s_.depth_m, 0.5 * g.pad_height_m);
  const double y0 = -0.5 * res, y1 = y0 + s_.depth_m;
  double mass = 0.0;
  Vec3 weighted = Vec3::Zero();
  const Eigen::Matrix3d rt = r.transpose();
  for (const auto& pt : cloud.points) {
    if (!pt.position_m.allFinite()) continue;
    const Vec3 d = pt.position_m - c;
    if (d.squaredNorm() > 0.01) continue;  // farther than 10 cm: cannot be under a pad
    if (!inFootprint(rt * d, half, y0, y1)) continue;
    const double p = std::clamp(pt.p, 0.0, 1.0);
    mass += p;
    weighted += p * pt.position_m;
    ++out.support_points;
  }
  double cells = latticeCells(c, r, half, y0, cloud);
  if (cells < 1.0)
    cells = std::max(1.0, g.pad_length_m * g.pad_height_m * s_.depth_m / (res * res * res));
  out.s = std::clamp(mass / (cells * s_.full_p), 0.0, 1.0);
  if (mass > 0.0) out.contact_centroid_m = weighted / mass;
  return out;
}

StabilityResult PadMassStability::evaluate(const GraspCandidate& grasp, const GripperModel& g,
                                           const ProbabilisticCloud& cloud) const {
  StabilityResult out;
  const Eigen::Matrix3d tool = grasp.world_T_tool.linear();
  for (Finger f : {Finger::left, Finger::right}) {
    const int i = static_cast<int>(f);
    Eigen::Matrix3d r;
    r.col(0) = tool.col(0);
    r.col(1) = tool * GripperModel::closingDirection(f);  // into the object
    r.col(2) = r.col(0).cross(r.col(1));
    const Vec3 c = s_.use_pad_centre ? grasp.padCentreWorld(g, f) : grasp.contacts_world[i];
    out.finger[i] = evaluateAt(c, r, g, cloud);
  }
  return out;
}

}  // namespace pretouch::plugins
