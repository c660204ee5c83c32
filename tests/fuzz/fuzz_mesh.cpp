// Any bytes given to the simulator's mesh readers (OBJ + MTL, STL ascii and binary, PLY, OFF:
// object files name meshes that other tools exported) must end in a mesh whose every vertex a
// face uses is finite and of tabletop size, or in a pretouch::Error naming the file; any other
// exception or a crash is a bug. The first byte picks the format; the rest is the file.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"

using namespace pretouch;
using namespace pretouch::sim;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kExt[] = {".obj", ".stl", ".ply", ".off", ".mtl"};
  const std::string dir = "/tmp/fuzz_mesh_" + std::to_string(getpid());
  static const bool made = (std::system(("mkdir -p " + dir).c_str()), true);
  (void)made;
  const unsigned pick = data[0] % 5;
  // ".mtl": the rest is a material library that a fixed OBJ names.
  const std::string file = dir + "/m" + (pick == 4 ? ".obj" : kExt[pick]);
  if (pick == 4) {
    std::ofstream(dir + "/m.mtl", std::ios::binary)
        .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    std::ofstream(file) << "mtllib m.mtl\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nusemtl a\nf 1 2 3\n";
  } else {
    std::ofstream(file, std::ios::binary)
        .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    MeshImportOptions o;
    const TriMesh m = importMesh(file, o);
    if (m.triangles.empty() || m.triangle_material.size() != m.triangles.size()) std::abort();
    for (const auto& t : m.triangles)
      for (int i : t) {
        if (i < 0 || static_cast<std::size_t>(i) >= m.vertices.size()) std::abort();
        const Vec3& v = m.vertices[static_cast<std::size_t>(i)];
        // The origin shift may move a vertex by up to the limit again.
        if (!v.allFinite() || v.cwiseAbs().maxCoeff() > 2 * kMaxObjectCoordinate_m) std::abort();
      }
  } catch (const Error& e) {
    if (std::string(e.what()).find(dir) == std::string::npos) std::abort();  // names the file
  }
  return 0;
}
