// Object and scene files: OBJ+MTL transparency, mesh import options, the shipped configs, and
// clear errors (file and line) for malformed input. Also the real Sweet Home 3D meshes, extracted
// from Debian's sweethome3d-furniture at test time when it is installed.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include "object_model.hpp"
#include "scene.hpp"
#include "sim_world.hpp"
#include "test_util.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::errorOf;
using pretouch::sim::test::sourceConfig;
using pretouch::sim::test::TempDir;

namespace {

// A unit quad of glass (d 0.25), a triangle of opaque plastic and one of frosted film given by
// Tr only (opacity 1 - 0.8 = 0.2), Y up.
const char* kMtl =
    "# test library\n"
    "newmtl glass\nKd 0.6 0.6 0.6\nd 0.25\n\n"
    "newmtl plastic\nKd 0.1 0.1 0.1\nd 1.0\n\n"
    "newmtl film\nTr 0.8\n";
const char* kObj =
    "# test\nmtllib parts.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nvt 0 0\nvn 0 0 1\n"
    "o quad\nusemtl glass\nf 1/1/1 2/1/1 3/1/1 4/1/1\n"
    "usemtl plastic\nf -4 -3 -1\n"
    "g film\nusemtl film\nf 1//1 3//1 4//1\n";

int countTransparent(const TriMesh& m) {
  int n = 0;
  for (int id : m.triangle_material) n += m.materials[static_cast<std::size_t>(id)].transparent;
  return n;
}

}  // namespace

TEST(ObjMtl, OpacityBelowTheThresholdMakesAPartTransparent) {
  TempDir dir;
  dir.write("parts.mtl", kMtl);
  const std::string obj = dir.write("parts.obj", kObj);
  MeshImportOptions o;
  o.origin = "as_is";
  const TriMesh m = importMesh(obj, o);
  ASSERT_EQ(m.size(), 4u);  // the quad fans into two triangles
  auto material = [&](std::size_t t) {
    return m.materials[static_cast<std::size_t>(m.triangle_material[t])];
  };
  EXPECT_EQ(material(0).name, "glass");
  EXPECT_TRUE(material(0).transparent);
  EXPECT_TRUE(material(1).transparent);
  EXPECT_EQ(material(2).name, "plastic");
  EXPECT_FALSE(material(2).transparent);
  EXPECT_EQ(material(3).name, "film");
  EXPECT_TRUE(material(3).transparent);  // from Tr
  // A stricter threshold keeps the film (opacity 0.2) and drops glass (0.25) from transparent.
  o.transparent_below_opacity = 0.22;
  const TriMesh strict = importMesh(obj, o);
  EXPECT_EQ(countTransparent(strict), 1);
}

TEST(ObjMtl, ScaleUpAxisAndOrigin) {
  TempDir dir;
  dir.write("parts.mtl", kMtl);
  const std::string obj = dir.write("parts.obj", kObj);
  MeshImportOptions o;
  o.up_axis = "y";
  o.scale[0] = o.scale[1] = o.scale[2] = 0.01;  // centimetres
  o.origin = "bottom_centre";
  const Box b = importMesh(obj, o).bounds();
  // File y (0 .. 2 cm) becomes height; file x stays x; centred on the footprint, base at z = 0.
  EXPECT_NEAR(b.min_m.z(), 0.0, 1e-12);
  EXPECT_NEAR(b.max_m.z(), 0.02, 1e-12);
  EXPECT_NEAR(b.min_m.x(), -0.005, 1e-12);
  EXPECT_NEAR(b.max_m.x(), 0.005, 1e-12);
  EXPECT_NEAR(b.size().y(), 0.0, 1e-12);
}

TEST(ObjMtl, ObjectFileWithAMeshPartMapsMaterials) {
  TempDir dir;
  dir.write("mesh/parts.mtl", kMtl);
  dir.write("mesh/parts.obj", kObj);
  const std::string yaml =
      dir.write("thing.yaml",
                "name: thing\n"
                "materials:\n  steel: {conductive: true, relative_permittivity: 1.0}\n"
                "parts:\n  - type: mesh\n    file: mesh/parts.obj\n    up_axis: y\n"
                "    materials: {plastic: steel}\n");
  const ObjectModel m = loadObjectModel(yaml);
  EXPECT_EQ(m.name, "thing");
  EXPECT_FALSE(m.closed);  // a quad and two triangles enclose nothing
  bool steel = false;
  for (const auto& mat : m.mesh.materials)
    steel = steel || (mat.name == "plastic" && mat.conductive);
  EXPECT_TRUE(steel);
  EXPECT_EQ(countTransparent(m.mesh), 3);
}

TEST(MalformedMeshes, FailWithFileAndLine) {
  TempDir dir;
  dir.write("parts.mtl", kMtl);
  MeshImportOptions o;
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.write(name, text);
    return errorOf([&] { importMesh(path, o); });
  };
  std::string e = err("bad_number.obj", "v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n");
  EXPECT_NE(e.find("bad_number.obj:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("'x'"), std::string::npos) << e;
  e = err("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n\nf 1 2 7\n");
  EXPECT_NE(e.find("bad_index.obj:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("vertex 7"), std::string::npos) << e;
  e = err("short_face.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n");
  EXPECT_NE(e.find("short_face.obj:3:"), std::string::npos) << e;
  e = err("no_material.obj",
          "mtllib parts.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl rubber\nf 1 2 3\n");
  EXPECT_NE(e.find("no_material.obj:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("rubber"), std::string::npos) << e;
  e = err("no_mtl.obj", "mtllib missing.mtl\nv 0 0 0\n");
  EXPECT_NE(e.find("no_mtl.obj:1:"), std::string::npos) << e;
  EXPECT_NE(e.find("missing.mtl"), std::string::npos) << e;
  dir.write("bad.mtl", "newmtl a\nd 0.5\nnewmtl b\nd 1.7\n");
  e = err("bad_mtl.obj", "mtllib bad.mtl\n");
  EXPECT_NE(e.find("bad.mtl:4:"), std::string::npos) << e;
  e = err("empty.obj", "# nothing\nv 0 0 0\n");
  EXPECT_NE(e.find("no faces"), std::string::npos) << e;
  e = err("unknown.dae", "<xml/>");
  EXPECT_NE(e.find("unsupported extension"), std::string::npos) << e;
  e = errorOf([&] { importMesh((dir.path / "absent.obj").string(), o); });
  EXPECT_NE(e.find("absent.obj"), std::string::npos) << e;
}

TEST(PolygonSoup, StlAndOffLoadAndTruncatedFilesFail) {
  TempDir dir;
  const std::string off = dir.write(
      "tet.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  MeshImportOptions o;
  o.origin = "as_is";
  const TriMesh tet = importMesh(off, o);
  EXPECT_EQ(tet.size(), 4u);
  EXPECT_TRUE(tet.closed());
  const std::string stl = dir.write(
      "tri.stl",
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
      "endloop\nendfacet\nendsolid t\n");
  EXPECT_EQ(importMesh(stl, o).size(), 1u);
  const std::string bad = dir.write("cut.off", "OFF\n4 4 0\n0 0 0\n1 0\n");
  const std::string e = errorOf([&] { importMesh(bad, o); });
  EXPECT_NE(e.find("cut.off"), std::string::npos) << e;
}

namespace {
// A binary STL of one facet with the given vertex coordinates (9 floats, little-endian as x86).
std::string binaryStl(const std::array<float, 9>& v) {
  std::string b(80, ' ');
  const std::uint32_t n = 1;
  b.append(reinterpret_cast<const char*>(&n), 4);
  const float normal[3] = {0, 0, 1};
  b.append(reinterpret_cast<const char*>(normal), 12);
  b.append(reinterpret_cast<const char*>(v.data()), 36);
  b.append(2, '\0');
  return b;
}
}  // namespace

TEST(MalformedMeshes, NonFiniteAbsurdAndDegenerateGeometryIsRefusedNamingTheElement) {
  TempDir dir;
  MeshImportOptions o;
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.write(name, text);
    return errorOf([&] { importMesh(path, o); });
  };
  std::string e = err("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
  EXPECT_NE(e.find("inf.obj:3: vertex 3 has a coordinate that is not finite"), std::string::npos)
      << e;
  // 1e39 is a finite double, but no tabletop object reaches that far.
  e = err("huge.obj", "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NE(e.find("huge.obj': face 1, vertex 2"), std::string::npos) << e;
  EXPECT_NE(e.find("more than 10 m"), std::string::npos) << e;
  // A mesh in millimetres read as metres: fine at scale 0.001, refused at scale 1.
  const std::string mm =
      "v 0 0 0\nv 80 0 0\nv 0 80 0\nv 0 0 80\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  o.scale[0] = o.scale[1] = o.scale[2] = 0.001;
  EXPECT_NO_THROW(importMesh(dir.write("mm.obj", mm), o));
  o.scale[0] = o.scale[1] = o.scale[2] = 1.0;
  e = err("mm.obj", mm);
  EXPECT_NE(e.find("mm.obj': face 1, vertex 3 (0, 80, 0) lies more than 10 m"), std::string::npos)
      << e;
  o.scale[0] = o.scale[1] = o.scale[2] = 200.0;
  e = err("big.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n");
  EXPECT_NE(e.find("after scale [200, 200, 200]"), std::string::npos) << e;
  o.scale[0] = o.scale[1] = o.scale[2] = 1.0;
  e = err("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n");
  EXPECT_NE(e.find("flat.obj': all of its 2 triangles have zero area"), std::string::npos) << e;
  e = err("flat.off", "OFF\n3 1 0\n0 0 0\n0 0 0\n0 0 0\n3 0 1 2\n");
  EXPECT_NE(e.find("flat.off': all of its 1 triangles have zero area"), std::string::npos) << e;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  e = err("nan.stl", binaryStl({0, 0, 0, 1, 0, 0, 0, nan, 0}));
  EXPECT_NE(e.find("nan.stl': binary STL facet 1, corner 3 (0, nan, 0)"), std::string::npos) << e;
  EXPECT_NE(e.find("is not a finite coordinate"), std::string::npos) << e;
  e = err("inf.stl", binaryStl({0, 0, 0, 1, 0, 0, 0, 0, std::numeric_limits<float>::infinity()}));
  EXPECT_NE(e.find("is not a finite coordinate"), std::string::npos) << e;
  // A header CGAL's PLY reader would crash on (found by fuzz_mesh): a property before any element.
  e = err("early_property.ply",
          "ply\nformat ascii 1.0\nproperty float x\nelement vertex 3\nend_header\n");
  EXPECT_NE(e.find("early_property.ply:3: a PLY 'property' before any 'element'"),
            std::string::npos)
      << e;
  e = err("no_end.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");
  EXPECT_NE(e.find("no_end.ply: the PLY header has no end_header line"), std::string::npos) << e;
  // CGAL reads x, y and z of every vertex element as floating point (found by fuzz_mesh: a
  // first 'vertex' element with an int32 y, a second one with floats).
  const std::string ply = "ply\nformat ascii 1.0\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  e = err("int_y.ply", ply + "element vertex 1\nproperty float x\nproperty int32 y\n" +
                           "property float z\nend_header\n");
  EXPECT_NE(e.find("int_y.ply:5: the PLY 'vertex' element needs float or double"),
            std::string::npos)
      << e;
  // An element of 10^11 rows in a file of a few hundred bytes (found by fuzz_mesh: CGAL stepped
  // through every row of an element that declared no properties), and no vertex element at all.
  e = err("rows.ply", ply + "element vertex 99999999999\n" + xyz + "end_header\n0 0 0\n");
  EXPECT_NE(e.find("rows.ply:3: PLY element 'vertex' counts 99999999999 rows in a file of"),
            std::string::npos)
      << e;
  e = err("no_vertex.ply", ply + "element face 1\nproperty list uchar int vertex_indices\n" +
                               "end_header\n3 0 1 2\n");
  EXPECT_NE(e.find("no_vertex.ply:5: the PLY header declares no 'vertex' element"),
            std::string::npos)
      << e;
  e = err("twice.ply", ply + "element vertex 1\n" + xyz + "element vertex 1\n" + xyz);
  EXPECT_NE(e.find("twice.ply:7: a second PLY element named 'vertex'"), std::string::npos) << e;
  e = err("twice_x.ply", ply + "element vertex 1\nproperty int x\n" + xyz);
  EXPECT_NE(e.find("twice_x.ply:5: a second PLY property named 'x' on element 'vertex'"),
            std::string::npos)
      << e;
  // The same facet with finite corners loads.
  EXPECT_NO_THROW(importMesh(dir.write("ok.stl", binaryStl({0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0})), o));
}

TEST(MalformedMeshes, CountsBeyondTheFileAreRefusedBeforeAnythingIsAllocated) {
  TempDir dir;
  MeshImportOptions o;
  o.origin = "as_is";
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.write(name, text);
    return errorOf([&] { importMesh(path, o); });
  };
  // A face claiming 10^16 corners (found by fuzz_mesh), an OFF header claiming 10^8 vertices (2.4
  // GB of points).
  std::string e = err("corners.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n9999999999999999 0 1 2\n");
  EXPECT_NE(e.find("corners.off' gives a count of"), std::string::npos) << e;
  EXPECT_NE(e.find("the file is corrupt"), std::string::npos) << e;
  e = err("vertices.off", "OFF\n100000000 1 0\n0 0 0\n");
  EXPECT_NE(e.find("vertices.off' gives a count of 100000000 "), std::string::npos) << e;
  // A PLY list counted by a signed int: -1 would be sized as 2^64 - 1.
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n";
  e = err("minus.ply", head + "-1 0 1 2\n");
  EXPECT_NE(e.find("minus.ply': a PLY list in row 1 of element 2 has a count of -1"),
            std::string::npos)
      << e;
  // The same list with an honest count loads.
  EXPECT_EQ(importMesh(dir.write("int_list.ply", head + "3 0 1 2\n"), o).size(), 1u);
  // And so does a binary one, big-endian, whose list the walk has to read to reach the end.
  std::string bin =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list int int vertex_indices\nend_header\n";
  auto be32 = [&](std::uint32_t u) {
    for (int s = 24; s >= 0; s -= 8) bin.push_back(static_cast<char>((u >> s) & 0xff));
  };
  const float xyz[9] = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0};
  for (float f : xyz) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    be32(u);
  }
  for (std::uint32_t i : {3u, 0u, 1u, 2u}) be32(i);
  EXPECT_EQ(importMesh(dir.write("int_list_be.ply", bin), o).size(), 1u);
  bin.resize(bin.size() - 16);
  be32(0xffffffffu);  // -1
  e = err("minus_be.ply", bin);
  EXPECT_NE(e.find("has a count of -1"), std::string::npos) << e;
}

TEST(ShippedConfigs, ScenesLoadWithAHeadCameraLookingAtTheTable) {
  for (const char* name :
       {"coffee_press", "press_jug", "juice_bottle", "box", "mug", "clear_tumbler"}) {
    SCOPED_TRACE(name);
    const Scene s = loadScene(sourceConfig(std::string("scenes/") + name + ".yaml"));
    ASSERT_EQ(s.objects.size(), 1u);
    const Vec3 eye = s.world_T_camera.translation();
    EXPECT_GE(eye.z(), 1.2);
    EXPECT_LE(eye.z(), 1.5);
    const double behind = s.objects[0].nominal.x_m - eye.x();
    EXPECT_GE(behind, 0.5);
    EXPECT_LE(behind, 1.0);
    // Optical frame: z forward and down towards the table, x to the robot's right, y down.
    const Eigen::Matrix3d r = s.world_T_camera.linear();
    EXPECT_LT(r.col(2).z(), -0.3);
    EXPECT_GT(r.col(2).x(), 0.5);
    EXPECT_LT(r.col(0).y(), -0.99);
    EXPECT_LT(r.col(1).z(), 0.0);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-9);
    // The object is in view: the optical axis passes near it.
    const Vec3 obj(s.objects[0].nominal.x_m, s.objects[0].nominal.y_m, s.table.height_m);
    const Vec3 to = (obj - eye).normalized();
    EXPECT_GT(to.dot(r.col(2)), std::cos(0.2));
  }
}

TEST(ShippedConfigs, TrialPosesAreDeterministicAndInRange) {
  const Scene s = loadScene(sourceConfig("scenes/juice_bottle.yaml"));
  const auto a = s.samplePoses(5), b = s.samplePoses(5), c = s.samplePoses(6);
  EXPECT_EQ(a[0].x_m, b[0].x_m);
  EXPECT_EQ(a[0].yaw_rad, b[0].yaw_rad);
  EXPECT_NE(a[0].x_m, c[0].x_m);
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const TablePose p = s.samplePoses(seed)[0];
    EXPECT_GE(p.x_m, s.objects[0].nominal.x_m + s.objects[0].x_range_m[0]);
    EXPECT_LE(p.x_m, s.objects[0].nominal.x_m + s.objects[0].x_range_m[1]);
    EXPECT_GE(p.y_m, s.objects[0].nominal.y_m + s.objects[0].y_range_m[0]);
    EXPECT_LE(p.y_m, s.objects[0].nominal.y_m + s.objects[0].y_range_m[1]);
  }
}

TEST(MalformedScenes, FailWithFileLineAndKey) {
  TempDir dir;
  const std::string box = sourceConfig("objects/box.yaml");
  const std::string good_camera = "camera: {position_m: [0.1, 0, 1.4], look_at_m: [0.7, 0, 0.8]}\n";
  const std::string good_table =
      "table: {height_m: 0.75, min_xy_m: [0.3, -0.5], max_xy_m: [1.1, 0.5]}\n";
  const std::string good_objects = "objects:\n  - model: " + box + "\n    pose: {x_m: 0.7}\n";
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.write(name, text);
    return errorOf([&] { loadScene(path); });
  };
  // A misspelt key, on line 2, with a suggestion.
  std::string e =
      err("typo.yaml", "seed: 1\ntabel: {height_m: 0.75}\n" + good_camera + good_objects);
  EXPECT_NE(e.find("typo.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'table'"), std::string::npos) << e;
  e = err("number.yaml",
          good_camera + "table: {height_m: tall, min_xy_m: [0.3, -0.5], max_xy_m: [1.1, 0.5]}\n" +
              good_objects);
  EXPECT_NE(e.find("number.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("table.height_m"), std::string::npos) << e;
  e = err("no_camera.yaml", good_table + good_objects);
  EXPECT_NE(e.find("no_camera.yaml:1:"), std::string::npos) << e;
  EXPECT_NE(e.find("camera"), std::string::npos) << e;
  e = err("off_table.yaml",
          good_table + good_camera + "objects:\n  - model: " + box + "\n    pose: {x_m: 1.2}\n");
  EXPECT_NE(e.find("off_table.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("off the table"), std::string::npos) << e;
  e = err("syntax.yaml", "table: {height_m: 0.75\ncamera: [\n");
  EXPECT_NE(e.find("syntax.yaml"), std::string::npos) << e;
  e = err("range.yaml",
          good_table + good_camera + good_objects + "    sample: {x_m: [0.02, -0.02]}\n");
  EXPECT_NE(e.find("range.yaml:6:"), std::string::npos) << e;
  // A bad object file: the error names the scene line and the object file's own line.
  const std::string bad_object =
      dir.write("bad_object.yaml",
                "name: bad\nmaterials: {m: {}}\nparts:\n  - type: lathe\n    profile:\n"
                "      - {z_m: 0.1, r_m: 0.02, material: m}\n"
                "      - {z_m: 0.0, r_m: 0.02}\n");
  e = err("bad_model.yaml", good_table + good_camera + "objects:\n  - model: bad_object.yaml\n");
  EXPECT_NE(e.find("bad_model.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("bad_object.yaml:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("downwards"), std::string::npos) << e;
  const std::string unknown_mat =
      dir.write("unknown_mat.yaml",
                "materials: {glass: {transparent: true}}\n"
                "parts:\n  - {type: box, size_m: [0.1, 0.1, 0.1], material: glas}\n");
  e = errorOf([&] { loadObjectModel(unknown_mat); });
  EXPECT_NE(e.find("unknown_mat.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'glass'"), std::string::npos) << e;
}

TEST(SceneFootprints, AreExactOverTheSampledPosesAndYaws) {
  // A 0.4 x 0.2 rectangle's corners (+-0.2, +-0.1), as one quad.
  TriMesh m;
  m.vertices = {{-0.2, -0.1, 0}, {0.2, -0.1, 0}, {0.2, 0.1, 0}, {-0.2, 0.1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  Footprint f = footprintOver(m, {1.0, 1.0}, {0.0, 0.0}, {0.0, 0.0});
  EXPECT_NEAR(f.min_xy_m.x(), 0.8, 1e-12);
  EXPECT_NEAR(f.max_xy_m.x(), 1.2, 1e-12);
  EXPECT_NEAR(f.max_xy_m.y(), 0.1, 1e-12);
  // A quarter turn: the long side along y.
  f = footprintOver(m, {1.0, 1.0}, {0.0, 0.0}, {M_PI / 2, M_PI / 2});
  EXPECT_NEAR(f.max_xy_m.x(), 1.1, 1e-12);
  EXPECT_NEAR(f.max_xy_m.y(), 0.2, 1e-12);
  // Yaw over [0, pi/2] passes the diagonal (radius hypot(0.2, 0.1)) on the way; x and y ranges
  // add their ends.
  f = footprintOver(m, {1.0, 1.5}, {-0.1, 0.1}, {0.0, M_PI / 2});
  const double r = std::hypot(0.2, 0.1);
  EXPECT_NEAR(f.max_xy_m.x(), 1.5 + r, 1e-12);
  EXPECT_NEAR(f.min_xy_m.x(), 1.0 - r, 1e-12);
  EXPECT_NEAR(f.max_xy_m.y(), 0.1 + r, 1e-12);
}

TEST(MalformedScenes, AnObjectLargerThanOrHangingOffTheTableIsRefused) {
  TempDir dir;
  const std::string camera = "camera: {position_m: [0.1, 0, 1.4], look_at_m: [0.7, 0, 0.8]}\n";
  const std::string table =
      "table: {height_m: 0.75, min_xy_m: [0.3, -0.5], max_xy_m: [1.1, 0.5]}\n";
  auto object = [&](const std::string& name, double x_m, double y_m) {
    return dir.write(name, "materials: {m: {}}\nparts:\n  - {type: box, size_m: [" +
                               std::to_string(x_m) + ", " + std::to_string(y_m) +
                               ", 0.1], material: m}\n");
  };
  auto err = [&](const std::string& name, const std::string& model, const std::string& place) {
    const std::string path =
        dir.write(name, table + camera + "objects:\n  - model: " + model + "\n" + place);
    return errorOf([&] { loadScene(path); });
  };
  const std::string wide = object("wide.yaml", 1.2, 0.1);  // the table is 0.8 m deep (x)
  std::string e = err("wide_scene.yaml", wide, "    pose: {x_m: 0.7}\n");
  EXPECT_NE(e.find("wide_scene.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("larger than the table: its footprint spans x [0.1, 1.3] m"), std::string::npos)
      << e;
  // Its centre at 1.05 is on the table (< 1.1); half of its 0.2 m overhangs the edge.
  const std::string cube = object("cube.yaml", 0.2, 0.2);
  e = err("edge.yaml", cube, "    pose: {x_m: 1.05}\n");
  EXPECT_NE(e.find("edge.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("reach off the table: its footprint spans x [0.95, 1.15] m"), std::string::npos)
      << e;
  // On the table at yaw 0, over the edge once turned by 45 degrees (the diagonal is 0.141 m).
  EXPECT_NO_THROW(loadScene(dir.write(
      "fits.yaml", table + camera + "objects:\n  - model: " + cube + "\n    pose: {x_m: 0.99}\n")));
  e = err("turned.yaml", cube, "    pose: {x_m: 0.99}\n    sample: {yaw_rad: [0, 0.8]}\n");
  EXPECT_NE(e.find("turned.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("reach off the table"), std::string::npos) << e;
}

TEST(SceneFootprints, AnObjectThatCanLeaveTheWorkspaceIsNamedInAWarning) {
  const Scene s = loadScene(sourceConfig("scenes/box.yaml"));
  Box ws{Vec3(0.30, -0.40, 0.60), Vec3(1.10, 0.40, 1.10)};  // configs/default.yaml's
  EXPECT_TRUE(workspaceWarnings(s, ws).empty());
  ws.max_m.x() = 0.70;  // the box stands at x 0.68 +- 0.03 and is 0.06 x 0.08 m
  auto w = workspaceWarnings(s, ws);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("box.yaml: objects[0] ('box') can lie outside the config's workspace: it "
                      "spans x [0.6"),
            std::string::npos)
      << w[0];
  ws.max_m.x() = 1.10, ws.max_m.z() = 0.80;  // lower than the box's top (0.75 + 0.12)
  w = workspaceWarnings(s, ws);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("spans z [0.75, 0.87] m"), std::string::npos) << w[0];
  EXPECT_TRUE(workspaceWarnings(s, Box{}).empty()) << "no workspace, no crop, no warning";
}

TEST(ObjectBodies, PartsAndBandsNameTheirBodies) {
  TempDir dir;
  const std::string file = dir.write(
      "pot.yaml",
      "name: pot\nmaterials: {steel: {conductive: true}}\n"
      "bodies:\n  lid: {detaches: true, when_lifted: lifts off}\n  knob: {detaches: true}\n"
      "  label: {}\n"
      "parts:\n"
      "  - type: lathe\n    profile:\n"
      "      - {z_m: 0.00, r_m: 0.05, material: steel}\n"
      "      - {z_m: 0.10, r_m: 0.05, material: steel, body: lid}\n"
      "      - {z_m: 0.11, r_m: 0.00}\n"
      "  - {type: cylinder, radius_m: 0.01, height_m: 0.02, material: steel, body: knob,\n"
      "     offset_m: [0, 0, 0.105]}\n"
      "  - {type: box, size_m: [0.01, 0.01, 0.01], material: steel, body: label,\n"
      "     offset_m: [0.05, 0, 0.05]}\n");
  const ObjectModel m = loadObjectModel(file);
  ASSERT_EQ(m.bodies.size(), 4u);
  EXPECT_EQ(m.bodies[0].name, "pot");
  EXPECT_FALSE(m.bodies[0].detaches);
  EXPECT_EQ(m.bodies[1].when_lifted, "lifts off");
  EXPECT_EQ(m.bodies[2].when_lifted, "comes away from the rest");  // the default phrase
  EXPECT_FALSE(m.bodies[3].detaches);
  // Side triangles below z 0.1 are the pot's, the cone above (and its apex) the lid's, the
  // cylinder the knob's; each part is a part of its own.
  std::array<int, 4> per_body{0, 0, 0, 0};
  for (std::size_t t = 0; t < m.mesh.size(); ++t) {
    const auto o = m.mesh.owner(t);
    ++per_body[static_cast<std::size_t>(o.body)];
    double z = 0;
    for (int i : m.mesh.triangles[t]) z += m.mesh.vertices[static_cast<std::size_t>(i)].z() / 3;
    const int expected = o.part == 0 ? (z < 0.1 ? 0 : 1) : o.part + 1;
    EXPECT_EQ(o.body, expected) << "triangle " << t << " of part " << o.part << " at z " << z;
  }
  for (int n : per_body) EXPECT_GT(n, 0);
  EXPECT_TRUE(m.closed);
}

TEST(ObjectBodies, BadBodiesFailWithFileAndLine) {
  TempDir dir;
  const std::string head = "name: jar\nmaterials: {glass: {transparent: true}}\n";
  const std::string box = "  - {type: box, size_m: [0.1, 0.1, 0.1], material: glass}\n";
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.write(name, text);
    return errorOf([&] { loadObjectModel(path); });
  };
  std::string e = err("unknown.yaml", head + "bodies: {lid: {detaches: true}}\nparts:\n" + box +
                                          "  - {type: box, size_m: [0.1, 0.1, 0.01], material: "
                                          "glass, body: lidd}\n");
  EXPECT_NE(e.find("unknown.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown body 'lidd'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'lid'"), std::string::npos) << e;
  e = err("band.yaml", head +
                           "parts:\n  - type: lathe\n    profile:\n"
                           "      - {z_m: 0.0, r_m: 0.05, material: glass}\n"
                           "      - {z_m: 0.1, r_m: 0.05, material: glass, body: cap}\n"
                           "      - {z_m: 0.1, r_m: 0.0}\n");
  EXPECT_NE(e.find("band.yaml:7:"), std::string::npos) << e;
  EXPECT_NE(e.find("parts[0].profile[1].body"), std::string::npos) << e;
  e = err("phrase.yaml", head + "bodies:\n  lid: {when_lifted: lifts off}\nparts:\n" + box);
  EXPECT_NE(e.find("phrase.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("detaches: true"), std::string::npos) << e;
  e = err("unused.yaml", head + "bodies:\n  lid: {detaches: true}\nparts:\n" + box);
  EXPECT_NE(e.find("unused.yaml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("no part or band belongs to this body"), std::string::npos) << e;
  e = err("all_loose.yaml",
          head +
              "bodies: {lid: {detaches: true}}\nparts:\n"
              "  - {type: box, size_m: [0.1, 0.1, 0.1], material: glass, body: lid}\n");
  EXPECT_NE(e.find("all_loose.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("nothing would lift the object"), std::string::npos) << e;
  e = err("own_name.yaml", head + "bodies: {jar: {}}\nparts:\n" + box);
  EXPECT_NE(e.find("own_name.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("object's own name"), std::string::npos) << e;
  e = err("key.yaml", head + "bodies: {lid: {detach: true}}\nparts:\n" + box);
  EXPECT_NE(e.find("key.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'detaches'"), std::string::npos) << e;
}

TEST(LatheProfiles, AHollowProfileComesBackDownInsideAndStaysClosed) {
  // A cup: outside up, over a 4 mm rim, inside down to a floor 6 mm up.
  const std::vector<std::pair<double, double>> cup{
      {0.0, 0.04}, {0.095, 0.04}, {0.095, 0.036}, {0.006, 0.036}, {0.006, 0.0}};
  EXPECT_FALSE(checkLatheProfile(cup).has_value());
  const TriMesh m = latheMesh(cup, {Material{"ceramic"}}, 32);
  EXPECT_TRUE(m.closed());
  // Every face winds outwards: the inside wall's normals point at the axis, the floor's up.
  for (std::size_t t = 0; t < m.size(); ++t) {
    const auto& tri = m.triangles[t];
    const Vec3 a = m.vertices[static_cast<std::size_t>(tri[0])],
               b = m.vertices[static_cast<std::size_t>(tri[1])],
               c = m.vertices[static_cast<std::size_t>(tri[2])];
    const Vec3 n = (b - a).cross(c - a), centre = (a + b + c) / 3.0;
    const double r = centre.head<2>().norm();
    if (centre.z() > 0.01 && centre.z() < 0.09 && r < 0.038) {
      EXPECT_LT(n.head<2>().dot(centre.head<2>()), 0.0) << "inside wall, triangle " << t;
    } else if (std::abs(centre.z() - 0.006) < 1e-9) {
      EXPECT_GT(n.z(), 0.0) << "floor, triangle " << t;
    } else if (std::abs(centre.z()) < 1e-9) {
      EXPECT_LT(n.z(), 0.0) << "base, triangle " << t;
    }
  }
  // Without the floor the inside would end in mid air: its cap (up, at 6 mm) closes it.
  const std::vector<std::pair<double, double>> no_floor{
      {0.0, 0.04}, {0.095, 0.04}, {0.095, 0.036}, {0.006, 0.036}};
  EXPECT_FALSE(checkLatheProfile(no_floor).has_value());
  EXPECT_TRUE(latheMesh(no_floor, {Material{"ceramic"}}, 32).closed());
}

TEST(LatheProfiles, ProfilesThatBoundNoSolidAreRefused) {
  using P = std::vector<std::pair<double, double>>;
  auto problem = [](const P& p) {
    const auto q = checkLatheProfile(p);
    return q ? q->what + " @" + std::to_string(q->point) : std::string("none");
  };
  // Listed top to bottom: the solid would lie outside it.
  EXPECT_NE(problem({{0.1, 0.02}, {0.0, 0.02}}).find("clockwise"), std::string::npos);
  EXPECT_NE(problem({{0.1, 0.02}, {0.0, 0.02}}).find("@1"), std::string::npos);
  // The inside wall coming down outside the outside wall.
  EXPECT_NE(
      problem({{0.0, 0.04}, {0.1, 0.04}, {0.1, 0.05}, {0.05, 0.05}, {0.05, 0.0}}).find("crosses"),
      std::string::npos);
  // An inside that goes through the floor.
  EXPECT_NE(problem({{0.0, 0.04}, {0.1, 0.04}, {0.1, 0.036}, {-0.01, 0.036}, {-0.01, 0.0}})
                .find("crosses"),
            std::string::npos);
  // Back down the way it came up.
  EXPECT_NE(problem({{0.0, 0.04}, {0.1, 0.04}, {0.05, 0.04}, {0.05, 0.0}}).find("doubles back"),
            std::string::npos);
  EXPECT_NE(problem({{0.0, 0.04}, {0.1, 0.04}, {0.1, 0.04}}).find("repeats"), std::string::npos);
  EXPECT_NE(problem({{0.0, 0.0}, {0.1, 0.0}}).find("encloses nothing"), std::string::npos);
  EXPECT_NE(problem({{0.0, 0.04}, {0.1, 0.04}, {0.1, 0.03}, {0.0, 0.03}}).find("height"),
            std::string::npos);
  // The shipped kinds stay fine: a cone to an apex, a bottle, a flat ring between bands.
  EXPECT_EQ(problem({{0.0, 0.04}, {0.1, 0.0}}), "none");
  EXPECT_EQ(problem({{0.0, 0.04}, {0.01, 0.04}, {0.01, 0.03}, {0.1, 0.03}, {0.1, 0.0}}), "none");
  // In an object file the error names the point.
  TempDir dir;
  const std::string file = dir.write("bad_cup.yaml",
                                     "materials: {m: {}}\nparts:\n  - type: lathe\n    profile:\n"
                                     "      - {z_m: 0.0, r_m: 0.04, material: m}\n"
                                     "      - {z_m: 0.1, r_m: 0.04, material: m}\n"
                                     "      - {z_m: 0.1, r_m: 0.05, material: m}\n"
                                     "      - {z_m: 0.05, r_m: 0.05, material: m}\n"
                                     "      - {z_m: 0.05, r_m: 0.0}\n");
  const std::string e = errorOf([&] { loadObjectModel(file); });
  EXPECT_NE(e.find("bad_cup.yaml:8:"), std::string::npos) << e;
  EXPECT_NE(e.find("parts[0].profile[3]"), std::string::npos) << e;
  EXPECT_NE(e.find("crosses"), std::string::npos) << e;
}

TEST(TorusParts, AHandleIsAClosedBentTube) {
  const TriMesh half = torusMesh(0.027, 0.005, M_PI, true, 24, 12, Material{"ceramic"});
  EXPECT_TRUE(half.closed());
  const Box b = half.bounds();
  // Upright, symmetric about +x: its flat ends stand at x 0, it reaches out to 27 + 5 mm, and as
  // far up and down; 5 mm either side in y.
  EXPECT_NEAR(b.max_m.x(), 0.032, 1e-9);
  EXPECT_NEAR(b.min_m.x(), 0.0, 1e-9);
  EXPECT_NEAR(b.max_m.z(), 0.032, 1e-4);
  EXPECT_NEAR(b.min_m.z(), -0.032, 1e-4);
  EXPECT_NEAR(b.max_m.y(), 0.005, 1e-9);
  // Every face winds outwards: the enclosed volume is positive and that of the tube (pi r^2 along
  // the arc, less the tessellation's flats: 12 sides keep 95 %), and each face of the tube's side
  // faces away from the arc (the end discs face along it).
  auto volume = [](const TriMesh& m) {
    double v = 0.0;
    for (const auto& t : m.triangles)
      v += m.vertices[static_cast<std::size_t>(t[0])].dot(
               m.vertices[static_cast<std::size_t>(t[1])].cross(
                   m.vertices[static_cast<std::size_t>(t[2])])) /
           6.0;
    return v;
  };
  const double tube = M_PI * 0.005 * 0.005 * 0.027 * M_PI;
  EXPECT_GT(volume(half), 0.9 * tube);
  EXPECT_LT(volume(half), tube);
  for (std::size_t t = 0; t < half.size(); ++t) {
    const auto& tri = half.triangles[t];
    const Vec3 a = half.vertices[static_cast<std::size_t>(tri[0])],
               p = half.vertices[static_cast<std::size_t>(tri[1])],
               c = half.vertices[static_cast<std::size_t>(tri[2])];
    const Vec3 centre = (a + p + c) / 3.0, n = (p - a).cross(c - a);
    const Vec3 from_arc = centre - 0.027 * Vec3(centre.x(), 0.0, centre.z()).normalized();
    if (from_arc.norm() < 0.004) continue;  // an end disc
    EXPECT_GT(n.dot(from_arc), 0.0) << "triangle " << t;
  }
  const TriMesh ring = torusMesh(0.03, 0.01, 2 * M_PI, false, 24, 12, Material{"rubber"});
  EXPECT_TRUE(ring.closed());
  EXPECT_NEAR(ring.bounds().size().z(), 0.02, 1e-9);
  const double donut = M_PI * 0.01 * 0.01 * 2 * M_PI * 0.03;
  EXPECT_GT(volume(ring), 0.9 * donut);
  EXPECT_LT(volume(ring), donut);
  // A tube as thick as its arc is refused.
  TempDir dir;
  const std::string file =
      dir.write("fat.yaml",
                "materials: {m: {}}\nparts:\n"
                "  - {type: torus, major_radius_m: 0.01, minor_radius_m: 0.01, material: m}\n");
  std::string e = errorOf([&] { loadObjectModel(file); });
  EXPECT_NE(e.find("fat.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("minor_radius_m"), std::string::npos) << e;
  const std::string axis = dir.write(
      "axis.yaml",
      "materials: {m: {}}\nparts:\n"
      "  - {type: torus, major_radius_m: 0.02, minor_radius_m: 0.01, axis: x, material: m}\n");
  e = errorOf([&] { loadObjectModel(axis); });
  EXPECT_NE(e.find("axis.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("yaw_rad"), std::string::npos) << e;
}

// ---------------------------------------------------------------- Sweet Home 3D meshes
namespace {

const char* kFurniture = "/usr/share/sweethome3d/furniture";

// Extracts `members` of a .sh3f (a zip archive) into `dir`; false if the archive is absent.
bool extract(const std::string& archive, const TempDir& dir, const std::string& members) {
  const std::string path = std::string(kFurniture) + "/" + archive;
  if (!std::filesystem::exists(path)) return false;
  const std::string cmd = "cd '" + dir.path.string() +
                          "' && '" PRETOUCH_CMAKE_COMMAND "' -E tar xf '" + path + "' " + members +
                          " > /dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

TEST(SweetHome3D, GlassCoffeePressIsOpenAndSeeThrough) {
  TempDir dir;
  if (!extract("BlendSwap-CC-BY.sh3f", dir,
               "blendswap-cc-by/coffeePress/coffeePress.obj "
               "blendswap-cc-by/coffeePress/coffeePress.mtl"))
    GTEST_SKIP()
        << "sweethome3d-furniture is not installed (apt-get install sweethome3d-furniture)";
  // The model is in centimetres with y up; the catalogue gives it 26.5 cm tall.
  const std::string yaml =
      dir.write("press.yaml",
                "name: sh3d_coffee_press\n"
                "parts:\n  - type: mesh\n    file: blendswap-cc-by/coffeePress/coffeePress.obj\n"
                "    scale: 0.01\n    up_axis: y\n    transparent_below_opacity: 0.5\n");
  const ObjectModel m = loadObjectModel(yaml);
  EXPECT_NEAR(m.mesh.bounds().size().z(), 0.265, 0.005);
  EXPECT_FALSE(m.closed);
  bool glass = false;
  for (const auto& mat : m.mesh.materials)
    glass = glass || (mat.name == "glass" && mat.transparent);
  EXPECT_TRUE(glass);
  // Across the jug, 2 cm beside its axis (clear of the plunger rod) and at right angles to the
  // handle: the ray enters and leaves through glass.
  TableSpec table;
  const SimWorld w(table, {m}, {{0.7, 0.0, 0.0}});
  Box glass_box{Vec3::Constant(1e9), Vec3::Constant(-1e9)};
  for (std::size_t t = 0; t < w.mesh().size(); ++t)
    if (w.mesh().materials[static_cast<std::size_t>(w.mesh().triangle_material[t])].transparent)
      for (int i : w.mesh().triangles[t]) {
        glass_box.min_m = glass_box.min_m.cwiseMin(w.mesh().vertices[static_cast<std::size_t>(i)]);
        glass_box.max_m = glass_box.max_m.cwiseMax(w.mesh().vertices[static_cast<std::size_t>(i)]);
      }
  const Vec3 o(glass_box.centre().x() + 0.02, 0.3,
               glass_box.min_m.z() + 0.5 * glass_box.size().z());
  const RayHit h = w.castRay(o, -Vec3::UnitY(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_TRUE(h.material.transparent) << h.material.name;
  const auto through = w.castRayThrough(o, -Vec3::UnitY(), 2.0);
  ASSERT_GE(through.size(), 2u);
  EXPECT_TRUE(through.back().material.transparent) << through.back().material.name;
  EXPECT_GT(through.back().distance_m - h.distance_m, 0.05);  // across a jug about 10 cm wide
}

TEST(SweetHome3D, ScopiaBottleHasTransparentAndOpaqueParts) {
  TempDir dir;
  if (!extract("Scopia.sh3f", dir, "scopia/com_bath/com_bath.obj scopia/com_bath/com_bath.mtl"))
    GTEST_SKIP()
        << "sweethome3d-furniture is not installed (apt-get install sweethome3d-furniture)";
  // 21.4 units tall in the file, 12 cm in the catalogue: 0.5615 cm per unit.
  const std::string yaml =
      dir.write("bottle.yaml",
                "name: sh3d_bottle\n"
                "parts:\n  - type: mesh\n    file: scopia/com_bath/com_bath.obj\n"
                "    scale: 0.005615\n    up_axis: y\n");
  const ObjectModel m = loadObjectModel(yaml);
  EXPECT_NEAR(m.mesh.bounds().size().z(), 0.12, 0.002);
  const int transparent = countTransparent(m.mesh);
  EXPECT_GT(transparent, 0);
  EXPECT_LT(transparent, static_cast<int>(m.mesh.size()));
}
