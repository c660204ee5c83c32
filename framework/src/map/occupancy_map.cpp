#include "pretouch/map/occupancy_map.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <unordered_map>

#include "pretouch/core/error.hpp"

namespace pretouch {

const char* toString(PriorRule r) {
  return r == PriorRule::set ? "set" : "add_log_odds";
}

namespace {
void configure(octomap::OcTree& t, const OccupancyMapParams& p) {
  t.setProbHit(p.p_hit);
  t.setProbMiss(p.p_miss);
  t.setClampingThresMin(p.clamp_min);
  t.setClampingThresMax(p.clamp_max);
  t.setOccupancyThres(0.5);
}
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

OccupancyMap::OccupancyMap(const OccupancyMapParams& params)
    : params_(params), tree_(std::make_shared<octomap::OcTree>(params.resolution_m)) {
  configure(*tree_, params_);
}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

bool OccupancyMap::keyOf(const Vec3& x, CellKey* key) const {
  if (!x.allFinite()) return false;
  return tree_->coordToKeyChecked(octomap::point3d(x.x(), x.y(), x.z()), *key);
}

Vec3 OccupancyMap::centreOf(const CellKey& key) const {
  const auto c = tree_->keyToCoord(key);
  return Vec3(c.x(), c.y(), c.z());
}

std::size_t OccupancyMap::applyScan(const CellKeySet& free, const CellKeySet& occupied) {
  // lazy_eval: inner nodes are refreshed once at the end instead of after every leaf.
  std::size_t n = 0;
  for (const auto& k : free) {
    if (occupied.count(k)) continue;
    tree_->updateNode(k, false, true);
    ++n;
  }
  for (const auto& k : occupied) {
    tree_->updateNode(k, true, true);
    ++n;
  }
  tree_->updateInnerOccupancy();
  return n;
}

std::size_t OccupancyMap::applyScanCells(const std::vector<ScanCell>& cells) {
  if (cells.empty()) return 0;
  octomap::OcTree& t = *tree_;
  const float l_hit = t.getProbHitLog(), l_miss = t.getProbMissLog();
  constexpr unsigned kDepth = 16;  // OcTreeKey has 16 bits per axis.
  if (t.getRoot() == nullptr) {
    // The root is protected in octomap: a zero update through updateNode creates it (and the
    // first cell's path, which the loop below then visits like any other).
    t.updateNode(cells[0].key, 0.0f, true);
  }
  // path[d]: the node at depth d on the way to the previous key; path[prev_stop] is the node
  // the previous update wrote (its leaf, or the node of a whole block).
  std::array<octomap::OcTreeNode*, kDepth + 1> path{};
  std::array<bool, kDepth + 1> just_created{};
  path[0] = t.getRoot();
  unsigned prev_stop = kDepth;
  bool have_prev = false;
  CellKey prev;
  // Largest block written as one node: 2^kMaxBlock cells per axis.
  constexpr unsigned kMaxBlock = 8;
  std::size_t free_end = 0;  // cells[i, free_end) are all misses, once free_end > i
  const std::size_t n = cells.size();
  for (std::size_t i = 0; i < n;) {
    const CellKey& k = cells[i].key;
    // A whole aligned block of 2^b x 2^b x 2^b misses in a row (Morton order, unique keys) is
    // one node at depth 16 - b: if nothing finer exists there, every cell of the block gets the
    // same value, which is what octomap's pruning leaves of eight equal children.
    unsigned block = 0;
    if (!cells[i].occupied) {
      if (free_end <= i) {
        free_end = i;
        while (free_end < n && !cells[free_end].occupied) ++free_end;
      }
      for (unsigned b = kMaxBlock; b >= 1; --b) {
        const std::size_t len = std::size_t(1) << (3 * b);
        if (i + len > free_end) continue;
        const CellKey& last = cells[i + len - 1].key;
        if ((k[0] >> b) == (last[0] >> b) && (k[1] >> b) == (last[1] >> b) &&
            (k[2] >> b) == (last[2] >> b) && ((k[0] | k[1] | k[2]) & ((1u << b) - 1)) == 0) {
          block = b;
          break;
        }
      }
    }
    unsigned stop = kDepth - block;  // the depth of the node this update writes
    unsigned shared = 0;  // Depth of the deepest node shared with the previous key's path.
    if (have_prev) {
      const unsigned diff =
          static_cast<unsigned>((k[0] ^ prev[0]) | (k[1] ^ prev[1]) | (k[2] ^ prev[2])) & 0xffffu;
      shared = diff == 0 ? kDepth : static_cast<unsigned>(__builtin_clz(diff)) - 16u;
      // Never below the previous written node nor below this block's node (unsorted input).
      shared = std::min({shared, prev_stop, stop});
      // Leaving the subtrees below `shared`: refresh their inner nodes bottom-up.
      for (unsigned d = prev_stop; d-- > shared + 1;) path[d]->updateOccupancyChildren();
    }
    // Descend as octomap's updateNodeRecurs does: create missing children, expand pruned nodes.
    for (unsigned d = shared; d < kDepth; ++d) {
      octomap::OcTreeNode* node = path[d];
      if (d == stop) {
        if (!t.nodeHasChildren(node)) break;  // the block's node is a leaf: write it whole
        stop = kDepth, block = 0;             // finer cells exist: this cell alone
      }
      const unsigned bit = kDepth - 1 - d;
      const unsigned pos =
          ((k[0] >> bit) & 1u) | (((k[1] >> bit) & 1u) << 1) | (((k[2] >> bit) & 1u) << 2);
      bool created = false;
      if (!t.nodeChildExists(node, pos)) {
        if (!t.nodeHasChildren(node) && !just_created[d]) {
          t.expandNode(node);
        } else {
          t.createNodeChild(node, pos);
          created = true;
        }
      }
      path[d + 1] = t.getNodeChild(node, pos);
      just_created[d + 1] = created;
    }
    t.updateNodeLogOdds(path[stop], cells[i].occupied ? l_hit : l_miss);
    prev = k;
    prev_stop = stop;
    have_prev = true;
    i += std::size_t(1) << (3 * block);
  }
  for (unsigned d = prev_stop; d-- > 0;) path[d]->updateOccupancyChildren();
  return cells.size();
}

namespace {

// Writes one node after another in the manner of applyScanCells: the descent from the root is
// shared with the previous write, and the inner nodes of a subtree are refreshed (maximum of
// their children) once the writes leave it.
class PathWriter {
 public:
  explicit PathWriter(octomap::OcTree& t) : t_(t) {}

  /// Creates the root if the tree is empty: octomap keeps it protected, and an update of zero
  /// through updateNode creates it (with the path to `key`, which the scan then writes).
  void ensureRoot(const CellKey& key) {
    if (t_.getRoot() == nullptr) t_.updateNode(key, 0.0f, true);
    path_[0] = t_.getRoot();
  }

  /// Adds `log_odds` to the node at depth `stop` on the way to `key` (16: the cell itself, less:
  /// the block of 2^(16 - stop) cells per axis that starts at `key`), creating and expanding
  /// nodes as octomap's updateNode does. A block whose node has children is not written (false):
  /// the caller writes its parts.
  bool write(const CellKey& key, unsigned stop, float log_odds) {
    return visit(key, stop, [&](octomap::OcTreeNode* n) { t_.updateNodeLogOdds(n, log_odds); });
  }
  /// Sets the cell's log-odds (clamped to the tree's thresholds, as octomap's setNodeValue).
  void set(const CellKey& key, float log_odds) {
    const float l =
        std::min(std::max(log_odds, t_.getClampingThresMinLog()), t_.getClampingThresMaxLog());
    visit(key, kDepth, [&](octomap::OcTreeNode* n) { n->setLogOdds(l); });
  }
  /// Refreshes the inner nodes on the last path (the writes are done).
  void finish() {
    if (!have_prev_) return;
    for (unsigned d = prev_stop_; d-- > 0;) path_[d]->updateOccupancyChildren();
    have_prev_ = false;
  }

 private:
  template <class Update>
  bool visit(const CellKey& key, unsigned stop, Update update) {
    unsigned shared = 0;  // depth of the deepest node shared with the previous write's path
    if (have_prev_) {
      const unsigned diff =
          static_cast<unsigned>((key[0] ^ prev_[0]) | (key[1] ^ prev_[1]) | (key[2] ^ prev_[2])) &
          0xffffu;
      shared = diff == 0 ? kDepth : static_cast<unsigned>(__builtin_clz(diff)) - 16u;
      shared = std::min({shared, prev_stop_, stop});
      // Leaving the subtrees below `shared`: refresh their inner nodes bottom-up.
      for (unsigned d = prev_stop_; d-- > shared + 1;) path_[d]->updateOccupancyChildren();
    }
    bool written = true;
    unsigned d = shared;
    for (; d < stop; ++d) {
      octomap::OcTreeNode* node = path_[d];
      const unsigned bit = kDepth - 1 - d;
      const unsigned pos =
          ((key[0] >> bit) & 1u) | (((key[1] >> bit) & 1u) << 1) | (((key[2] >> bit) & 1u) << 2);
      bool created = false;
      if (!t_.nodeChildExists(node, pos)) {
        if (!just_created_[d] && !t_.nodeHasChildren(node)) {  // (a new node has none)
          t_.expandNode(node);
        } else {
          t_.createNodeChild(node, pos);
          created = true;
        }
      }
      path_[d + 1] = t_.getNodeChild(node, pos);
      just_created_[d + 1] = created;
    }
    if (stop < kDepth && t_.nodeHasChildren(path_[stop]))
      written = false;  // finer cells exist there
    else
      update(path_[stop]);
    prev_ = key;
    prev_stop_ = stop;
    have_prev_ = true;
    return written;
  }

  static constexpr unsigned kDepth = 16;  // OcTreeKey has 16 bits per axis.
  octomap::OcTree& t_;
  std::array<octomap::OcTreeNode*, kDepth + 1> path_{};
  std::array<bool, kDepth + 1> just_created_{};
  unsigned prev_stop_ = kDepth;
  bool have_prev_ = false;
  CellKey prev_;
};

// Cell (x, y, z) within a block of the one whose local Morton index is m.
inline CellKey cellOfBlock(const CellKey& origin, unsigned m) {
  const auto compact = [](unsigned v) { return (v & 1u) | ((v >> 2) & 2u) | ((v >> 4) & 4u); };
  return CellKey(static_cast<octomap::key_type>(origin[0] + compact(m)),
                 static_cast<octomap::key_type>(origin[1] + compact(m >> 1)),
                 static_cast<octomap::key_type>(origin[2] + compact(m >> 2)));
}

// The cells [m0, m0 + 8^level) of a block (local Morton order), all misses where `free` says so
// and hits where `occupied` does: the whole group as one node when it is all misses, else its
// eight parts.
void writeBlockPart(PathWriter& w, const CellKey& origin, const std::uint64_t* free,
                    const std::uint64_t* occupied, unsigned m0, unsigned level, float l_hit,
                    float l_miss) {
  constexpr unsigned kDepth = 16;
  if (level == 0) {
    const std::uint64_t bit = std::uint64_t(1) << (m0 & 63u);
    if (occupied[m0 >> 6] & bit)
      w.write(cellOfBlock(origin, m0), kDepth, l_hit);
    else if (free[m0 >> 6] & bit)
      w.write(cellOfBlock(origin, m0), kDepth, l_miss);
    return;
  }
  const unsigned n = 1u << (3 * level);  // cells in the group
  bool any = false, all_free = true;
  if (n >= 64) {
    for (unsigned i = m0 >> 6; i < (m0 + n) >> 6; ++i) {
      any = any || (free[i] | occupied[i]) != 0;
      all_free = all_free && free[i] == ~std::uint64_t(0) && occupied[i] == 0;
    }
  } else {
    const std::uint64_t mask = ((std::uint64_t(1) << n) - 1) << (m0 & 63u);
    const std::uint64_t f = free[m0 >> 6] & mask, o = occupied[m0 >> 6] & mask;
    any = (f | o) != 0;
    all_free = f == mask && o == 0;
  }
  if (!any) return;
  if (all_free && w.write(cellOfBlock(origin, m0), kDepth - level, l_miss)) return;
  if (level == 1) {  // the group's cells one by one, in Morton order
    const unsigned shift = m0 & 63u;
    const unsigned f = static_cast<unsigned>(free[m0 >> 6] >> shift) & 0xffu,
                   o = static_cast<unsigned>(occupied[m0 >> 6] >> shift) & 0xffu;
    for (unsigned cells = f | o; cells; cells &= cells - 1) {
      const unsigned c = static_cast<unsigned>(__builtin_ctz(cells));
      w.write(cellOfBlock(origin, m0 + c), kDepth, (o >> c) & 1u ? l_hit : l_miss);
    }
    return;
  }
  for (unsigned c = 0; c < 8; ++c)
    writeBlockPart(w, origin, free, occupied, m0 + c * (n / 8), level - 1, l_hit, l_miss);
}

// Bits set in v (without a popcnt instruction the builtin is a library call).
inline std::size_t popcount64(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ULL);
  v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  return static_cast<std::size_t>((v * 0x0101010101010101ULL) >> 56);
}

std::uint64_t blockCode(const CellKey& origin) {
  std::uint64_t code = 0;
  for (unsigned b = 0; b < 13; ++b)
    for (unsigned a = 0; a < 3; ++a)
      code |= std::uint64_t((origin[a] >> (b + 3)) & 1u) << (3 * b + a);
  return code;
}

}  // namespace

std::size_t OccupancyMap::applyScanBlocks(const std::vector<ScanBlock>& blocks) {
  // No allocation here: a large one makes malloc sort every small free chunk first, and the
  // nodes are best taken straight from those of a map freed before.
  const auto cellsOf = [](const ScanBlock& b) {
    std::size_t n = 0;
    for (unsigned w = 0; w < 8; ++w) n += popcount64(b.free[w] | b.occupied[w]);
    return n;
  };
  const auto allFree = [](const ScanBlock& b) {
    for (unsigned w = 0; w < 8; ++w)
      if (b.free[w] != ~std::uint64_t(0) || b.occupied[w] != 0) return false;
    return true;
  };
  octomap::OcTree& t = *tree_;
  const float l_hit = t.getProbHitLog(), l_miss = t.getProbMissLog();
  PathWriter w(t);
  bool rooted = false;
  // Largest group written as one node: 2^kMaxBlock cells per axis (as applyScanCells).
  constexpr unsigned kMaxBlock = 8;
  constexpr unsigned kDepth = 16;
  std::size_t cells = 0;
  std::size_t free_end = 0;  // blocks[i, free_end) are all-miss blocks with consecutive codes
  for (std::size_t i = 0; i < blocks.size();) {
    const ScanBlock& b = blocks[i];
    const std::size_t n = cellsOf(b);
    if (n == 0) {
      ++i;
      continue;
    }
    if (!rooted) {
      unsigned m = 0;
      while (!(((b.free[m >> 6] | b.occupied[m >> 6]) >> (m & 63u)) & 1u)) ++m;
      w.ensureRoot(cellOfBlock(b.origin, m));
      rooted = true;
    }
    std::size_t group = 1;  // blocks written by this step
    if (allFree(b)) {
      const std::uint64_t code = blockCode(b.origin);
      if (free_end <= i) {
        free_end = i + 1;
        std::uint64_t next = code;
        while (free_end < blocks.size() && allFree(blocks[free_end]) &&
               blockCode(blocks[free_end].origin) == ++next)
          ++free_end;
      }
      // A group of 8^k blocks: its first block's code is a multiple of 8^k, and the run holds
      // the next 8^k - 1 codes.
      for (unsigned level = kMaxBlock - 3; level >= 1; --level) {
        const std::size_t len = std::size_t(1) << (3 * level);
        if (i + len > free_end || (code & (len - 1)) != 0) continue;
        if (w.write(b.origin, kDepth - 3 - level, l_miss)) {
          group = len;
          break;
        }  // finer nodes exist there: a smaller group, or the block alone
      }
    }
    if (group == 1) {
      writeBlockPart(w, b.origin, b.free.data(), b.occupied.data(), 0, 3, l_hit, l_miss);
      cells += n;
    } else {
      cells += group * 512;
    }
    i += group;
  }
  w.finish();
  return cells;
}

namespace {
// Collapses repeated keys, keeping per cell the value chosen by `better(new, old)`.
template <class Better>
std::unordered_map<CellKey, double, CellKey::KeyHash> collapse(
    const std::vector<std::pair<CellKey, double>>& cells, Better better) {
  std::unordered_map<CellKey, double, CellKey::KeyHash> out;
  out.reserve(cells.size());
  for (const auto& [k, p] : cells) {
    if (!(p > 0.0 && p < 1.0)) continue;  // NaN or degenerate: no information.
    auto [it, inserted] = out.emplace(k, p);
    if (!inserted && better(p, it->second)) it->second = p;
  }
  return out;
}
}  // namespace

namespace {

enum class WriteMode {
  keep_stronger,  ///< Set the cell's log-odds unless it already holds stronger evidence.
  add,            ///< Add to the cell's log-odds, as octomap's updateNode.
};

/// Writes log-odds to cells in Morton order, so that the lookups and the writes share their
/// descent with the previous cell and only the touched inner nodes are refreshed: the same tree as
/// octomap's updateNode for each cell followed by updateInnerOccupancy over the whole tree (whose
/// other inner nodes are already up to date), at a cost that grows with the cells written, not
/// with the map. Returns the cells changed.
std::size_t writeInMortonOrder(octomap::OcTree& t,
                               const std::vector<std::pair<CellKey, float>>& cells,
                               WriteMode mode) {
  std::vector<std::pair<std::uint64_t, std::pair<CellKey, float>>> order;
  order.reserve(cells.size());
  for (const auto& [k, l] : cells) {
    std::uint64_t m = 0;
    for (unsigned bit = 0; bit < 16; ++bit)
      m |= (std::uint64_t((k[0] >> bit) & 1u) << (3 * bit)) |
           (std::uint64_t((k[1] >> bit) & 1u) << (3 * bit + 1)) |
           (std::uint64_t((k[2] >> bit) & 1u) << (3 * bit + 2));
    order.push_back({m, {k, l}});
  }
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  CellSearch search(t);
  PathWriter w(t);
  bool rooted = false;  // the writer holds the root (made if the tree is empty)
  std::size_t changed = 0;
  for (const auto& [m, cell] : order) {
    const auto& [k, l] = cell;
    const octomap::OcTreeNode* node = search.find(k);
    if (mode == WriteMode::keep_stronger) {
      // Keep evidence that is stronger than the inference, in either direction.
      if (node && std::abs(node->getLogOdds()) >= std::abs(l)) continue;
      if (!rooted) w.ensureRoot(k), rooted = true;
      w.set(k, l);
    } else if (!(node && ((l >= 0 && node->getLogOdds() >= t.getClampingThresMaxLog()) ||
                          (l <= 0 && node->getLogOdds() <= t.getClampingThresMinLog())))) {
      // (octomap's updateNode leaves a cell already at the threshold in l's direction as is)
      if (!rooted) w.ensureRoot(k), rooted = true;
      w.write(k, 16, l);
    }
    ++changed;
  }
  w.finish();
  return changed;
}

}  // namespace

std::size_t OccupancyMap::applyProbabilities(const std::vector<std::pair<CellKey, double>>& cells) {
  const auto unique =
      collapse(cells, [](double a, double b) { return std::abs(a - 0.5) > std::abs(b - 0.5); });
  std::vector<std::pair<CellKey, float>> logodds;
  logodds.reserve(unique.size());
  for (const auto& [k, p] : unique) logodds.push_back({k, static_cast<float>(logit(p))});
  // A probe integrates a few cells at each of hundreds of readings: a whole-tree refresh each
  // time was most of a probe's cost.
  writeInMortonOrder(*tree_, logodds, WriteMode::add);
  return unique.size();
}

std::size_t OccupancyMap::applyPrior(const std::vector<std::pair<CellKey, double>>& cells,
                                     PriorRule rule) {
  const auto unique = collapse(cells, [](double a, double b) { return a > b; });
  const float lmin = static_cast<float>(logit(params_.clamp_min));
  const float lmax = static_cast<float>(logit(params_.clamp_max));
  std::vector<std::pair<CellKey, float>> logodds;
  logodds.reserve(unique.size());
  for (const auto& [k, p] : unique)
    logodds.push_back({k, std::clamp(static_cast<float>(logit(p)), lmin, lmax)});
  return writeInMortonOrder(*tree_, logodds,
                            rule == PriorRule::set ? WriteMode::keep_stronger : WriteMode::add);
}

double OccupancyMap::probability(const Vec3& x) const {
  CellKey k;
  if (!keyOf(x, &k)) return 0.5;
  return probability(k);
}

double OccupancyMap::probability(const CellKey& key) const {
  const octomap::OcTreeNode* n = tree_->search(key);
  return n ? n->getOccupancy() : 0.5;
}

bool OccupancyMap::known(const CellKey& key) const {
  return tree_->search(key) != nullptr;
}

std::size_t OccupancyMap::knownCells() const {
  std::size_t n = 0;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    const std::size_t side = std::size_t(1) << (tree_->getTreeDepth() - it.getDepth());
    n += side * side * side;
  }
  return n;
}

std::size_t OccupancyMap::cellsAbove(double min_p) const {
  return probabilisticCloud(min_p).size();
}

ProbabilisticCloud OccupancyMap::probabilisticCloud(double min_p) const {
  ProbabilisticCloud cloud;
  cloud.resolution_m = params_.resolution_m;
  const unsigned depth = tree_->getTreeDepth();
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    const double p = it->getOccupancy();
    if (p < min_p) continue;
    if (it.getDepth() == depth) {
      cloud.points.push_back({Vec3(it.getX(), it.getY(), it.getZ()), p});
      continue;
    }
    // A pruned inner leaf stands for a block of equal cells: emit each one.
    const double res = params_.resolution_m, half = 0.5 * it.getSize();
    const int side = static_cast<int>(std::lround(it.getSize() / res));
    const Vec3 lo(it.getX() - half + 0.5 * res, it.getY() - half + 0.5 * res,
                  it.getZ() - half + 0.5 * res);
    for (int i = 0; i < side; ++i)
      for (int j = 0; j < side; ++j)
        for (int k = 0; k < side; ++k) cloud.points.push_back({lo + res * Vec3(i, j, k), p});
  }
  return cloud;
}

void OccupancyMap::save(const std::string& path) const {
  if (!endsWith(path, ".bt") && !endsWith(path, ".ot"))
    throw Error(path + ": unknown map format; use .bt (binary) or .ot (full probabilities)");
  // Stream overloads: the file-name ones print progress to stdout, which belongs to the user.
  std::ofstream out(path, std::ios::binary);
  bool ok = static_cast<bool>(out);
  // writeBinary() would convert the tree to maximum likelihood and prune it in place before
  // writing; the const variant writes the same file and leaves the map as it is.
  if (ok) {
    // OctoMap reports " done." on std::cerr after each write, and Debian's library, built without
    // NDEBUG, prints "Writing N nodes..." with fprintf(stderr) for .ot files; keep the user's
    // stderr for errors. (Saving is not meant to run beside other threads that report errors.)
    struct QuietStderr {
      std::ostringstream sink;
      std::streambuf* saved = std::cerr.rdbuf(sink.rdbuf());
      int saved_fd = -1;
      QuietStderr() {
        std::fflush(stderr);
        const int null_fd = ::open("/dev/null", O_WRONLY);
        if (null_fd >= 0) {
          saved_fd = ::dup(2);
          if (saved_fd >= 0) ::dup2(null_fd, 2);
          ::close(null_fd);
        }
      }
      ~QuietStderr() {
        std::cerr.rdbuf(saved);
        if (saved_fd >= 0) {
          std::fflush(stderr);
          ::dup2(saved_fd, 2);
          ::close(saved_fd);
        }
      }
    } quiet;
    ok = endsWith(path, ".bt") ? tree_->writeBinaryConst(out) : tree_->write(out);
  }
  ok = ok && static_cast<bool>(out.flush());
  if (!ok)
    throw Error(path + ": cannot write the map; check that the directory exists and is writable");
}

OccupancyMap OccupancyMap::load(const std::string& path, const OccupancyMapParams& params) {
  OccupancyMap map(params);
  if (endsWith(path, ".bt")) {
    auto t = std::make_shared<octomap::OcTree>(params.resolution_m);
    if (!t->readBinary(path)) throw Error(path + ": cannot read as an OctoMap .bt file");
    map.params_.resolution_m = t->getResolution();
    map.tree_ = t;
  } else if (endsWith(path, ".ot")) {
    std::unique_ptr<octomap::AbstractOcTree> a(octomap::AbstractOcTree::read(path));
    auto* t = dynamic_cast<octomap::OcTree*>(a.get());
    if (!t) throw Error(path + ": not an OctoMap OcTree .ot file");
    a.release();
    map.tree_.reset(t);
    map.params_.resolution_m = t->getResolution();
  } else {
    throw Error(path + ": unknown map format; use .bt or .ot");
  }
  configure(*map.tree_, map.params_);
  return map;
}

void savePcd(const ProbabilisticCloud& cloud, const std::string& path) {
  std::ofstream out(path);
  if (!out)
    throw Error(path + ": cannot write the cloud; check that the directory exists and is writable");
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\n"
      << "SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH " << cloud.size() << "\nHEIGHT 1\n"
      << "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << cloud.size() << "\nDATA ascii\n";
  char line[128];
  for (const auto& p : cloud.points) {
    std::snprintf(line, sizeof line, "%.5f %.5f %.5f %.4f\n", p.position_m.x(), p.position_m.y(),
                  p.position_m.z(), p.p);
    out << line;
  }
  if (!out) throw Error(path + ": write failed");
}

}  // namespace pretouch
