// sightline-agent: one robot's onboard process on a replay of recorded scans
// (a directory of scan_NNNNNN.pcd files with trajectory.csv, as written by
// `sightline-sim trajectory`). Parses arguments and wires the replay to an
// AgentNode; the DDS side is in agent_node.cpp.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "agent_node.h"
#include "boot_counter.h"
#include "replay.h"
#include "sightline/api/dds_config.h"
#include "sightline/io/point_cloud_io.h"

int main(int argc, char** argv) {
  namespace tools = sightline::tools;
  CLI::App app{"sightline-agent: one robot's onboard process on a replay of recorded scans"};
  tools::AgentNodeOptions options;
  sightline::agent::AgentOptions agent_options;
  sightline::core::AgentId id = 1;
  std::string scans_dir;
  std::string kind = "ugv";
  std::string log_level = "info";
  double rate_hz = 10.0;
  bool exit_when_done = false;
  bool progress = false;
  std::string start_mode = "idle";
  std::vector<double> home;
  std::vector<double> sensor_band;
  std::vector<double> mission_area;
  std::string state_dir;
  app.add_option("--scans", scans_dir, "Directory of scan_*.pcd files (and trajectory.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--id", id, "Agent id")->check(CLI::Range(0u, 1000000u))->capture_default_str();
  app.add_option("--kind", kind, "ugv or uav")
      ->check(CLI::IsMember({"ugv", "uav"}))
      ->capture_default_str();
  app.add_option("--home", home, "Home base position x y z (default: the first scan's)")
      ->expected(3);
  app.add_option("--sensor-band", sensor_band,
                 "Elevation band MIN MAX (degrees) the LiDAR sees: the range sphere samples only "
                 "there (default: the recording's sensor.json, else every elevation)")
      ->expected(2)
      ->check(CLI::Range(-90.0, 90.0));
  app.add_option("--mission-area", mission_area,
                 "Geofence XMIN YMIN ZMIN XMAX YMAX ZMAX (metres, map frame): frontiers outside it "
                 "are tracked but never chosen (default: no limit)")
      ->expected(6);
  app.add_option("--state-dir", state_dir,
                 "Where this robot counts its boots (agent-<id>.boot): every id a restarted "
                 "process sends differs from the earlier boots' (default: "
                 "$XDG_STATE_HOME/sightline, else ~/.local/state/sightline)");
  app.add_option("--domain", options.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  app.add_option("--partition", options.partition, "DDS partition (default: the default one)");
  app.add_option("--rate", rate_hz, "Scans per second of the replay; 0: as fast as possible")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_flag("--exit-when-done", exit_when_done,
               "Exit after the last scan (default: keep serving commands until a signal)");
  app.add_option("--start-mode", start_mode,
                 "Mode before the first command: idle (wait for commands) or explore")
      ->check(CLI::IsMember({"idle", "explore"}))
      ->capture_default_str();
  app.add_flag("--progress", progress, "Print 'ready', 'scan <n>' and 'done' lines on stdout");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  spdlog::set_default_logger(spdlog::stderr_color_mt("sightline-agent"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (auto uri = sightline::api::ensure_dds_config(); !uri) {
    spdlog::error("{}", uri.error().message);
    return 1;
  }
  auto replay = tools::load_replay(scans_dir);
  if (!replay) {
    spdlog::error("{}", replay.error().message);
    return 1;
  }
  auto closures = tools::load_corrections(scans_dir, replay->size());
  if (!closures) {
    spdlog::error("{}", closures.error().message);
    return 1;
  }
  // The range sphere covers what the sensor saw, no more: sphere points in
  // its blind directions would be frontiers no scan can remove.
  if (sensor_band.size() == 2) {
    if (!(sensor_band[0] < sensor_band[1])) {
      spdlog::error("--sensor-band: MIN must be below MAX");
      return 1;
    }
    agent_options.pipeline.range_sphere.min_elevation_deg = sensor_band[0];
    agent_options.pipeline.range_sphere.max_elevation_deg = sensor_band[1];
  } else if (auto band = tools::load_sensor_band(scans_dir); !band) {
    spdlog::error("{}", band.error().message);
    return 1;
  } else if (*band) {
    agent_options.pipeline.range_sphere.min_elevation_deg = (*band)->min_deg;
    agent_options.pipeline.range_sphere.max_elevation_deg = (*band)->max_deg;
  } else {
    spdlog::warn("{}: no sensor.json and no --sensor-band: the range sphere covers every elevation",
                 scans_dir);
  }
  spdlog::info("range sphere over elevations [{}, {}] degrees",
               agent_options.pipeline.range_sphere.min_elevation_deg,
               agent_options.pipeline.range_sphere.max_elevation_deg);
  if (mission_area.size() == 6) {
    agent_options.mission_area =
        std::make_pair(sightline::core::Vec3(mission_area[0], mission_area[1], mission_area[2]),
                       sightline::core::Vec3(mission_area[3], mission_area[4], mission_area[5]));
  }
  agent_options.kind =
      kind == "uav" ? sightline::agent::VehicleKind::kUav : sightline::agent::VehicleKind::kUgv;
  if (home.size() == 3) {
    options.home = {home[0], home[1], home[2]};
  } else {
    sightline::tools::ReplayScan& first = replay->front();
    if (!first.pose_known) {
      auto cloud = sightline::io::load_point_cloud(first.file);
      if (cloud && cloud->sensor_origin) {
        first.start_position = *cloud->sensor_origin;
        first.start_yaw_rad = cloud->sensor_yaw_rad;
      }
    }
    options.home = first.start_position;
    if (agent_options.kind == sightline::agent::VehicleKind::kUgv) {
      options.home.z() -= agent_options.sensor_height_m;
    }
  }

  // Signals are taken by a watcher thread; every other thread has them blocked.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  if (auto st = sightline::agent::validate(agent_options); !st) {
    spdlog::error("agent options: {}", st.error().message);
    return 1;
  }
  // The boot is taken last, once everything else is known to be right: a
  // start refused for bad arguments uses none.
  std::filesystem::path state = state_dir;
  if (state.empty()) {
    auto d = tools::default_state_dir();
    if (!d) {
      spdlog::error("{}", d.error().message);
      return 1;
    }
    state = *d;
  }
  auto boot = tools::take_boot(state, id);
  if (!boot) {
    spdlog::error("{}", boot.error().message);
    return 1;
  }
  agent_options.boot = *boot;
  spdlog::info("agent {} boot {} (counted in {})", id, *boot, state.string());
  sightline::agent::Agent agent(id, agent_options, options.home);
  auto node = tools::AgentNode::create(agent, options);
  if (!node) {
    spdlog::error("{}", node.error().message);
    return 1;
  }
  if (start_mode == "explore") agent.explore();
  std::atomic<bool> stop{false};
  std::thread watcher([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    stop = true;
    (*node)->wake();
  });
  auto say = [progress](const std::string& line) {
    if (!progress) return;
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  say("ready");
  spdlog::info("agent {} ({}) replaying {} scans from {}", id, kind, replay->size(), scans_dir);

  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  double mission_s = 0.0;
  std::size_t n = 0;
  // The loop closures of the recording, by the scan after which each applies,
  // and the pose id the agent gave each scan (0: skipped).
  std::map<std::size_t, std::vector<tools::ReplayCorrection>> closure_after;
  for (const tools::ReplayCorrection& c : *closures) closure_after[c.after_scan].push_back(c);
  std::vector<sightline::core::PoseId> pose_of_scan(replay->size(), 0);
  auto apply_closure = [&](std::size_t k, double time_s) {
    const auto it = closure_after.find(k);
    if (it == closure_after.end()) return;
    std::vector<sightline::core::PoseCorrection> corrections;
    for (const tools::ReplayCorrection& c : it->second) {
      if (pose_of_scan[c.scan] == 0) {
        spdlog::warn("corrections.csv: scan {} was skipped: its correction is not applied", c.scan);
        continue;
      }
      sightline::core::PoseCorrection pc;
      pc.id = pose_of_scan[c.scan];
      pc.pose = Eigen::Translation3d(c.position) *
                Eigen::AngleAxisd(c.yaw_rad, sightline::core::Vec3::UnitZ());
      corrections.push_back(pc);
    }
    if (corrections.empty()) return;
    if (auto st = agent.correct_poses(corrections); !st) {
      spdlog::warn("loop closure after scan {} not applied: {}", k, st.error().message);
      return;
    }
    (*node)->on_corrections(time_s, corrections);
    spdlog::info("loop closure after scan {}: {} poses corrected", k, corrections.size());
  };
  for (std::size_t k = 0; k < replay->size(); ++k) {
    tools::ReplayScan scan = (*replay)[k];
    if (stop) break;
    auto cloud = sightline::io::load_point_cloud(scan.file);
    if (!cloud) {
      spdlog::warn("{}: skipped: {}", scan.file.string(), cloud.error().message);
      apply_closure(k, scan.time_s);
      continue;
    }
    if (!scan.pose_known) {
      if (!cloud->sensor_origin) {
        spdlog::warn("{}: skipped: no pose (no VIEWPOINT and no trajectory.csv)",
                     scan.file.string());
        apply_closure(k, scan.time_s);
        continue;
      }
      scan.start_position = *cloud->sensor_origin;
      scan.start_yaw_rad = cloud->sensor_yaw_rad;
    }
    std::vector<sightline::core::Vec3f> points, origins;
    tools::finite_points(*cloud, scan.start_position, points, origins);
    mission_s = scan.time_s;
    (*node)->set_link(scan.time_s, true);  // a replay has no comms model
    const sightline::core::PoseId before = agent.latest_pose_id();
    agent.on_scan(scan.time_s, points, origins, scan.start_position, scan.start_yaw_rad);
    if (agent.latest_pose_id() != before) pose_of_scan[k] = agent.latest_pose_id();
    (void)agent.take_path();  // the replay's vehicle follows the recording, not the plan
    (*node)->after_scan(scan.time_s, scan.start_position, scan.start_yaw_rad);
    apply_closure(k, scan.time_s);
    say("scan " + std::to_string(++n));
    // Commands between scans; the replay clock paces the scans.
    const auto next =
        rate_hz > 0.0 ? start + std::chrono::duration_cast<clock::duration>(
                                    std::chrono::duration<double>(static_cast<double>(n) / rate_hz))
                      : clock::now();
    (*node)->serve_commands(mission_s, next);
  }
  say("done");
  spdlog::info("replay done after {} scans", n);
  while (!stop && !exit_when_done) {
    // Keep the state on the wire (transient-local) and serve commands;
    // a status heartbeat each second advances the mission clock.
    mission_s += 1.0;
    (*node)->serve_commands(mission_s, clock::now() + std::chrono::seconds(1));
    if (!stop) (*node)->publish_status(mission_s);
  }
  // Transient-local state lives in this process: give matched readers the
  // chance to acknowledge it before it goes.
  if (!(*node)->flush(clock::now() + std::chrono::seconds(5))) {
    spdlog::warn("exiting with samples not acknowledged by every reader");
  }
  const tools::AgentNodeStats s = (*node)->stats();
  spdlog::info("{} scans, {} frontier versions published, {} disposed, {} commands ({} rejected)",
               s.scans, s.frontiers_published, s.frontiers_disposed, s.commands_received,
               s.commands_rejected);
  if (!stop) {
    pthread_kill(watcher.native_handle(), SIGTERM);
  }
  watcher.join();
  return 0;
}
