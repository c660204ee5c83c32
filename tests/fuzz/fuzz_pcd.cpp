// Any bytes given to the PCD reader (`perceive --cloud` reads clouds that other programs wrote:
// ascii, binary and binary_compressed) must end in a depth frame whose report adds up, or in a
// pretouch::Error naming the file; any other exception or a crash is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "pretouch/core/error.hpp"
#include "pretouch/perception/tabletop.hpp"

using namespace pretouch;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The reader takes a path: one file per process, rewritten for each input.
  static const std::string path = "/tmp/fuzz_pcd_" + std::to_string(getpid()) + ".pcd";
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  try {
    PcdLoadReport r;
    const DepthFrame f = loadDepthFramePcd(path, Vec3(0, 0, 1.5), &r);
    if (r.used + r.non_finite + r.behind_sensor + r.outside_view + r.behind_nearer_point !=
            r.points_in_file ||
        f.validCount() != r.used)
      std::abort();
  } catch (const Error& e) {
    if (std::string(e.what()).find(path) == std::string::npos) std::abort();  // names the file
  }
  return 0;
}
