#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include <octomap/OcTree.h>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/export.hpp"
#include "pretouch/core/pose.hpp"

namespace pretouch {

/// Sensor-model and clamping parameters of the map (defaults: the paper's Kinect model, which
/// are OctoMap's own defaults).
struct OccupancyMapParams {
  double resolution_m = 0.005;
  double p_hit = 0.7;
  double p_miss = 0.4;
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
};

/// How a shape prior's inferred probability meets what the map already holds for a cell.
enum class PriorRule {
  /// The paper: the cell takes the inferred probability, l = logit(p). Within one batch a cell
  /// written several times takes the largest p. Applies only to cells that no sensor has updated
  /// in a way that says "free" or "occupied" more strongly: a cell whose current probability is
  /// further from 0.5 than the inferred one keeps its value. So a prior never overrides a sensed
  /// free cell and never lowers a sensed occupied cell.
  set,
  /// The authors' later code: l += logit(p), clamped.
  add_log_odds,
};
PRETOUCH_API const char* toString(PriorRule r);

using CellKey = octomap::OcTreeKey;
/// A set of cells (std::unordered_set: OctoMap's own KeySet is a tr1 set without initializer
/// lists).
using CellKeySet = std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash>;

/// One cell of a bulk scan update: a hit (occupied) or a miss.
struct ScanCell {
  CellKey key;
  bool occupied = false;
};

/// 8 x 8 x 8 cells of a bulk scan update. `origin` is the block's lowest key (each coordinate a
/// multiple of 8); bit i of the 512 bits of `free` and `occupied` is the cell whose Morton index
/// within the block is i (x lowest: the bits of x, y and z interleaved as x0 y0 z0 x1 y1 ...).
struct ScanBlock {
  CellKey origin;
  std::array<std::uint64_t, 8> free{}, occupied{};
};

/// The probabilistic occupancy grid of the scene over `octomap::OcTree`. Cells nobody has written
/// are unknown (p = 0.5). Not thread-safe for writes; const methods may run concurrently while
/// nobody writes. Move-only (the tree can be large).
class PRETOUCH_API OccupancyMap {
 public:
  explicit OccupancyMap(const OccupancyMapParams& params = {});
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;
  OccupancyMap(const OccupancyMap&) = delete;
  OccupancyMap& operator=(const OccupancyMap&) = delete;

  const OccupancyMapParams& params() const { return params_; }
  double resolution() const { return params_.resolution_m; }

  // ---- keys and coordinates ----
  /// False if `x` lies outside the tree's addressable volume (about +-163 m at 5 mm).
  bool keyOf(const Vec3& x, CellKey* key) const;
  Vec3 centreOf(const CellKey& key) const;

  // ---- batched updates: compute key sets first, then apply once per cell ----
  /// One scan: every key in `occupied` gets a hit, every key in `free` that is not also in
  /// `occupied` gets a miss (occupied wins, as in OctoMap's insertPointCloud). Returns the number
  /// of cells updated.
  std::size_t applyScan(const CellKeySet& free, const CellKeySet& occupied);
  /// The same update as applyScan, for callers that have already made the cells unique and
  /// resolved occupied-over-free (a depth sensor's ray caster): each key must appear at most
  /// once (a repeated key is updated twice). Any order is correct; keys in Morton (octree
  /// depth-first) order are fastest, because the descent from the root is shared with the
  /// previous key and only the inner nodes on the touched paths are refreshed (no pass over the
  /// whole tree). Leaf values equal those of octomap's updateNode with the map's p_hit / p_miss
  /// and clamping. In Morton order, a complete aligned block of 2^b cells per axis that are all
  /// misses, where the tree holds nothing finer than one node for the block, is written as that
  /// one node (the form octomap's pruning gives eight equal children): the same value for every
  /// cell, far fewer nodes to allocate. Returns the number of cells updated.
  std::size_t applyScanCells(const std::vector<ScanCell>& cells);
  /// The same update as applyScanCells for cells given as blocks: every cell whose `occupied`
  /// bit is set gets a hit, every other cell whose `free` bit is set a miss. Each block must
  /// appear at most once. Any order is correct; blocks in Morton order of their origins are
  /// fastest. A complete aligned group of 2^b x 2^b x 2^b misses (within a block, or whole
  /// blocks of misses one after the other in Morton order) where the tree holds nothing finer
  /// than one node for the group is written as that node, as in applyScanCells. Returns the
  /// number of cells updated.
  std::size_t applyScanBlocks(const std::vector<ScanBlock>& blocks);
  /// One update with an explicit inverse-model probability per cell (pretouch sensors): each
  /// key's log-odds moves by logit(p), clamped. Keys repeated in the list are applied once, with
  /// the probability furthest from 0.5.
  std::size_t applyProbabilities(const std::vector<std::pair<CellKey, double>>& cells);
  /// A shape prior's inferred probabilities, combined by `rule` (see PriorRule). Returns the
  /// number of cells whose value changed.
  std::size_t applyPrior(const std::vector<std::pair<CellKey, double>>& cells, PriorRule rule);

  // ---- queries ----
  /// Occupancy probability of the cell containing `x` (0.5 if unknown).
  double probability(const Vec3& x) const;
  double probability(const CellKey& key) const;
  /// True if some update has written the cell.
  bool known(const CellKey& key) const;
  std::size_t knownCells() const;
  std::size_t cellsAbove(double min_p) const;
  /// Leaf cells with p >= min_p, each with its probability (the planners' input).
  ProbabilisticCloud probabilisticCloud(double min_p = 0.5) const;

  // ---- export ----
  /// `.bt` (binary, max-likelihood) or `.ot` (full probabilities), chosen by extension; octovis
  /// opens both. Throws pretouch::Error on failure.
  void save(const std::string& path) const;
  /// Loads a `.bt` or `.ot` written by save(). Throws pretouch::Error on failure.
  static OccupancyMap load(const std::string& path, const OccupancyMapParams& params = {});

  /// The underlying tree, for readers such as FCL's OcTree (which keeps a shared pointer to it:
  /// do not update the map while such a reader runs).
  std::shared_ptr<const octomap::OcTree> tree() const { return tree_; }

 private:
  OccupancyMapParams params_;
  std::shared_ptr<octomap::OcTree> tree_;
};

/// octomap's `search(key)` (the cell's node, or the pruned node that covers it, or nullptr where
/// nothing covers it) for many keys: each search starts from the deepest node it shares with the
/// previous one, so keys along a ray or in Morton order cost a step or two instead of sixteen.
/// Nodes may be added to the tree between searches, never removed.
class CellSearch {
 public:
  explicit CellSearch(const octomap::OcTree& tree) : tree_(tree) {}

  const octomap::OcTreeNode* find(const CellKey& key) {
    const octomap::OcTreeNode* root = tree_.getRoot();
    if (root == nullptr) return nullptr;
    unsigned d = 0;
    if (root == path_[0]) {
      const unsigned diff =
          static_cast<unsigned>((key[0] ^ prev_[0]) | (key[1] ^ prev_[1]) | (key[2] ^ prev_[2])) &
          0xffffu;
      d = diff == 0 ? kDepth : static_cast<unsigned>(__builtin_clz(diff)) - 16u;
      d = std::min(d, valid_);
    }
    path_[0] = root;
    prev_ = key;
    for (; d < kDepth; ++d) {
      const unsigned bit = kDepth - 1 - d;
      const unsigned pos =
          ((key[0] >> bit) & 1u) | (((key[1] >> bit) & 1u) << 1) | (((key[2] >> bit) & 1u) << 2);
      if (!tree_.nodeChildExists(path_[d], pos)) {
        valid_ = d;
        return tree_.nodeHasChildren(path_[d]) ? nullptr : path_[d];
      }
      path_[d + 1] = tree_.getNodeChild(path_[d], pos);
    }
    valid_ = kDepth;
    return path_[kDepth];
  }

 private:
  static constexpr unsigned kDepth = 16;
  const octomap::OcTree& tree_;
  std::array<const octomap::OcTreeNode*, kDepth + 1> path_{};
  unsigned valid_ = 0;  // path_[0..valid_] lead to prev_
  CellKey prev_;
};

/// Writes a probabilistic cloud as an ASCII PCD (fields x y z intensity, intensity = p), which
/// pcl_viewer and CloudCompare colour by probability. Throws pretouch::Error on failure.
PRETOUCH_API void savePcd(const ProbabilisticCloud& cloud, const std::string& path);

/// log(p / (1 - p)).
inline double logit(double p) {
  return std::log(p / (1.0 - p));
}
inline double sigmoid(double l) {
  return 1.0 / (1.0 + std::exp(-l));
}

}  // namespace pretouch
