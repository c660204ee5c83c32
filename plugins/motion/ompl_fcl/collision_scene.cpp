#include "collision_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "pretouch/core/error.hpp"

#if !FCL_HAVE_OCTOMAP
#error "ompl_fcl needs an FCL built with OctoMap support (FCL_HAVE_OCTOMAP)"
#endif

namespace pretouch::plugins {

namespace {

constexpr std::array<const char*, 3> kPartNames = {"palm", "left finger", "right finger"};

std::shared_ptr<fcl::Boxd> boxShape(const Box& b, double grow_m) {
  const Vec3 s = b.size() + Vec3::Constant(2.0 * grow_m);
  return std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z());
}

Pose boxOffset(const Box& b) {
  Pose p = Pose::Identity();
  p.translation() = b.centre();
  return p;
}

std::string mm(const Vec3& x) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm", 1000.0 * x.x(), 1000.0 * x.y(),
                1000.0 * x.z());
  return buf;
}

}  // namespace

struct CollisionScene::Impl {
  CollisionSceneOptions opt;
  GripperModel gripper;
  bool ready = false;
  std::shared_ptr<const octomap::OcTree> tree;        // the map's own tree, read in place
  std::unique_ptr<fcl::CollisionObjectd> octree_obj;  // null when the map holds no cells
  // The cells that stop the palm at their face when it may reach into fainter ones (null
  // otherwise: octree_obj stops every part).
  std::unique_ptr<fcl::CollisionObjectd> firm_obj;
  std::unique_ptr<fcl::CollisionObjectd> table_obj;
  double occupied_log_odds = 0.0;  // cells at or above this collide (FCL's rule)
  // Gripper parts: palm, left finger, right finger; shapes rebuilt when the opening changes.
  std::array<std::unique_ptr<fcl::CollisionObjectd>, 3> parts;
  std::array<Pose, 3> tool_T_part;
  // The palm as the checks see it, boxes each against every obstacle cell or only the firm
  // ones. Without palm_inset_m, the palm. With it, the palm beside the fingers' height (all of
  // it, unless palm_outside_pads_inset) with its front palm_inset_m further back against every
  // cell and whole against the firm ones; with palm_outside_pads_inset also the palm above and
  // below that height, shortened, against every cell.
  struct PalmCheck {
    std::unique_ptr<fcl::CollisionObjectd> obj;
    Pose tool_T;
    bool firm_only;
  };
  std::vector<PalmCheck> palm;
  // One box around all three parts: when it touches nothing, neither do they (one octree query
  // instead of three in free space).
  std::unique_ptr<fcl::CollisionObjectd> envelope;
  Pose tool_T_envelope = Pose::Identity();
  double parts_opening_m = std::numeric_limits<double>::quiet_NaN();
  std::size_t pose_checks = 0;

  void buildParts(double opening_m) {
    if (opening_m == parts_opening_m) return;
    const std::array<Box, 3> boxes = {gripper.palm, gripper.fingerBox(Finger::left, opening_m),
                                      gripper.fingerBox(Finger::right, opening_m)};
    for (std::size_t i = 0; i < 3; ++i) {
      parts[i] = std::make_unique<fcl::CollisionObjectd>(boxShape(boxes[i], opt.clearance_m));
      tool_T_part[i] = boxOffset(boxes[i]);
    }
    Box all = boxes[0];
    for (const Box& b : boxes) {
      all.min_m = all.min_m.cwiseMin(b.min_m);
      all.max_m = all.max_m.cwiseMax(b.max_m);
    }
    palm.clear();
    auto check = [&](const Box& b, bool shortened, bool firm_only) {
      Box c = b;
      if (shortened) c.max_m.x() = std::max(c.min_m.x() + 1e-4, c.max_m.x() - opt.palm_inset_m);
      palm.push_back({std::make_unique<fcl::CollisionObjectd>(boxShape(c, opt.clearance_m)),
                      boxOffset(c), firm_only});
    };
    if (!(opt.palm_inset_m > 0.0)) {
      check(gripper.palm, false, false);
    } else {
      Box beside = gripper.palm;
      if (opt.palm_outside_pads_inset) {
        const GripperModel::PalmBands bands = gripper.palmBands();
        beside = bands.beside;
        if (bands.above.size().z() > 0) check(bands.above, true, false);
        if (bands.below.size().z() > 0) check(bands.below, true, false);
      }
      check(beside, true, false);
      check(beside, false, true);
    }
    envelope = std::make_unique<fcl::CollisionObjectd>(boxShape(all, opt.clearance_m));
    tool_T_envelope = boxOffset(all);
    parts_opening_m = opening_m;
  }

  void placeParts(const Pose& world_T_tool) {
    for (std::size_t i = 0; i < 3; ++i) {
      parts[i]->setTransform(world_T_tool * tool_T_part[i]);
      parts[i]->computeAABB();
    }
    for (PalmCheck& c : palm) {
      c.obj->setTransform(world_T_tool * c.tool_T);
      c.obj->computeAABB();
    }
  }

  /// Whether part i touches a map obstacle (the parts placed).
  bool partHitsMap(std::size_t i) const {
    if (i != 0) return collides(*parts[i], *octree_obj);
    // Without firm cells of their own (the threshold at or above palm_firm_min_p), every
    // obstacle cell is firm.
    const fcl::CollisionObjectd& firm = firm_obj ? *firm_obj : *octree_obj;
    for (const PalmCheck& c : palm)
      if (collides(*c.obj, c.firm_only ? firm : *octree_obj)) return true;
    return false;
  }

  /// Whether the palm (placed) touches one cell, firm or not.
  bool palmHitsCell(const fcl::CollisionObjectd& cell, bool cell_firm) const {
    for (const PalmCheck& c : palm)
      if ((cell_firm || !c.firm_only) && collides(*c.obj, cell)) return true;
    return false;
  }

  static bool collides(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
    fcl::CollisionRequestd request;  // boolean query: one contact, no contact details
    fcl::CollisionResultd result;
    return fcl::collide(&a, &b, request, result) > 0;
  }
};

CollisionScene::CollisionScene(const CollisionSceneOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->opt = options;
  if (!(options.obstacle_min_p > 0.0 && options.obstacle_min_p < 1.0))
    throw Error("ompl_fcl: obstacle_min_p must lie strictly between 0 and 1.");
  if (!(options.step_m > 0.0) || !(options.step_rad > 0.0))
    throw Error("ompl_fcl: step_m and step_deg must be positive.");
}

CollisionScene::~CollisionScene() = default;

bool CollisionScene::ready() const {
  return impl_->ready;
}
const CollisionSceneOptions& CollisionScene::options() const {
  return impl_->opt;
}
const GripperModel& CollisionScene::gripper() const {
  return impl_->gripper;
}
std::size_t CollisionScene::poseChecks() const {
  return impl_->pose_checks;
}

namespace {
// FCL's OcTree over the live tree: cells with p above `above_p` are obstacles.
std::unique_ptr<fcl::CollisionObjectd> octreeAbove(
    const std::shared_ptr<const octomap::OcTree>& tree, double above_p) {
  auto octree = std::make_shared<fcl::OcTreed>(tree);
  octree->setFreeThres(above_p);
  octree->setOccupancyThres(std::min(above_p + 1e-9, 1.0 - 1e-12));
  auto obj = std::make_unique<fcl::CollisionObjectd>(octree);
  obj->computeAABB();
  return obj;
}

// The octrees for the current obstacle threshold (and the firm one the palm may not enter).
void rebuildOctree(CollisionScene::Impl& s) {
  s.octree_obj.reset();
  s.firm_obj.reset();
  if (s.tree && s.tree->size() > 0) {
    const double p = s.opt.obstacle_min_p;
    s.octree_obj = octreeAbove(s.tree, p);
    s.occupied_log_odds = octomap::logodds(std::min(p + 1e-9, 1.0 - 1e-12));
    // Just under the firm p, so that a cell of exactly that p is firm.
    const double firm = s.opt.palm_firm_min_p - 1e-9;
    if (s.opt.palm_inset_m > 0.0 && firm > p) s.firm_obj = octreeAbove(s.tree, firm);
  }
}
}  // namespace

void CollisionScene::setObstacleThreshold(double min_p) {
  if (!(min_p > 0.0 && min_p < 1.0))
    throw Error("ompl_fcl: an obstacle threshold must lie strictly between 0 and 1.");
  impl_->opt.obstacle_min_p = min_p;
  rebuildOctree(*impl_);
}

void CollisionScene::setEnvironment(const OccupancyMap& map, const TablePlane& table,
                                    const GripperModel& gripper) {
  Impl& s = *impl_;
  s.ready = false;
  if (!table.normal.allFinite() || std::abs(table.normal.norm() - 1.0) > 1e-6 ||
      !std::isfinite(table.offset_m))
    throw Error(
        "ompl_fcl: the table plane's normal must be a finite unit vector and its offset finite.");
  for (const Box& b : {gripper.palm, gripper.fingerBox(Finger::left, gripper.max_opening_m)})
    if (!b.min_m.allFinite() || !b.max_m.allFinite() || (b.size().array() <= 0.0).any())
      throw Error("ompl_fcl: the gripper model has an empty or non-finite palm or finger box.");
  if (!(gripper.max_opening_m >= gripper.min_opening_m) || gripper.min_opening_m < 0.0)
    throw Error("ompl_fcl: the gripper model's opening range is invalid (need 0 <= min <= max).");
  s.gripper = gripper;
  s.parts_opening_m = std::numeric_limits<double>::quiet_NaN();

  // The map: FCL's OcTree over the live tree. A cell is an obstacle when p > obstacle_min_p; cells
  // at or below it count as free, so FCL prunes whole free subtrees (an inner node carries the
  // largest log-odds of its children) and no cell is left "uncertain".
  s.tree = map.tree();
  rebuildOctree(s);

  // The table: a box whose top face lies in the plane, below it by its thickness.
  const double ex = table.extent_x_m > 0.0 ? table.extent_x_m : s.opt.table_default_extent_m;
  const double ey = table.extent_y_m > 0.0 ? table.extent_y_m : s.opt.table_default_extent_m;
  const double th = s.opt.table_thickness_m;
  const Vec3 on_plane = table.centre_m - table.height(table.centre_m) * table.normal;
  Pose world_T_table = Pose::Identity();
  world_T_table.linear() = frameFromZ(table.normal, Vec3::UnitX());
  world_T_table.translation() = on_plane - 0.5 * th * table.normal;
  s.table_obj = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(ex, ey, th),
                                                        world_T_table);
  s.table_obj->computeAABB();
  s.ready = true;
}

void CollisionScene::checkOpening(double opening_m) const {
  const GripperModel& g = impl_->gripper;
  if (!std::isfinite(opening_m) || opening_m < g.min_opening_m - 1e-9 ||
      opening_m > g.max_opening_m + 1e-9) {
    char buf[200];
    std::snprintf(
        buf, sizeof buf,
        "ompl_fcl: gripper opening %.4f m is outside the gripper's range [%.4f, %.4f] m; pass an "
        "opening the gripper can reach.",
        opening_m, g.min_opening_m, g.max_opening_m);
    throw Error(buf);
  }
}

bool CollisionScene::poseFree(const Pose& world_T_tool, double opening_m) {
  Impl& s = *impl_;
  if (!s.ready) throw Error("ompl_fcl: call setEnvironment before checking motions.");
  ++s.pose_checks;
  s.buildParts(opening_m);
  s.envelope->setTransform(world_T_tool * s.tool_T_envelope);
  s.envelope->computeAABB();
  const bool near_table = Impl::collides(*s.envelope, *s.table_obj);
  const bool near_map = s.octree_obj && Impl::collides(*s.envelope, *s.octree_obj);
  if (!near_table && !near_map) return true;
  s.placeParts(world_T_tool);
  if (near_table)
    for (const auto& part : s.parts)
      if (Impl::collides(*part, *s.table_obj)) return false;
  if (near_map)
    for (std::size_t i = 0; i < s.parts.size(); ++i)
      if (s.partHitsMap(i)) return false;
  return true;
}

std::string CollisionScene::explain(const Pose& world_T_tool, double opening_m) {
  Impl& s = *impl_;
  if (!s.ready) throw Error("ompl_fcl: call setEnvironment before checking motions.");
  s.buildParts(opening_m);
  s.placeParts(world_T_tool);
  std::string out;
  auto append = [&out](const std::string& text) { out += (out.empty() ? "" : "; ") + text; };
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& part = *s.parts[i];
    fcl::CollisionRequestd request(1, true);
    fcl::CollisionResultd result;
    if (fcl::collide(&part, s.table_obj.get(), request, result) > 0) {
      const Vec3 at =
          result.numContacts() > 0 ? Vec3(result.getContact(0).pos) : part.getTranslation();
      append(std::string(kPartNames[i]) + " hits the table near " + mm(at));
    }
  }
  if (s.octree_obj) {
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& part = *s.parts[i];
      if (!s.partHitsMap(i)) continue;
      // Name the cell: test the obstacle leaves inside the part's bounding box one by one.
      const auto& bb = part.getAABB();
      const double r = s.tree->getResolution();
      const octomap::point3d lo(bb.min_.x() - r, bb.min_.y() - r, bb.min_.z() - r);
      const octomap::point3d hi(bb.max_.x() + r, bb.max_.y() + r, bb.max_.z() + r);
      std::size_t hits = 0;
      Vec3 first_at = Vec3::Zero();
      double first_p = 0.0;
      for (auto it = s.tree->begin_leafs_bbx(lo, hi), end = s.tree->end_leafs_bbx(); it != end;
           ++it) {
        if (it->getLogOdds() < s.occupied_log_odds) continue;
        const double size = it.getSize();
        const Vec3 c(it.getX(), it.getY(), it.getZ());
        Pose cell_pose = Pose::Identity();
        cell_pose.translation() = c;
        fcl::CollisionObjectd cell(std::make_shared<fcl::Boxd>(size, size, size), cell_pose);
        cell.computeAABB();
        const bool firm = !s.firm_obj || it->getOccupancy() >= s.opt.palm_firm_min_p - 1e-9;
        if (!(i == 0 ? s.palmHitsCell(cell, firm) : Impl::collides(part, cell))) continue;
        if (hits++ == 0) {
          first_at = c;
          first_p = it->getOccupancy();
        }
      }
      char buf[200];
      if (hits > 0)
        std::snprintf(buf, sizeof buf,
                      "%s hits map cell at %s with p = %.2f (%zu cells above p = %.2f in all)",
                      kPartNames[i], mm(first_at).c_str(), first_p, hits, s.opt.obstacle_min_p);
      else
        std::snprintf(buf, sizeof buf, "%s hits map cells above p = %.2f", kPartNames[i],
                      s.opt.obstacle_min_p);
      append(buf);
    }
  }
  return out;
}

SegmentCheck CollisionScene::checkSegment(const Pose& from, const Pose& to, double opening_m,
                                          bool check_from, Order order) {
  const Impl& s = *impl_;
  const double dist_m = (to.translation() - from.translation()).norm();
  const double angle_rad =
      Eigen::Quaterniond(from.linear()).angularDistance(Eigen::Quaterniond(to.linear()));
  const double n_f = std::max(
      {1.0, std::ceil(dist_m / s.opt.step_m - 1e-9), std::ceil(angle_rad / s.opt.step_rad - 1e-9)});
  if (!std::isfinite(n_f) || n_f > 1e7)
    throw Error("ompl_fcl: a segment is too long (or not finite) to check at the configured step.");
  SegmentCheck out;
  out.steps = static_cast<std::size_t>(n_f);
  const auto poseAt = [&](std::size_t i) {
    return i == 0
               ? from
               : (i == out.steps ? to : interpolatePose(from, to, double(i) / double(out.steps)));
  };
  if (order == Order::bisect) {
    const auto hit = [&](std::size_t i) {
      if (poseFree(poseAt(i), opening_m)) return false;
      out.free = false;
      out.first_hit = i;
      out.last_free_fraction = 0.0;
      return true;
    };
    if (hit(out.steps) || (check_from && hit(0))) return out;
    // Open intervals (lo, hi) of unchecked indices, widest first.
    std::vector<std::pair<std::size_t, std::size_t>> queue{{0, out.steps}};
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto [lo, hi] = queue[q];
      if (hi - lo < 2) continue;
      const std::size_t mid = lo + (hi - lo) / 2;
      if (hit(mid)) return out;
      queue.emplace_back(lo, mid);
      queue.emplace_back(mid, hi);
    }
    return out;
  }
  for (std::size_t i = check_from ? 0 : 1; i <= out.steps; ++i) {
    if (!poseFree(poseAt(i), opening_m)) {
      out.free = false;
      out.first_hit = i;
      out.last_free_fraction =
          i == 0 ? 0.0 : static_cast<double>(i - 1) / static_cast<double>(out.steps);
      return out;
    }
  }
  return out;
}

std::size_t CollisionScene::obstacleCells() const {
  const Impl& s = *impl_;
  if (!s.ready || !s.octree_obj) return 0;
  std::size_t n = 0;
  for (auto it = s.tree->begin_leafs(), end = s.tree->end_leafs(); it != end; ++it)
    n += it->getLogOdds() >= s.occupied_log_odds ? 1 : 0;
  return n;
}

Pose interpolatePose(const Pose& a, const Pose& b, double t) {
  Pose p = Pose::Identity();
  p.translation() = (1.0 - t) * a.translation() + t * b.translation();
  p.linear() =
      Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return p;
}

}  // namespace pretouch::plugins
