// Mesh files: the two real worlds of ../shared/data (unit, up axis, size),
// load options, OBJ/PLY round trips, and bad files of every kind giving a
// clear error that names the file.

#include "sightline/sim/mesh_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

namespace fs = std::filesystem;
using core::ErrorCode;
using core::Vec3;

const fs::path kWorldsDir = SIGHTLINE_WORLDS_DIR;

// A fresh directory per test under the test temp dir.
class MeshIo : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / (std::string("sightline_mesh_io_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& bytes) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::vector<fs::path> files() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path());
    return out;
  }

  fs::path dir_;
};

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The error's code and that its message names the file.
void expect_file_error(const core::Result<World>& r, ErrorCode code, const fs::path& p) {
  ASSERT_FALSE(r.ok()) << p;
  EXPECT_EQ(r.error().code, code) << r.error().message;
  EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos) << r.error().message;
}

Bounds aabb(const core::TriangleMesh& mesh) {
  Bounds b{mesh.vertices.front(), mesh.vertices.front()};
  for (const Vec3& v : mesh.vertices) {
    b.min = b.min.cwiseMin(v);
    b.max = b.max.cwiseMax(v);
  }
  return b;
}

// Total area of near-horizontal triangles (|n_z| > 0.99) whose centroid lies
// within tol of height z.
double horizontal_area_at(const core::TriangleMesh& mesh, double z, double tol) {
  double area = 0.0;
  for (const core::Triangle& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3& b = mesh.vertices[t[1]];
    const Vec3& c = mesh.vertices[t[2]];
    const Vec3 n = (b - a).cross(c - a);
    if (n.norm() < 1e-12 || std::abs(n.z()) < 0.99 * n.norm()) continue;
    if (std::abs((a.z() + b.z() + c.z()) / 3.0 - z) > tol) continue;
    area += 0.5 * n.norm();
  }
  return area;
}

core::TriangleMesh office() { return make_office_floor(OfficeFloorOptions{}, 7).mesh; }

// A one-triangle COLLADA document with the given unit and up axis: the
// triangle spans 100 file units along x and along the up axis.
std::string collada_triangle(const std::string& meter, const std::string& up) {
  const std::string positions =
      up == "Z_UP" ? "0 0 0 100 0 0 0 0 100" : "0 0 0 100 0 0 0 100 0";  // Y_UP: up is y
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="u" meter=")" +
         meter + R"("/><up_axis>)" + up + R"(</up_axis></asset>
  <library_geometries>
    <geometry id="g"><mesh>
      <source id="p"><float_array id="pa" count="9">)" +
         positions + R"(</float_array>
        <technique_common><accessor source="#pa" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
}

// ---------------------------------------------------------------------------
// The real worlds.
// ---------------------------------------------------------------------------

TEST_F(MeshIo, ParkingGarageLoadsInMetresWithZUp) {
  const fs::path p = kWorldsDir / "parking_garage.dae";
  if (!fs::exists(p)) GTEST_SKIP() << "shared data absent: " << p;
  const core::Result<World> r = load_world_mesh(p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = *r;
  EXPECT_EQ(w.name, "parking_garage");
  EXPECT_EQ(w.mesh.triangles.size(), 6413u);
  const Vec3 size = w.bounds.size();
  // The README: about 60 x 41 x 46 m (inches in the file).
  EXPECT_NEAR(size.x(), 60.5, 1.0);
  EXPECT_NEAR(size.y(), 41.5, 1.0);
  EXPECT_NEAR(size.z(), 45.9, 1.0);
  EXPECT_NEAR(w.bounds.min.z(), 0.0, 0.05);
  // Eight decks: large horizontal surfaces at these heights, little between.
  for (const double deck : {0.0, 5.5, 11.0, 16.5, 22.5, 28.0, 33.5, 39.0}) {
    EXPECT_GT(horizontal_area_at(w.mesh, deck, 0.6), 1500.0) << "deck at " << deck;
  }
  for (const double between : {2.75, 8.25, 13.75, 19.5, 25.25, 30.75, 36.25}) {
    EXPECT_LT(horizontal_area_at(w.mesh, between, 0.5), 400.0) << "between decks at " << between;
  }
  EXPECT_TRUE(w.ugv_starts.empty());
  EXPECT_TRUE(w.landmarks.empty());
}

TEST_F(MeshIo, PittsburghMineNeedsTheUpAxisOverride) {
  const fs::path p = kWorldsDir / "pittsburgh_mine.dae";
  if (!fs::exists(p)) GTEST_SKIP() << "shared data absent: " << p;
  MeshLoadOptions o;
  o.up_axis = 'z';
  const core::Result<World> r = load_world_mesh(p, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangles.size(), 13834u);
  const Vec3 size = r->bounds.size();
  EXPECT_NEAR(size.x(), 252.3, 1.0);
  EXPECT_NEAR(size.y(), 327.2, 1.0);
  EXPECT_NEAR(size.z(), 2.75, 0.05);  // one level, walls 2.75 m tall
  EXPECT_NEAR(r->bounds.min.z(), 0.0, 0.01);

  // Trusting its (wrong) Y_UP declaration stands the mine on its side.
  const core::Result<World> lying = load_world_mesh(p);
  ASSERT_TRUE(lying.ok()) << lying.error().message;
  EXPECT_NEAR(lying->bounds.size().z(), 327.2, 1.0);
  EXPECT_NEAR(lying->bounds.size().y(), 2.75, 0.05);
}

TEST_F(MeshIo, TruncatedCopiesOfTheGarageFail) {
  const fs::path p = kWorldsDir / "parking_garage.dae";
  if (!fs::exists(p)) GTEST_SKIP() << "shared data absent: " << p;
  const std::string bytes = read_all(p);
  for (const double fraction : {0.001, 0.1, 0.5, 0.9, 0.999}) {
    const fs::path t = write("garage_" + std::to_string(static_cast<int>(fraction * 1000)) + ".dae",
                             bytes.substr(0, static_cast<std::size_t>(fraction * bytes.size())));
    expect_file_error(load_world_mesh(t), ErrorCode::kParse, t);
  }
}

// ---------------------------------------------------------------------------
// Units, axes and options on small files with known answers.
// ---------------------------------------------------------------------------

TEST_F(MeshIo, ColladaUnitAndUpAxisAreHonoured) {
  // 100 cm along x and along the declared up axis: 1 m wide, 1 m tall.
  for (const std::string up : {"Z_UP", "Y_UP"}) {
    const fs::path p = write("tri_" + up + ".dae", collada_triangle("0.01", up));
    const core::Result<World> r = load_world_mesh(p);
    ASSERT_TRUE(r.ok()) << up << ": " << r.error().message;
    ASSERT_EQ(r->mesh.triangles.size(), 1u);
    EXPECT_NEAR(r->bounds.size().x(), 1.0, 1e-6) << up;
    EXPECT_NEAR(r->bounds.size().y(), 0.0, 1e-6) << up;
    EXPECT_NEAR(r->bounds.max.z(), 1.0, 1e-6) << up;
    EXPECT_NEAR(r->bounds.min.z(), 0.0, 1e-6) << up;
  }
  // An override reads the file's own axes: a Z_UP file forced to y up lies
  // flat with the old up axis along -y.
  MeshLoadOptions o;
  o.up_axis = 'Y';
  const core::Result<World> r = load_world_mesh(write("z.dae", collada_triangle("1", "Z_UP")), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->bounds.size().z(), 0.0, 1e-6);
  EXPECT_NEAR(r->bounds.min.y(), -100.0, 1e-4);
}

TEST_F(MeshIo, ObjIsTakenAsZUpUnlessOverridden) {
  const fs::path p = write("t.obj", "v 0 0 0\nv 2 0 0\nv 0 3 0\nf 1 2 3\n");
  const core::Result<World> plain = load_world_mesh(p);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_NEAR(plain->bounds.max.y(), 3.0, 1e-9);
  EXPECT_NEAR(plain->bounds.size().z(), 0.0, 1e-9);

  MeshLoadOptions y_up;
  y_up.up_axis = 'y';  // file y -> world z, file z -> world -y
  const core::Result<World> r = load_world_mesh(p, y_up);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->bounds.max.z(), 3.0, 1e-9);
  EXPECT_NEAR(r->bounds.size().y(), 0.0, 1e-9);

  MeshLoadOptions x_up;
  x_up.up_axis = 'x';  // (x, y, z) -> (-y, -z, x)
  const core::Result<World> rx = load_world_mesh(p, x_up);
  ASSERT_TRUE(rx.ok()) << rx.error().message;
  EXPECT_NEAR(rx->bounds.max.z(), 2.0, 1e-9);
  EXPECT_NEAR(rx->bounds.min.x(), -3.0, 1e-9);
}

TEST_F(MeshIo, ScaleThenTransformThenBounds) {
  const fs::path p = write("t.obj", "v 0 0 0\nv 2 0 0\nv 0 3 1\nf 1 2 3\n");
  MeshLoadOptions o;
  o.scale = 2.0;
  o.transform =
      Eigen::Translation3d(10, 0, 0) * Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ());
  const core::Result<World> r = load_world_mesh(p, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  // (2, 0, 0) * 2 -> (4, 0, 0) -> rotated (0, 4, 0) -> (10, 4, 0).
  EXPECT_NEAR(r->bounds.max.y(), 4.0, 1e-9);
  EXPECT_NEAR(r->bounds.min.x(), 4.0, 1e-9);  // (0, 6, 2) -> (-6, 0, 2) -> (4, 0, 2)
  EXPECT_NEAR(r->bounds.max.x(), 10.0, 1e-9);
  EXPECT_NEAR(r->bounds.max.z(), 2.0, 1e-9);

  o.bounds = Bounds{Vec3(-1, -2, -3), Vec3(1, 2, 3)};
  const core::Result<World> b = load_world_mesh(p, o);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->bounds.min, Vec3(-1, -2, -3));
  EXPECT_EQ(b->bounds.max, Vec3(1, 2, 3));
}

TEST_F(MeshIo, AsciiStlAndUpperCaseExtensionLoad) {
  const fs::path p = write("tet.STL", R"(solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 1 0 0
  vertex 0 1 0
  vertex 0 0 1
 endloop
endfacet
endsolid tet
)");
  const core::Result<World> r = load_world_mesh(p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangles.size(), 4u);
  EXPECT_EQ(r->mesh.vertices.size(), 4u);  // identical vertices joined
  EXPECT_NEAR(r->bounds.max.z(), 1.0, 1e-9);
  EXPECT_EQ(r->name, "tet");
}

TEST_F(MeshIo, OptionsAreValidatedByField) {
  const fs::path p = write("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_TRUE(validate(MeshLoadOptions{}).ok());
  auto expect_field = [&](const MeshLoadOptions& o, const std::string& field) {
    const core::Result<World> r = load_world_mesh(p, o);
    ASSERT_FALSE(r.ok()) << field;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find(field), std::string::npos) << r.error().message;
  };
  MeshLoadOptions o;
  o.up_axis = 'w';
  expect_field(o, "up_axis");
  o = {};
  o.scale = 0.0;
  expect_field(o, "scale");
  o.scale = std::nan("");
  expect_field(o, "scale");
  o = {};
  o.transform.matrix()(0, 3) = std::numeric_limits<double>::infinity();
  expect_field(o, "transform");
  o = {};
  o.transform.linear().setZero();
  expect_field(o, "transform");
  o = {};
  o.bounds = Bounds{Vec3(0, 0, 0), Vec3(1, 0, 1)};
  expect_field(o, "bounds");
  o = {};
  o.max_triangles = 0;
  expect_field(o, "max_triangles");
}

// ---------------------------------------------------------------------------
// Export and round trips.
// ---------------------------------------------------------------------------

TEST_F(MeshIo, ObjAndPlyRoundTripAnOfficeFloor) {
  const core::TriangleMesh mesh = office();
  const Bounds expected = aabb(mesh);
  for (const std::string name : {"office.obj", "office.ply"}) {
    const fs::path p = dir_ / name;
    const core::Status s = save_mesh(mesh, p);
    ASSERT_TRUE(s.ok()) << s.error().message;
    const core::Result<World> r = load_world_mesh(p);
    ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
    EXPECT_EQ(r->mesh.triangles.size(), mesh.triangles.size()) << name;
    // assimp keeps single precision; the PLY stores it.
    EXPECT_LT((r->bounds.min - expected.min).norm(), 1e-5) << name;
    EXPECT_LT((r->bounds.max - expected.max).norm(), 1e-5) << name;
    double area_in = 0.0;
    double area_out = 0.0;
    for (const auto& t : mesh.triangles) {
      area_in += core::triangle_area(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
    }
    for (const auto& t : r->mesh.triangles) {
      area_out += core::triangle_area(r->mesh.vertices[t[0]], r->mesh.vertices[t[1]],
                                      r->mesh.vertices[t[2]]);
    }
    EXPECT_NEAR(area_out, area_in, 1e-4 * area_in) << name;
  }
  // Only the two files: no temporary left behind.
  EXPECT_EQ(files().size(), 2u);
}

TEST_F(MeshIo, ObjKeepsDoublesExactly) {
  core::TriangleMesh mesh;
  mesh.vertices = {Vec3(0.1, 1.0 / 3.0, -2e-7), Vec3(123456.789012345, 0, 0), Vec3(0, 1, 1)};
  mesh.triangles = {{0, 1, 2}};
  const fs::path p = dir_ / "exact.obj";
  ASSERT_TRUE(save_mesh(mesh, p).ok());
  const std::string text = read_all(p);
  EXPECT_NE(text.find("v 0.1 0.3333333333333333 -2e-07\n"), std::string::npos) << text;
  EXPECT_NE(text.find("f 1 2 3\n"), std::string::npos) << text;
}

TEST_F(MeshIo, SaveOverwritesAtomicallyAndRejectsBadMeshes) {
  const core::TriangleMesh mesh = office();
  const fs::path p = dir_ / "w.ply";
  ASSERT_TRUE(save_mesh(mesh, p).ok());
  const std::string first = read_all(p);

  core::TriangleMesh bad = mesh;
  bad.triangles.push_back({0, 1, static_cast<std::int32_t>(mesh.vertices.size())});
  core::Status s = save_mesh(bad, p);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("w.ply"), std::string::npos);
  EXPECT_EQ(read_all(p), first);  // the old file stays

  bad = mesh;
  bad.vertices[3].y() = std::nan("");
  s = save_mesh(bad, p);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kNonFinite);

  s = save_mesh(core::TriangleMesh{}, dir_ / "empty.obj");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kDegenerateInput);

  s = save_mesh(mesh, dir_ / "w.stl");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);

  s = save_mesh(mesh, dir_ / "no" / "such" / "dir.obj");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("dir.obj"), std::string::npos);

  s = save_mesh(mesh, dir_);  // a directory has no extension: unsupported
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(files().size(), 1u);  // only w.ply, no temporaries
}

// ---------------------------------------------------------------------------
// Bad files.
// ---------------------------------------------------------------------------

TEST_F(MeshIo, MissingDirectoryAndUnsupportedFilesFail) {
  expect_file_error(load_world_mesh(dir_ / "absent.obj"), ErrorCode::kIo, dir_ / "absent.obj");
  const fs::path sub = dir_ / "sub.obj";
  fs::create_directories(sub);
  expect_file_error(load_world_mesh(sub), ErrorCode::kIo, sub);
  const fs::path fbx = write("model.fbx", "whatever");
  expect_file_error(load_world_mesh(fbx), ErrorCode::kInvalidArgument, fbx);
  const fs::path none = write("model", "v 0 0 0\n");
  expect_file_error(load_world_mesh(none), ErrorCode::kInvalidArgument, none);
}

TEST_F(MeshIo, EmptyFilesFail) {
  for (const std::string ext : {".obj", ".stl", ".dae", ".ply"}) {
    const fs::path p = write("empty" + ext, "");
    expect_file_error(load_world_mesh(p), ErrorCode::kParse, p);
  }
}

TEST_F(MeshIo, RandomBytesFail) {
  std::mt19937_64 rng(42);
  for (const std::string ext : {".obj", ".stl", ".dae", ".ply"}) {
    for (int trial = 0; trial < 4; ++trial) {
      std::string bytes(static_cast<std::size_t>(200 + 1000 * trial), '\0');
      for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
      const fs::path p = write("random" + std::to_string(trial) + ext, bytes);
      const core::Result<World> r = load_world_mesh(p);
      ASSERT_FALSE(r.ok()) << p << " loaded " << r->mesh.triangles.size() << " triangles";
      EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos)
          << r.error().message;
    }
  }
}

TEST_F(MeshIo, TruncatedPlyAndStlFail) {
  const core::TriangleMesh mesh = office();
  ASSERT_TRUE(save_mesh(mesh, dir_ / "full.ply").ok());
  const std::string ply = read_all(dir_ / "full.ply");
  // A binary STL of the same mesh, written here: 80-byte header, count,
  // 50 bytes per triangle.
  std::string stl(80, ' ');
  const auto n = static_cast<std::uint32_t>(mesh.triangles.size());
  stl.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : mesh.triangles) {
    float f[12] = {0, 0, 1};
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) f[3 + 3 * k + c] = static_cast<float>(mesh.vertices[t[k]][c]);
    }
    stl.append(reinterpret_cast<const char*>(f), sizeof(f));
    stl.append(2, '\0');
  }
  const fs::path full_stl = write("full.stl", stl);
  const core::Result<World> whole = load_world_mesh(full_stl);
  ASSERT_TRUE(whole.ok()) << whole.error().message;
  EXPECT_EQ(whole->mesh.triangles.size(), mesh.triangles.size());

  for (const double fraction : {0.01, 0.3, 0.7, 0.99}) {
    const std::string tag = std::to_string(static_cast<int>(fraction * 100));
    const fs::path p =
        write("cut" + tag + ".ply", ply.substr(0, static_cast<std::size_t>(ply.size() * fraction)));
    const core::Result<World> r = load_world_mesh(p);
    EXPECT_FALSE(r.ok()) << p;
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos);
    }
    const fs::path s =
        write("cut" + tag + ".stl", stl.substr(0, static_cast<std::size_t>(stl.size() * fraction)));
    const core::Result<World> rs = load_world_mesh(s);
    EXPECT_FALSE(rs.ok()) << s;
    if (!rs.ok()) {
      EXPECT_NE(rs.error().message.find(s.filename().string()), std::string::npos);
    }
  }
}

TEST_F(MeshIo, PlyVariantsLoad) {
  // ascii, a quad (fanned into two triangles), extra properties and elements.
  const fs::path ascii = write("quad.ply",
                               "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
                               "element vertex 4\r\nproperty double x\r\nproperty float nx\r\n"
                               "property float y\r\nproperty float z\r\nproperty uchar red\r\n"
                               "element face 2\r\nproperty list uchar int vertex_indices\r\n"
                               "property uchar flags\r\n"
                               "element edge 1\r\nproperty int v1\r\nproperty int v2\r\n"
                               "end_header\r\n"
                               "0 9 0 0 255\r\n2 9 0 0 1\r\n2 9 1 0 2\r\n0 9 1 3 3\r\n"
                               "4 0 1 2 3 7\r\n2 0 1 0\r\n"
                               "0 1\r\n");
  const core::Result<World> r = load_world_mesh(ascii);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->mesh.triangles.size(), 2u);  // the two-vertex face is dropped
  EXPECT_EQ(r->mesh.vertices.size(), 4u);
  EXPECT_EQ(r->bounds.max, Vec3(2, 1, 3));

  // binary big endian, ushort list counts and uint indices.
  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list ushort uint vertex_index\nend_header\n";
  auto put = [&be](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) be.push_back(static_cast<char>(b[n - 1 - i]));
  };
  for (const float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.5f}) put(&f, 4);
  const std::uint16_t three = 3;
  put(&three, 2);
  for (const std::uint32_t i : {0u, 1u, 2u}) put(&i, 4);
  const core::Result<World> b = load_world_mesh(write("be.ply", be));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->mesh.triangles.size(), 1u);
  EXPECT_EQ(b->bounds.max, Vec3(1, 1, 0.5));
}

TEST_F(MeshIo, BadPlyFilesFail) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"no_magic.ply", "format ascii 1.0\nend_header\n"},
      {"no_end.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"},
      {"bad_format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"},
      {"bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n"},
      {"no_xyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n"},
      {"index.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"},
      {"negative.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"},
      {"short.ply", head + "0 0 0\n1 0 0\n"},
      {"text.ply", head + "0 0 0\n1 0 zero\n0 1 0\n3 0 1 2\n"},
      {"fraction.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 1.5\n"},
      {"huge_count.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n\x01\x02\x03\x04"},
      {"huge_list.ply", head + "0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n"},
  };
  for (const auto& [name, text] : cases) {
    const fs::path p = write(name, text);
    const core::Result<World> r = load_world_mesh(p);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  }
  const fs::path nan = write("nan.ply", head + "nan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  expect_file_error(load_world_mesh(nan), ErrorCode::kNonFinite, nan);
}

// Seeded byte mutations of small valid files: each loads or fails cleanly.
TEST_F(MeshIo, MutatedFilesNeverCrash) {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(0, 0, 0), Vec3(1, 2, 3));
  ASSERT_TRUE(save_mesh(mesh, dir_ / "box.ply").ok());
  ASSERT_TRUE(save_mesh(mesh, dir_ / "box.obj").ok());
  std::mt19937_64 rng(3);
  for (const std::string name : {"box.ply", "box.obj"}) {
    const std::string original = read_all(dir_ / name);
    for (int trial = 0; trial < 100; ++trial) {
      std::string bytes = original;
      const int flips = 1 + trial % 8;
      for (int k = 0; k < flips; ++k) {
        bytes[rng() % bytes.size()] = static_cast<char>(rng() & 0xff);
      }
      const fs::path p = write("m" + std::to_string(trial) + "_" + name, bytes);
      const core::Result<World> r = load_world_mesh(p);
      if (r.ok()) {
        EXPECT_FALSE(r->mesh.triangles.empty());
      } else {
        EXPECT_NE(r.error().message.find(p.filename().string()), std::string::npos);
      }
    }
  }
}

TEST_F(MeshIo, ObjWithIndicesOutOfRangeFails) {
  const fs::path p = write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  const core::Result<World> r = load_world_mesh(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("bad_index.obj"), std::string::npos) << r.error().message;
  const fs::path neg = write("neg_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n");
  EXPECT_FALSE(load_world_mesh(neg).ok());
}

TEST_F(MeshIo, FilesWithoutTrianglesFail) {
  const fs::path points = write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  EXPECT_FALSE(load_world_mesh(points).ok());
  // Points and lines beside triangles are dropped and do not widen the bounds.
  const fs::path mixed =
      write("mixed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 50 50 50\nf 1 2 3\nl 3 4\np 4\n");
  const core::Result<World> m = load_world_mesh(mixed);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m->mesh.triangles.size(), 1u);
  EXPECT_EQ(m->bounds.max, Vec3(1, 1, 0));
  const fs::path lines = write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n");
  const core::Result<World> r = load_world_mesh(lines);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("lines.obj"), std::string::npos) << r.error().message;
  const fs::path ply =
      write("no_faces.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_FALSE(load_world_mesh(ply).ok());
}

TEST_F(MeshIo, NonFiniteAndAbsurdCoordinatesFail) {
  const fs::path inf = write("inf.obj", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_file_error(load_world_mesh(inf), ErrorCode::kNonFinite, inf);
  const fs::path far = write("far.obj", "v 1e8 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_file_error(load_world_mesh(far), ErrorCode::kInvalidArgument, far);
  // A scale that takes a fine mesh out of range is caught after the transform.
  const fs::path ok = write("ok.obj", "v 1e4 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  MeshLoadOptions o;
  o.scale = 1e5;
  expect_file_error(load_world_mesh(ok, o), ErrorCode::kInvalidArgument, ok);
}

TEST_F(MeshIo, SizeLimitsAreEnforced) {
  const fs::path p = dir_ / "office.obj";
  ASSERT_TRUE(save_mesh(office(), p).ok());
  MeshLoadOptions o;
  o.max_triangles = 10;
  expect_file_error(load_world_mesh(p, o), ErrorCode::kLimitExceeded, p);
  o = {};
  o.max_vertices = 10;
  expect_file_error(load_world_mesh(p, o), ErrorCode::kLimitExceeded, p);
  o = {};
  o.max_file_bytes = 1000;
  expect_file_error(load_world_mesh(p, o), ErrorCode::kLimitExceeded, p);
}

}  // namespace
}  // namespace sightline::sim
