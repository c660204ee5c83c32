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

std::size_t OccupancyMap::applyProbabilities(const std::vector<std::pair<CellKey, double>>& cells) {
  const auto unique =
      collapse(cells, [](double a, double b) { return std::abs(a - 0.5) > std::abs(b - 0.5); });
  for (const auto& [k, p] : unique) tree_->updateNode(k, static_cast<float>(logit(p)), true);
  tree_->updateInnerOccupancy();
  return unique.size();
}

std::size_t OccupancyMap::applyPrior(const std::vector<std::pair<CellKey, double>>& cells,
                                     PriorRule rule) {
  const auto unique = collapse(cells, [](double a, double b) { return a > b; });
  const float lmin = static_cast<float>(logit(params_.clamp_min));
  const float lmax = static_cast<float>(logit(params_.clamp_max));
  std::size_t changed = 0;
  for (const auto& [k, p] : unique) {
    const float l = std::clamp(static_cast<float>(logit(p)), lmin, lmax);
    octomap::OcTreeNode* node = tree_->search(k);
    if (rule == PriorRule::set) {
      // Keep evidence that is stronger than the inference, in either direction.
      if (node && std::abs(node->getLogOdds()) >= std::abs(l)) continue;
      tree_->setNodeValue(k, l, true);
    } else {
      tree_->updateNode(k, l, true);
    }
    ++changed;
  }
  tree_->updateInnerOccupancy();
  return changed;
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
