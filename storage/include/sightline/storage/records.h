#pragma once

// The records the base station keeps for a mission (DESIGN.md "storage"):
// what the server writes to the mission database and what it reads back to
// rebuild its state after a restart. Plain structs of core types; nothing of
// SQLite or DDS. Times are seconds on the server's clock (storage orders by
// them but never reads a clock for them). Identifiers that core declares
// unsigned 64-bit (PoseId, frontier uids, viewpoint ids) are stored as SQLite
// INTEGERs, so values above 2^63 - 1 are rejected with kLimitExceeded.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/topometric_map.h"

namespace sightline::storage {

// -- limits (bad input beyond them gets kLimitExceeded) ------------------------

/// Largest mesh BLOB (vertices or triangles) of one viewpoint, bytes: 16 MiB,
/// about 1.4 million vertices; a visible mesh from one scan has about 7,000.
inline constexpr std::size_t kMaxBlobBytes = std::size_t{16} << 20;
/// Largest JSON text (agent status, command parameters, event detail), bytes.
inline constexpr std::size_t kMaxJsonBytes = std::size_t{64} << 10;
/// Largest plain text (names, event messages, reasons), bytes.
inline constexpr std::size_t kMaxTextBytes = 4096;
/// Largest command kind ("goto", "explore_sync"), bytes; [a-z0-9_-] only.
inline constexpr std::size_t kMaxCommandKindBytes = 64;

// -- agents -------------------------------------------------------------------

/// What an agent is. kUnknown marks an agent that sent data before its
/// first status (the store records it so that its rows have an owner).
enum class AgentKind : std::uint8_t { kUnknown, kUgv, kUav };
const char* to_string(AgentKind kind);  ///< "unknown", "ugv", "uav"
std::optional<AgentKind> agent_kind_from_string(std::string_view text);

/// One agent of the team and its latest status. Agents are never removed: a
/// mission's record keeps every agent that took part.
struct AgentRecord {
  core::AgentId id = 0;
  AgentKind kind = AgentKind::kUnknown;
  /// Display name, UTF-8, at most kMaxTextBytes.
  std::string name;
  /// The latest status as a JSON document (mode, pose, goal, link state), in
  /// the server's encoding; storage checks only that it is valid JSON.
  std::string status_json = "{}";
  /// When the server last heard from the agent; nullopt for an agent known
  /// only from data that arrived before its status.
  std::optional<double> last_heard_s;
};

// -- trajectories -------------------------------------------------------------

/// One pose of an agent's trajectory (paper III-B), body to world.
struct PoseRecord {
  core::AgentId agent = 0;
  core::PoseId id = 0;
  double stamp_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();
  /// Unit quaternion (norm within 1e-6 of 1).
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  /// True once a pose-graph correction replaced the estimate.
  bool corrected = false;
};

// -- viewpoints ---------------------------------------------------------------

using ViewpointId = std::uint64_t;

/// A stored viewpoint (paper III-B): where the sensor was, the pose it is
/// anchored to and its visible mesh, kept as sent (float32 vertices in the
/// frame the api defines, uint32 triangle indices).
struct ViewpointRecord {
  core::AgentId agent = 0;
  ViewpointId id = 0;
  core::PoseId anchor = 0;
  double stamp_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();
  /// At most kMaxBlobBytes / 12 vertices; finite.
  std::vector<std::array<float, 3>> vertices;
  /// At most kMaxBlobBytes / 12 triangles; every index below vertices.size().
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

// -- topometric map (paper IV-C) ----------------------------------------------

/// A node of an agent's topometric map, keyed by (agent, id).
struct TopoNodeRecord {
  core::AgentId agent = 0;
  core::TopoNodeId id = 0;
  core::TopoNodeKind kind = core::TopoNodeKind::kTrajectory;
  core::PoseId pose = 0;  ///< trajectory nodes
  double stamp_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();
  core::FrontierKey frontier;  ///< frontier nodes
};

/// Identifies an edge: from node `from` of `agent` to node `to` of `to_agent`
/// (the same agent, or a teammate for an inter-agent link). The node it points
/// to need not be stored yet: nodes and edges arrive on different topics.
struct TopoEdgeKey {
  core::AgentId agent = 0;
  core::TopoNodeId from = 0;
  core::AgentId to_agent = 0;
  core::TopoNodeId to = 0;
};

struct TopoEdgeRecord {
  TopoEdgeKey key;
  core::TopoEdgeKind kind = core::TopoEdgeKind::kTrajectory;
};

// -- frontiers (paper III-D summaries) ----------------------------------------

enum class FrontierState : std::uint8_t { kAlive, kRemoved };
const char* to_string(FrontierState state);  ///< "alive", "removed"

/// A frontier's current state, or one entry of its history.
struct FrontierRecord {
  core::FrontierSummary summary;
  FrontierState state = FrontierState::kAlive;
  /// When the owner removed it (server clock); set for kRemoved only.
  std::optional<double> removed_s;
};

// -- commands -----------------------------------------------------------------

using CommandId = std::int64_t;

/// A command's lifecycle:
///
///   created ──► sent ──► accepted ──► completed
///      │          │ └──► rejected   └─► failed
///      └──► failed└────► completed, failed
///
/// sent -> completed and sent -> failed are legal because acknowledgements
/// are keep-last per command on the wire: after a link outage the server may
/// see only the final one. created -> failed covers a command that could not
/// be sent (agent gone). rejected, completed and failed are terminal.
enum class CommandState : std::uint8_t {
  kCreated,
  kSent,
  kAccepted,
  kRejected,
  kCompleted,
  kFailed
};
const char* to_string(CommandState state);  ///< "created", "sent", ...
std::optional<CommandState> command_state_from_string(std::string_view text);
bool is_terminal(CommandState state);
bool is_legal_transition(CommandState from, CommandState to);

/// A command the server is about to send.
struct NewCommand {
  core::AgentId agent = 0;
  /// What to do, e.g. "explore", "explore_sync", "goto", "stop", "return_home".
  std::string kind;
  /// Its parameters as a JSON document (duration, target point or frontier).
  std::string params_json = "{}";
  double stamp_s = 0.0;
};

struct CommandRecord {
  CommandId id = 0;
  core::AgentId agent = 0;
  std::string kind;
  std::string params_json;
  CommandState state = CommandState::kCreated;
  /// The reason given with the latest transition (a rejection's, a failure's).
  std::string reason;
  double created_s = 0.0;
  /// When each state was entered; nullopt when it was not (or, for a command
  /// migrated from schema version 1, when it is not known).
  std::optional<double> sent_s;
  std::optional<double> accepted_s;
  std::optional<double> rejected_s;
  std::optional<double> completed_s;
  std::optional<double> failed_s;
  double updated_s = 0.0;
};

/// One entry of a command's transition history.
struct CommandTransition {
  CommandId command = 0;
  /// nullopt for the creation, and for a transition migrated from schema
  /// version 1 whose predecessor is not known.
  std::optional<CommandState> from;
  CommandState to = CommandState::kCreated;
  double stamp_s = 0.0;
  std::string reason;
};

struct CommandQuery {
  /// Only this agent's commands.
  std::optional<core::AgentId> agent;
  /// Only commands not yet in a terminal state.
  bool active_only = false;
  /// Commands with id > after_id, ascending (keyset paging).
  CommandId after_id = 0;
  /// The newest first (descending id) instead: the latest `limit` commands.
  bool newest_first = false;
  /// Page size, [1, 10000].
  std::size_t limit = 1000;
};

// -- event log ----------------------------------------------------------------

using EventId = std::int64_t;

enum class Severity : std::uint8_t { kDebug, kInfo, kWarning, kError };
const char* to_string(Severity severity);  ///< "debug", "info", "warning", "error"
std::optional<Severity> severity_from_string(std::string_view text);

struct EventRecord {
  /// Assigned by the store when the event is committed (ascending); ignored
  /// on write.
  EventId id = 0;
  double stamp_s = 0.0;
  Severity severity = Severity::kInfo;
  /// Who reports it ("server", "agent/3", "planner"), 1 to kMaxTextBytes.
  std::string source;
  std::string message;
  /// Structured detail as a JSON document, if any.
  std::optional<std::string> detail_json;
};

/// A page of the event log (keyset paging on the event id).
struct EventQuery {
  enum class Order : std::uint8_t { kOldestFirst, kNewestFirst };
  Order order = Order::kOldestFirst;
  /// kOldestFirst: events with id > cursor. kNewestFirst: events with
  /// id < cursor, where 0 means from the newest.
  EventId cursor = 0;
  /// Page size, [1, 10000].
  std::size_t limit = 100;
  /// Only events at least this severe.
  Severity min_severity = Severity::kDebug;
};

struct EventPage {
  std::vector<EventRecord> events;
  /// Pass as EventQuery::cursor for the next page; nullopt on the last page.
  std::optional<EventId> next_cursor;
};

// -- the mission as a whole ---------------------------------------------------

struct MissionMeta {
  /// 32 hex digits, random, fixed when the database is created.
  std::string mission_id;
  std::string mission_name;
  double created_unix_s = 0.0;
  /// PRAGMA user_version of the file (the schema version).
  int schema_version = 0;
  /// Hash of the server's bearer token (issue 6), when one was stored.
  std::optional<std::string> server_token_hash;
};

/// Everything needed to rebuild the server's in-memory state after a restart.
/// Every list is in key order (agent, then id) so that two loads of the same
/// database are identical.
struct MissionSnapshot {
  MissionMeta meta;
  std::vector<AgentRecord> agents;
  std::vector<PoseRecord> poses;
  std::vector<ViewpointRecord> viewpoints;
  std::vector<TopoNodeRecord> topo_nodes;
  std::vector<TopoEdgeRecord> topo_edges;
  /// Alive frontiers only (removed ones are in the history).
  std::vector<FrontierRecord> frontiers;
  /// Every command of the mission, by id.
  std::vector<CommandRecord> commands;
  /// Id of the newest event, 0 when the log is empty.
  EventId last_event_id = 0;
};

}  // namespace sightline::storage
