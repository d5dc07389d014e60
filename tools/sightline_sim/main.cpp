// sightline-sim: simulated worlds, LiDAR scans and scripted trajectories.
// See README.md ("sightline-sim") for usage.
#include <CLI/CLI.hpp>
#include <string>

#include "explore.h"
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

  tools::ExploreArgs ex;
  bool no_progress = false;
  auto* explore = app.add_subcommand("explore", "Closed-loop exploration by a simulated team");
  add_world_options(explore, ex.world);
  explore->add_option("--agents", ex.agents, "Team, e.g. ugv:1 or ugv:5,uav:2");
  explore->add_option("--start", ex.start, "Start the team here X,Y,Z[,YAW_DEG] (ground below it)");
  explore->add_option("--duration", ex.duration_s, "Simulated seconds");
  explore->add_option("--run-seed", ex.seed, "Seed of the sensor noise");
  explore->add_option("--selector", ex.selector, "paper, nearest or largest")
      ->check(CLI::IsMember({"paper", "nearest", "largest"}));
  explore
      ->add_option("--frontiers", ex.frontiers,
                   "visibility (the paper's) or octomap (the dense baseline)")
      ->check(CLI::IsMember({"visibility", "octomap"}));
  explore->add_option("--behaviour", ex.behaviour, "explore or explore-sync")
      ->check(CLI::IsMember({"explore", "explore-sync"}));
  explore->add_option("--sync", ex.sync_s, "Explore-sync: seconds of exploring between syncs");
  explore->add_option("--lidar", ex.lidar, "vlp16 or vlp16-rotating (default)");
  explore->add_option("--comms-range", ex.comms_range_m, "Link range to the base station, metres");
  explore->add_option("--out", ex.out, "Write result.json here");
  explore->add_flag("--no-progress", no_progress, "No progress bar");

  CLI11_PARSE(app, argc, argv);
  if (*explore) {
    ex.progress = !no_progress;
    return tools::run_explore(ex);
  }
  if (*world) return tools::run_world(world_args, out, reachability);
  if (*scan) return tools::run_scan(scan_args, pose, lidar, noise_seed, scan_out);
  return tools::run_trajectory(traj_args, waypoints, speed, traj_lidar, traj_seed, max_scans,
                               out_dir);
}
