#pragma once

// The operator's live feed (issue 6): GET /api/v1/stream as a WebSocket.
// On connect a client gets one "snapshot" message (agents, alive frontiers,
// the topometric map, viewpoint summaries, recent commands and events), then
// "delta" messages with what changed since: agents, frontiers (upserted,
// removed), topometric nodes and edges, viewpoints, commands, events, and a
// simulated mission's coverage samples.
//
// One hub thread compares consecutive MissionState snapshots at most
// max_rate_hz times a second and queues each change for every client, keyed
// by what it is about ("f/3/17" for frontier 3/17): a client that reads
// slowly gets the latest value of each key once (its queue coalesces), and
// one whose queue still outgrows max_pending_items or max_pending_bytes is
// closed (1008 "too slow") instead of holding the server's memory. Every
// message is one JSON object:
//
//   {"type": "snapshot", "revision": 42, "agents": [...], "frontiers": [...],
//    "topo_nodes": [...], "topo_edges": [...], "viewpoints": [...],
//    "commands": [...], "events": [...], "coverage": [...]}
//   {"type": "delta", "revision": 57, "agents": [...], "frontiers": [...],
//    "frontiers_removed": [{"owner": 1, "uid": 7}], "topo_nodes": [...],
//    "topo_nodes_removed": [...], "topo_edges": [...], "topo_edges_removed":
//    [...], "viewpoints": [...], "viewpoints_removed": [...],
//    "commands": [...], "events": [...], "coverage": [...]}
//
// (a delta carries only the lists that are not empty). Items are the REST
// API's JSON forms (json_codec.h). The token is required even with
// --open-reads: as "Authorization: Bearer <token>", or, from a browser (whose
// WebSocket API cannot set headers), as the subprotocol "bearer.<token>".

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sightline/core/result.h"
#include "sightline/server/http_server.h"
#include "sightline/server/mission_state.h"
#include "sightline/server/worker.h"
#include "sightline/storage/records.h"

namespace sightline::server {

struct StreamOptions {
  /// Deltas per second at most, per client, [0.1, 100].
  double max_rate_hz = 10.0;
  /// Queued changes per client beyond which it is disconnected, [16, 10^7].
  std::size_t max_pending_items = 100000;
  /// Queued bytes per client beyond which it is disconnected, [64 KiB, 1 GiB].
  std::size_t max_pending_bytes = std::size_t{64} << 20;
  /// Clients at once; one more is refused with 503, [1, 1024].
  std::size_t max_clients = 32;
  /// Newest commands and events in a snapshot, [0, 10000].
  std::size_t snapshot_commands = 200;
  std::size_t snapshot_events = 200;
  /// Newest coverage samples in a snapshot (older ones: GET
  /// /api/v1/coverage), [0, 10^5].
  std::size_t snapshot_coverage = 10000;
};

/// What the hub reads from. Every function is called from the hub's thread
/// (or tick()'s caller), never under the hub's lock held by a client.
struct StreamBackend {
  /// The latest state; null until there is one.
  std::function<std::shared_ptr<const MissionState>()> snapshot;
  /// The event log (MissionStore::list_events). Absent: no events.
  std::function<storage::Result<storage::EventPage>(const storage::EventQuery&)> events;
  /// The newest commands for a snapshot, oldest first. Absent: none.
  std::function<std::vector<storage::CommandRecord>(std::size_t newest)> recent_commands;
  /// Whether an Authorization header value carries the token
  /// (RestApi::token_ok).
  std::function<bool(const std::string&)> authorize;
  /// The autonomy switch shown with each agent (Assigner::autonomous).
  /// Absent: false.
  std::function<bool(core::AgentId)> is_autonomous;
};

struct StreamStats {
  std::size_t clients = 0;
  std::uint64_t connected = 0;
  std::uint64_t refused = 0;       ///< over max_clients, or without the token
  std::uint64_t dropped_slow = 0;  ///< closed for outgrowing their queue
  std::uint64_t messages = 0;      ///< snapshots and deltas handed to clients
  std::uint64_t coalesced = 0;     ///< changes that replaced a queued one
  std::uint64_t ticks = 0;
};

class StreamHub {
 public:
  /// Errors: options out of range (kInvalidArgument).
  static core::Result<std::unique_ptr<StreamHub>> create(StreamOptions options,
                                                         StreamBackend backend);
  ~StreamHub();
  StreamHub(const StreamHub&) = delete;
  StreamHub& operator=(const StreamHub&) = delete;

  /// HttpServer's WsHandler for /api/v1/stream: checks the path and the
  /// token, admits the client (its first message is the snapshot).
  WsAccept accept(const HttpRequest& request, std::function<void()> wake);

  /// A command was created or moved on (IngestServer's on_command). Any thread.
  void on_command(const storage::CommandRecord& command);

  /// Compares the latest state with the previous tick's and queues the
  /// changes (and new events, and the commands reported since) for every
  /// client. The thread started by start() calls it; tests may call it.
  void tick();

  /// Ticks at max_rate_hz on a thread of the hub's own until stop().
  void start();
  /// Idempotent; the destructor calls it. Clients stay open (HttpServer::stop
  /// closes them).
  void stop();

  StreamStats stats() const;

  struct Client;  // one connection's queue (stream_hub.cpp)

 private:
  struct Counters;
  StreamHub(StreamOptions options, StreamBackend backend);
  void run();
  /// Under tick_mutex_: the first state the queues are relative to.
  bool prime();
  /// Under tick_mutex_, once primed: queues what changed since last_.
  void advance();
  std::string agent_text(const AgentState& a) const;

  StreamOptions options_;
  StreamBackend backend_;
  std::shared_ptr<Counters> counters_;

  // Serialises tick() and accept(): a client's snapshot and the deltas it
  // gets after it are relative to the same state and event id.
  std::mutex tick_mutex_;
  /// The state the clients' queues are relative to (their snapshots too).
  std::shared_ptr<const MissionState> last_;
  std::map<core::AgentId, std::string> last_agents_;  ///< encoded, to detect changes
  storage::EventId last_event_ = 0;

  // Clients and the commands reported since the last tick.
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<Client>> clients_;
  std::map<storage::CommandId, storage::CommandRecord> pending_commands_;

  Worker worker_;
};

}  // namespace sightline::server
