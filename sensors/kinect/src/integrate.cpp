// The inverse model: OctoMap's beam model (insertPointCloud with discretize = true), computed
// on a cropped key box with per-thread bit marks instead of hash sets.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define PRETOUCH_KINECT_AVX2 1
#endif

#include "pretouch/core/clock.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/parallel.hpp"
#include "pretouch/kinect/kinect_sensor.hpp"

namespace pretouch::kinect {

namespace {

using Clock = SteadyClock;
// CPU time of the calling thread: on a shared machine wall time also counts other people's work.
double threadCpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Bits set in v (without a popcnt instruction the builtin is a library call).
inline std::size_t popcount64(std::uint64_t v) {
  v = v - ((v >> 1) & 0x5555555555555555ULL);
  v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
  v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  return static_cast<std::size_t>((v * 0x0101010101010101ULL) >> 56);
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

// octomap's coordToKeyChecked and keyToCoord with the same arithmetic (the same
// keys and bits), inline and with floor done by truncation: without SSE4.1 std::floor is a
// library call, and there are three per point and six per ray.
class KeyMath {
 public:
  explicit KeyMath(const octomap::OcTree& t)
      : res_(t.getResolution()), factor_(1.0 / t.getResolution()) {}
  static constexpr int kMaxVal = 32768;  // octomap's tree_max_val at depth 16
  /// floor(coordinate / res) + 32768, false outside [0, 65536) (octomap's test).
  bool key(double coordinate, octomap::key_type* k) const {
    const double scaled = factor_ * coordinate;
    if (!(scaled > -1e9 && scaled < 1e9)) return false;  // also NaN
    int i = static_cast<int>(scaled);
    i -= scaled < i;  // truncation rounds negative values up
    i += kMaxVal;
    if (i < 0 || i >= 2 * kMaxVal) return false;
    *k = static_cast<octomap::key_type>(i);
    return true;
  }
  bool key(double x, double y, double z, CellKey* k) const {
    return key(x, &(*k)[0]) && key(y, &(*k)[1]) && key(z, &(*k)[2]);
  }
  bool key(const octomap::point3d& p, CellKey* k) const { return key(p(0), p(1), p(2), k); }
  double coord(int key) const { return (double(key - kMaxVal) + 0.5) * res_; }
  double factor() const { return factor_; }
  octomap::point3d coord(const CellKey& k) const {
    return octomap::point3d(float(coord(k[0])), float(coord(k[1])), float(coord(k[2])));
  }

 private:
  double res_, factor_;
};

}  // namespace

// Types of the buffers that one call leaves to the next (KinectSensor keeps them).
namespace detail {

// 8 x 8 x 8 cells; bit i of the 512 is the cell whose local Morton code is i.
struct Block {  // 128 bytes, no padding (DenseAddress writes its words directly)
  std::array<std::uint64_t, 8> free{};
  std::array<std::uint64_t, 8> occupied{};
};

// One thread's cell marks over the key box: a dense index of blocks, blocks made on demand.
class Marks {
 public:
  /// `dense`: every block exists from the start (block i at index i), so a ray walk can address
  /// a cell's bit directly (see DenseAddress); otherwise blocks are made on first touch. Keeps
  /// the memory of an earlier use.
  void reset(const std::array<int, 3>& block_lo, const std::array<int, 3>& blocks_n, bool dense) {
    lo_ = block_lo, n_ = blocks_n;
    const std::size_t count = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
    index_.resize(count);
    if (dense) {
      for (std::size_t i = 0; i < count; ++i) index_[i] = static_cast<int>(i);
      blocks_.assign(count, Block{});
    } else {
      std::fill(index_.begin(), index_.end(), -1);
      blocks_.clear();
    }
    last_ = {-1, -1, -1};
    last_block_ = -1;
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
  std::array<int, 3> lo_{}, n_{};
  std::vector<int> index_;
  std::vector<Block> blocks_;
  std::array<int, 3> last_{{-1, -1, -1}};
  int last_block_ = -1;
};

struct RayEnd {
  octomap::point3d end;  // cell centre of the endpoint, or the max-range end
  bool occupied_end = false;
};

// A block with a cell, by its Morton code.
struct BlockEntry {
  std::uint64_t morton;
  int block;
  std::array<int, 3> b;  // absolute block coordinates
};

struct IntegrateScratch {
  std::mutex mutex;                              // one call at a time uses the kept buffers
  std::vector<std::vector<RayEnd>> part_ends;    // per thread
  std::vector<std::vector<std::uint64_t>> seen;  // per thread: the endpoint cache
  std::vector<std::vector<std::uint64_t>> keys;  // per thread: the points' cells
  std::vector<RayEnd> ends;
  std::vector<Marks> marks;                      // per thread
  std::vector<std::vector<std::uint8_t>> cells;  // per thread: a CellGrid's bytes, all zero
  std::vector<BlockEntry> order;
  std::vector<ScanBlock> chunk;
};

std::shared_ptr<IntegrateScratch> makeIntegrateScratch() {
  return std::make_shared<IntegrateScratch>();
}

}  // namespace detail

namespace {

using detail::Block;
using detail::Marks;
using detail::RayEnd;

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

// One byte per cell over the dense marks' cells (x fastest): a walk step sets a byte with one
// store at an address that moves by a fixed amount per axis, where a bit in a Block needs a
// table read and a read-modify-write. The bytes are folded into the blocks after the walks.
struct CellGrid {
  std::array<int, 3> key_lo{}, n{};  // cells [key_lo, key_lo + n) per axis
  std::array<std::ptrdiff_t, 3> stride{};
  CellGrid(const std::array<int, 3>& block_lo, const std::array<int, 3>& blocks_n) {
    for (int a = 0; a < 3; ++a) key_lo[a] = block_lo[a] * 8, n[a] = blocks_n[a] * 8;
    stride = {1, n[0], std::ptrdiff_t(n[0]) * n[1]};
  }
  std::size_t cells() const { return std::size_t(n[0]) * n[1] * n[2]; }
};

// Ray walker with octomap's computeRayKeys semantics (Amanatides-Woo on the tree's float
// coordinates), started at the entry into the clip box instead of at the origin.
class Walker {
 public:
  Walker(const octomap::OcTree& tree, const octomap::point3d& origin, bool origin_ok,
         const KeyBox& box)
      : tree_(tree), km_(tree), origin_(origin), origin_ok_(origin_ok), box_(box) {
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
    if (!km_.key(end, &s->key_end)) return false;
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
      if (!km_.key(p[0], p[1], p[2], &current)) return false;
    }
    for (int i = 0; i < 3; ++i) {
      const float d = direction(i);
      s->step[i] = d > 0.0f ? 1 : (d < 0.0f ? -1 : 0);
      if (s->step[i] != 0) {
        double border = km_.coord(current[i]);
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

  /// A ray on a CellGrid: the walk's state plus how far it may go without its stop tests.
  struct GridRay {
    double t[3], d[3];              // next border crossing per axis, spacing of crossings
    std::ptrdiff_t delta[3];        // address change of a step per axis
    std::ptrdiff_t addr = 0;        // current cell
    std::ptrdiff_t addr_end = -1;   // the end cell, -1 if it is off the grid
    double limit = 0;               // min(length, clip exit), as walkDense
    std::ptrdiff_t free_steps = 0;  // steps that cannot meet a stop test
  };
  enum class GridStart { none, ready, off_grid };

  /// begin() on a CellGrid; marks the entry cell when ready. A walk ends at the cell of its stop
  /// point (origin + limit * direction: with the limit at the length that is the end cell), and
  /// every step moves one axis one cell towards it, so it takes as many steps as the cells
  /// between the entry cell and that one along the three axes, all but the last marking a cell.
  /// The walk's sums carry rounding errors some 1e-12 cells, the stop point's up to 1e-5 (the
  /// end point is a float): only a stop point within 1e-3 cells of a border can end the walk in
  /// the neighbouring cell instead, one step fewer per such axis. So the walk takes at least the
  /// distance less the axes near a border, and one step fewer than that need no stop test. It
  /// stays between its entry and stop cells on every axis (a cell more in rounding), so a walk
  /// whose two cells are two cells inside the grid stays on it (the workspace grid has a spare
  /// block on every side of the clip box, so that is every ray there; off_grid is left to
  /// walkDense's checked steps).
  GridStart startGrid(const octomap::point3d& end, const CellGrid& g, std::uint8_t* cells,
                      GridRay* r) const {
    Start s;
    if (!begin(end, &s)) return GridStart::none;
    r->limit = std::min(s.length, s.t1);
    const double f = r->limit / s.length;
    const octomap::point3d dir = end - origin_;
    bool on_grid = true, end_on_grid = true;
    std::ptrdiff_t distance = 0, addr = 0, addr_end = 0;
    int near_border = 0;
    for (int a = 0; a < 3; ++a) {
      const int i = s.current[a] - g.key_lo[a];
      const double scaled = km_.factor() * (double(origin_(a)) + f * double(dir(a)));
      const int floor = static_cast<int>(scaled) - (scaled < static_cast<int>(scaled));
      const double frac = scaled - floor;
      near_border += frac < 1e-3 || frac > 1.0 - 1e-3;
      const int stop = floor + KeyMath::kMaxVal - g.key_lo[a];
      const int j = s.key_end[a] - g.key_lo[a];
      on_grid = on_grid && i >= 2 && i + 2 < g.n[a] && stop >= 2 && stop + 2 < g.n[a];
      end_on_grid = end_on_grid && j >= 0 && j < g.n[a];
      distance += std::abs(stop - i);
      addr += i * g.stride[a];
      addr_end += j * g.stride[a];
      r->t[a] = s.t_max[a];
      r->d[a] = s.t_delta[a];
      r->delta[a] = s.step[a] * g.stride[a];
    }
    if (!on_grid) return GridStart::off_grid;
    r->addr = addr;
    r->addr_end = end_on_grid ? addr_end : -1;
    r->free_steps = std::max<std::ptrdiff_t>(0, distance - near_border - 1);
    cells[addr] = 1;
    return GridStart::ready;
  }

  /// The rest of a grid walk with every stop test of computeRayKeys (walkDense's loop on grid
  /// addresses). Returns the steps walked.
  static std::size_t finishGrid(const GridRay& r, std::uint8_t* cells) {
    std::size_t steps = 0;
    std::ptrdiff_t addr = r.addr;
    const std::ptrdiff_t ex = r.delta[0], ey = r.delta[1], ez = r.delta[2], addr_end = r.addr_end;
    double tx = r.t[0], ty = r.t[1], tz = r.t[2];
    const double dx = r.d[0], dy = r.d[1], dz = r.d[2], limit = r.limit;
    for (;;) {
      // Same choice of axis as computeRayKeys, ties included.
      if (tx < ty) {
        if (tx < tz)
          addr += ex, tx += dx;
        else
          addr += ez, tz += dz;
      } else if (ty < tz) {
        addr += ey, ty += dy;
      } else {
        addr += ez, tz += dz;
      }
      ++steps;
      if (addr == addr_end) return steps;
      const double t_xy = ty < tx ? ty : tx;
      if ((tz < t_xy ? tz : t_xy) > limit) return steps;
      cells[addr] = 1;
    }
  }

  /// Walks ends[0], ends[stride], ... (count rays) into `cells`; rays off the grid go to
  /// walkDense's checked walk into `words`. Returns the steps walked.
  std::size_t walkGrid(const RayEnd* ends, std::size_t count, std::size_t stride, const CellGrid& g,
                       std::uint8_t* cells, const DenseAddress& da, std::uint64_t* words) const {
#if defined(PRETOUCH_KINECT_AVX2)
    if (haveAvx2()) return walkGridAvx2(ends, count, stride, g, cells, da, words);
#endif
    std::size_t steps = 0;
    GridRay r;
    for (std::size_t i = 0; i < count; ++i) {
      const octomap::point3d& e = ends[i * stride].end;
      const GridStart st = startGrid(e, g, cells, &r);
      if (st == GridStart::ready)
        steps += finishGrid(r, cells);
      else if (st == GridStart::off_grid)
        steps += walkDense(e, da, words);
    }
    return steps;
  }

#if defined(PRETOUCH_KINECT_AVX2)
  static bool haveAvx2() {
    static const bool have = __builtin_cpu_supports("avx2");
    return have;
  }

  /// One step of four rays at once: the same choice of axis as computeRayKeys (x if tx < ty and
  /// tx < tz, else y if ty < tz, else z), made with masks instead of branches, the same sums.
  [[gnu::target("avx2"), gnu::always_inline]] static inline void stepFour(
      __m256d& tx, __m256d& ty, __m256d& tz, __m256i& addr, const double* d,
      const std::int64_t* delta, std::int64_t* out) {
    const __m256d x_lt_y = _mm256_cmp_pd(tx, ty, _CMP_LT_OQ);
    const __m256d z_first = _mm256_cmp_pd(tz, _mm256_min_pd(tx, ty), _CMP_LE_OQ);
    const __m256d x_first = _mm256_andnot_pd(z_first, x_lt_y);
    const __m256d y_first = _mm256_andnot_pd(_mm256_or_pd(z_first, x_lt_y),
                                             _mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
    tx = _mm256_add_pd(tx, _mm256_and_pd(_mm256_load_pd(d), x_first));
    ty = _mm256_add_pd(ty, _mm256_and_pd(_mm256_load_pd(d + 8), y_first));
    tz = _mm256_add_pd(tz, _mm256_and_pd(_mm256_load_pd(d + 16), z_first));
    const __m256i dx = _mm256_load_si256(reinterpret_cast<const __m256i*>(delta));
    const __m256i dy = _mm256_load_si256(reinterpret_cast<const __m256i*>(delta + 8));
    const __m256i dz = _mm256_load_si256(reinterpret_cast<const __m256i*>(delta + 16));
    const __m256i step =
        _mm256_or_si256(_mm256_or_si256(_mm256_and_si256(dx, _mm256_castpd_si256(x_first)),
                                        _mm256_and_si256(dy, _mm256_castpd_si256(y_first))),
                        _mm256_and_si256(dz, _mm256_castpd_si256(z_first)));
    addr = _mm256_add_epi64(addr, step);
    _mm256_store_si256(reinterpret_cast<__m256i*>(out), addr);
  }

  /// walkGrid with eight rays in flight: each advances its free steps in the vector lanes (no
  /// branch on the data: the one-ray walk's axis choice is as unpredictable as the ray's slope),
  /// then finishes with finishGrid's stop tests, and its lane takes the next ray.
  [[gnu::target("avx2")]] std::size_t walkGridAvx2(const RayEnd* ends, std::size_t count,
                                                   std::size_t stride, const CellGrid& g,
                                                   std::uint8_t* cells, const DenseAddress& da,
                                                   std::uint64_t* words) const {
    constexpr int kLanes = 8;  // two groups of four: two independent chains of compare and add
    alignas(32) double t[3][kLanes], d[3][kLanes];
    alignas(32) std::int64_t delta[3][kLanes], addr[kLanes], out[kLanes];
    GridRay lane[kLanes];
    std::ptrdiff_t left[kLanes];
    bool live[kLanes];
    std::size_t next = 0, steps = 0;
    auto load = [&](int k) {
      while (next < count) {
        const octomap::point3d& e = ends[next * stride].end;
        ++next;
        const GridStart st = startGrid(e, g, cells, &lane[k]);
        if (st == GridStart::off_grid) steps += walkDense(e, da, words);
        if (st != GridStart::ready) continue;
        for (int a = 0; a < 3; ++a)
          t[a][k] = lane[k].t[a], d[a][k] = lane[k].d[a], delta[a][k] = lane[k].delta[a];
        addr[k] = lane[k].addr;
        left[k] = lane[k].free_steps;
        return true;
      }
      return false;
    };
    auto finish = [&](int k) {
      GridRay& r = lane[k];
      for (int a = 0; a < 3; ++a) r.t[a] = t[a][k];
      r.addr = addr[k];
      steps += finishGrid(r, cells);
    };
    int alive = 0;
    for (int k = 0; k < kLanes; ++k) alive += live[k] = load(k);
    while (alive == kLanes) {
      std::ptrdiff_t run = left[0];
      for (int k = 1; k < kLanes; ++k) run = std::min(run, left[k]);
      if (run > 0) {
        __m256d tx0 = _mm256_load_pd(t[0]), ty0 = _mm256_load_pd(t[1]), tz0 = _mm256_load_pd(t[2]);
        __m256d tx1 = _mm256_load_pd(t[0] + 4), ty1 = _mm256_load_pd(t[1] + 4),
                tz1 = _mm256_load_pd(t[2] + 4);
        __m256i a0 = _mm256_load_si256(reinterpret_cast<const __m256i*>(addr));
        __m256i a1 = _mm256_load_si256(reinterpret_cast<const __m256i*>(addr + 4));
        for (std::ptrdiff_t r = 0; r < run; ++r) {
          stepFour(tx0, ty0, tz0, a0, d[0], delta[0], out);
          stepFour(tx1, ty1, tz1, a1, d[0] + 4, delta[0] + 4, out + 4);
          for (int k = 0; k < kLanes; ++k) cells[out[k]] = 1;
        }
        _mm256_store_pd(t[0], tx0), _mm256_store_pd(t[1], ty0), _mm256_store_pd(t[2], tz0);
        _mm256_store_pd(t[0] + 4, tx1), _mm256_store_pd(t[1] + 4, ty1);
        _mm256_store_pd(t[2] + 4, tz1);
        _mm256_store_si256(reinterpret_cast<__m256i*>(addr), a0);
        _mm256_store_si256(reinterpret_cast<__m256i*>(addr + 4), a1);
        steps += std::size_t(run) * kLanes;
      }
      for (int k = 0; k < kLanes; ++k) {
        left[k] -= run;
        if (left[k] > 0) continue;
        finish(k);
        if (!(live[k] = load(k))) --alive;
      }
    }
    for (int k = 0; k < kLanes; ++k)
      if (live[k]) finish(k);  // free steps still left are walked with the stop tests
    return steps;
  }
#endif

 private:
  const octomap::OcTree& tree_;
  KeyMath km_;
  octomap::point3d origin_;
  bool origin_ok_;
  CellKey key_origin_;
  KeyBox box_;
  double lo_[3], hi_[3];
};

// Folds a thread's CellGrid into its dense Marks (the grid's cells are the marks' cells) and
// clears the grid. Along each row of the grid (x, at one y and z), eight bytes are one block's
// row of cells, and each half of those one row of a 4 x 4 x 4 word of the block.
void foldCells(const CellGrid& g, std::uint8_t* grid, Marks& m) {
  // The Morton bits of x = 0..3 within a word (x0 -> bit 0, x1 -> bit 3) of a row's four cells.
  static const auto row_bits = [] {
    std::array<std::uint64_t, 16> r{};
    for (unsigned n = 0; n < 16; ++n)
      for (unsigned x = 0; x < 4; ++x)
        if ((n >> x) & 1u) r[n] |= std::uint64_t(1) << ((x & 1u) | ((x & 2u) << 2));
    return r;
  }();
  const int row_blocks = g.n[0] / 8;
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y) {
      std::uint8_t* row = grid + g.stride[1] * y + g.stride[2] * z;
      // The row's place within its blocks' words (y and z's low two bits) and the word.
      const int ly = y & 7, lz = z & 7;
      const unsigned shift = ((ly & 1) << 1) | ((ly & 2) << 3) | ((lz & 1) << 2) | ((lz & 2) << 4);
      const unsigned w = ((ly >> 2) & 1) << 1 | ((lz >> 2) & 1) << 2;
      Block* blocks = m.blocks().data() + m.entry(0, y >> 3, z >> 3);
      auto fold = [&](int bx, unsigned cells) {  // bit x set: cell x of block bx's row
        std::uint64_t* free = blocks[bx].free.data();
        free[w] |= row_bits[cells & 15u] << shift;
        free[w | 1u] |= row_bits[cells >> 4] << shift;
      };
      int bx = 0;
#if defined(__SSE2__)
      // Sixteen cells (two blocks) at a time: each byte 0 or 1, shifted to its top bit.
      for (; bx + 2 <= row_blocks; bx += 2) {
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + bx * 8));
        const unsigned cells = static_cast<unsigned>(_mm_movemask_epi8(_mm_slli_epi16(v, 7)));
        if (!cells) continue;
        _mm_storeu_si128(reinterpret_cast<__m128i*>(row + bx * 8), _mm_setzero_si128());
        if (cells & 0xffu) fold(bx, cells & 0xffu);
        if (cells >> 8) fold(bx + 1, cells >> 8);
      }
#endif
      for (; bx < row_blocks; ++bx) {
        unsigned cells = 0;
        for (int x = 0; x < 8; ++x) cells |= unsigned(row[bx * 8 + x]) << x;
        if (!cells) continue;
        std::memset(row + bx * 8, 0, 8);
        fold(bx, cells);
      }
    }
}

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
[[gnu::always_inline]] inline bool toWorld(const Pose& T, const Vec3f& pc, octomap::point3d* out) {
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

// The cells of the points toWorld() accepts whose keys are in range (KeyMath::key), packed
// x | y << 16 | z << 32, in point order; returns the end of `out`. The same values as toWorld
// and KeyMath one point at a time, computed for every point and kept or not without a branch.
const std::uint64_t* pointCells(const Pose& T, const Vec3f* pts, std::size_t count,
                                const KeyMath& km, std::uint64_t* out) {
  const Eigen::Matrix4d& m = T.matrix();
  const double m00 = m(0, 0), m01 = m(0, 1), m02 = m(0, 2), m03 = m(0, 3);
  const double m10 = m(1, 0), m11 = m(1, 1), m12 = m(1, 2), m13 = m(1, 3);
  const double m20 = m(2, 0), m21 = m(2, 1), m22 = m(2, 2), m23 = m(2, 3);
  const double factor = km.factor();
  constexpr float kMax = std::numeric_limits<float>::max();
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3f& pc = pts[i];
    const double x = pc.x(), y = pc.y(), z = pc.z();
    const float wx = static_cast<float>(((m00 * x + m01 * y) + m02 * z) + m03);
    const float wy = static_cast<float>(((m10 * x + m11 * y) + m12 * z) + m13);
    const float wz = static_cast<float>(((m20 * x + m21 * y) + m22 * z) + m23);
    const double sx = factor * wx, sy = factor * wy, sz = factor * wz;
    // Finite with z > 0 (every comparison with NaN is false), the world point finite and its
    // scaled coordinates where KeyMath::key takes them.
    bool ok = (pc.z() > 0.0f) & (std::fabs(pc.x()) <= kMax) & (std::fabs(pc.y()) <= kMax) &
              (pc.z() <= kMax);
    ok &= (sx > -1e9) & (sx < 1e9) & (sy > -1e9) & (sy < 1e9) & (sz > -1e9) & (sz < 1e9);
    const double cx = ok ? sx : 0.0, cy = ok ? sy : 0.0, cz = ok ? sz : 0.0;
    int ix = static_cast<int>(cx), iy = static_cast<int>(cy), iz = static_cast<int>(cz);
    ix -= cx < ix, iy -= cy < iy, iz -= cz < iz;  // floor
    ix += KeyMath::kMaxVal, iy += KeyMath::kMaxVal, iz += KeyMath::kMaxVal;
    ok &= (unsigned(ix) < 2u * KeyMath::kMaxVal) & (unsigned(iy) < 2u * KeyMath::kMaxVal) &
          (unsigned(iz) < 2u * KeyMath::kMaxVal);
    *out = std::uint64_t(unsigned(ix)) | (std::uint64_t(unsigned(iy)) << 16) |
           (std::uint64_t(unsigned(iz)) << 32);
    out += ok;
  }
  return out;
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
  // The endpoints are split in `threads` parts whatever the budget lets run at once: the parts'
  // caches drop repeats per part, so the rays walked and points_used depend on the split (the
  // map does not), and a run's log should not change with the machine's cores.
  const int threads = std::max(1, options_.threads);
  const octomap::point3d origin = sensorOriginWorld(frame);
  CellKey key_origin;
  const bool origin_ok = tree.coordToKeyChecked(origin, key_origin);
  const KeyMath km(tree);

  // Buffers that outlive the call: fresh pages cost about 10 us each on this kind of virtual
  // machine (a 4 MB cell grid would cost 10 ms a frame), and a large allocation makes malloc
  // sort all small free chunks first (those of a map freed just before: milliseconds). A
  // concurrent call uses its own.
  std::unique_lock<std::mutex> lock(scratch_->mutex, std::try_to_lock);
  detail::IntegrateScratch own;
  detail::IntegrateScratch& scratch = lock.owns_lock() ? *scratch_ : own;
  scratch.part_ends.resize(std::max<std::size_t>(scratch.part_ends.size(), threads));
  scratch.seen.resize(std::max<std::size_t>(scratch.seen.size(), threads));
  scratch.keys.resize(std::max<std::size_t>(scratch.keys.size(), threads));

  // ---- pass 1: endpoints to cell centres, roughly unique (a lossy cache per thread: a
  // repeated endpoint only costs a repeated ray, never a different result) ----
  struct Part {
    const RayEnd* ends = nullptr;
    std::size_t count = 0;
    std::array<int, 3> lo{{1 << 30, 1 << 30, 1 << 30}}, hi{{-1, -1, -1}};
  };
  std::vector<Part> parts(threads);
  std::vector<double> cpu(threads, 0.0);
  const std::size_t n = frame.points_camera.size();
  parallelFor(threads, [&](int t) {
    const double c0 = threadCpu_s();
    Part& part = parts[t];
    const std::size_t begin = n * t / threads, end = n * (t + 1) / threads;
    // Written through a plain pointer into room for every pixel (kept from call to call):
    // push_back's size and capacity stay in memory through the loop.
    std::vector<RayEnd>& buffer = scratch.part_ends[t];
    if (buffer.size() < end - begin) buffer.resize(end - begin);
    RayEnd* out = buffer.data();
    constexpr std::size_t kCache = 1 << 14;
    std::vector<std::uint64_t>& cache = scratch.seen[t];
    cache.assign(kCache, ~std::uint64_t(0));
    // The usable points' cells first, without a branch per point (which point is usable, and
    // whether its cell is a repeat, cannot be predicted); then the repeats are dropped.
    std::vector<std::uint64_t>& keys = scratch.keys[t];
    if (keys.size() < end - begin) keys.resize(end - begin);
    const std::uint64_t* keys_end =
        pointCells(frame.world_T_camera, &frame.points_camera[begin], end - begin, km, keys.data());
    // The previous pixel's cell: it was just looked up, so the cache holds it; neighbouring
    // pixels often share a cell, and this test is cheaper than the cache's.
    std::uint64_t last = ~std::uint64_t(0);
    for (const std::uint64_t* kp = keys.data(); kp < keys_end; ++kp) {
      const std::uint64_t packed = *kp;
      const CellKey k(static_cast<octomap::key_type>(packed & 0xffffu),
                      static_cast<octomap::key_type>((packed >> 16) & 0xffffu),
                      static_cast<octomap::key_type>(packed >> 32));
      if (packed == last) continue;
      last = packed;
      std::uint64_t& slot = cache[(packed * 0x9e3779b97f4a7c15ULL) >> 50];
      if (slot == packed) continue;
      slot = packed;
      RayEnd r;
      const octomap::point3d centre = km.coord(k);
      if (maxrange < 0.0 || (centre - origin).norm() <= maxrange) {
        r.end = centre;
        r.occupied_end = true;
      } else {
        const octomap::point3d direction = (centre - origin).normalized();
        r.end = origin + direction * static_cast<float>(maxrange);
      }
      *out++ = r;
      if (!crop) {
        CellKey ke;
        if (km.key(r.end, &ke))
          for (int a = 0; a < 3; ++a)
            part.lo[a] = std::min<int>(part.lo[a], ke[a]),
            part.hi[a] = std::max<int>(part.hi[a], ke[a]);
      }
    }
    part.ends = buffer.data();
    part.count = static_cast<std::size_t>(out - buffer.data());
    cpu[t] += threadCpu_s() - c0;
  });
  if (timings) timings->endpoints_cpu_max_s = *std::max_element(cpu.begin(), cpu.end());
  std::vector<RayEnd>& ends = scratch.ends;
  ends.clear();
  for (auto& p : parts) ends.insert(ends.end(), p.ends, p.ends + p.count);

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
  std::vector<Marks>& marks = scratch.marks;
  marks.resize(std::max<std::size_t>(marks.size(), threads));
  for (int t = 0; t < threads; ++t) marks[t].reset(block_lo, blocks_n, dense);
  std::unique_ptr<CellGrid> grid;
  if (dense) {
    grid = std::make_unique<CellGrid>(block_lo, blocks_n);
    auto& cells = scratch.cells;
    cells.resize(std::max<std::size_t>(cells.size(), threads));
    // Zero on creation; folding the cells into the blocks clears them again.
    for (int t = 0; t < threads; ++t)
      if (cells[t].size() != grid->cells()) cells[t].assign(grid->cells(), 0);
  }
  std::vector<std::size_t> used(threads, 0), steps(threads, 0);
  const Walker walker(tree, origin, origin_ok, box);
  std::unique_ptr<DenseAddress> address;
  if (dense) address = std::make_unique<DenseAddress>(block_lo, blocks_n);
  parallelFor(threads, [&](int t) {
    const double c0 = threadCpu_s();
    Marks& m = marks[t];
    if (dense) {
      const std::size_t count =
          ends.size() > std::size_t(t) ? (ends.size() - t + threads - 1) / threads : 0;
      steps[t] += walker.walkGrid(ends.data() + t, count, threads, *grid, scratch.cells[t].data(),
                                  *address, reinterpret_cast<std::uint64_t*>(m.blocks().data()));
    }
    for (std::size_t i = t; i < ends.size(); i += threads) {
      const RayEnd& r = ends[i];
      if (!dense)
        steps[t] += walker.walk(
            r.end, [&m](int x, int y, int z)
                       __attribute__((always_inline)) { m.mark(x, y, z, false); });
      if (r.occupied_end) {
        CellKey k;
        if (km.key(r.end, &k) && box.contains(k)) {
          m.mark(k, true);
          ++used[t];
        }
      }
    }
    if (dense) {
      // Fold the thread's cells into its blocks while they are still in its caches.
      foldCells(*grid, scratch.cells[t].data(), m);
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
  // ---- merge: the threads' marks (and cells) into the first's blocks, masked to the key box ----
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
  // Cells outside the key box (spare blocks, the outer part of edge blocks) are masked off.
  auto maskToBox = [&](Block& blk, const std::array<int, 3>& abs) {
    int lo[3], hi[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(box.lo[a] - abs[a] * 8, 0);
      hi[a] = std::min(box.hi[a] - abs[a] * 8, 7);
      inside = inside && lo[a] <= hi[a];
    }
    for (unsigned w = 0; w < 8; ++w) {
      const std::uint64_t keep = inside ? axis_masks[0][lo[0]][hi[0]][w] &
                                              axis_masks[1][lo[1]][hi[1]][w] &
                                              axis_masks[2][lo[2]][hi[2]][w]
                                        : 0;
      blk.free[w] &= keep, blk.occupied[w] &= keep;
    }
  };
  Marks& into = marks[0];
  if (dense) {
    // Every block exists in every thread's marks at the same index.
    for (std::size_t e = 0; e < into.blocks().size(); ++e) {
      Block& d = into.blocks()[e];
      for (int u = 1; u < threads; ++u) {
        const Block& s = marks[u].blocks()[e];
        for (int w = 0; w < 8; ++w) d.free[w] |= s.free[w], d.occupied[w] |= s.occupied[w];
      }
    }
  } else {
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
  }
  // Blocks with a cell, in Morton order.
  using Entry = detail::BlockEntry;
  std::vector<Entry>& order = scratch.order;
  order.clear();
  for (int bz = 0; bz < blocks_n[2]; ++bz)
    for (int by = 0; by < blocks_n[1]; ++by)
      for (int bx = 0; bx < blocks_n[0]; ++bx) {
        const int b = into.index()[into.entry(bx, by, bz)];
        if (b < 0) continue;
        const std::array<int, 3> abs{bx + block_lo[0], by + block_lo[1], bz + block_lo[2]};
        Block& blk = into.blocks()[b];
        maskToBox(blk, abs);
        std::uint64_t any = 0;
        for (int w = 0; w < 8; ++w) any |= blk.free[w] | blk.occupied[w];
        if (!any) continue;
        order.push_back(
            {spread13(abs[0]) | (spread13(abs[1]) << 1) | (spread13(abs[2]) << 2), b, abs});
      }
  std::sort(order.begin(), order.end(),
            [](const Entry& a, const Entry& b) { return a.morton < b.morton; });

  // ---- apply in chunks of blocks ----
  // A reused buffer; chunks end only where a 64 x 64 x 64-cell group (512 blocks in Morton
  // order) begins, so no group of free cells up to that size that applyScanBlocks writes as one
  // node is split.
  constexpr std::size_t kChunkBlocks = 4096;
  std::vector<ScanBlock>& chunk = scratch.chunk;
  chunk.clear();
  double apply_s = 0.0, apply_cpu_s = 0.0;
  auto flush = [&] {
    if (chunk.empty()) return;
    const auto a0 = Clock::now();
    const double c0 = threadCpu_s();
    stats.cells_updated += map.applyScanBlocks(chunk);
    apply_s += secondsSince(a0);
    apply_cpu_s += threadCpu_s() - c0;
    chunk.clear();
  };
  for (const Entry& e : order) {
    if ((e.morton & 511u) == 0 && chunk.size() >= kChunkBlocks) flush();
    const Block& blk = into.blocks()[e.block];
    ScanBlock sb;
    sb.origin = CellKey(static_cast<octomap::key_type>(e.b[0] * 8),
                        static_cast<octomap::key_type>(e.b[1] * 8),
                        static_cast<octomap::key_type>(e.b[2] * 8));
    for (unsigned w = 0; w < 8; ++w) {
      sb.occupied[w] = blk.occupied[w];
      sb.free[w] = blk.free[w] & ~blk.occupied[w];  // occupied wins
      stats.occupied_cells += popcount64(sb.occupied[w]);
      stats.free_cells += popcount64(sb.free[w]);
    }
    chunk.push_back(sb);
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
