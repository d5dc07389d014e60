#pragma once

// An agent's DDS side, around an agent::Agent its host owns and drives
// (sightline-agent's replay, sightline-sim run's closed loop): after each
// scan it publishes what the agent knows (status, trajectory, frontier
// summaries with disposes, viewpoints, topometric nodes and edges) and executes the
// commands addressed to it, acknowledging each (docs/api.md "Commands").
// DDS stays in agent_node.cpp.
//
// Link gating: while set_link() says the link to the base station is down,
// nothing is published and no command is taken (they wait in the reader,
// keep-last-1 per agent). When it comes back up the node publishes the
// latest state at once: the status, every frontier whose version the base
// has not seen, disposes of those gone meanwhile, and the nodes it missed;
// intermediate versions are never sent (what a reconnecting reader of a
// keep-last-1 topic would get anyway).
// Viewpoints: every viewpoint the agent keeps is sent once (its mesh does
// not change) and disposed when the agent evicts it; a mesh beyond the
// wire's limits (api/limits.h) is counted and not sent.

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sightline/agent/agent.h"
#include "sightline/core/result.h"

namespace sightline::tools {

struct AgentNodeOptions {
  /// Home base (return-home's target), world, metres.
  core::Vec3 home = core::Vec3::Zero();
  std::uint32_t domain_id = 0;
  std::string partition;
  /// A goto or return-home completes when the agent counts its target
  /// reached (Agent::arrived_at) or its sensor is within this distance of
  /// it, metres.
  double arrive_tolerance_m = 1.0;
  /// Acknowledgement instances kept registered (older ones are unregistered).
  std::size_t acks_kept = 16;
};

/// Counters for the log at exit and for tests.
struct AgentNodeStats {
  std::size_t scans = 0;
  std::size_t frontiers_published = 0;
  std::size_t frontiers_disposed = 0;
  std::size_t viewpoints_published = 0;
  std::size_t viewpoints_disposed = 0;
  std::size_t viewpoints_too_large = 0;
  std::size_t topo_nodes_published = 0;
  std::size_t topo_nodes_dropped = 0;  ///< beyond 2^20 in one boot
  std::size_t corrections_published = 0;
  std::size_t commands_received = 0;
  std::size_t commands_rejected = 0;
  std::size_t publish_errors = 0;
};

class AgentNode {
 public:
  /// `agent` must outlive the node; the node calls its commands
  /// (explore, go_to, ...) and reads its state, the host feeds it scans.
  static core::Result<std::unique_ptr<AgentNode>> create(agent::Agent& agent,
                                                         const AgentNodeOptions& options);
  ~AgentNode();
  AgentNode(const AgentNode&) = delete;
  AgentNode& operator=(const AgentNode&) = delete;

  /// After the host ran agent::Agent::on_scan for one LiDAR turn ending at
  /// `time_s` with the sensor at `sensor_position`, heading `yaw_rad`:
  /// watches the command in progress and publishes (when the link is up).
  void after_scan(double time_s, const core::Vec3& sensor_position, double yaw_rad);
  /// After the host applied a loop closure (agent::Agent::correct_poses, which
  /// must have succeeded): publishes a pose correction per pose (held while
  /// the link is down, the latest per pose) and re-sends what moved with
  /// them (at once while the link is up): viewpoints anchored to a corrected pose,
  /// topometric nodes placed at one with their edges, and frontiers whose
  /// mean moved (a new wire version). Each corrected pose stays an instance
  /// of the transient-local writer (about 100 bytes), so a late reader gets
  /// every correction.
  void on_corrections(double time_s, std::span<const core::PoseCorrection> corrections);
  /// The link to the base station (forwarded to the agent too). Going up
  /// publishes the latest state.
  void set_link(double time_s, bool up);
  bool link_up() const;
  /// Waits for commands until `deadline` (or wake()), executes and
  /// acknowledges those addressed to this agent. `time_s`: mission clock.
  /// Returns at once while the link is down.
  void serve_commands(double time_s, std::chrono::steady_clock::time_point deadline);
  /// Publishes the status again (a heartbeat while replay is over).
  void publish_status(double time_s);
  /// Waits until every matched reader acknowledged what the node's reliable
  /// writers sent (before a host exits), or `deadline`; false on timeout.
  /// Cyclone does not wait for a reader that has not answered a heartbeat yet.
  bool flush(std::chrono::steady_clock::time_point deadline);
  /// Wakes serve_commands() from another thread (a signal watcher).
  void wake();

  AgentNodeStats stats() const;

 private:
  struct Impl;
  explicit AgentNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::tools
