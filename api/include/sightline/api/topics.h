#pragma once

// The one place that says, for every topic, its name and its QoS (free of
// DDS types; dds.h turns a QosProfile into Cyclone's QoS). The reasons are
// in docs/api.md "Topics and QoS"; change both together.
//
// Names follow ROS 2's mapping: ROS topic /sightline/<name> is the DDS topic
// rt/sightline/<name>, and the IDL struct sightline::msg::dds_::Name_ is the
// ROS message sightline/msg/Name.

#include <array>
#include <cstdint>
#include <string_view>

namespace sightline::api {

enum class Reliability : std::uint8_t { kBestEffort, kReliable };
enum class Durability : std::uint8_t { kVolatile, kTransientLocal };

/// The QoS of a topic; readers and writers of the topic use the same.
struct QosProfile {
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kTransientLocal;
  /// History KEEP_LAST with this depth per instance, >= 1. Never KEEP_ALL:
  /// while a link is down for minutes a KEEP_ALL writer either blocks or
  /// grows without bound; keep-last replaces an instance's older samples.
  std::int32_t history_depth = 1;
  /// Reliable writers only: the longest a write may block, seconds. With
  /// KEEP_LAST a write never waits for a slow reader; this bounds the wait
  /// for Cyclone's own resources.
  double max_blocking_time_s = 0.1;
  /// Whether unregistering an instance (or deleting its writer) disposes it.
  /// false: only an explicit dispose means "removed"; an agent process that
  /// exits leaves its instances NOT_ALIVE_NO_WRITERS, not deleted.
  bool autodispose_unregistered = false;

  friend bool operator==(const QosProfile&, const QosProfile&) = default;
};

/// DDS topic names.
namespace topic_names {
inline constexpr std::string_view kAgentStatus = "rt/sightline/agent_status";
inline constexpr std::string_view kTrajectory = "rt/sightline/trajectory";
inline constexpr std::string_view kPoseCorrections = "rt/sightline/pose_corrections";
inline constexpr std::string_view kFrontiers = "rt/sightline/frontiers";
inline constexpr std::string_view kViewpoints = "rt/sightline/viewpoints";
inline constexpr std::string_view kTopoNodes = "rt/sightline/topo_nodes";
inline constexpr std::string_view kTopoEdges = "rt/sightline/topo_edges";
inline constexpr std::string_view kCommands = "rt/sightline/commands";
inline constexpr std::string_view kCommandAcks = "rt/sightline/command_acks";
inline constexpr std::string_view kCoverage = "rt/sightline/sim/coverage";
}  // namespace topic_names

/// Trajectory samples keep this many per agent: one scan period each (0.1 s),
/// so a reader that stalls for 1.6 s still gets the most recent ones.
inline constexpr std::int32_t kTrajectoryHistoryDepth = 16;

// QoS per topic.

/// State: reliable, transient-local, keep-last-1 per instance.
QosProfile agent_status_qos();
/// Best effort, volatile, keep-last-16 per agent: high rate, superseded.
QosProfile trajectory_qos();
/// Reliable, transient-local, keep-last-1 per (agent, pose).
QosProfile pose_corrections_qos();
/// State: reliable, transient-local, keep-last-1 per (owner, uid).
QosProfile frontiers_qos();
/// State: reliable, transient-local, keep-last-1 per (agent, viewpoint).
QosProfile viewpoints_qos();
/// State: reliable, transient-local, keep-last-1 per (agent, node).
QosProfile topo_nodes_qos();
/// State: reliable, transient-local, keep-last-1 per (agent, from, to).
QosProfile topo_edges_qos();
/// Reliable, transient-local, keep-last-1 per target agent (latest order wins).
QosProfile commands_qos();
/// Reliable, transient-local, keep-last-1 per (agent, command id).
QosProfile command_acks_qos();
/// Reliable, transient-local, keep-last-1 per sample (the whole series).
QosProfile coverage_qos();

/// A topic's name, its DDS type name and QoS, for documentation, tools and
/// tests.
struct TopicInfo {
  std::string_view name;
  std::string_view type_name;
  QosProfile qos;
};

/// Every topic of the wire, in the order of docs/api.md.
std::array<TopicInfo, 10> all_topics();

}  // namespace sightline::api
