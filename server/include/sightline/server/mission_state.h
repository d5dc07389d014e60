#pragma once

// The base station's one in-memory picture of the mission (DESIGN.md
// "server": a single mission state, one writer thread, readers get
// snapshots). Free of DDS and SQLite: plain values of api/types.h and core.
//
// MissionFolder is the only code that changes a MissionState. It folds what
// the wire delivers (the api values) into the state and, for every change,
// adds the matching record to a storage::WriteBatch, so the state and the
// mission database change together. Rules follow the wire's contract
// (docs/api.md): a frontier changes only with a newer version, a dispose
// removes, "no writers" keeps the data and marks the agent unreachable.
//
// Snapshots are immutable copies (shared_ptr<const MissionState>); meshes are
// shared between snapshots, so a copy costs the maps, not the viewpoints.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sightline/api/types.h"
#include "sightline/core/frontier_summary.h"
#include "sightline/core/topometric_map.h"
#include "sightline/core/trajectory.h"
#include "sightline/storage/records.h"
#include "sightline/storage/result.h"
#include "sightline/storage/write_batch.h"

namespace sightline::server {

/// One agent as the base station knows it.
struct AgentState {
  core::AgentId id = 0;
  /// kUnknown until its first status arrives (data may come first).
  storage::AgentKind kind = storage::AgentKind::kUnknown;
  /// The latest status, if any arrived (or was reloaded).
  std::optional<api::AgentStatus> status;
  /// Server clock (Unix seconds) of the latest status.
  std::optional<double> last_heard_s;
  /// False once its status instance has no writer left (process gone, or a
  /// link outage past the DDS lease); its data is kept.
  bool reachable = false;
  /// The latest trajectory sample (or reloaded pose), body to world.
  std::optional<core::TrajectoryPose> latest_pose;
  /// The highest boot of its onboard process heard in a status (0 until
  /// then). Frontiers of earlier boots are retired when a later boot's
  /// status arrives, and dropped when they arrive after it.
  core::Boot boot = 0;
};

/// The whole mission in memory. Maps are in key order, so two states built
/// from the same database compare equal field by field.
struct MissionState {
  std::map<core::AgentId, AgentState> agents;
  /// Alive frontiers only.
  std::map<core::FrontierKey, core::FrontierSummary> frontiers;
  std::map<api::ViewpointKey, std::shared_ptr<const api::Viewpoint>> viewpoints;
  std::map<api::TopoNodeRef, api::TopoNode> topo_nodes;
  std::map<api::TopoEdgeKey, api::TopoEdge> topo_edges;
  /// The latest acknowledgement of every command seen this run (not reloaded:
  /// the command table holds the lifecycle).
  std::map<api::CommandAckKey, api::CommandAck> command_acks;
  /// A simulated mission's ground truth (sightline-sim), by sample index.
  /// Not in the database: the simulator's transient-local writer hands a
  /// restarted server the whole series again.
  std::map<std::uint32_t, api::CoverageSample> coverage;
  /// Increases with every change (readers can tell snapshots apart).
  std::uint64_t revision = 0;
};

/// Builds the state a restarted server starts from. Every agent starts
/// unreachable until its status arrives again; edge lengths are recomputed
/// from the nodes (the database does not keep them).
MissionState state_from_snapshot(const storage::MissionSnapshot& snapshot);

/// The status as the JSON the agents table keeps (status_json), and back.
std::string encode_status_json(const api::AgentStatus& status);
std::optional<api::AgentStatus> decode_status_json(const std::string& json, core::AgentId agent);

/// Counters of what the folder did, for logs and /metrics.
struct FoldStats {
  std::uint64_t changes = 0;          ///< changes applied to the state
  std::uint64_t stale_frontiers = 0;  ///< same or older version: ignored
  /// Trajectory samples of a pose a correction already replaced: ignored.
  std::uint64_t stale_poses = 0;
  /// Statuses and frontiers of an earlier boot than the agent's latest
  /// (a process that restarted): ignored.
  std::uint64_t stale_boot = 0;
  /// Live frontiers of an earlier boot removed when a later boot's status
  /// arrived (nothing will update or dispose them again).
  std::uint64_t retired_frontiers = 0;
  std::uint64_t records_refused = 0;  ///< refused by WriteBatch validation
  std::string last_refusal;
};

/// Folds wire values into a MissionState and a WriteBatch. `now_s` is the
/// server clock (Unix seconds) for last-heard and removal times.
class MissionFolder {
 public:
  explicit MissionFolder(MissionState initial = {}) : state_(std::move(initial)) {}
  /// Remembers the stamps of stored poses (after a restart), so that a
  /// correction of one keeps the pose's own time.
  void remember_pose_stamps(const std::vector<storage::PoseRecord>& poses);

  /// An agent that joins or becomes reachable again is also an event. A
  /// status of a later boot than the agent's (its process restarted) logs
  /// an event and retires the agent's live frontiers of earlier boots; its
  /// viewpoints, poses and topometric map stay (their ids never collide).
  void on_status(const api::AgentStatus& status, double now_s, storage::WriteBatch& batch);
  /// Keeps its data; logs an event the first time.
  void on_agent_unreachable(core::AgentId agent, double now_s, storage::WriteBatch& batch);
  void on_trajectory(const api::TrajectorySample& sample, storage::WriteBatch& batch);
  void on_pose_correction(const api::PoseCorrection& correction, storage::WriteBatch& batch);
  void on_frontier(const core::FrontierSummary& frontier, storage::WriteBatch& batch);
  void on_frontier_removed(const core::FrontierKey& key, double now_s, storage::WriteBatch& batch);
  void on_viewpoint(const api::Viewpoint& viewpoint, storage::WriteBatch& batch);
  void on_viewpoint_removed(const api::ViewpointKey& key, storage::WriteBatch& batch);
  void on_topo_node(const api::TopoNode& node, storage::WriteBatch& batch);
  void on_topo_node_removed(const api::TopoNodeRef& key, storage::WriteBatch& batch);
  void on_topo_edge(const api::TopoEdge& edge, storage::WriteBatch& batch);
  void on_topo_edge_removed(const api::TopoEdgeKey& key, storage::WriteBatch& batch);
  /// Records the acknowledgement in the state; the command's lifecycle in
  /// the database is the caller's (MissionStore::transition_command, durable).
  void on_command_ack(const api::CommandAck& ack);
  /// A sample of the simulator's ground truth (replaces one of the same index).
  void on_coverage(const api::CoverageSample& sample);

  const MissionState& state() const { return state_; }
  const FoldStats& stats() const { return stats_; }

 private:
  AgentState& agent(core::AgentId id);
  void changed() {
    ++state_.revision;
    ++stats_.changes;
  }
  void check(const storage::Status& s);

  MissionState state_;
  FoldStats stats_;
  /// Every pose seen: its mission-clock stamp (a correction carries none of
  /// its own pose's) and whether a correction replaced it (a late raw
  /// sample of it must not undo that); about 0.6 MB per agent and hour at
  /// 10 Hz.
  struct PoseMemo {
    double stamp_s = 0.0;
    bool corrected = false;
  };
  std::map<api::PoseKey, PoseMemo> poses_;
};

/// The command state an acknowledgement moves a command to.
storage::CommandState command_state_of(api::AckState ack);

}  // namespace sightline::server
