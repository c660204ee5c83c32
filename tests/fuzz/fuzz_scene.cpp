// Any text given as an object or scene file (YAML that people write by hand) must load or end
// in a pretouch::Error naming the file; any other exception or a crash is a bug. The first byte
// picks object (even) or scene (odd). A scene's `../objects/NAME.yaml` finds the shipped objects.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"
#include "scene.hpp"

using namespace pretouch;
using namespace pretouch::sim;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const fs::path root = [] {
    const fs::path r = "/tmp/fuzz_scene_" + std::to_string(getpid());
    fs::create_directories(r / "scenes");
    fs::copy(fs::path(PRETOUCH_SOURCE_DIR) / "configs" / "objects", r / "objects",
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    return r;
  }();
  const bool scene = data[0] & 1u;
  const std::string file = (root / "scenes" / (scene ? "s.yaml" : "o.yaml")).string();
  std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  try {
    if (scene) {
      const Scene s = loadScene(file);
      if (s.objects.empty()) std::abort();
      (void)s.samplePoses(7);
    } else {
      const ObjectModel m = loadObjectModel(file);
      if (m.bodies.empty()) std::abort();
    }
  } catch (const Error& e) {
    if (std::string(e.what()).find(root.string()) == std::string::npos &&
        std::string(e.what()).find("s.yaml") == std::string::npos &&
        std::string(e.what()).find("o.yaml") == std::string::npos)
      std::abort();  // names the file
  }
  return 0;
}
