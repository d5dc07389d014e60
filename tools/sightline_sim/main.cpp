// sightline-sim: simulated worlds, LiDAR scans and scripted trajectories.
// See README.md ("sightline-sim") for usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "explore.h"
#include "sightline/api/dds_config.h"
#include "sim_tool.h"

namespace {

void add_world_options(CLI::App* cmd, sightline::tools::WorldArgs& w, bool required = true) {
  auto* opt = cmd->add_option("--world,--name", w.world,
                              "Generated world (building, mine, office) or a mesh file "
                              "(.dae, .obj, .ply, .stl)");
  if (required) opt->required();
  cmd->add_option("--seed", w.seed, "Seed of a generated world and of the sensor noise");
  cmd->add_option("--up", w.up, "Mesh files: which file axis is up (x, y or z)")
      ->check(CLI::IsMember({"x", "y", "z"}));
  cmd->add_option("--scale", w.scale, "Mesh files: scale after the file's own unit");
  cmd->add_option("--bounds", w.bounds,
                  "Explorable box XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in metres (overrides the world's)");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sightline;
  CLI::App app{"Sightline simulator: worlds, LiDAR scans and trajectories"};
  app.set_version_flag("--version", "sightline-sim 0.1.0");
  app.require_subcommand(1);

  tools::WorldArgs world_args;
  std::string out;
  auto* world = app.add_subcommand("world", "Generate or load a world and export its mesh");
  add_world_options(world, world_args);
  world->add_option("--out", out, "Write the mesh here (.obj or .ply)");
  bool reachability = false;
  world->add_flag("--reachability", reachability,
                  "Also report the free, UGV- and UAV-reachable volumes");
  bool landmarks = false;
  world->add_flag("--landmarks", landmarks,
                  "Also list the world's landmarks (stairs, doors, rooms, shaft) and starts");

  tools::WorldArgs scan_args;
  std::string pose, scan_out, lidar = "vlp16";
  std::uint64_t noise_seed = 1;
  auto* scan = app.add_subcommand("scan", "One LiDAR scan at a pose, written as PCD");
  add_world_options(scan, scan_args);
  scan->add_option("--pose", pose, "Sensor position X,Y,Z[,YAW_DEG]")->required();
  scan->add_option("--out", scan_out, "PCD file to write")->required();
  scan->add_option("--lidar", lidar, "vlp16 (level, fixed) or vlp16-rotating");
  scan->add_option("--noise-seed", noise_seed, "Seed of the range noise");

  tools::WorldArgs traj_args;
  std::string waypoints, out_dir, traj_lidar = "vlp16";
  double speed = 1.0;
  std::size_t max_scans = 0;
  std::uint64_t traj_seed = 1;
  auto* traj = app.add_subcommand("trajectory", "Scans along a scripted path, one per LiDAR turn");
  add_world_options(traj, traj_args);
  traj->add_option("--waypoints", waypoints, "Sensor positions X,Y,Z;X,Y,Z;...")->required();
  traj->add_option("--speed", speed, "Speed along the path, m/s");
  traj->add_option("--lidar", traj_lidar, "vlp16 (level, fixed) or vlp16-rotating");
  traj->add_option("--max-scans", max_scans, "Stop after this many scans (0 = the whole path)");
  traj->add_option("--noise-seed", traj_seed, "Seed of the range noise");
  traj->add_option("--out", out_dir, "Directory for scan_NNNNNN.pcd and trajectory.csv")
      ->required();

  auto add_explore_options = [&](CLI::App* cmd, tools::ExploreArgs& e, bool& quiet) {
    add_world_options(cmd, e.world);
    cmd->add_option("--agents", e.agents, "Team, e.g. ugv:1 or ugv:5,uav:2");
    cmd->add_option("--start", e.start, "Start the team here X,Y,Z[,YAW_DEG] (ground below it)");
    cmd->add_option("--duration", e.duration_s, "Simulated seconds");
    cmd->add_option("--run-seed", e.seed, "Seed of the sensor noise");
    cmd->add_option("--threads", e.threads,
                    "Threads for the agents' onboard pipelines (0: one per core, at most one per "
                    "agent); the result does not depend on it")
        ->check(CLI::Range(0u, 256u));
    cmd->add_option("--shared-viewpoints", e.shared_viewpoints,
                    "Latest stored viewpoints each agent shares with teammates, whose own "
                    "frontiers they observed go (0: the paper's sharing, none)")
        ->check(CLI::Range(std::size_t{0}, std::size_t{1000}));
    cmd->add_option("--selector", e.selector, "paper, nearest or largest")
        ->check(CLI::IsMember({"paper", "nearest", "largest"}));
    cmd->add_option("--frontiers", e.frontiers,
                    "visibility (the paper's) or octomap (the dense baseline)")
        ->check(CLI::IsMember({"visibility", "octomap"}));
    cmd->add_option("--behaviour", e.behaviour,
                    "explore, explore-sync, or goto (every agent to --goal: a navigation check)")
        ->check(CLI::IsMember({"explore", "explore-sync", "goto"}));
    cmd->add_option("--goal", e.goal, "goto: X,Y,Z in metres (a UGV's base, a UAV's centre)");
    cmd->add_option("--sync", e.sync_s, "Explore-sync: seconds of exploring between syncs");
    cmd->add_option("--lidar", e.lidar, "vlp16 or vlp16-rotating (default)");
    cmd->add_option("--comms-range", e.comms_range_m, "Link range to the base station, metres");
    cmd->add_option("--out", e.out, "Write result.json here");
    cmd->add_flag("--no-progress", quiet, "No progress bar");
  };
  tools::ExploreArgs ex;
  bool no_progress = false;
  auto* explore = app.add_subcommand("explore", "Closed-loop exploration by a simulated team");
  add_explore_options(explore, ex, no_progress);

  tools::ExploreArgs run_args;
  run_args.dds = true;
  bool run_quiet = false;
  auto* run = app.add_subcommand(
      "run",
      "explore with every agent on DDS, publishing to sightline-server through the comms model");
  add_explore_options(run, run_args, run_quiet);
  run->add_option("--domain", run_args.domain_id, "DDS domain id")->check(CLI::Range(0, 230));
  run->add_option("--partition", run_args.partition, "DDS partition (default: the default one)");
  run->add_option("--state-dir", run_args.state_dir,
                  "Count the agents' boots here, as sightline-agent does, to run again against "
                  "the same mission database (default: every agent is boot 0)");
  run->add_option("--realtime", run_args.realtime,
                  "Simulated seconds per wall second (default 1; 0: as fast as possible)")
      ->check(CLI::Range(0.0, 1000.0));

  CLI11_PARSE(app, argc, argv);
  if (*explore) {
    ex.progress = !no_progress;
    return tools::run_explore(ex);
  }
  if (*run) {
    // Before any participant or thread: loopback unless CYCLONEDDS_URI says otherwise.
    if (auto uri = api::ensure_dds_config(); !uri) {
      std::fprintf(stderr, "sightline-sim run: error: %s\n", uri.error().message.c_str());
      return 1;
    }
    run_args.progress = !run_quiet;
    return tools::run_explore(run_args);
  }
  if (*world) return tools::run_world(world_args, out, reachability, landmarks);
  if (*scan) return tools::run_scan(scan_args, pose, lidar, noise_seed, scan_out);
  return tools::run_trajectory(traj_args, waypoints, speed, traj_lidar, traj_seed, max_scans,
                               out_dir);
}
