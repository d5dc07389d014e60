#pragma once

// sightline-sim explore: the closed loop. The simulator moves the vehicles
// and casts their LiDARs; each agent plans only from what it has sensed; the
// ground truth scores the run. Writes result.json.
//
// sightline-sim run is the same loop with every agent also on DDS
// (ExploreArgs::dds): its own participant, publishing its state while the
// comms model says its link to the base station is up and the latest state
// when it comes back, executing the commands it receives then. Teammates
// still exchange summaries in process, as in explore.

#include <cstddef>
#include <cstdint>
#include <string>

#include "sim_tool.h"

namespace sightline::tools {

struct ExploreArgs {
  WorldArgs world;
  /// "ugv:N,uav:M" (either part optional).
  std::string agents = "ugv:1";
  /// "X,Y,Z": start the team here (on the ground below it) instead of at
  /// the world's starts.
  std::string start;
  double duration_s = 600.0;
  std::uint64_t seed = 1;
  /// paper | nearest | largest
  std::string selector = "paper";
  /// visibility | octomap
  std::string frontiers = "visibility";
  /// explore | explore-sync
  /// explore | explore-sync | goto (every agent to `goal`: a navigation check)
  std::string behaviour = "explore";
  /// goto: X,Y,Z in metres (a UGV's base on the ground, a UAV's centre).
  std::string goal;
  double sync_s = 180.0;
  /// vlp16 | vlp16-rotating
  std::string lidar = "vlp16-rotating";
  /// Comms range to the base station (at the first start), metres.
  double comms_range_m = 60.0;
  std::string out;
  /// Print a progress bar on stderr when it is a terminal.
  bool progress = true;
  /// Threads the agents' onboard pipelines run on at each step (each agent
  /// on one thread at a time; the world, vehicles and ground truth stay on
  /// the main thread). 0: one per core, at most one per agent. The result
  /// is the same for every value.
  unsigned threads = 0;
  /// Each agent's latest stored viewpoints its summary carries to
  /// teammates (AgentOptions::shared_viewpoints); 0 (the default) shares
  /// what the paper's agents share and no more.
  std::size_t shared_viewpoints = 0;

  // sightline-sim run: every agent also has its own DDS participant and
  // publishes to the base station, gated by the comms model (AgentNode).
  bool dds = false;
  std::uint32_t domain_id = 0;
  std::string partition;
  /// run: where the simulated robots count their boots (as sightline-agent
  /// --state-dir). Empty: every agent is boot 0, which is right against a
  /// fresh mission database (deploy/run.sh makes one per run).
  std::string state_dir;
  /// Simulated seconds per wall-clock second; 0 runs as fast as possible.
  double realtime = 1.0;
};

int run_explore(const ExploreArgs& args);

}  // namespace sightline::tools
