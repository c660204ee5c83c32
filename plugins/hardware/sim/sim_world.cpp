#include "sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace pretouch::sim {

namespace {
Pose tablePose(const TableSpec& t, const TablePose& p) {
  return makePose(Vec3(p.x_m, p.y_m, t.height_m), 0.0, 0.0, p.yaw_rad);
}

TriMesh worldMesh(const std::vector<ObjectModel>& models, const std::vector<TablePose>& poses,
                  const TableSpec& t, std::vector<int>* tri_object) {
  TriMesh all;
  for (std::size_t i = 0; i < models.size(); ++i) {
    const std::size_t before = all.triangles.size();
    all.append(models[i].mesh, tablePose(t, poses.at(i)));
    tri_object->resize(all.triangles.size(), static_cast<int>(i));
    (void)before;
  }
  return all;
}
}  // namespace

SimWorld::SimWorld(const TableSpec& table, const std::vector<ObjectModel>& models,
                   const std::vector<TablePose>& poses)
    : table_(table),
      mesh_(worldMesh(models, poses, table, &triangle_object_)),
      index_(mesh_.vertices, mesh_.triangles) {
  for (std::size_t i = 0; i < models.size(); ++i)
    placed_.push_back(
        {models[i].name, tablePose(table, poses.at(i)), models[i].closed, models[i].bodies});
  triangle_normal_.reserve(mesh_.triangles.size());
  for (const auto& t : mesh_.triangles) {
    const Vec3& a = mesh_.vertices[static_cast<std::size_t>(t[0])];
    const Vec3 n = (mesh_.vertices[static_cast<std::size_t>(t[1])] - a)
                       .cross(mesh_.vertices[static_cast<std::size_t>(t[2])] - a);
    triangle_normal_.push_back(n.normalized());
  }
  // One collision surface per object, so a contact names its object.
  for (std::size_t i = 0; i < models.size(); ++i) {
    std::vector<std::array<int, 3>> tris;
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t)
      if (triangle_object_[t] == static_cast<int>(i)) tris.push_back(mesh_.triangles[t]);
    collider_.addSurface(mesh_.vertices, tris);
  }
}

std::unique_ptr<SimWorld> SimWorld::fromScene(const Scene& scene,
                                              const std::vector<TablePose>& poses) {
  std::vector<ObjectModel> models;
  for (const auto& o : scene.objects) models.push_back(o.model);
  return std::make_unique<SimWorld>(scene.table, models, poses);
}

RayHit SimWorld::hitFromTriangle(const TriangleIndex::Hit& h, const Vec3& o, const Vec3& d) const {
  RayHit r;
  if (!h.hit) return r;
  const auto t = static_cast<std::size_t>(h.triangle);
  r.hit = true;
  r.distance_m = h.t;
  r.point_m = o + h.t * d;
  r.normal = triangle_normal_[t];
  if (r.normal.dot(d) > 0) r.normal = -r.normal;  // facing the ray's origin, whatever the winding
  r.material = mesh_.materials[static_cast<std::size_t>(mesh_.triangle_material[t])];
  r.object_id = triangle_object_[t];
  return r;
}

RayHit SimWorld::tableHit(const Vec3& o, const Vec3& d, double max_range_m) const {
  RayHit r;
  if (std::abs(d.z()) < 1e-12) return r;
  const double t = (table_.height_m - o.z()) / d.z();
  if (t < 0.0 || t > max_range_m) return r;
  const Vec3 p = o + t * d;
  if (p.x() < table_.min_xy_m.x() || p.x() > table_.max_xy_m.x() || p.y() < table_.min_xy_m.y() ||
      p.y() > table_.max_xy_m.y())
    return r;
  r.hit = true;
  r.distance_m = t;
  r.point_m = p;
  r.normal = d.z() < 0 ? Vec3::UnitZ() : Vec3(-Vec3::UnitZ());
  r.material = table_.material;
  r.object_id = -1;
  return r;
}

RayHit SimWorld::castRay(const Vec3& o, const Vec3& direction, double max_range_m) const {
  return castRayToBody(o, direction, max_range_m).ray;
}

SimWorld::BodyHit SimWorld::castRayToBody(const Vec3& o, const Vec3& direction,
                                          double max_range_m) const {
  const Vec3 d = direction.normalized();  // distances are along a unit ray, whatever was passed
  BodyHit best{tableHit(o, d, max_range_m), -1};
  const double limit = best.ray.hit ? best.ray.distance_m : max_range_m;
  const TriangleIndex::Hit h = index_.firstHit(o, d, limit);
  if (h.hit) {
    best.ray = hitFromTriangle(h, o, d);
    best.body = mesh_.owner(static_cast<std::size_t>(h.triangle)).body;
  }
  return best;
}

std::vector<RayHit> SimWorld::castRayThrough(const Vec3& o, const Vec3& direction,
                                             double max_range_m) const {
  const Vec3 d = direction.normalized();
  std::vector<RayHit> out;
  for (const auto& h : index_.allHits(o, d, max_range_m)) out.push_back(hitFromTriangle(h, o, d));
  return out;
}

RayHit SimWorld::nearestInCone(const Vec3& o, const Vec3& dir, double half_angle_rad,
                               double max_range_m) const {
  const Vec3 d = dir.normalized();
  RayHit best = castRay(o, d, max_range_m);
  const Eigen::Matrix3d frame = frameFromZ(d);
  // Rings at 1/3, 2/3 and all of the half angle, 12 rays each: a pretouch sensor's lobe is a few
  // centimetres across at its range, so 37 rays resolve it at about millimetres.
  constexpr int kRings = 3, kPerRing = 12;
  for (int ring = 1; ring <= kRings; ++ring) {
    const double a = half_angle_rad * ring / kRings;
    for (int k = 0; k < kPerRing; ++k) {
      const double phi = 2.0 * M_PI * (k + 0.5 * (ring % 2)) / kPerRing;
      const Vec3 local(std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi), std::cos(a));
      const RayHit h = castRay(o, frame * local, max_range_m);
      if (h.hit && (!best.hit || h.distance_m < best.distance_m)) best = h;
    }
  }
  // The exact nearest object point, when it lies inside the cone (the common case of a sensor
  // facing a surface), beats the sampled rays.
  Vec3 q;
  const TriangleIndex::Hit c = index_.closestPoint(o, &q);
  if (c.hit && c.t > 1e-12 && c.t <= max_range_m && (!best.hit || c.t < best.distance_m)) {
    const Vec3 to = (q - o) / c.t;
    if (std::acos(std::clamp(to.dot(d), -1.0, 1.0)) <= half_angle_rad) {
      best = hitFromTriangle(TriangleIndex::Hit{true, c.t, c.triangle}, o, to);
    }
  }
  return best;
}

double SimWorld::distanceToObjects(const Vec3& p) const {
  if (index_.empty()) return std::numeric_limits<double>::infinity();
  return index_.closestPoint(p, nullptr).t;
}

bool SimWorld::insideObject(const Vec3& p, int* object_id) const {
  // Parity along a direction skewed off the axes, so that the ray does not run along the seams
  // of tessellated solids.
  // Each part is a closed surface of its own and parts may overlap (a handle's ends sunk into a
  // wall), where the object's crossings together would be even: count per object and part.
  const Vec3 d = Vec3(0.0123, 0.0217, 1.0).normalized();
  std::map<std::pair<int, int>, int> crossings;
  for (const auto& h : index_.allHits(p, d, 100.0)) {
    const auto t = static_cast<std::size_t>(h.triangle);
    ++crossings[{triangle_object_[t], mesh_.owner(t).part}];
  }
  for (const auto& [object_part, n] : crossings)
    if (placed_[static_cast<std::size_t>(object_part.first)].closed && n % 2 == 1) {
      if (object_id) *object_id = object_part.first;
      return true;
    }
  return false;
}

int SimWorld::boxHitObject(const Pose& world_T_box, const Box& box) const {
  const int surface = collider_.firstHit(world_T_box, box);
  if (surface >= 0) return surface;
  int inside = -1;
  if (insideObject(world_T_box * box.centre(), &inside)) return inside;
  return -1;
}

bool SimWorld::boxHitsObjects(const Pose& world_T_box, const Box& box) const {
  return boxHitObject(world_T_box, box) >= 0;
}

bool SimWorld::boxHitsTable(const Pose& world_T_box, const Box& box) const {
  for (int i = 0; i < 8; ++i) {
    const Vec3 corner(i & 1 ? box.max_m.x() : box.min_m.x(), i & 2 ? box.max_m.y() : box.min_m.y(),
                      i & 4 ? box.max_m.z() : box.min_m.z());
    const Vec3 w = world_T_box * corner;
    if (w.z() < table_.height_m && w.x() >= table_.min_xy_m.x() && w.x() <= table_.max_xy_m.x() &&
        w.y() >= table_.min_xy_m.y() && w.y() <= table_.max_xy_m.y())
      return true;
  }
  return false;
}

}  // namespace pretouch::sim
