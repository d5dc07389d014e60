// sightline-sim as a user runs it: worlds, scans, trajectories, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "sightline/io/point_cloud_io.h"
#include "tool_runner.h"

namespace sightline::test {
namespace {

namespace fs = std::filesystem;

class SimTool : public ToolTest {
 protected:
  SimTool() : ToolTest(SIGHTLINE_SIM_BIN) {}
  // `sightline-sim explore ARGS --no-progress --out NAME.json`: the result,
  // or nullopt (with the failure recorded) when the run failed.
  std::optional<nlohmann::json> explore(const std::string& args, const std::string& name) {
    const fs::path out = dir_ / (name + ".json");
    const ToolRun r = run("explore " + args + " --no-progress --out " + out.string());
    if (r.code != 0) {
      ADD_FAILURE() << "explore " << args << " exited " << r.code << ": " << r.err;
      return std::nullopt;
    }
    return nlohmann::json::parse(slurp(out));
  }
};

const std::string kWorlds = SIGHTLINE_TEST_DATA_DIR "/worlds";

TEST_F(SimTool, GeneratedWorldsExportToObjAndPly) {
  for (const char* name : {"building", "mine", "office"}) {
    for (const char* ext : {".obj", ".ply"}) {
      const fs::path out = dir_ / (std::string(name) + ext);
      const ToolRun r =
          run(std::string("world --name ") + name + " --seed 3 --out " + out.string());
      ASSERT_EQ(r.code, 0) << name << ": " << r.err;
      EXPECT_NE(r.out.find(name), std::string::npos) << r.out;
      EXPECT_NE(r.out.find("UGV starts"), std::string::npos);
      ASSERT_TRUE(fs::exists(out));
      EXPECT_GT(fs::file_size(out), 1000u);
    }
  }
  // Same seed, same file; another seed, another building.
  ASSERT_EQ(run("world --name building --seed 3 --out " + (dir_ / "b3.obj").string()).code, 0);
  ASSERT_EQ(run("world --name building --seed 4 --out " + (dir_ / "b4.obj").string()).code, 0);
  EXPECT_EQ(slurp(dir_ / "b3.obj"), slurp(dir_ / "building.obj"));
  EXPECT_NE(slurp(dir_ / "b3.obj"), slurp(dir_ / "b4.obj"));
  // --landmarks lists what the generator placed: two stairwells of three
  // storeys have 8 flights (a bottom and a top each), and the shaft.
  const ToolRun l = run("world --name building --seed 3 --landmarks");
  ASSERT_EQ(l.code, 0) << l.err;
  std::size_t bottoms = 0;
  for (auto at = l.out.find("landmark stair_bottom"); at != std::string::npos;
       at = l.out.find("landmark stair_bottom", at + 1)) {
    ++bottoms;
  }
  EXPECT_EQ(bottoms, 8u) << l.out;
  EXPECT_NE(l.out.find("landmark shaft_bottom level 0"), std::string::npos) << l.out;
  EXPECT_NE(l.out.find("ugv start at "), std::string::npos) << l.out;
}

TEST_F(SimTool, RealMeshesLoadWithUnitsAndUpAxis) {
  ToolRun r = run("world --world " + kWorlds + "/parking_garage.dae --out " +
                  (dir_ / "garage.ply").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("6413 triangles"), std::string::npos) << r.out;
  r = run("world --world " + kWorlds + "/pittsburgh_mine.dae --up z");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("13834 triangles"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("x 2.75"), std::string::npos) << r.out;  // 2.75 m tall with z up
  // Bounds override.
  r = run("world --world " + kWorlds + "/parking_garage.dae --bounds -30,-21,-1,30,20,12 --out " +
          (dir_ / "g.obj").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(60 x 41 x 13 m)"), std::string::npos) << r.out;
}

TEST_F(SimTool, ScanWritesAPcdWithOriginsAndPose) {
  const fs::path pcd = dir_ / "scan.pcd";
  const ToolRun r = run("scan --world office --seed 2 --pose 20,7,1.2,30 --out " + pcd.string());
  ASSERT_EQ(r.code, 0) << r.err;
  auto cloud = io::load_point_cloud(pcd);
  ASSERT_TRUE(cloud.ok()) << cloud.error().message;
  EXPECT_GT(cloud->points.size(), 20000u);  // a closed floor: nearly every beam returns
  ASSERT_EQ(cloud->origins.size(), cloud->points.size());
  ASSERT_TRUE(cloud->sensor_origin.has_value());
  EXPECT_LT((*cloud->sensor_origin - core::Vec3(20, 7, 1.2)).norm(), 1e-5);
  EXPECT_NEAR(cloud->sensor_yaw_rad, 30.0 * 3.14159265358979 / 180.0, 1e-5);
  // The rotating mount looks up and down too.
  const fs::path rot = dir_ / "rot.pcd";
  ASSERT_EQ(
      run("scan --world office --pose 20,7,1.2 --lidar vlp16-rotating --out " + rot.string()).code,
      0);
  double max_up = 0;
  auto rc = io::load_point_cloud(rot);
  ASSERT_TRUE(rc.ok());
  for (std::size_t i = 0; i < rc->points.size(); ++i) {
    const core::Vec3f d = (rc->points[i] - rc->origins[i]).normalized();
    max_up = std::max(max_up, static_cast<double>(d.z()));
  }
  EXPECT_GT(max_up, 0.5);  // beyond a level VLP-16's sin(15 deg) = 0.26
}

TEST_F(SimTool, TrajectoryWritesScansAndAPoseTable) {
  const fs::path out = dir_ / "run";
  const ToolRun r =
      run("trajectory --world office --waypoints '5,7,1.2;9,7,1.2;9,8,1.2' "
          "--speed 1 --max-scans 12 --out " +
          out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = slurp(out / "trajectory.csv");
  int rows = 0;
  for (const char c : csv) rows += c == '\n' ? 1 : 0;
  EXPECT_EQ(rows, 13);  // header + 12 scans
  EXPECT_TRUE(fs::exists(out / "scan_000000.pcd"));
  EXPECT_TRUE(fs::exists(out / "scan_000011.pcd"));
  EXPECT_FALSE(fs::exists(out / "scan_000012.pcd"));
  // The level VLP-16's band, for a replay's range sphere.
  const std::string sensor = slurp(out / "sensor.json");
  EXPECT_NE(sensor.find("\"min_elevation_deg\": -15.0"), std::string::npos) << sensor;
  EXPECT_NE(sensor.find("\"max_elevation_deg\": 15.0"), std::string::npos) << sensor;
  // 1 m/s at 10 Hz: the sensor moved 0.1 m during scan 3.
  auto s3 = io::load_point_cloud(out / "scan_000003.pcd");
  ASSERT_TRUE(s3.ok());
  float min_x = 1e9f, max_x = -1e9f;
  for (const auto& o : s3->origins) min_x = std::min(min_x, o.x()), max_x = std::max(max_x, o.x());
  EXPECT_NEAR(min_x, 5.3f, 1e-3f);
  EXPECT_NEAR(max_x, 5.4f, 2e-3f);
}

TEST_F(SimTool, BadInputIsAClearError) {
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"world --name castle", "castle"},
      {"world --world " + (dir_ / "missing.dae").string(), "missing.dae"},
      {"world --name building --out " + (dir_ / "x.stl").string(), "stl"},
      {"world --name building --bounds 1,2,3", "XMIN"},
      {"world --name building --bounds 0,0,0,1,1,abc", "malformed number 'abc'"},
      {"world --world " + kWorlds + "/parking_garage.dae --up w", "up"},
      {"world --world " + kWorlds + "/parking_garage.dae --scale -2", "scale"},
      {"scan --world office --pose 1,2 --out " + (dir_ / "s.pcd").string(), "X,Y,Z"},
      {"scan --world office --pose 1,2,3 --lidar hdl64 --out " + (dir_ / "s.pcd").string(),
       "hdl64"},
      {"scan --world office --pose 1,2,3 --out " + (dir_ / "nodir" / "s.pcd").string(), "nodir"},
      {"trajectory --world office --waypoints '1,2,3' --out " + (dir_ / "t").string(),
       "two waypoints"},
      {"trajectory --world office --waypoints '1,2,3;4,5,6' --speed 0 --out " +
           (dir_ / "t").string(),
       "speed"},
      {"explore --world office --frontiers voxels --duration 1", "frontiers"},
      {"explore --world office --agents ugv:x --duration 1", "--agents"},
      {"explore --world office --duration -5", "duration"},
      {"explore --world office --duration 1 --behaviour goto", "--goal"},
      {"explore --world office --duration 1 --goal 1,2,0", "--behaviour goto"},
      {"explore --world office --duration 1 --behaviour goto --goal 1,x,0", "--goal"},
      {"frobnicate", "subcommand"},
  };
  for (const Case& c : cases) {
    const ToolRun r = run(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "s.pcd"));
}

// A short closed-loop run (issue 4): one UGV alone in the office floor, which
// it has never seen, explores most of its reachable volume in 150 s (seed 1
// reaches 94.3 %, docs/benchmarks.md). A generous bound, distinct from the
// benchmarks' targets. (At two minutes the share depends on the first few
// goals more than on anything else: seed 1 gave 75 to 98 % over the code of
// the last sessions, 75.6 % now.)
TEST_F(SimTool, ClosedLoopUgvExploresMostOfTheOfficeFloor) {
  const auto doc = explore("--world office --seed 1 --agents ugv:1 --duration 150", "result");
  ASSERT_TRUE(doc.has_value());
  EXPECT_GT(doc->at("final").at("fraction").get<double>(), 0.8) << doc->at("final").dump();
  EXPECT_FALSE(doc->at("timeline").empty());
  EXPECT_GT(doc->at("update_compute_ms").at("count").get<int>(), 10);
  // Updates in its first 100 m, none after a kilometre (150 s at 1 m/s).
  EXPECT_GT(doc->at("update_compute_ms").at("count_first_100m").get<int>(), 10);
  EXPECT_GT(doc->at("update_compute_ms").at("median_first_100m").get<double>(), 0.0);
  EXPECT_EQ(doc->at("update_compute_ms").at("count_after_1km").get<int>(), 0);
  EXPECT_TRUE(doc->at("update_compute_ms").at("median_after_1km").is_null());
}

// Navigation from sensing alone: a UGV at the foot of the building's
// stair, told to go to the landing 1.75 m up, climbs the flight tread by
// tread as it sees them (the treads above its LiDAR are seen only once it
// is on the lower ones) and arrives. Seed 1 arrives at 13 s.
TEST_F(SimTool, AUgvToldToGoUpAFlightClimbsIt) {
  const auto doc = explore(
      "--world building --seed 1 --agents ugv:1 --duration 25 --start 1.2,2.55,0,0 "
      "--behaviour goto --goal 4.9,2.55,1.75",
      "goto");
  ASSERT_TRUE(doc.has_value());
  const auto& agent = doc->at("agents").at(0);
  EXPECT_EQ(agent.at("final_mode"), "idle") << agent.dump();  // arrived: the goto is over
  EXPECT_GT(agent.at("final_position")[2].get<double>(), 1.2) << agent.dump();
  EXPECT_GT(agent.at("final_position")[0].get<double>(), 3.8) << agent.dump();
  EXPECT_EQ(agent.at("goals_failed"), 0) << agent.dump();  // not given up
  // The track: every 10 s, rising up the flight.
  const auto& track = agent.at("track");
  ASSERT_EQ(track.size(), 4u);  // 0, 10, 20 s and the end
  EXPECT_DOUBLE_EQ(track[0][0].get<double>(), 0.0);
  EXPECT_NEAR(track[0][3].get<double>(), 0.0, 0.05);
  EXPECT_GT(track[2][3].get<double>(), 1.2);
}

// Exploring from the foot of a stair, the frontiers up it pull the UGV to
// the next storey (3.5 m up, round the half landing at 1.75 m). Its
// observer, put up the stair, stays there when an update from a place on
// the way offers only a lower one: when it dropped back to the foot at
// every other update, the robot turned between the stair and the ground
// floor and got no higher than 1.2 m in 90 s. Seed 1 is at 3.5 m at 40 s.
TEST_F(SimTool, AUgvExploringFromAStairsFootClimbsToTheNextStorey) {
  const auto doc = explore(
      "--world building --seed 1 --agents ugv:1 --duration 45 --start 39.3,2.55,0,180", "stair");
  ASSERT_TRUE(doc.has_value());
  const auto& agent = doc->at("agents").at(0);
  double highest = 0.0;
  for (const auto& p : agent.at("track")) highest = std::max(highest, p[3].get<double>());
  EXPECT_GT(highest, 3.0) << agent.dump();
}

// Explore-sync (issue 4): with the base station's link short, the UGV
// explores, turns back when the time is up, returns until the link is up,
// stays to upload, then goes back to where it turned and explores again
// (the paper's agents did not go back; it named that a flaw).
// Seed 1 turns at 40 s, syncs at 53 s and resumes exploring at 70.5 s.
TEST_F(SimTool, ExploreSyncReturnsToItsRegionAfterSyncing) {
  const auto result = explore(
      "--world office --seed 1 --agents ugv:1 --duration 85 --behaviour explore-sync "
      "--sync 40 --comms-range 5",
      "sync");
  ASSERT_TRUE(result.has_value());
  const nlohmann::json& doc = *result;
  const auto& events = doc.at("agents").at(0).at("sync_events");
  auto pos = [](const nlohmann::json& e) {
    return core::Vec3(e.at("position")[0], e.at("position")[1], e.at("position")[2]);
  };
  std::optional<core::Vec3> turned;
  bool synced = false;
  std::optional<core::Vec3> resumed_at;
  for (const auto& e : events) {
    const std::string phase = e.at("phase");
    if (phase == "returning" && !turned) turned = pos(e);
    if (phase == "syncing" && turned) synced = true;
    if (phase == "exploring" && synced && !resumed_at) resumed_at = pos(e);
  }
  ASSERT_TRUE(turned.has_value()) << events.dump();
  ASSERT_TRUE(synced) << events.dump();
  ASSERT_TRUE(resumed_at.has_value()) << events.dump();
  // Back where it turned, within the goal tolerance plus a step.
  EXPECT_LT((*resumed_at - *turned).norm(), 1.5) << events.dump();
  // It had gone out of range: the return was real.
  const auto& modes = doc.at("agents").at(0).at("distance_per_mode_m");
  EXPECT_GT(modes.at("explore_sync").get<double>(), 10.0);
}

// The dense baseline runs in the same harness, with the same selection.
// The agents' pipelines run in parallel, and the run is the same whatever
// the thread count: the same timeline, tracks and goal counts, sample for
// sample (a UAV among them, its flight planner included).
TEST_F(SimTool, TheResultDoesNotDependOnTheThreadCount) {
  const std::string run = "--world office --seed 2 --agents ugv:2,uav:1 --duration 20";
  const auto one = explore(run + " --threads 1", "one");
  const auto three = explore(run + " --threads 3", "three");
  ASSERT_TRUE(one.has_value() && three.has_value());
  EXPECT_EQ(one->at("timeline"), three->at("timeline"));
  EXPECT_EQ(one->at("final"), three->at("final"));
  // The ground truth takes a step's turns in the next step's parallel
  // phase; a sample first adds those still pending, so the one at t = 0
  // counts the first turns.
  EXPECT_GT(one->at("timeline").at(0).at("observed_free_m3").get<double>(), 0.0);
  EXPECT_EQ(one->at("timeline").back().at("observed_free_m3"),
            one->at("final").at("observed_free_m3"));
  ASSERT_EQ(one->at("agents").size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& x = one->at("agents").at(i);
    const auto& y = three->at("agents").at(i);
    EXPECT_EQ(x.at("track"), y.at("track")) << i;
    EXPECT_EQ(x.at("distance_m"), y.at("distance_m")) << i;
    EXPECT_EQ(x.at("goals_selected"), y.at("goals_selected")) << i;
    EXPECT_EQ(x.at("updates"), y.at("updates")) << i;
    EXPECT_GT(x.at("updates").get<int>(), 0) << i;
  }
}

TEST_F(SimTool, OctomapFrontiersDriveTheSameLoop) {
  const auto result =
      explore("--world office --seed 1 --agents ugv:1 --duration 60 --frontiers octomap", "octo");
  ASSERT_TRUE(result.has_value());
  const nlohmann::json& doc = *result;
  EXPECT_EQ(doc.at("run").at("frontiers"), "octomap");
  EXPECT_GT(doc.at("final").at("fraction").get<double>(), 0.15);
  EXPECT_GT(doc.at("agents").at(0).at("updates").get<int>(), 5);
  EXPECT_GT(doc.at("agents").at(0).at("compute_s").get<double>(), 0.0);
}

}  // namespace
}  // namespace sightline::test
