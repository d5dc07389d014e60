#pragma once

// The base station's REST API under /api/v1 (issue 6), as a pure function of
// a request: no sockets here (http_server.h serves it over Boost.Beast), so
// the contract is testable on its own and Beast stays out of this header.
//
// Reads work on one MissionState snapshot per request (consistent within a
// response). Routes and frontiers' pruned marks use a TeamPlanner built from
// a snapshot, at most once per min_planner_rebuild_s while the state
// changes: after start_planner() on a background thread (the server's way:
// a request never waits for a build, it gets the latest planner, or 503 for
// a route before the first), before it on the request's thread. Commands: POST
// /api/v1/agents/{id}/commands creates one (durable), sends it over DDS and answers 201 with its
// record, and takes the agent out of autonomous mode; POST /api/v1/agents/{id}/autonomy
// {"enabled": bool} switches the assignment cycle (assigner.h) on or off
// for it; GET
// /api/v1/commands[/{id}] shows their lifecycle from the mission database.
// Errors are JSON {"error": {"code", "message"}}: 400 bad parameters or
// body, 401 without the token, 404 unknown path or thing, 405 wrong method,
// 409 a command the agent cannot take now, 413 body too large
// (http_server.h), 503 no state yet.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "sightline/server/mission_state.h"
#include "sightline/server/team_planner.h"
#include "sightline/server/worker.h"
#include "sightline/storage/mission_store.h"

namespace sightline::server {

struct HttpRequest {
  std::string method;         ///< "GET", "POST", ...
  std::string target;         ///< path and query, e.g. "/api/v1/frontiers?limit=10"
  std::string authorization;  ///< the Authorization header, if any
  std::string body;
  /// A WebSocket upgrade request (handled by HttpServer's WsHandler).
  bool websocket_upgrade = false;
  /// Its Sec-WebSocket-Protocol header, if any ("a, b").
  std::string websocket_protocols;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  /// False: never served from the response cache (a route from an older
  /// planner than the snapshot).
  bool cacheable = true;
  /// For 405: the methods the path takes (the Allow header).
  std::string allow;
  /// For 426: the protocol to upgrade to (the Upgrade header).
  std::string upgrade;
  /// For 429 and 503: the Retry-After header, seconds (0: none).
  int retry_after_s = 0;
  /// The Cache-Control header (the API's answers are never cached; the
  /// dashboard's files are revalidated).
  std::string cache_control = "no-store";
};

/// Builds the JSON error body.
HttpResponse error_response(int status, const std::string& code, const std::string& message);

struct RestOptions {
  /// The bearer token; every request must carry "Authorization: Bearer
  /// <token>" except /healthz, and reads when open_reads. Empty: refused
  /// (the server always has one).
  std::string token;
  /// Instead of `token` (when that is empty): its token_hash() (token.h),
  /// as kept with the mission; requests are checked by hashing theirs.
  std::string token_hash;
  /// Reads (GET) without the token: only behind an explicit flag.
  bool open_reads = false;
  /// Largest page a list returns (`limit`), [1, 100000].
  std::size_t max_page = 1000;
  /// Page size when `limit` is absent.
  std::size_t default_page = 100;
  /// The planner is rebuilt at most once per this period, s, so routes and
  /// pruned marks lag the state by up to this (plus a build's time).
  /// Range [0, 3600].
  double min_planner_rebuild_s = 1.0;
  /// GET responses kept for the state revision they were computed from
  /// (the dashboard polls the same pages; identical requests on the same
  /// snapshot give identical bytes), evicted oldest first. 0 disables.
  /// Range [0, 100000].
  std::size_t response_cache_entries = 256;
  TeamPlannerOptions planner;
};

/// What the API reads from.
struct RestBackend {
  /// The latest state (IngestServer::snapshot); null until the first one.
  std::function<std::shared_ptr<const MissionState>()> snapshot;
  /// Extra Prometheus lines for /metrics (ingest and store counters).
  std::function<std::string()> metrics;
  /// Issues a command (IngestServer::send_command). Absent: commands are
  /// refused with 503.
  std::function<core::Result<storage::CommandRecord>(const api::Command&, const std::string&)>
      send_command;
  /// The mission database, for reading commands. Null: 503 for those reads.
  storage::MissionStore* store = nullptr;
  /// The assignment cycle's switch (Assigner::set_autonomous, autonomous,
  /// on_operator_command). Absent: POST /agents/{id}/autonomy is 503 and
  /// every agent shows "autonomous": false.
  std::function<void(core::AgentId, bool)> set_autonomous;
  std::function<bool(core::AgentId)> is_autonomous;
  /// After an operator command went to an agent (it leaves autonomous mode).
  std::function<void(core::AgentId)> on_operator_command;
};

class RestApi {
 public:
  RestApi(RestOptions options, RestBackend backend);
  /// Stops the planner thread.
  ~RestApi();
  RestApi(const RestApi&) = delete;
  RestApi& operator=(const RestApi&) = delete;

  /// From now on the planner is built on a thread of its own whenever the
  /// state's revision moved (at most once per min_planner_rebuild_s), and
  /// requests only read the latest one. Idempotent.
  void start_planner();
  /// Joins that thread; idempotent, the destructor calls it. Requests then
  /// keep the last planner.
  void stop_planner();

  /// Any thread, concurrently.
  HttpResponse handle(const HttpRequest& request) const;

  /// Whether an Authorization header value carries this server's token
  /// ("Bearer <token>", the scheme in any case; compared in constant time).
  bool token_ok(const std::string& authorization) const;

  /// The OpenAPI 3 document served at /api/v1/openapi.json.
  static const std::string& openapi_json();

 private:
  std::shared_ptr<const TeamPlanner> planner_for(
      const std::shared_ptr<const MissionState>& state) const;
  /// Builds a planner for `state` (under build_mutex_) and publishes it;
  /// null, with the old one kept, when the build fails.
  std::shared_ptr<const TeamPlanner> build_planner(const MissionState& state) const;
  void run_planner();

  HttpResponse compute(const HttpRequest& request,
                       const std::shared_ptr<const MissionState>& state) const;
  HttpResponse post_command(core::AgentId agent, const std::string& body,
                            const MissionState& state) const;
  bool autonomous(core::AgentId agent) const;

  RestOptions options_;
  RestBackend backend_;
  std::string token_hash_;  ///< what presented tokens' hashes must equal
  // (revision, target) -> response, for the current revision only.
  mutable std::mutex cache_mutex_;
  mutable std::uint64_t cache_revision_ = 0;
  mutable std::map<std::string, HttpResponse> cache_;
  mutable std::deque<std::string> cache_order_;
  // Bumped each time planner_ is replaced: the cache then empties (its
  // responses carry the old planner's marks), and a response computed
  // across a replacement is not cached.
  mutable std::atomic<std::uint64_t> planner_generation_{0};
  mutable std::uint64_t cache_generation_ = 0;  // under cache_mutex_
  mutable std::mutex planner_mutex_;            // planner_, planner_built_at_s_
  mutable std::shared_ptr<const TeamPlanner> planner_;
  mutable double planner_built_at_s_ = -1e300;
  mutable double planner_build_s_ = 0.0;
  mutable std::string planner_error_;  ///< why the last build failed, if it did
  mutable std::mutex build_mutex_;     // one build at a time; viewpoint_index_
  mutable ViewpointIndexCache viewpoint_index_;
  std::atomic<bool> background_{false};
  Worker planner_worker_;
};

}  // namespace sightline::server
