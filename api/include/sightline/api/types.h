#pragma once

// What travels on the wire, as plain C++ values free of DDS: one type per
// topic (docs/api.md lists the topics) and the key that names an instance.
// Frontier summaries travel as core::FrontierSummary itself. Hosts (agent,
// server, storage adapters) work with these; only the translation units that
// talk DDS include messages.h and convert.h.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/topometric_map.h"
#include "sightline/core/trajectory.h"

namespace sightline::api {

enum class VehicleKind : std::uint8_t { kUgv = 0, kUav = 1 };

/// What an agent is doing (commands set it; explore-sync cycles by itself).
enum class AgentMode : std::uint8_t {
  kIdle = 0,
  kExplore = 1,
  kExploreSync = 2,
  kGoto = 3,
  kStop = 4,
  kReturnHome = 5,
};

/// Phases of explore-sync; kExploring in every other mode.
enum class SyncPhase : std::uint8_t { kExploring = 0, kReturning = 1, kSyncing = 2, kResuming = 3 };

/// An agent's own view of its link to the base station.
enum class LinkState : std::uint8_t { kDown = 0, kUp = 1 };

enum class CommandKind : std::uint8_t {
  kExplore = 0,
  kExploreSync = 1,  ///< explore for duration_s, return to sync, resume
  kGotoPoint = 2,
  kGotoFrontier = 3,
  kGotoNode = 4,
  kStop = 5,
  kReturnHome = 6,
};

enum class AckState : std::uint8_t { kAccepted = 0, kRejected = 1, kCompleted = 2, kFailed = 3 };

/// A topometric edge as agents publish it: along their own trajectory, or a
/// traversable path they found (core::TopoEdgeKind::kDetected).
enum class TopoEdgeKind : std::uint8_t { kTrajectory = 0, kTraversable = 1 };

/// Short stable names, e.g. "explore_sync"; "unknown" for a value out of range.
const char* to_string(VehicleKind kind);
const char* to_string(AgentMode mode);
const char* to_string(SyncPhase phase);
const char* to_string(LinkState link);
const char* to_string(CommandKind kind);
const char* to_string(AckState state);
const char* to_string(TopoEdgeKind kind);

/// Topic rt/sightline/agent_status, one instance per agent.
struct AgentStatus {
  core::AgentId agent = 0;
  VehicleKind kind = VehicleKind::kUgv;
  core::Vec3 position = core::Vec3::Zero();  ///< world, metres
  double yaw_rad = 0.0;
  AgentMode mode = AgentMode::kIdle;
  SyncPhase sync_phase = SyncPhase::kExploring;
  std::optional<core::Vec3> goal;                  ///< world, metres
  std::optional<core::FrontierKey> goal_frontier;  ///< the frontier the goal observes
  LinkState link = LinkState::kDown;
  double stamp_s = 0.0;     ///< mission clock
  double distance_m = 0.0;  ///< travelled since the start
  /// The agent's geofence, min and max corners (world, metres): none of its
  /// own choices, nor the base station's assignments, lie outside.
  std::optional<std::pair<core::Vec3, core::Vec3>> mission_area;
  /// The onboard process's boot number (core::Boot, at most core::kMaxBoot).
  core::Boot boot = 0;
};

/// Topic rt/sightline/trajectory (best effort), one instance per agent.
struct TrajectorySample {
  core::AgentId agent = 0;
  /// id, mission-clock time and body-to-world pose (rigid).
  core::TrajectoryPose pose;
};

/// Topic rt/sightline/pose_corrections, one instance per (agent, pose).
struct PoseCorrection {
  core::AgentId agent = 0;
  core::PoseCorrection correction;
  double stamp_s = 0.0;  ///< mission clock when the correction was made
};

/// Topic rt/sightline/viewpoints, one instance per (agent, viewpoint id).
struct Viewpoint {
  core::AgentId agent = 0;
  std::uint64_t viewpoint_id = 0;
  core::PoseId anchor = 0;
  double stamp_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();  ///< sensor origin, world, metres
  /// World frame, metres; sent as floats (about 0.06 mm at 1 km), at most
  /// kMaxViewpointVertices vertices and kMaxViewpointTriangles triangles.
  core::TriangleMesh mesh;
};

/// Topic rt/sightline/topo_nodes, one instance per (agent, node id).
struct TopoNode {
  core::AgentId agent = 0;
  std::uint32_t node_id = 0;
  core::TopoNodeKind kind = core::TopoNodeKind::kTrajectory;
  core::Vec3 position = core::Vec3::Zero();  ///< world, metres
  double stamp_s = 0.0;                      ///< pose time or the frontier's last update
  core::PoseId pose = 0;                     ///< trajectory nodes only
  core::FrontierKey frontier;                ///< frontier nodes only
};

/// Topic rt/sightline/topo_edges, one instance per (agent, from, to); both
/// ends are nodes of the same agent's map.
struct TopoEdge {
  core::AgentId agent = 0;
  std::uint32_t from = 0;
  std::uint32_t to = 0;
  TopoEdgeKind kind = TopoEdgeKind::kTrajectory;
  double length_m = 0.0;
};

/// A topometric node of some agent's map.
struct TopoNodeRef {
  core::AgentId agent = 0;
  std::uint32_t node_id = 0;
  friend auto operator<=>(const TopoNodeRef&, const TopoNodeRef&) = default;
};

/// Topic rt/sightline/commands, one instance per target agent: its current
/// order. Only the fields of `kind` are meaningful.
struct Command {
  std::uint64_t command_id = 0;  ///< > 0, unique per mission
  core::AgentId target = 0;
  CommandKind kind = CommandKind::kStop;
  double duration_s = 0.0;                       ///< kExploreSync
  core::Vec3 target_point = core::Vec3::Zero();  ///< kGotoPoint, world, metres
  bool explore_after = false;                    ///< kGotoPoint: explore once there
  core::FrontierKey frontier;                    ///< kGotoFrontier
  TopoNodeRef node;                              ///< kGotoNode
  double issued_s = 0.0;                         ///< mission clock
};

/// Topic rt/sightline/command_acks, one instance per (agent, command id).
struct CommandAck {
  std::uint64_t command_id = 0;
  core::AgentId agent = 0;
  AckState state = AckState::kAccepted;
  std::string reason;  ///< UTF-8, at most kMaxAckReasonBytes bytes
  double stamp_s = 0.0;
};

/// Topic rt/sightline/sim/coverage (simulator ground truth), one instance
/// per sample.
struct CoverageSample {
  std::uint32_t index = 0;   ///< 0, 1, 2, ... in time order
  double stamp_s = 0.0;      ///< the simulator's clock (its agents' stamps)
  double explored_m3 = 0.0;  ///< observed reachable free volume
  double reachable_m3 = 0.0;
  double distance_m = 0.0;  ///< the team's, so far
  /// explored / reachable (0 when nothing is reachable).
  double fraction() const { return reachable_m3 > 0.0 ? explored_m3 / reachable_m3 : 0.0; }
};

// Instance keys: what names one instance of a topic (its @key fields).

struct AgentKey {
  core::AgentId agent = 0;
  friend auto operator<=>(const AgentKey&, const AgentKey&) = default;
};
struct PoseKey {
  core::AgentId agent = 0;
  core::PoseId pose = 0;
  friend auto operator<=>(const PoseKey&, const PoseKey&) = default;
};
struct ViewpointKey {
  core::AgentId agent = 0;
  std::uint64_t viewpoint_id = 0;
  friend auto operator<=>(const ViewpointKey&, const ViewpointKey&) = default;
};
struct TopoEdgeKey {
  core::AgentId agent = 0;
  std::uint32_t from = 0;
  std::uint32_t to = 0;
  friend auto operator<=>(const TopoEdgeKey&, const TopoEdgeKey&) = default;
};
struct CoverageKey {
  std::uint32_t index = 0;
  friend auto operator<=>(const CoverageKey&, const CoverageKey&) = default;
};
struct CommandAckKey {
  core::AgentId agent = 0;
  std::uint64_t command_id = 0;
  friend auto operator<=>(const CommandAckKey&, const CommandAckKey&) = default;
};

}  // namespace sightline::api
