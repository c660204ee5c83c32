// The inverse model: OctoMap's beam model (insertPointCloud with discretize = true), computed
// on a cropped key box with per-thread bit marks instead of hash sets.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/kinect/kinect_sensor.hpp"

namespace pretouch::kinect {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
// CPU time of the calling thread: on a shared machine wall time also counts other people's work.
double threadCpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Spreads 3 bits to positions 0, 3, 6 (Morton interleave, x lowest as in octomap's child index).
constexpr unsigned spread3(unsigned v) {
  return (v & 1u) | ((v & 2u) << 2) | ((v & 4u) << 4);
}
std::uint64_t spread13(std::uint64_t v) {
  std::uint64_t out = 0;
  for (unsigned b = 0; b < 13; ++b) out |= ((v >> b) & 1u) << (3 * b);
  return out;
}

struct KeyBox {
  std::array<int, 3> lo{}, hi{};  // inclusive key ranges
  bool contains(const CellKey& k) const {
    return k[0] >= lo[0] && k[0] <= hi[0] && k[1] >= lo[1] && k[1] <= hi[1] && k[2] >= lo[2] &&
           k[2] <= hi[2];
  }
};

// 8 x 8 x 8 cells; bit i of the 512 is the cell whose local Morton code is i.
struct Block {  // 128 bytes, no padding (DenseAddress writes its words directly)
  std::array<std::uint64_t, 8> free{};
  std::array<std::uint64_t, 8> occupied{};
};

// One thread's cell marks over the key box: a dense index of blocks, blocks made on demand.
class Marks {
 public:
  /// `dense`: every block exists from the start (block i at index i), so a ray walk can address
  /// a cell's bit directly (see DenseAddress); otherwise blocks are made on first touch.
  Marks(const std::array<int, 3>& block_lo, const std::array<int, 3>& blocks_n, bool dense = false)
      : lo_(block_lo), n_(blocks_n), index_(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1) {
    if (dense) {
      for (std::size_t i = 0; i < index_.size(); ++i) index_[i] = static_cast<int>(i);
      blocks_.resize(index_.size());
    }
  }

  void mark(const CellKey& k, bool occupied) { mark(k[0], k[1], k[2], occupied); }
  [[gnu::always_inline]] inline void mark(unsigned kx, unsigned ky, unsigned kz, bool occupied) {
    const int bx = static_cast<int>(kx >> 3) - lo_[0], by = static_cast<int>(ky >> 3) - lo_[1],
              bz = static_cast<int>(kz >> 3) - lo_[2];
    // Rays move cell by cell: most marks land in the block of the previous one.
    if (bx != last_[0] || by != last_[1] || bz != last_[2] || last_block_ < 0) {
      int& b = index_[entry(bx, by, bz)];
      if (b < 0) {
        b = static_cast<int>(blocks_.size());
        blocks_.emplace_back();
      }
      last_ = {bx, by, bz};
      last_block_ = b;
    }
    const unsigned m = spread3(kx & 7u) | (spread3(ky & 7u) << 1) | (spread3(kz & 7u) << 2);
    Block& blk = blocks_[last_block_];
    (occupied ? blk.occupied : blk.free)[m >> 6] |= std::uint64_t(1) << (m & 63u);
  }
  std::size_t entry(int bx, int by, int bz) const {
    return static_cast<std::size_t>(bx) +
           static_cast<std::size_t>(n_[0]) * (by + static_cast<std::size_t>(n_[1]) * bz);
  }
  std::vector<int>& index() { return index_; }
  std::vector<Block>& blocks() { return blocks_; }

 private:
  std::array<int, 3> lo_, n_;
  std::vector<int> index_;
  std::vector<Block> blocks_;
  std::array<int, 3> last_{{-1, -1, -1}};
  int last_block_ = -1;
};

// Bit addresses of cells in a dense Marks: block entry * 512 + local Morton index, split into
// one table per axis so that a walk step on one axis costs one table read (the address is the
// sum of the three axes' entries). Covers keys [key_lo, key_lo + n) per axis.
struct DenseAddress {
  std::array<int, 3> key_lo{}, n{};
  std::array<std::vector<std::uint32_t>, 3> table;
  DenseAddress(const std::array<int, 3>& block_lo, const std::array<int, 3>& blocks_n) {
    const std::uint32_t stride[3] = {
        512u, 512u * static_cast<std::uint32_t>(blocks_n[0]),
        512u * static_cast<std::uint32_t>(blocks_n[0]) * static_cast<std::uint32_t>(blocks_n[1])};
    for (int a = 0; a < 3; ++a) {
      key_lo[a] = block_lo[a] * 8;
      n[a] = blocks_n[a] * 8;
      table[a].resize(n[a]);
      for (int i = 0; i < n[a]; ++i)
        table[a][i] = static_cast<std::uint32_t>(i >> 3) * stride[a] + (spread3(i & 7u) << a);
    }
  }
  // Sets the free bit at address `addr` in blocks laid out as Block {free[8], occupied[8]}.
  [[gnu::always_inline]] static inline void setFree(std::uint64_t* words, std::uint32_t addr) {
    const std::uint32_t w = addr >> 6;
    words[w + (w & ~7u)] |= std::uint64_t(1) << (addr & 63u);
  }
};

struct RayEnd {
  octomap::point3d end;  // cell centre of the endpoint, or the max-range end
  bool occupied_end = false;
};

// Runs fn(t) on `threads` threads (t = 0 on the caller's), rethrowing the first exception.
template <class Fn>
void parallel(int threads, Fn fn) {
  std::vector<std::exception_ptr> errors(threads);
  auto guarded = [&](int t) {
    try {
      fn(t);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// Ray walker with octomap's computeRayKeys semantics (Amanatides-Woo on the tree's float
// coordinates), started at the entry into the clip box instead of at the origin.
class Walker {
 public:
  Walker(const octomap::OcTree& tree, const octomap::point3d& origin, bool origin_ok,
         const KeyBox& box)
      : tree_(tree), origin_(origin), origin_ok_(origin_ok), box_(box) {
    if (origin_ok_) key_origin_ = tree.coordToKey(origin);
    const double res = tree.getResolution();
    for (int i = 0; i < 3; ++i) {
      // The key box's outer faces, one cell further out so that rounding at the entry point
      // cannot drop a cell of the box.
      lo_[i] = tree.keyToCoord(static_cast<octomap::key_type>(box.lo[i])) - 1.5 * res;
      hi_[i] = tree.keyToCoord(static_cast<octomap::key_type>(box.hi[i])) + 1.5 * res;
    }
  }

  /// A ray's state at its first cell in the clip box.
  struct Start {
    CellKey current, key_end;
    int step[3];
    double t_max[3], t_delta[3];
    double length, t1;
    bool emit_first;  // the entry cell belongs to the ray (octomap would add it)
  };

  /// False if the ray has no cell in the clip box.
  bool begin(const octomap::point3d& end, Start* s) const {
    if (!origin_ok_) return false;
    if (!tree_.coordToKeyChecked(end, s->key_end)) return false;
    if (key_origin_ == s->key_end) return false;
    octomap::point3d direction = end - origin_;
    const float length = static_cast<float>(direction.norm());
    direction /= length;
    s->length = length;

    // Slab clipping of [0, length] against the clip box.
    double t0 = 0.0, t1 = length;
    for (int i = 0; i < 3; ++i) {
      const double o = origin_(i), d = direction(i);
      if (d == 0.0) {
        if (o < lo_[i] || o > hi_[i]) return false;
        continue;
      }
      double ta = (lo_[i] - o) / d, tb = (hi_[i] - o) / d;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return false;
    }
    s->t1 = t1;

    const double res = tree_.getResolution();
    CellKey& current = s->current;
    current = key_origin_;
    if (t0 > 0.0) {
      const double p[3] = {origin_(0) + t0 * direction(0), origin_(1) + t0 * direction(1),
                           origin_(2) + t0 * direction(2)};
      if (!tree_.coordToKeyChecked(p[0], p[1], p[2], current)) return false;
    }
    for (int i = 0; i < 3; ++i) {
      const float d = direction(i);
      s->step[i] = d > 0.0f ? 1 : (d < 0.0f ? -1 : 0);
      if (s->step[i] != 0) {
        double border = tree_.keyToCoord(current[i]);
        border += static_cast<float>(s->step[i] * res * 0.5);
        s->t_max[i] = (border - origin_(i)) / d;
        s->t_delta[i] = res / std::fabs(d);
      } else {
        s->t_max[i] = std::numeric_limits<double>::max();
        s->t_delta[i] = std::numeric_limits<double>::max();
      }
    }
    s->emit_first = true;
    if (t0 > 0.0) {
      // A cell entered mid-ray: octomap adds it unless it is the end cell or ends past the ray.
      if (current == s->key_end) return false;
      if (std::min(std::min(s->t_max[0], s->t_max[1]), s->t_max[2]) > length) return false;
    }
    return true;
  }

  /// Emits the ray's cells inside the key box; returns the number of cells walked.
  template <class Emit>
  std::size_t walk(const octomap::point3d& end, Emit emit) const {
    std::size_t steps = 0;
    Start s;
    if (!begin(end, &s)) return steps;
    const CellKey& current = s.current;
    if (box_.contains(current)) emit(current[0], current[1], current[2]);
    // The incremental phase with everything in registers (an indexed t_max array would live
    // on the stack and stall on store-to-load forwarding).
    double tx = s.t_max[0], ty = s.t_max[1], tz = s.t_max[2];
    const double dx = s.t_delta[0], dy = s.t_delta[1], dz = s.t_delta[2];
    int cx = current[0], cy = current[1], cz = current[2];
    const int sx = s.step[0], sy = s.step[1], sz = s.step[2];
    const int ex = s.key_end[0], ey = s.key_end[1], ez = s.key_end[2];
    const int lx = box_.lo[0], ly = box_.lo[1], lz = box_.lo[2];
    const int hx = box_.hi[0], hy = box_.hi[1], hz = box_.hi[2];
    const double len = s.length, t1 = s.t1;
    for (;;) {
      // Same choice of axis as computeRayKeys, ties included.
      double t_enter;
      if (tx < ty) {
        if (tx < tz) {
          t_enter = tx, cx += sx, tx += dx;
        } else {
          t_enter = tz, cz += sz, tz += dz;
        }
      } else if (ty < tz) {
        t_enter = ty, cy += sy, ty += dy;
      } else {
        t_enter = tz, cz += sz, tz += dz;
      }
      ++steps;
      if (cx == ex && cy == ey && cz == ez) return steps;
      if (std::min(std::min(tx, ty), tz) > len) return steps;
      if (t_enter > t1) return steps;  // left the clip box
      if (cx >= lx && cx <= hx && cy >= ly && cy <= hy && cz >= lz && cz <= hz) emit(cx, cy, cz);
    }
  }

  /// walk() into a dense Marks whose blocks cover the key box with at least one block to
  /// spare on every side: the same cells inside the key box, plus some just outside it (the
  /// caller drops those). Per step: one table read and one bit set, no box test. Stopping once
  /// the current cell ends beyond min(length, clip exit) instead of once it starts beyond the
  /// clip exit only leaves out cells outside the key box: the clip box is one cell larger.
  std::size_t walkDense(const octomap::point3d& end, const DenseAddress& da,
                        std::uint64_t* words) const {
    std::size_t steps = 0;
    Start s;
    if (!begin(end, &s)) return steps;
    int ix = s.current[0] - da.key_lo[0], iy = s.current[1] - da.key_lo[1],
        iz = s.current[2] - da.key_lo[2];
    const unsigned nx = da.n[0], ny = da.n[1], nz = da.n[2];
    if (unsigned(ix) >= nx || unsigned(iy) >= ny || unsigned(iz) >= nz) return steps;
    const std::uint32_t* tabx = da.table[0].data();
    const std::uint32_t* taby = da.table[1].data();
    const std::uint32_t* tabz = da.table[2].data();
    std::uint32_t ax = tabx[ix], ay = taby[iy], az = tabz[iz];
    std::uint32_t addr_end = ~std::uint32_t(0);
    {
      const int jx = s.key_end[0] - da.key_lo[0], jy = s.key_end[1] - da.key_lo[1],
                jz = s.key_end[2] - da.key_lo[2];
      if (unsigned(jx) < nx && unsigned(jy) < ny && unsigned(jz) < nz)
        addr_end = tabx[jx] + taby[jy] + tabz[jz];
    }
    DenseAddress::setFree(words, ax + ay + az);
    double tx = s.t_max[0], ty = s.t_max[1], tz = s.t_max[2];
    const double dx = s.t_delta[0], dy = s.t_delta[1], dz = s.t_delta[2];
    const int sx = s.step[0], sy = s.step[1], sz = s.step[2];
    const double limit = std::min(s.length, s.t1);
    for (;;) {
      // Same choice of axis as computeRayKeys, ties included.
      if (tx < ty) {
        if (tx < tz) {
          ix += sx, tx += dx;
          if (unsigned(ix) >= nx) return steps;
          ax = tabx[ix];
        } else {
          iz += sz, tz += dz;
          if (unsigned(iz) >= nz) return steps;
          az = tabz[iz];
        }
      } else if (ty < tz) {
        iy += sy, ty += dy;
        if (unsigned(iy) >= ny) return steps;
        ay = taby[iy];
      } else {
        iz += sz, tz += dz;
        if (unsigned(iz) >= nz) return steps;
        az = tabz[iz];
      }
      ++steps;
      const std::uint32_t addr = ax + ay + az;
      if (addr == addr_end) return steps;
      // By value: std::min returns references, which kept the t's in memory.
      const double t_xy = ty < tx ? ty : tx;
      if ((tz < t_xy ? tz : t_xy) > limit) return steps;
      DenseAddress::setFree(words, addr);
    }
  }

 private:
  const octomap::OcTree& tree_;
  octomap::point3d origin_;
  bool origin_ok_;
  CellKey key_origin_;
  KeyBox box_;
  double lo_[3], hi_[3];
};

bool isEmptyBox(const Box& b) {
  return b.min_m == b.max_m;
}

}  // namespace

octomap::point3d sensorOriginWorld(const DepthFrame& frame) {
  const Vec3 o = frame.origin_world();
  return octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()),
                          static_cast<float>(o.z()));
}

namespace {
// The one place a camera point becomes a world point, shared by worldPoints() and integrate().
inline bool toWorld(const Pose& T, const Vec3f& pc, octomap::point3d* out) {
  if (!pc.allFinite() || !(pc.z() > 0.0f)) return false;
  // T * pc with the operations of Eigen's Transform * vector in the same order (the same bits),
  // inline: Eigen's out-of-line call was a third of the endpoint pass.
  const Eigen::Matrix4d& m = T.matrix();
  const double x = pc.x(), y = pc.y(), z = pc.z();
  const Vec3 w(((m(0, 0) * x + m(0, 1) * y) + m(0, 2) * z) + m(0, 3),
               ((m(1, 0) * x + m(1, 1) * y) + m(1, 2) * z) + m(1, 3),
               ((m(2, 0) * x + m(2, 1) * y) + m(2, 2) * z) + m(2, 3));
  *out = octomap::point3d(static_cast<float>(w.x()), static_cast<float>(w.y()),
                          static_cast<float>(w.z()));
  return std::isfinite((*out)(0)) && std::isfinite((*out)(1)) && std::isfinite((*out)(2));
}
}  // namespace

octomap::Pointcloud worldPoints(const DepthFrame& frame) {
  octomap::Pointcloud cloud;
  cloud.reserve(frame.points_camera.size());
  octomap::point3d p;
  for (const auto& pc : frame.points_camera)
    if (toWorld(frame.world_T_camera, pc, &p)) cloud.push_back(p);
  return cloud;
}

ScanStats KinectSensor::integrate(const DepthFrame& frame, const Box& workspace_world,
                                  OccupancyMap& map, IntegrateTimings* timings) const {
  ScanStats stats;
  stats.points_in = frame.points_camera.size();
  if (frame.points_camera.empty()) return stats;
  if (!frame.world_T_camera.matrix().allFinite())
    throw Error(
        "kinect integrate: the frame's camera pose is not finite; check the capture's pose");
  const bool crop = !isEmptyBox(workspace_world);
  if (crop && !((workspace_world.min_m.array() <= workspace_world.max_m.array()).all() &&
                workspace_world.min_m.allFinite() && workspace_world.max_m.allFinite()))
    throw Error(
        "kinect integrate: the workspace box needs finite min_m <= max_m on every axis "
        "(or min_m == max_m for no crop)");

  const auto t_start = Clock::now();
  const octomap::OcTree& tree = *map.tree();
  const double maxrange = options_.integration_max_range_m;
  const int threads = std::max(1, options_.threads);
  const octomap::point3d origin = sensorOriginWorld(frame);
  CellKey key_origin;
  const bool origin_ok = tree.coordToKeyChecked(origin, key_origin);

  // ---- pass 1: endpoints to cell centres, roughly unique (a lossy cache per thread: a
  // repeated endpoint only costs a repeated ray, never a different result) ----
  struct Part {
    std::vector<RayEnd> ends;
    std::size_t used = 0;
    std::array<int, 3> lo{{1 << 30, 1 << 30, 1 << 30}}, hi{{-1, -1, -1}};
  };
  std::vector<Part> parts(threads);
  std::vector<double> cpu(threads, 0.0);
  const std::size_t n = frame.points_camera.size();
  parallel(threads, [&](int t) {
    const double c0 = threadCpu_s();
    Part& part = parts[t];
    const std::size_t begin = n * t / threads, end = n * (t + 1) / threads;
    constexpr std::size_t kCache = 1 << 14;
    std::vector<std::uint64_t> cache(kCache, ~std::uint64_t(0));
    part.ends.reserve((end - begin) / 4);
    octomap::point3d p;
    for (std::size_t i = begin; i < end; ++i) {
      if (!toWorld(frame.world_T_camera, frame.points_camera[i], &p)) continue;
      CellKey k;
      if (!tree.coordToKeyChecked(p, k)) continue;
      const std::uint64_t packed =
          std::uint64_t(k[0]) | (std::uint64_t(k[1]) << 16) | (std::uint64_t(k[2]) << 32);
      std::uint64_t& slot = cache[(packed * 0x9e3779b97f4a7c15ULL) >> 50];
      if (slot == packed) continue;
      slot = packed;
      RayEnd r;
      const octomap::point3d centre = tree.keyToCoord(k);
      if (maxrange < 0.0 || (centre - origin).norm() <= maxrange) {
        r.end = centre;
        r.occupied_end = true;
      } else {
        const octomap::point3d direction = (centre - origin).normalized();
        r.end = origin + direction * static_cast<float>(maxrange);
      }
      part.ends.push_back(r);
      if (!crop) {
        CellKey ke;
        if (tree.coordToKeyChecked(r.end, ke))
          for (int a = 0; a < 3; ++a)
            part.lo[a] = std::min<int>(part.lo[a], ke[a]),
            part.hi[a] = std::max<int>(part.hi[a], ke[a]);
      }
    }
    cpu[t] += threadCpu_s() - c0;
  });
  if (timings) timings->endpoints_cpu_max_s = *std::max_element(cpu.begin(), cpu.end());
  std::vector<RayEnd> ends;
  {
    std::size_t total = 0;
    for (auto& p : parts) total += p.ends.size();
    ends.reserve(total);
    for (auto& p : parts) ends.insert(ends.end(), p.ends.begin(), p.ends.end());
  }

  // ---- the key box ----
  KeyBox box;
  if (crop) {
    CellKey a, b;
    auto clampKey = [&](const Vec3& x, CellKey* k) {
      const Vec3 lim = Vec3::Constant(tree.getNodeSize(0) / 2.0 * 0.999999);
      const Vec3 c = x.cwiseMax(-lim).cwiseMin(lim);
      tree.coordToKeyChecked(c.x(), c.y(), c.z(), *k);
    };
    clampKey(workspace_world.min_m, &a);
    clampKey(workspace_world.max_m, &b);
    for (int i = 0; i < 3; ++i) box.lo[i] = a[i], box.hi[i] = b[i];
  } else {
    box.lo = parts[0].lo;
    box.hi = parts[0].hi;
    for (auto& p : parts)
      for (int a = 0; a < 3; ++a)
        box.lo[a] = std::min(box.lo[a], p.lo[a]), box.hi[a] = std::max(box.hi[a], p.hi[a]);
    if (origin_ok)
      for (int a = 0; a < 3; ++a)
        box.lo[a] = std::min<int>(box.lo[a], key_origin[a]),
        box.hi[a] = std::max<int>(box.hi[a], key_origin[a]);
    if (box.hi[0] < 0) {  // no usable endpoint
      if (timings) timings->keys_s = secondsSince(t_start);
      return stats;
    }
    for (int a = 0; a < 3; ++a)  // walks may overshoot their end cell by one through rounding
      box.lo[a] = std::max(box.lo[a] - 1, 0), box.hi[a] = std::min(box.hi[a] + 1, 65535);
  }
  std::array<int, 3> block_lo, blocks_n;
  double block_count = 1.0, padded_count = 1.0;
  for (int a = 0; a < 3; ++a) {
    block_lo[a] = box.lo[a] >> 3;
    blocks_n[a] = (box.hi[a] >> 3) - block_lo[a] + 1;
    block_count *= blocks_n[a];
    padded_count *= blocks_n[a] + 2;
  }
  // A workspace-sized box gets dense marks (all blocks allocated, one spare block on every side
  // so that walks need no box test); a whole uncropped scan keeps blocks made on demand.
  constexpr double kMaxDenseBlocks = 1 << 17;  // 16 MB of marks per thread
  const bool dense = padded_count <= kMaxDenseBlocks && block_lo[0] >= 1 && block_lo[1] >= 1 &&
                     block_lo[2] >= 1 && block_lo[0] + blocks_n[0] < 8191 &&
                     block_lo[1] + blocks_n[1] < 8191 && block_lo[2] + blocks_n[2] < 8191;
  if (block_count > double(1 << 24)) {
    // snprintf, not std::to_string: the latter plants a GNU-unique symbol that pins the plugin.
    char cells[32];
    std::snprintf(cells, sizeof cells, "%.3g", block_count * 512);
    throw Error(std::string("kinect integrate: the scan spans ") + cells +
                " cells; give a workspace box or set integration_max_range_m to bound the update");
  }

  // ---- pass 2: ray walks, marks per thread ----
  if (dense)
    for (int a = 0; a < 3; ++a) block_lo[a] -= 1, blocks_n[a] += 2;
  std::vector<Marks> marks;
  marks.reserve(threads);
  for (int t = 0; t < threads; ++t) marks.emplace_back(block_lo, blocks_n, dense);
  std::vector<std::size_t> used(threads, 0), steps(threads, 0);
  const Walker walker(tree, origin, origin_ok, box);
  std::unique_ptr<DenseAddress> address;
  if (dense) address = std::make_unique<DenseAddress>(block_lo, blocks_n);
  parallel(threads, [&](int t) {
    const double c0 = threadCpu_s();
    Marks& m = marks[t];
    std::uint64_t* words = dense ? reinterpret_cast<std::uint64_t*>(m.blocks().data()) : nullptr;
    for (std::size_t i = t; i < ends.size(); i += threads) {
      const RayEnd& r = ends[i];
      if (dense)
        steps[t] += walker.walkDense(r.end, *address, words);
      else
        steps[t] += walker.walk(
            r.end, [&m](int x, int y, int z)
                       __attribute__((always_inline)) { m.mark(x, y, z, false); });
      if (r.occupied_end) {
        CellKey k;
        if (tree.coordToKeyChecked(r.end, k) && box.contains(k)) {
          m.mark(k, true);
          ++used[t];
        }
      }
    }
    cpu[t] += threadCpu_s() - c0;
  });
  for (auto u : used) stats.points_used += u;
  if (timings) {
    timings->rays = ends.size();
    timings->keys_cpu_s = 0;
    timings->keys_cpu_max_s = 0;
    for (double c : cpu)
      timings->keys_cpu_s += c, timings->keys_cpu_max_s = std::max(timings->keys_cpu_max_s, c);
    timings->steps = 0;
    for (auto st : steps) timings->steps += st;
  }
  const auto t_keys = Clock::now();
  if (timings) timings->keys_s = std::chrono::duration<double>(t_keys - t_start).count();

  const double merge_cpu0 = threadCpu_s();
  // ---- merge: OR the threads' blocks into the first, then emit in Morton order ----
  Marks& into = marks[0];
  for (int t = 1; t < threads; ++t) {
    auto& idx = marks[t].index();
    auto& blocks = marks[t].blocks();
    for (std::size_t e = 0; e < idx.size(); ++e) {
      if (idx[e] < 0) continue;
      int& dst = into.index()[e];
      if (dst < 0) {
        dst = static_cast<int>(into.blocks().size());
        into.blocks().push_back(blocks[idx[e]]);
        continue;
      }
      Block& d = into.blocks()[dst];
      const Block& s = blocks[idx[e]];
      for (int w = 0; w < 8; ++w) d.free[w] |= s.free[w], d.occupied[w] |= s.occupied[w];
    }
  }
  struct Entry {
    std::uint64_t morton;
    int block;
    std::array<int, 3> b;
  };
  std::vector<Entry> order;
  order.reserve(into.blocks().size());
  for (int bz = 0; bz < blocks_n[2]; ++bz)
    for (int by = 0; by < blocks_n[1]; ++by)
      for (int bx = 0; bx < blocks_n[0]; ++bx) {
        const int b = into.index()[into.entry(bx, by, bz)];
        if (b < 0) continue;
        const std::array<int, 3> abs{bx + block_lo[0], by + block_lo[1], bz + block_lo[2]};
        order.push_back(
            {spread13(abs[0]) | (spread13(abs[1]) << 1) | (spread13(abs[2]) << 2), b, abs});
      }
  std::sort(order.begin(), order.end(),
            [](const Entry& a, const Entry& b) { return a.morton < b.morton; });
  static const auto local = [] {
    std::array<std::array<std::uint8_t, 3>, 512> l{};
    for (unsigned x = 0; x < 8; ++x)
      for (unsigned y = 0; y < 8; ++y)
        for (unsigned z = 0; z < 8; ++z) {
          const unsigned m = spread3(x) | (spread3(y) << 1) | (spread3(z) << 2);
          l[m] = {static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y),
                  static_cast<std::uint8_t>(z)};
        }
    return l;
  }();
  // Cells outside the key box (spare blocks, the outer part of edge blocks) are masked off
  // first, so every block's count is exact and the threads emit straight into their slices.
  // axis_masks[a][lo][hi]: the cells of a block whose local coordinate on axis a is in [lo, hi].
  static const auto axis_masks = [] {
    std::array<std::array<std::array<std::array<std::uint64_t, 8>, 8>, 8>, 3> m{};
    for (unsigned a = 0; a < 3; ++a)
      for (unsigned lo = 0; lo < 8; ++lo)
        for (unsigned hi = lo; hi < 8; ++hi)
          for (unsigned c = 0; c < 512; ++c)
            if (local[c][a] >= lo && local[c][a] <= hi)
              m[a][lo][hi][c >> 6] |= std::uint64_t(1) << (c & 63u);
    return m;
  }();
  for (const Entry& e : order) {
    Block& blk = into.blocks()[e.block];
    int lo[3], hi[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(box.lo[a] - e.b[a] * 8, 0);
      hi[a] = std::min(box.hi[a] - e.b[a] * 8, 7);
      inside = inside && lo[a] <= hi[a];
    }
    for (unsigned w = 0; w < 8; ++w) {
      const std::uint64_t keep = inside ? axis_masks[0][lo[0]][hi[0]][w] &
                                              axis_masks[1][lo[1]][hi[1]][w] &
                                              axis_masks[2][lo[2]][hi[2]][w]
                                        : 0;
      blk.free[w] &= keep, blk.occupied[w] &= keep;
    }
  }

  // ---- emit and apply in chunks ----
  // A small reused buffer instead of one list of every cell: fresh pages are expensive (about
  // 10 us each on this kind of virtual machine), and a first frame pays for every one. Chunks
  // end only where a 32 x 32 x 32-cell group (64 blocks in Morton order) begins, so no block of
  // free cells that applyScanCells writes as one node of up to that size is split.
  constexpr std::size_t kChunkCells = std::size_t(1) << 16;
  std::vector<ScanCell> chunk;
  chunk.reserve(kChunkCells + 64 * 512);
  double apply_s = 0.0, apply_cpu_s = 0.0;
  auto flush = [&] {
    if (chunk.empty()) return;
    const auto a0 = Clock::now();
    const double c0 = threadCpu_s();
    stats.cells_updated += map.applyScanCells(chunk);
    apply_s += secondsSince(a0);
    apply_cpu_s += threadCpu_s() - c0;
    chunk.clear();
  };
  for (const Entry& e : order) {
    if ((e.morton & 63u) == 0 && chunk.size() >= kChunkCells) flush();
    const Block& blk = into.blocks()[e.block];
    for (unsigned w = 0; w < 8; ++w) {
      const std::uint64_t occ = blk.occupied[w];
      std::uint64_t any = blk.free[w] | occ;
      while (any) {
        const unsigned bit = static_cast<unsigned>(__builtin_ctzll(any));
        any &= any - 1;
        const auto& l = local[w * 64 + bit];
        ScanCell c;
        c.key = CellKey(static_cast<octomap::key_type>(e.b[0] * 8 + l[0]),
                        static_cast<octomap::key_type>(e.b[1] * 8 + l[1]),
                        static_cast<octomap::key_type>(e.b[2] * 8 + l[2]));
        c.occupied = (occ >> bit) & 1u;
        if (c.occupied)
          ++stats.occupied_cells;
        else
          ++stats.free_cells;
        chunk.push_back(c);
      }
    }
  }
  flush();
  if (timings) {
    timings->merge_s = secondsSince(t_keys) - apply_s;
    timings->merge_cpu_s = threadCpu_s() - merge_cpu0 - apply_cpu_s;
    timings->apply_s = apply_s;
    timings->apply_cpu_s = apply_cpu_s;
  }
  return stats;
}

}  // namespace pretouch::kinect
