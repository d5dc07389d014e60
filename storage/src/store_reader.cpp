#include "store_reader.h"

#include <limits>
#include <string>
#include <utility>

#include "row_codec.h"
#include "validation.h"

namespace sightline::storage {
namespace {

using sqlite::bind_all;

constexpr std::size_t kMaxPage = 10000;

template <typename Decode>
auto select_all(sqlite::Database& db, const std::string& sql, std::string_view table, Decode decode)
    -> decltype(codec::collect(std::declval<sqlite::Statement&>(), table, decode)) {
  auto stmt = db.prepare(sql);
  if (!stmt) return stmt.error();
  return codec::collect(*stmt, table, decode);
}

std::string select(const char* columns, const char* rest) {
  return std::string("SELECT ") + columns + " " + rest;
}

Status check_limit(std::size_t limit, const char* what) {
  if (limit < 1 || limit > kMaxPage) {
    return make_error(ErrorCode::kInvalidArgument, std::string(what) + ".limit must be in [1, " +
                                                       std::to_string(kMaxPage) + "]");
  }
  return Ok{};
}

}  // namespace

Status run_integrity_check(sqlite::Database& db) {
  auto stmt = db.prepare("PRAGMA integrity_check(20)");
  if (!stmt) return stmt.error();
  auto lines =
      codec::collect(*stmt, "integrity_check", [](sqlite::RowReader& row) { return row.text(0); });
  if (!lines) return lines.error();
  if (lines->size() == 1 && lines->front() == "ok") return Ok{};
  std::string message = "integrity_check of '" + db.path() + "' failed:";
  for (const std::string& line : *lines) message += "\n  " + line;
  return make_error(ErrorCode::kCorrupt, std::move(message));
}

Result<MissionSnapshot> StoreReader::load_mission() {
  // One read transaction: in WAL mode it sees one commit's state throughout.
  auto txn = sqlite::Transaction::begin(*db_, sqlite::Transaction::Kind::kDeferred);
  if (!txn) return txn.error();
  MissionSnapshot s;
  auto m = meta();
  if (!m) return m.error();
  s.meta = std::move(*m);
  auto a = agents();
  if (!a) return a.error();
  s.agents = std::move(*a);
  auto p = poses();
  if (!p) return p.error();
  s.poses = std::move(*p);
  auto v = viewpoints();
  if (!v) return v.error();
  s.viewpoints = std::move(*v);
  auto n = topo_nodes();
  if (!n) return n.error();
  s.topo_nodes = std::move(*n);
  auto e = topo_edges();
  if (!e) return e.error();
  s.topo_edges = std::move(*e);
  auto f = frontiers(false);
  if (!f) return f.error();
  s.frontiers = std::move(*f);
  auto c = select_all(*db_, select(codec::kCommandColumns, "FROM commands ORDER BY command_id"),
                      "commands", codec::read_command);
  if (!c) return c.error();
  s.commands = std::move(*c);
  auto last = db_->query_int("SELECT coalesce(max(event_id), 0) FROM events");
  if (!last) return last.error();
  s.last_event_id = *last;
  if (auto done = txn->commit(); !done) return done.error();
  return s;
}

Result<MissionMeta> StoreReader::meta() {
  auto version = db_->query_int("PRAGMA user_version");
  if (!version) return version.error();
  auto rows = select_all(
      *db_,
      "SELECT mission_id, mission_name, created_unix_s, server_token_hash FROM meta WHERE id = 1",
      "meta", [](sqlite::RowReader& row) {
        MissionMeta m;
        m.mission_id = row.text(0);
        m.mission_name = row.text(1);
        m.created_unix_s = row.real(2);
        m.server_token_hash = row.optional_text(3);
        return m;
      });
  if (!rows) return rows.error();
  if (rows->size() != 1) return make_error(ErrorCode::kCorrupt, "the meta table has no row");
  MissionMeta m = std::move(rows->front());
  m.schema_version = static_cast<int>(*version);
  return m;
}

Result<std::vector<AgentRecord>> StoreReader::agents() {
  return select_all(*db_, select(codec::kAgentColumns, "FROM agents ORDER BY agent_id"), "agents",
                    codec::read_agent);
}

Result<std::vector<PoseRecord>> StoreReader::poses() {
  return select_all(*db_, select(codec::kPoseColumns, "FROM poses ORDER BY agent_id, pose_id"),
                    "poses", codec::read_pose);
}

Result<std::vector<ViewpointRecord>> StoreReader::viewpoints() {
  return select_all(
      *db_, select(codec::kViewpointColumns, "FROM viewpoints ORDER BY agent_id, viewpoint_id"),
      "viewpoints", codec::read_viewpoint);
}

Result<std::vector<TopoNodeRecord>> StoreReader::topo_nodes() {
  return select_all(*db_,
                    select(codec::kTopoNodeColumns, "FROM topo_nodes ORDER BY agent_id, node_id"),
                    "topo_nodes", codec::read_topo_node);
}

Result<std::vector<TopoEdgeRecord>> StoreReader::topo_edges() {
  return select_all(*db_,
                    select(codec::kTopoEdgeColumns,
                           "FROM topo_edges ORDER BY agent_id, from_node, to_agent, to_node"),
                    "topo_edges", codec::read_topo_edge);
}

Result<std::vector<FrontierRecord>> StoreReader::frontiers(bool include_removed) {
  return select_all(
      *db_,
      select(codec::kFrontierColumns,
             include_removed ? "FROM frontiers ORDER BY owner, uid"
                             : "FROM frontiers WHERE state = 'alive' ORDER BY owner, uid"),
      "frontiers", codec::read_frontier);
}

Result<std::vector<FrontierRecord>> StoreReader::frontier_history(core::AgentId owner,
                                                                  std::uint64_t uid) {
  if (auto s = validation::check_id(uid, "uid"); !s) return s.error();
  // 'alive' sorts before 'removed': a removal comes after the version it removed.
  auto stmt = db_->prepare(select(codec::kFrontierColumns,
                                  "FROM frontier_history WHERE owner = ?1 AND uid = ?2 "
                                  "ORDER BY version, state"));
  if (!stmt) return stmt.error();
  if (auto s = bind_all(*stmt, owner, uid); !s) return s.error();
  return codec::collect(*stmt, "frontier_history", codec::read_frontier);
}

Result<CommandRecord> StoreReader::command(CommandId id) {
  auto stmt = db_->prepare(select(codec::kCommandColumns, "FROM commands WHERE command_id = ?1"));
  if (!stmt) return stmt.error();
  if (auto s = bind_all(*stmt, id); !s) return s.error();
  auto rows = codec::collect(*stmt, "commands", codec::read_command);
  if (!rows) return rows.error();
  if (rows->empty()) return make_error(ErrorCode::kNotFound, "no command " + std::to_string(id));
  return std::move(rows->front());
}

Result<std::vector<CommandRecord>> StoreReader::commands(const CommandQuery& query) {
  if (auto s = check_limit(query.limit, "CommandQuery"); !s) return s.error();
  // Parameters 2 and 3 switch the filters off when NULL / 0.
  const char* where =
      "FROM commands WHERE command_id > ?1 AND (?2 IS NULL OR agent_id = ?2) AND "
      "(?3 = 0 OR state NOT IN ('rejected', 'completed', 'failed')) ";
  auto stmt = db_->prepare(select(
      codec::kCommandColumns,
      (std::string(where) +
       (query.newest_first ? "ORDER BY command_id DESC LIMIT ?4" : "ORDER BY command_id LIMIT ?4"))
          .c_str()));
  if (!stmt) return stmt.error();
  const std::optional<std::int64_t> agent =
      query.agent ? std::optional<std::int64_t>(*query.agent) : std::nullopt;
  if (auto s = bind_all(*stmt, query.after_id, agent, query.active_only,
                        static_cast<std::int64_t>(query.limit));
      !s) {
    return s.error();
  }
  return codec::collect(*stmt, "commands", codec::read_command);
}

Result<std::vector<CommandTransition>> StoreReader::command_history(CommandId id) {
  auto stmt = db_->prepare(select(codec::kTransitionColumns,
                                  "FROM command_transitions WHERE command_id = ?1 "
                                  "ORDER BY transition_id"));
  if (!stmt) return stmt.error();
  if (auto s = bind_all(*stmt, id); !s) return s.error();
  auto rows = codec::collect(*stmt, "command_transitions", codec::read_transition);
  if (!rows) return rows.error();
  if (rows->empty()) {
    // Every command has its creation; none means there is no such command.
    auto exists = command(id);
    if (!exists) return exists.error();
  }
  return rows;
}

Result<EventPage> StoreReader::events(const EventQuery& query) {
  if (auto s = check_limit(query.limit, "EventQuery"); !s) return s.error();
  if (query.cursor < 0) {
    return make_error(ErrorCode::kInvalidArgument, "EventQuery.cursor must not be negative");
  }
  const bool newest_first = query.order == EventQuery::Order::kNewestFirst;
  const std::int64_t cursor =
      newest_first && query.cursor == 0 ? std::numeric_limits<std::int64_t>::max() : query.cursor;
  // The severities at least as severe as the minimum, for the index.
  std::string severities;
  for (Severity s : {Severity::kDebug, Severity::kInfo, Severity::kWarning, Severity::kError}) {
    if (s < query.min_severity) continue;
    severities += severities.empty() ? "'" : ", '";
    severities += to_string(s);
    severities += "'";
  }
  const std::string where = newest_first ? "event_id < ?1" : "event_id > ?1";
  const std::string order = newest_first ? "DESC" : "ASC";
  auto stmt = db_->prepare(
      select(codec::kEventColumns, ("FROM events WHERE " + where + " AND severity IN (" +
                                    severities + ") ORDER BY event_id " + order + " LIMIT ?2")
                                       .c_str()));
  if (!stmt) return stmt.error();
  // One more than a page tells whether another page follows.
  if (auto s = bind_all(*stmt, cursor, static_cast<std::int64_t>(query.limit + 1)); !s) {
    return s.error();
  }
  auto rows = codec::collect(*stmt, "events", codec::read_event);
  if (!rows) return rows.error();
  EventPage page;
  page.events = std::move(*rows);
  if (page.events.size() > query.limit) {
    page.events.resize(query.limit);
    page.next_cursor = page.events.back().id;
  }
  return page;
}

Status StoreReader::integrity() { return run_integrity_check(*db_); }

}  // namespace sightline::storage
