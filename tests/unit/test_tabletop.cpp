// Table and object segmentation and PCD frames (framework/src/perception), on synthetic frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "pretouch/core/error.hpp"
#include "pretouch/perception/tabletop.hpp"
#include "synthetic_scene.hpp"

using namespace pretouch;

namespace {

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("pretouch_tabletop_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

DepthFrame twoBoxes(double noise, double table_z = 0.75) {
  test::SyntheticScene scene(table_z);
  scene.add(Box{Vec3(0.75, -0.12, table_z), Vec3(0.81, -0.06, table_z + 0.10)}, false);
  scene.add(Box{Vec3(0.78, 0.05, table_z), Vec3(0.84, 0.11, table_z + 0.15)}, false);
  return test::renderFrame(
      scene, test::lookAt(Vec3(0.3, 0.0, table_z + 0.6), Vec3(0.8, 0.0, table_z + 0.03)),
      test::kinectIntrinsics(640), noise, 21);
}

}  // namespace

TEST(Tabletop, FindsTheTableHeightOnANoisyFrame) {
  for (const double z : {0.72, 0.75, 0.81}) {
    const DepthFrame f = twoBoxes(1.5, z);  // 1.5 x the Kinect's axial noise
    const TabletopSegmentation s = segmentTabletop(f);
    ASSERT_TRUE(s.table_found);
    EXPECT_NEAR(-s.table.offset_m, z, 0.01);
    EXPECT_NEAR(s.table.height(Vec3(0.8, 0.0, z)), 0.0, 0.01);
    EXPECT_GT(s.table.normal.z(), std::cos(0.02));
    EXPECT_GT(s.table_pixels.size(), 100000u);
  }
}

TEST(Tabletop, SeparatesTwoObjects) {
  const DepthFrame f = twoBoxes(1.0);
  const TabletopSegmentation s = segmentTabletop(f);
  ASSERT_EQ(s.object_pixels.size(), 2u);
  // The taller box (y > 0) shows more pixels and comes first; every pixel is on its own side.
  for (std::size_t o = 0; o < 2; ++o)
    for (int i : s.object_pixels[o]) {
      const Vec3 w = f.world_T_camera * f.points_camera[i].cast<double>();
      ASSERT_EQ(w.y() > 0, o == 0) << "object " << o;
      ASSERT_GT(s.table.height(w), 0.009);
    }
}

TEST(Tabletop, NoTableInEmptyOrBrokenFrames) {
  DepthFrame empty;
  EXPECT_FALSE(segmentTabletop(empty).table_found);
  DepthFrame nan;
  nan.points_camera.assign(640 * 480, Vec3f::Constant(NAN));
  EXPECT_FALSE(segmentTabletop(nan).table_found);
  DepthFrame inf = nan;
  for (auto& p : inf.points_camera) p = Vec3f(INFINITY, 0, 1);
  EXPECT_FALSE(segmentTabletop(inf).table_found);
  // A wall facing the camera is not a table.
  DepthFrame wall = nan;
  wall.world_T_camera = test::lookAt(Vec3(0, 0, 1), Vec3(1, 0, 1));
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      wall.points_camera[v * 640 + u] = Vec3f((u - 320) / 525.f, (v - 240) / 525.f, 1.0f);
  EXPECT_FALSE(segmentTabletop(wall).table_found);
}

TEST(TabletopPcd, OrganisedRoundTripKeepsPixelsAndCamera) {
  const DepthFrame f = twoBoxes(1.0);
  const std::string path = tempPath("organised.pcd");
  saveDepthFramePcd(f, path);
  const DepthFrame g = loadDepthFramePcd(path, f.origin_world());
  std::filesystem::remove(path);
  ASSERT_TRUE(g.organised());
  ASSERT_EQ(g.intrinsics.width_px, 640);
  EXPECT_NEAR(g.intrinsics.fx_px, 525.0, 1.0);
  EXPECT_NEAR(g.intrinsics.cx_px, f.intrinsics.cx_px, 1.0);
  EXPECT_LT((g.world_T_camera.linear() - f.world_T_camera.linear()).norm(), 1e-3);
  std::size_t same = 0;
  for (std::size_t i = 0; i < f.points_camera.size(); ++i) {
    ASSERT_EQ(f.points_camera[i].allFinite(), g.points_camera[i].allFinite()) << "pixel " << i;
    if (f.points_camera[i].allFinite())
      same += (f.world_T_camera * f.points_camera[i].cast<double>() -
               g.world_T_camera * g.points_camera[i].cast<double>())
                  .norm() < 1e-4;
  }
  EXPECT_EQ(same, f.validCount());
  EXPECT_NEAR(-segmentTabletop(g).table.offset_m, 0.75, 0.01);
}

TEST(TabletopPcd, UnorganisedCloudIsProjectedIntoAVirtualCamera) {
  const DepthFrame f = twoBoxes(0.0);
  const std::string path = tempPath("flat.pcd");
  std::ofstream out(path);
  const auto pts = f.validPointsWorld();
  out << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << pts.size() / 7
      << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << pts.size() / 7 << "\nDATA ascii\n";
  for (std::size_t i = 0; i + 7 <= pts.size(); i += 7)
    out << pts[i].x() << " " << pts[i].y() << " " << pts[i].z() << "\n";
  out.close();
  const DepthFrame g = loadDepthFramePcd(path, f.origin_world());
  std::filesystem::remove(path);
  EXPECT_TRUE(g.organised());
  EXPECT_GT(g.validCount(), pts.size() / 7 * 8 / 10);  // few points share a pixel
  const auto s = segmentTabletop(g);
  ASSERT_TRUE(s.table_found);
  EXPECT_NEAR(-s.table.offset_m, 0.75, 0.01);
}

TEST(TabletopPcd, BadFilesGiveClearErrors) {
  auto expectError = [](const std::string& path, const std::string& needle) {
    try {
      loadDepthFramePcd(path, Vec3(0, 0, 1));
      ADD_FAILURE() << path << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectError(tempPath("missing.pcd"), "no such file");
  const std::string garbage = tempPath("garbage.pcd");
  std::ofstream(garbage) << "this is not a point cloud\n";
  expectError(garbage, "garbage.pcd:1: 'this' is not a PCD header line");
  const std::string nofields = tempPath("nofields.pcd");
  std::ofstream(nofields)
      << "VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n";
  expectError(nofields, "no x, y, z");
  const std::string allnan = tempPath("nan.pcd");
  std::ofstream(allnan)
      << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\nnan nan nan\nnan nan nan\n";
  expectError(allnan, "no finite point");
  const std::string behind = tempPath("behind.pcd");
  std::ofstream(behind)
      << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n0 0 1\n";
  expectError(behind, "centred on the sensor origin");
  // A header claiming 4 billion points in a file of 200 bytes (found by fuzz_pcd: PCL's header
  // reader allocated for them before reading any), in each of the three encodings.
  std::vector<std::string> claims;
  for (const char* data : {"ascii", "binary", "binary_compressed"}) {
    claims.push_back(tempPath(std::string("claims_") + data + ".pcd"));
    std::ofstream(claims.back())
        << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4278190080\n"
           "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4278190080\nDATA "
        << data << "\n0 0 1\n";
    expectError(claims.back(),
                "the header claims 4.27819e+09 points of 12 bytes, more than a file");
  }
  // Headers PCL's reader reads its own way (found by fuzz_pcd, each allocating for billions of
  // points): two POINTS lines (PCL took its width from the first), a keyword run into its value
  // (PCL matches keywords by prefix), a count with a tail (PCL reads the digits it begins with).
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  const std::pair<const char*, const char*> quirks[] = {
      {"POINTS 4278190080\nPOINTS 1\n", ":7: a second POINTS line in the header"},
      {"POINTS0.75 4278190080\n", ":6: 'POINTS0.75' is not a PCD header line"},
      {"WIDTH 1\nPOINTS 4278190080x\n", "POINTS value '4278190080x' is not an integer"}};
  // A binary_compressed block that says it unpacks to 1.4 GB (PCL allocated it, twice).
  claims.push_back(tempPath("unpacks.pcd"));
  {
    std::ofstream out(claims.back(), std::ios::binary);
    out << head << "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n";
    const unsigned char sizes[8] = {4, 0, 0, 0, 0x6c, 0x6f, 0x45, 0x52};
    out.write(reinterpret_cast<const char*>(sizes), 8);
    out << "abcd";
  }
  expectError(claims.back(), "the binary_compressed block says 4 bytes packed");
  for (const auto& [lines, needle] : quirks) {
    claims.push_back(tempPath("quirk" + std::to_string(claims.size()) + ".pcd"));
    std::ofstream(claims.back()) << head << lines << "DATA ascii\n0 0 1\n";
    expectError(claims.back(), needle);
  }
  // SIZE 8 1 1 and no TYPE line (found by fuzz_pcd: y and z were read as floats, 4 bytes each,
  // past the end of each 10-byte point).
  const std::string sizes = tempPath("sizes.pcd");
  {
    std::ofstream out(sizes, std::ios::binary);
    out << "VERSION 0.7\nFIELDS x y z\nSIZE 8 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
           "POINTS 2\nDATA binary\n";
    out << std::string(20, '\0');
  }
  expectError(sizes, "field 'y' spans 1 byte(s) of each point, too few for its TYPE");
  for (const auto& p : {garbage, nofields, allnan, behind, sizes}) std::filesystem::remove(p);
  for (const auto& p : claims) std::filesystem::remove(p);
}

namespace {

std::string pcdHeader(const std::string& size, const std::string& type, std::size_t points,
                      const std::string& data) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE " + size + "\nTYPE " + type + "\nCOUNT 1 1 1\nWIDTH " +
         std::to_string(points) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(points) + "\nDATA " + data + "\n";
}

// A small table top in front of a sensor at (0, 0, 1.5): `n` points of a 0.6 m grid at z 0.75.
std::vector<Vec3> tableTop(int side) {
  std::vector<Vec3> pts;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      pts.emplace_back(0.5 + 0.6 * i / side, -0.3 + 0.6 * j / side, 0.75);
  return pts;
}

PcdLoadReport load(const std::string& path) {
  PcdLoadReport r;
  loadDepthFramePcd(path, Vec3(0, 0, 1.5), &r);
  return r;
}

std::string errorOf(const std::string& path) {
  try {
    loadDepthFramePcd(path, Vec3(0, 0, 1.5));
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(TabletopPcd, Float64FieldsAreReadInAsciiAndBinary) {
  const auto pts = tableTop(20);
  const std::string ascii = tempPath("f64_ascii.pcd"), binary = tempPath("f64_binary.pcd");
  {
    std::ofstream a(ascii);
    a << pcdHeader("8 8 8", "F F F", pts.size(), "ascii");
    a.precision(17);
    for (const auto& p : pts) a << p.x() << " " << p.y() << " " << p.z() << "\n";
    std::ofstream b(binary, std::ios::binary);
    b << pcdHeader("8 8 8", "F F F", pts.size(), "binary");
    for (const auto& p : pts) b.write(reinterpret_cast<const char*>(p.data()), 24);
  }
  for (const auto& path : {ascii, binary}) {
    const PcdLoadReport r = load(path);
    EXPECT_EQ(r.points_in_file, pts.size()) << path;
    EXPECT_EQ(r.used + r.behind_nearer_point, pts.size()) << r.summary(path);
    EXPECT_GT(r.used, pts.size() * 9 / 10) << r.summary(path);
    std::filesystem::remove(path);
  }
}

TEST(TabletopPcd, BinaryCompressedIsRead) {
  // PCL's binary_compressed: sizes, then LZF data of the fields one after another (all x, then
  // all y, then all z). LZF literal runs (a control byte below 32: that many bytes + 1) are a
  // valid LZF stream.
  const auto pts = tableTop(10);
  std::string raw;
  for (int a = 0; a < 3; ++a)
    for (const auto& p : pts) {
      const float v = static_cast<float>(p[a]);
      raw.append(reinterpret_cast<const char*>(&v), 4);
    }
  std::string lzf;
  for (std::size_t i = 0; i < raw.size(); i += 32) {
    const std::size_t run = std::min<std::size_t>(32, raw.size() - i);
    lzf.push_back(static_cast<char>(run - 1));
    lzf.append(raw, i, run);
  }
  const std::string path = tempPath("compressed.pcd");
  {
    std::ofstream out(path, std::ios::binary);
    out << pcdHeader("4 4 4", "F F F", pts.size(), "binary_compressed");
    const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(lzf.size()),
                                    static_cast<std::uint32_t>(raw.size())};
    out.write(reinterpret_cast<const char*>(sizes), 8);
    out << lzf;
  }
  const PcdLoadReport r = load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.points_in_file, pts.size());
  EXPECT_EQ(r.used, pts.size()) << r.summary(path);
}

TEST(TabletopPcd, AsciiWordsAndIntegerCoordinatesAreRefusedWithTheLine) {
  const std::string words = tempPath("words.pcd");
  std::ofstream(words) << pcdHeader("4 4 4", "F F F", 3, "ascii")
                       << "0.5 0 0.75\n0.6 zero 0.75\n0.7 0 0.75 0\n";
  EXPECT_NE(errorOf(words).find("words.pcd:12:5: expected a number, got 'zero'"), std::string::npos)
      << errorOf(words);
  const std::string shortline = tempPath("short.pcd");
  std::ofstream(shortline) << pcdHeader("4 4 4", "F F F", 2, "ascii") << "0.5 0 0.75\n0.6 0\n";
  EXPECT_NE(errorOf(shortline).find("short.pcd:12: expected 3 numbers"), std::string::npos)
      << errorOf(shortline);
  const std::string ints = tempPath("ints.pcd");
  std::ofstream(ints) << pcdHeader("4 4 4", "I I I", 1, "ascii") << "1 0 0\n";
  EXPECT_NE(errorOf(ints).find("field 'x' has TYPE/SIZE I 4"), std::string::npos) << errorOf(ints);
  for (const auto& p : {words, shortline, ints}) std::filesystem::remove(p);
}

TEST(TabletopPcd, AnUnorganisedCloudSaysHowManyPointsItUsedAndWhyItDroppedTheRest) {
  // 40000 points on a 0.6 m square, and two more: one behind the sensor and one NaN. The
  // virtual camera's pixels are fewer than the points: most share a pixel with a nearer one.
  auto pts = tableTop(200);
  pts.emplace_back(-0.5, 0.0, 1.6);  // behind the sensor, which looks forward and down
  pts.emplace_back(NAN, 0.0, 0.75);  // no return
  const std::string path = tempPath("dense.pcd");
  {
    std::ofstream b(path, std::ios::binary);
    b << pcdHeader("4 4 4", "F F F", pts.size(), "binary");
    for (const auto& p : pts) {
      const Eigen::Vector3f f = p.cast<float>();
      b.write(reinterpret_cast<const char*>(f.data()), 12);
    }
  }
  const PcdLoadReport r = load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.points_in_file, pts.size());
  EXPECT_FALSE(r.organised);
  EXPECT_EQ(r.non_finite, 1u);
  EXPECT_EQ(r.behind_sensor, 1u);
  EXPECT_GT(r.behind_nearer_point, 0u);
  EXPECT_EQ(r.used + r.non_finite + r.behind_sensor + r.outside_view + r.behind_nearer_point,
            r.points_in_file);
  const std::string s = r.summary("dense.pcd");
  EXPECT_NE(s.find("40002 points in dense.pcd: " + std::to_string(r.used) + " used"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("1 non-finite, 1 behind the sensor origin"), std::string::npos) << s;
  EXPECT_NE(s.find("behind a nearer point in the same virtual pixel"), std::string::npos) << s;
}
