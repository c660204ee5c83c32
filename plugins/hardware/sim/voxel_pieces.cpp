// Convex pieces of a mesh read from a file, for the physics judge. MuJoCo collides a mesh as its
// convex hull, which fills a mug's opening and a handle's hole. Debian packages no V-HACD, and
// Bullet's HACD makes flat pieces of thin walls (docs/simulation.md), so a non-convex mesh is cut
// into boxes instead: voxelised conservatively, its inside found by flooding the outside, and the
// solid voxels merged greedily into axis-aligned boxes. Boxes are MuJoCo primitives (cheap,
// exact contacts), and the result is cached on disk by the mesh's hash, because every bench
// worker process loads its scene anew.

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/hash.hpp"

namespace pretouch::sim {

namespace {

namespace fs = std::filesystem;

// Separating-axis test of a triangle against an axis-aligned cube of half size `e` at the
// origin: the cube's three face normals, the triangle's normal and the nine edge-by-axis
// crosses (Akenine-Moeller's set of 13 axes).
bool triangleTouchesCube(const Vec3& a, const Vec3& b, const Vec3& c, double e) {
  const auto separates = [&](const Vec3& axis) {
    const double pa = a.dot(axis), pb = b.dot(axis), pc = c.dot(axis);
    const double r = e * axis.cwiseAbs().sum();
    return std::min({pa, pb, pc}) > r || std::max({pa, pb, pc}) < -r;
  };
  for (int k = 0; k < 3; ++k)
    if (separates(Vec3::Unit(k))) return false;
  const Vec3 edges[3] = {b - a, c - b, a - c};
  const Vec3 n = edges[0].cross(edges[1]);
  if (n.squaredNorm() > 0.0 && separates(n)) return false;
  for (const Vec3& ed : edges)
    for (int k = 0; k < 3; ++k) {
      const Vec3 axis = ed.cross(Vec3::Unit(k));
      if (axis.squaredNorm() > 1e-30 && separates(axis)) return false;
    }
  return true;
}

struct Grid {
  Vec3 origin;
  double h = 0.0;
  int n[3] = {0, 0, 0};
  std::size_t index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * n[1] + y) * n[0] + x;
  }
  std::size_t size() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
};

// Bump when the algorithm changes what it makes, so old cache files are not read.
constexpr int kCacheVersion = 1;

// Over what decides the result: the algorithm's version, the voxel size, the mesh.
std::uint64_t meshHash(const TriMesh& mesh, double voxel_m) {
  std::uint64_t h = fnv1a64(&kCacheVersion, sizeof kCacheVersion);
  h = fnv1a64(&voxel_m, sizeof voxel_m, h);
  h = fnv1a64(mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3), h);
  h = fnv1a64(mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]), h);
  return fnv1a64(mesh.triangle_material.data(), mesh.triangle_material.size() * sizeof(int), h);
}

fs::path cacheDirectory() {
  if (const char* d = std::getenv("PRETOUCH_CACHE_DIR"); d && *d) return fs::path(d);
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return fs::path(d) / "pretouch";
  if (const char* d = std::getenv("HOME"); d && *d) return fs::path(d) / ".cache" / "pretouch";
  return {};
}

fs::path cacheFile(std::uint64_t key) {
  const fs::path dir = cacheDirectory();
  if (dir.empty()) return {};
  return dir / "voxel-pieces" / (hashText(key) + ".boxes");
}

// A cache file is a header line and one box per line; anything unexpected (another version,
// another key, a short or garbled file) reads as a miss and the boxes are made again.
std::optional<VoxelBoxes> readCache(const fs::path& file, std::uint64_t key,
                                    std::size_t materials) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  std::string magic;
  int version = 0;
  unsigned long long stored_key = 0;
  std::size_t count = 0;
  VoxelBoxes out;
  if (!(in >> magic >> version >> std::hex >> stored_key >> std::dec >> count >>
        out.solid_voxels) ||
      magic != "pretouch-voxel-boxes" || version != kCacheVersion || stored_key != key ||
      count > 10'000'000)
    return std::nullopt;
  for (std::size_t i = 0; i < count; ++i) {
    Box b;
    int m = -1;
    if (!(in >> b.min_m.x() >> b.min_m.y() >> b.min_m.z() >> b.max_m.x() >> b.max_m.y() >>
          b.max_m.z() >> m) ||
        !b.min_m.allFinite() || !b.max_m.allFinite() ||
        (b.min_m.array() >= b.max_m.array()).any() || m < -1 || m >= static_cast<int>(materials))
      return std::nullopt;
    out.boxes.push_back(b);
    out.material.push_back(m);
  }
  std::string rest;
  if (in >> rest) return std::nullopt;
  return out;
}

// Written beside and renamed into place, so that bench workers making the same file at once
// never read half of one. A cache that cannot be written is no error: the boxes are made again
// next time.
void writeCache(const fs::path& file, std::uint64_t key, const VoxelBoxes& v) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return;
  const fs::path tmp = file.string() + "." + std::to_string(::getpid()) + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) return;
    char line[256];
    out << "pretouch-voxel-boxes " << kCacheVersion << " " << hashText(key) << " " << v.boxes.size()
        << " " << v.solid_voxels << "\n";
    for (std::size_t i = 0; i < v.boxes.size(); ++i) {
      const Box& b = v.boxes[i];
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %d\n", b.min_m.x(),
                    b.min_m.y(), b.min_m.z(), b.max_m.x(), b.max_m.y(), b.max_m.z(), v.material[i]);
      out << line;
    }
    if (!out.flush()) {
      fs::remove(tmp, ec);
      return;
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
}

}  // namespace

bool isConvex(const TriMesh& mesh, double tolerance_m) {
  if (mesh.triangles.empty() || !mesh.closed()) return false;
  // Every face against every vertex: a non-convex mesh fails within a few faces, a convex one
  // costs the whole product, so a huge one is taken as not convex (voxel boxes still hold it).
  if (static_cast<double>(mesh.triangles.size()) * static_cast<double>(mesh.vertices.size()) > 2e9)
    return false;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    Vec3 n = (mesh.vertices[static_cast<std::size_t>(t[1])] - a)
                 .cross(mesh.vertices[static_cast<std::size_t>(t[2])] - a);
    if (n.norm() == 0.0) continue;
    n.normalize();
    // Either winding: every vertex on one side of the face's plane.
    bool above = false, below = false;
    for (const Vec3& v : mesh.vertices) {
      const double d = n.dot(v - a);
      above = above || d > tolerance_m;
      below = below || d < -tolerance_m;
      if (above && below) return false;
    }
  }
  return true;
}

VoxelBoxes voxelBoxes(const TriMesh& mesh, double voxel_m) {
  const Box bounds = mesh.bounds();
  if (mesh.triangles.empty() || (bounds.min_m.array() > bounds.max_m.array()).any())
    throw Error("voxel decomposition: the mesh has no triangles");
  if (!(voxel_m > 0.0) || !std::isfinite(voxel_m))
    throw Error("voxel decomposition: the voxel size must be a positive number of metres");
  Grid g;
  g.h = voxel_m;
  // One free voxel of margin on every side, so the outside is connected all round.
  g.origin = bounds.min_m - Vec3::Constant(voxel_m);
  double voxels = 1.0;
  for (int k = 0; k < 3; ++k) {
    g.n[k] = static_cast<int>(std::ceil(bounds.size()[k] / voxel_m - 1e-9)) + 2;
    g.n[k] = std::max(g.n[k], 3);
    voxels *= g.n[k];
  }
  constexpr double kMaxVoxels = 16e6;
  if (voxels > kMaxVoxels) {
    std::ostringstream m;
    m << "voxel decomposition: a " << bounds.size().x() << " x " << bounds.size().y() << " x "
      << bounds.size().z() << " m mesh at " << voxel_m << " m voxels makes " << voxels / 1e6
      << " M voxels (at most " << kMaxVoxels / 1e6
      << " M); raise collision_voxel_m or use collision: hull";
    throw Error(m.str());
  }
  // 0 free, 1 surface, 2 outside (after the flood); the material of the first triangle that
  // touches a surface voxel.
  std::vector<std::uint8_t> state(g.size(), 0);
  std::vector<std::int16_t> label(g.size(), -1);
  // A face lying on a voxel boundary (a flat floor at a multiple of the voxel size) touches the
  // voxels on both sides; rounding can make it miss both and open a gap the flood leaks through,
  // so each voxel is tested a nanometre larger.
  const double e = 0.5 * voxel_m + 1e-9;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 p[3] = {mesh.vertices[static_cast<std::size_t>(tri[0])],
                       mesh.vertices[static_cast<std::size_t>(tri[1])],
                       mesh.vertices[static_cast<std::size_t>(tri[2])]};
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      const double mn = std::min({p[0][k], p[1][k], p[2][k]}) - g.origin[k];
      const double mx = std::max({p[0][k], p[1][k], p[2][k]}) - g.origin[k];
      lo[k] = std::clamp(static_cast<int>(std::floor(mn / voxel_m)), 0, g.n[k] - 1);
      hi[k] = std::clamp(static_cast<int>(std::floor(mx / voxel_m)), 0, g.n[k] - 1);
    }
    const int m = t < mesh.triangle_material.size() ? mesh.triangle_material[t] : -1;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const std::size_t i = g.index(x, y, z);
          if (state[i] == 1) continue;
          const Vec3 c = g.origin + voxel_m * Vec3(x + 0.5, y + 0.5, z + 0.5);
          if (!triangleTouchesCube(p[0] - c, p[1] - c, p[2] - c, e)) continue;
          state[i] = 1;
          label[i] = static_cast<std::int16_t>(m);
        }
  }
  // Flood the outside from a corner through face neighbours. A conservative voxelisation has no
  // face-connected gap, so the flood cannot leak into a closed surface; a hole in an open mesh
  // wider than a voxel lets it in, and that part is then only its shell.
  std::vector<std::size_t> stack{g.index(0, 0, 0)};
  state[stack.back()] = 2;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    const int x = static_cast<int>(i % g.n[0]), y = static_cast<int>((i / g.n[0]) % g.n[1]),
              z = static_cast<int>(i / (static_cast<std::size_t>(g.n[0]) * g.n[1]));
    const int nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z},
                          {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
    for (const auto& q : nb) {
      if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= g.n[0] || q[1] >= g.n[1] || q[2] >= g.n[2])
        continue;
      const std::size_t j = g.index(q[0], q[1], q[2]);
      if (state[j] != 0) continue;
      state[j] = 2;
      stack.push_back(j);
    }
  }
  VoxelBoxes out;
  // Greedy merge: the first free solid voxel in z-y-x order grows along x, then row by row
  // along y, then slab by slab along z, as far as every voxel it takes is solid and free.
  std::vector<std::uint8_t> taken(g.size(), 0);
  std::vector<int> votes(mesh.materials.size());
  const auto free_solid = [&](int x, int y, int z) {
    const std::size_t i = g.index(x, y, z);
    return state[i] != 2 && !taken[i];
  };
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y)
      for (int x = 0; x < g.n[0]; ++x) {
        if (!free_solid(x, y, z)) continue;
        int x1 = x, y1 = y, z1 = z;
        while (x1 + 1 < g.n[0] && free_solid(x1 + 1, y, z)) ++x1;
        const auto row_free = [&](int yy, int zz) {
          for (int xx = x; xx <= x1; ++xx)
            if (!free_solid(xx, yy, zz)) return false;
          return true;
        };
        while (y1 + 1 < g.n[1] && row_free(y1 + 1, z)) ++y1;
        const auto slab_free = [&](int zz) {
          for (int yy = y; yy <= y1; ++yy)
            if (!row_free(yy, zz)) return false;
          return true;
        };
        while (z1 + 1 < g.n[2] && slab_free(z1 + 1)) ++z1;
        // The box's material: the most common among its surface voxels (-1: none touched).
        std::fill(votes.begin(), votes.end(), 0);
        for (int zz = z; zz <= z1; ++zz)
          for (int yy = y; yy <= y1; ++yy)
            for (int xx = x; xx <= x1; ++xx) {
              const std::size_t i = g.index(xx, yy, zz);
              taken[i] = 1;
              ++out.solid_voxels;
              if (label[i] >= 0 && static_cast<std::size_t>(label[i]) < votes.size())
                ++votes[static_cast<std::size_t>(label[i])];
            }
        const auto best = std::max_element(votes.begin(), votes.end());
        out.material.push_back(
            best == votes.end() || *best == 0 ? -1 : static_cast<int>(best - votes.begin()));
        Box b;
        b.min_m = g.origin + voxel_m * Vec3(x, y, z);
        b.max_m = g.origin + voxel_m * Vec3(x1 + 1, y1 + 1, z1 + 1);
        out.boxes.push_back(b);
      }
  return out;
}

VoxelBoxes cachedVoxelBoxes(const TriMesh& mesh, double voxel_m, bool* from_cache) {
  const std::uint64_t key = meshHash(mesh, voxel_m);
  const fs::path file = cacheFile(key);
  if (from_cache) *from_cache = false;
  if (!file.empty())
    if (auto hit = readCache(file, key, mesh.materials.size())) {
      if (from_cache) *from_cache = true;
      return *hit;
    }
  VoxelBoxes v = voxelBoxes(mesh, voxel_m);
  if (!file.empty()) writeCache(file, key, v);
  return v;
}

}  // namespace pretouch::sim
