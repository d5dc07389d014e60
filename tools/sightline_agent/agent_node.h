#pragma once

// One robot's onboard process around agent::Agent: feeds it scans, publishes
// what it knows over DDS (status, trajectory, frontier summaries with
// disposes, topometric nodes and edges) and executes the commands addressed
// to it, acknowledging each (docs/api.md "Commands"). DDS stays in
// agent_node.cpp.
//
// Viewpoints are not published: agent::Agent keeps its viewpoints inside its
// FrontierTracker and does not expose them (yet).

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sightline/agent/agent.h"
#include "sightline/core/result.h"

namespace sightline::tools {

struct AgentNodeOptions {
  core::AgentId id = 1;
  agent::AgentOptions agent;
  core::Vec3 home = core::Vec3::Zero();
  std::uint32_t domain_id = 0;
  std::string partition;
  /// A goto or return-home completes within this distance of its target, metres.
  double arrive_tolerance_m = 1.0;
  /// Acknowledgement instances kept registered (older ones are unregistered).
  std::size_t acks_kept = 16;
};

/// Counters for the log at exit and for tests.
struct AgentNodeStats {
  std::size_t scans = 0;
  std::size_t frontiers_published = 0;
  std::size_t frontiers_disposed = 0;
  std::size_t topo_nodes_published = 0;
  std::size_t commands_received = 0;
  std::size_t commands_rejected = 0;
  std::size_t publish_errors = 0;
};

class AgentNode {
 public:
  static core::Result<std::unique_ptr<AgentNode>> create(const AgentNodeOptions& options);
  ~AgentNode();
  AgentNode(const AgentNode&) = delete;
  AgentNode& operator=(const AgentNode&) = delete;

  /// One LiDAR turn at `time_s` (see agent::Agent::on_scan); then publishes
  /// the new state.
  void on_scan(double time_s, const std::vector<core::Vec3f>& points,
               const std::vector<core::Vec3f>& origins, const core::Vec3& sensor_position,
               double yaw_rad);
  /// Waits for commands until `deadline` (or wake()), executes and
  /// acknowledges those addressed to this agent. `time_s`: mission clock.
  void serve_commands(double time_s, std::chrono::steady_clock::time_point deadline);
  /// Publishes the status again (a heartbeat while replay is over).
  void publish_status(double time_s);
  /// Starts exploring without a command (--start-mode explore).
  void explore();
  /// Wakes serve_commands() from another thread (a signal watcher).
  void wake();

  AgentNodeStats stats() const;

 private:
  struct Impl;
  explicit AgentNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::tools
