// sightline-frontiers as a user runs it: real scan, formats, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "sightline/io/point_cloud_io.h"
#include "tool_runner.h"

namespace sightline::test {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

class FrontiersTool : public ToolTest {
 protected:
  FrontiersTool() : ToolTest(SIGHTLINE_FRONTIERS_BIN) {}

  // A closed 6 x 5 x 3 m room with a doorway, as text "x y z".
  static std::vector<core::Vec3f> room_points() {
    std::vector<core::Vec3f> pts;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> j(-0.02f, 0.02f);
    for (float a = -3; a <= 3; a += 0.1f) {
      for (float b = -2.5f; b <= 2.5f; b += 0.1f) {
        pts.emplace_back(a + j(rng), b + j(rng), 0.0f);
        pts.emplace_back(a + j(rng), b + j(rng), 3.0f);
      }
      for (float c = 0; c <= 3; c += 0.1f) {
        pts.emplace_back(a + j(rng), -2.5f, c + j(rng));
        pts.emplace_back(a + j(rng), 2.5f, c + j(rng));
      }
    }
    for (float b = -2.5f; b <= 2.5f; b += 0.1f) {
      for (float c = 0; c <= 3; c += 0.1f) {
        pts.emplace_back(-3.0f, b + j(rng), c + j(rng));
        if (!(b > 0.2f && b < 1.2f && c < 2.0f)) pts.emplace_back(3.0f, b + j(rng), c + j(rng));
      }
    }
    return pts;
  }
};

TEST_F(FrontiersTool, RealHalfSpaceScanHasFrontiersAtTheFieldOfViewEdge) {
  const fs::path json = dir_ / "scan.json";
  const fs::path mesh = dir_ / "scan.ply";
  const ToolRun r =
      run(std::string("--cloud ") + SIGHTLINE_TEST_DATA_DIR +
          "/octomap_scan.dat.bz2 --viewpoint 0,0,0 --config " + SIGHTLINE_CONFIG_DIR +
          "/frontiers-halfspace-scan.json --json " + json.string() + " --mesh " + mesh.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const Json doc = Json::parse(slurp(json));
  EXPECT_EQ(doc["input_points"], 88206);
  ASSERT_FALSE(doc["frontiers"].empty());
  int at_fov_edge = 0;
  int total = 0;
  for (const Json& f : doc["frontiers"]) {
    EXPECT_GT(f["area_m2"].get<double>(), 0.2);
    for (const Json& idx : f["frontier_points"]) {
      const Json& p = f["vertices"][idx.get<int>()];
      const double x = p[0], y = p[1];
      ++total;
      // Nothing behind the sensor: the scan saw only x >= 0.
      EXPECT_GE(x, -0.05) << p;
      const double az = std::atan2(y, x) * 180.0 / std::numbers::pi;
      at_fov_edge += std::abs(az) > 80.0 ? 1 : 0;
    }
  }
  EXPECT_GT(at_fov_edge, 20) << "of " << total << " frontier points";
  // Every number of the documented schema is present.
  for (const char* key :
       {"viewpoint", "input_points", "visible", "mesh", "frontiers", "timing_ms"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  EXPECT_TRUE(std::is_sorted(doc["visible"].begin(), doc["visible"].end()));
  EXPECT_GT(doc["visible"].size(), 1000u);
  EXPECT_TRUE(doc["timing_ms"].contains("visibility"));
  const Json& f0 = doc["frontiers"][0];
  for (const char* key :
       {"uid", "area_m2", "mean", "covariance", "vertices", "triangles", "frontier_points"}) {
    EXPECT_TRUE(f0.contains(key)) << key;
  }
  EXPECT_EQ(f0["covariance"].size(), 3u);
  // The mesh file has the JSON mesh's element counts.
  const std::string ply = slurp(mesh);
  ASSERT_EQ(ply.rfind("ply\n", 0), 0u);
  EXPECT_NE(ply.find("element vertex " + std::to_string(doc["mesh"]["vertices"].size())),
            std::string::npos);
  EXPECT_NE(ply.find("element face " + std::to_string(doc["mesh"]["triangles"].size())),
            std::string::npos);
}

TEST_F(FrontiersTool, VisibilityOnlyReportsExactlyTheGivenPoints) {
  std::string text = "# a comment line\n";
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 300; ++i) {
    text += std::to_string(2 * g(rng)) + " " + std::to_string(2 * g(rng)) + " " +
            std::to_string(2 * g(rng)) + "\n";
  }
  const fs::path cloud = write("cloud.xyz", text);
  const fs::path json = dir_ / "vis.json";
  const ToolRun r =
      run("--cloud " + cloud.string() +
          " --viewpoint 0.1,0.2,-0.1 --visibility-only --kernel spherical --radius 1000 "
          "--json " +
          json.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const Json doc = Json::parse(slurp(json));
  EXPECT_EQ(doc["input_points"], 300);
  EXPECT_EQ(doc["kernel"], "spherical");
  EXPECT_TRUE(doc["frontiers"].empty());
  const auto& vis = doc["visible"];
  ASSERT_GT(vis.size(), 10u);
  EXPECT_TRUE(std::is_sorted(vis.begin(), vis.end()));
  EXPECT_EQ(doc["mesh"]["vertices"].size(), vis.size());
  EXPECT_EQ(doc["mesh"]["input_index"], vis);
  for (const Json& t : doc["mesh"]["triangles"]) {
    for (const Json& v : t) EXPECT_LT(v.get<std::size_t>(), vis.size());
  }
  // JSON to stdout with "-".
  const ToolRun s =
      run("--cloud " + cloud.string() + " --viewpoint 0.1,0.2,-0.1 --visibility-only --json -");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(Json::parse(s.out)["input_points"], 300);
}

TEST_F(FrontiersTool, ReadsPcdAndPlyFiles) {
  const auto pts = room_points();
  const fs::path pcd = dir_ / "room.pcd";
  ASSERT_TRUE(io::save_pcd(pcd, pts, core::Vec3(0.4, -0.3, 1.2)).ok());
  std::string ply = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(pts.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const auto& p : pts) {
    ply += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  const fs::path plyfile = write("room.ply", ply);
  for (const fs::path& file : {pcd, plyfile}) {
    const fs::path json = dir_ / "room.json";
    const ToolRun r =
        run("--cloud " + file.string() + " --viewpoint 0.4,-0.3,1.2 --json " + json.string());
    ASSERT_EQ(r.code, 0) << file << ": " << r.err;
    const Json doc = Json::parse(slurp(json));
    EXPECT_EQ(doc["input_points"], pts.size());
    ASSERT_EQ(doc["frontiers"].size(), 1u) << file;  // the doorway
    EXPECT_GT(doc["frontiers"][0]["mean"][0].get<double>(), 3.0);
  }
}

TEST_F(FrontiersTool, BadInputGivesAClearErrorAndNoOutputFile) {
  const fs::path good = write("good.xyz", "1 0 0\n0 1 0\n0 0 1\n1 1 1\n-1 2 0.5\n");
  const fs::path json = dir_ / "out.json";
  const fs::path mesh = dir_ / "out.ply";
  const std::string outs = " --json " + json.string() + " --mesh " + mesh.string();
  struct Case {
    std::string args;
    std::string expect_in_stderr;
  };
  const std::vector<Case> cases = {
      {"--cloud " + (dir_ / "missing.pcd").string() + " --viewpoint 0,0,0", "missing.pcd"},
      {"--cloud " + write("garbage.pcd", "this is not a pcd file\n").string() +
           " --viewpoint 0,0,0",
       "PCD"},
      {"--cloud " + write("garbage.ply", "ply\nformat nonsense\n").string() + " --viewpoint 0,0,0",
       "PLY"},
      {"--cloud " + write("empty.xyz", "").string() + " --viewpoint 0,0,0", "empty"},
      {"--cloud " + write("comments.xyz", "# nothing\n\n").string() + " --viewpoint 0,0,0",
       "no points"},
      {"--cloud " + write("bad.xyz", "1 2 3\n1.0 2.x 3\n").string() + " --viewpoint 0,0,0",
       "bad.xyz:2: malformed number '2.x'"},
      {"--cloud " + write("short.xyz", "1 2\n").string() + " --viewpoint 0,0,0",
       "expected 3 numbers"},
      {"--cloud " + write("trunc.bz2", "BZh91AY&SY garbage").string() + " --viewpoint 0,0,0",
       "bzip2"},
      {"--cloud " + good.string() + " --viewpoint 1,abc,3", "malformed number 'abc'"},
      {"--cloud " + good.string() + " --viewpoint 1,2", "X,Y,Z"},
      {"--cloud " + good.string() + " --viewpoint 1,2,nan", "malformed number 'nan'"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --gamma abc", "gamma"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --gamma 0.5", "gamma must be in"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --kernel cubic", "kernel"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --radius -3", "radius"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --config " +
           write("unknown.json", R"({"visibility": {"gama": 1}})").string(),
       "visibility.gama: unknown key"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --config " +
           write("broken.json", R"({"visibility": )").string(),
       "invalid JSON"},
      {"--cloud " + good.string() + " --viewpoint 0,0,0 --config " + (dir_ / "nope.json").string(),
       "nope.json"},
      {"--cloud " + good.string() + " --viewpoint 1,0,0 --visibility-only",
       "lies at the viewpoint"},
      {"--cloud " + write("flat.xyz", "1 0 0\n2 0 0\n0 1 0\n0 2 0\n3 3 0\n").string() +
           " --viewpoint 0,0,0 --visibility-only",
       "qhull"},
      {"--viewpoint 0,0,0", "--cloud"},
  };
  for (const Case& c : cases) {
    const ToolRun r = run(c.args + outs);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.err.find(c.expect_in_stderr), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_FALSE(fs::exists(json)) << c.args;
    EXPECT_FALSE(fs::exists(mesh)) << c.args;
  }
  // Unwritable output directory: an error, and nothing half-written.
  const ToolRun r =
      run("--cloud " + good.string() + " --viewpoint 5,5,5 --visibility-only --json " +
          (dir_ / "no_such_dir" / "x.json").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no_such_dir"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sightline::test
