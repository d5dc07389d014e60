#include "store_writer.h"

#include <string>
#include <utility>

#include "row_codec.h"

namespace sightline::storage {
namespace {

using sqlite::bind_all;

#define SIGHTLINE_TRY(expr)      \
  do {                           \
    if (auto _s = (expr); !_s) { \
      return _s;                 \
    }                            \
  } while (false)

const std::string kFrontierValues =
    "?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, "
    "?21, ?22";

// The frontier's columns (without state and removed_s) as parameters 1..22.
Status bind_frontier(sqlite::Statement& stmt, const core::FrontierSummary& f) {
  const core::Mat3& c = f.gaussian.covariance;
  const auto& o = f.observer;
  return bind_all(stmt, f.owner, f.uid, f.version, f.gaussian.mean.x(), f.gaussian.mean.y(),
                  f.gaussian.mean.z(), c(0, 0), c(0, 1), c(0, 2), c(1, 0), c(1, 1), c(1, 2),
                  c(2, 0), c(2, 1), c(2, 2), f.area_m2, f.reward,
                  o ? std::optional<double>(o->x()) : std::nullopt,
                  o ? std::optional<double>(o->y()) : std::nullopt,
                  o ? std::optional<double>(o->z()) : std::nullopt, f.anchor, f.updated_s);
}

}  // namespace

Result<StoreWriter> StoreWriter::create(sqlite::Database& db) {
  StoreWriter w(db);
  struct Sql {
    sqlite::Statement* target;
    std::string text;
  };
  const std::string frontier_columns = codec::kFrontierColumns;
  const Sql statements[] = {
      {&w.ensure_agent_,
       "INSERT INTO agents (agent_id, kind, name, status_json, last_heard_s) "
       "VALUES (?1, 'unknown', '', '{}', NULL) ON CONFLICT (agent_id) DO NOTHING"},
      {&w.upsert_agent_,
       "INSERT INTO agents (agent_id, kind, name, status_json, last_heard_s) "
       "VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (agent_id) DO UPDATE SET kind = excluded.kind, "
       "name = excluded.name, status_json = excluded.status_json, "
       "last_heard_s = excluded.last_heard_s"},
      {&w.upsert_pose_,
       "INSERT INTO poses (agent_id, pose_id, stamp_s, px, py, pz, qw, qx, qy, qz, corrected) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) "
       "ON CONFLICT (agent_id, pose_id) DO UPDATE SET stamp_s = excluded.stamp_s, "
       "px = excluded.px, py = excluded.py, pz = excluded.pz, qw = excluded.qw, "
       "qx = excluded.qx, qy = excluded.qy, qz = excluded.qz, corrected = excluded.corrected"},
      {&w.remove_pose_, "DELETE FROM poses WHERE agent_id = ?1 AND pose_id = ?2"},
      {&w.upsert_viewpoint_,
       "INSERT INTO viewpoints (agent_id, viewpoint_id, anchor_pose, stamp_s, px, py, pz, "
       "vertices, triangles) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9) "
       "ON CONFLICT (agent_id, viewpoint_id) DO UPDATE SET anchor_pose = excluded.anchor_pose, "
       "stamp_s = excluded.stamp_s, px = excluded.px, py = excluded.py, pz = excluded.pz, "
       "vertices = excluded.vertices, triangles = excluded.triangles"},
      {&w.remove_viewpoint_, "DELETE FROM viewpoints WHERE agent_id = ?1 AND viewpoint_id = ?2"},
      {&w.upsert_topo_node_,
       "INSERT INTO topo_nodes (agent_id, node_id, kind, pose_id, stamp_s, px, py, pz, "
       "frontier_owner, frontier_uid) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) "
       "ON CONFLICT (agent_id, node_id) DO UPDATE SET kind = excluded.kind, "
       "pose_id = excluded.pose_id, stamp_s = excluded.stamp_s, px = excluded.px, "
       "py = excluded.py, pz = excluded.pz, frontier_owner = excluded.frontier_owner, "
       "frontier_uid = excluded.frontier_uid"},
      {&w.remove_topo_node_, "DELETE FROM topo_nodes WHERE agent_id = ?1 AND node_id = ?2"},
      {&w.upsert_topo_edge_,
       "INSERT INTO topo_edges (agent_id, from_node, to_agent, to_node, kind) "
       "VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (agent_id, from_node, to_agent, to_node) "
       "DO UPDATE SET kind = excluded.kind"},
      {&w.remove_topo_edge_,
       "DELETE FROM topo_edges WHERE agent_id = ?1 AND from_node = ?2 AND to_agent = ?3 AND "
       "to_node = ?4"},
      // Only a newer version changes the current state: the owner bumps the
      // version with every change, so the same version again is a resend and
      // an older one a late sample, and neither may roll the frontier back or
      // bring a removed one back.
      {&w.upsert_frontier_,
       "INSERT INTO frontiers (" + frontier_columns + ") VALUES (" + kFrontierValues +
           ", 'alive', NULL) ON CONFLICT (owner, uid) DO UPDATE SET version = excluded.version, "
           "mx = excluded.mx, my = excluded.my, mz = excluded.mz, cxx = excluded.cxx, "
           "cxy = excluded.cxy, cxz = excluded.cxz, cyx = excluded.cyx, cyy = excluded.cyy, "
           "cyz = excluded.cyz, czx = excluded.czx, czy = excluded.czy, czz = excluded.czz, "
           "area_m2 = excluded.area_m2, reward = excluded.reward, ox = excluded.ox, "
           "oy = excluded.oy, oz = excluded.oz, anchor_pose = excluded.anchor_pose, "
           "updated_s = excluded.updated_s, state = 'alive', removed_s = NULL "
           "WHERE excluded.version > frontiers.version"},
      {&w.insert_frontier_version_, "INSERT INTO frontier_history (" + frontier_columns +
                                        ") VALUES (" + kFrontierValues + ", 'alive', NULL)"},
      {&w.mark_frontier_removed_,
       "UPDATE frontiers SET state = 'removed', removed_s = ?3 "
       "WHERE owner = ?1 AND uid = ?2 AND state = 'alive'"},
      {&w.insert_frontier_removal_, "INSERT INTO frontier_history (" + frontier_columns +
                                        ") SELECT " + frontier_columns +
                                        " FROM frontiers WHERE owner = ?1 AND uid = ?2"},
      {&w.insert_event_,
       "INSERT INTO events (stamp_s, severity, source, message, detail_json) "
       "VALUES (?1, ?2, ?3, ?4, ?5)"},
      {&w.agent_exists_, "SELECT 1 FROM agents WHERE agent_id = ?1"},
      {&w.insert_command_,
       "INSERT INTO commands (agent_id, kind, params_json, state, reason, created_s, updated_s) "
       "VALUES (?1, ?2, ?3, 'created', '', ?4, ?4)"},
      {&w.command_state_, "SELECT state FROM commands WHERE command_id = ?1"},
      {&w.update_command_,
       "UPDATE commands SET state = ?2, reason = ?3, updated_s = ?4, "
       "sent_s = CASE ?2 WHEN 'sent' THEN ?4 ELSE sent_s END, "
       "accepted_s = CASE ?2 WHEN 'accepted' THEN ?4 ELSE accepted_s END, "
       "rejected_s = CASE ?2 WHEN 'rejected' THEN ?4 ELSE rejected_s END, "
       "completed_s = CASE ?2 WHEN 'completed' THEN ?4 ELSE completed_s END, "
       "failed_s = CASE ?2 WHEN 'failed' THEN ?4 ELSE failed_s END "
       "WHERE command_id = ?1"},
      {&w.insert_transition_,
       "INSERT INTO command_transitions (command_id, from_state, to_state, stamp_s, reason) "
       "VALUES (?1, ?2, ?3, ?4, ?5)"},
      {&w.select_command_,
       std::string("SELECT ") + codec::kCommandColumns + " FROM commands WHERE command_id = ?1"},
      {&w.set_token_hash_, "UPDATE meta SET server_token_hash = ?1 WHERE id = 1"},
  };
  for (const Sql& sql : statements) {
    auto stmt = db.prepare(sql.text, /*persistent=*/true);
    if (!stmt) return stmt.error();
    *sql.target = std::move(*stmt);
  }
  return w;
}

Status StoreWriter::apply(const detail::BulkOp& op) {
  return std::visit([this](const auto& o) { return apply_op(o); }, op);
}

Status StoreWriter::ensure_agent(core::AgentId agent) {
  if (known_agents_.contains(agent)) return Ok{};
  SIGHTLINE_TRY(bind_all(ensure_agent_, agent));
  SIGHTLINE_TRY(ensure_agent_.run());
  known_agents_.insert(agent);
  return Ok{};
}

Status StoreWriter::apply_op(const AgentRecord& a) {
  SIGHTLINE_TRY(
      bind_all(upsert_agent_, a.id, to_string(a.kind), a.name, a.status_json, a.last_heard_s));
  SIGHTLINE_TRY(upsert_agent_.run());
  known_agents_.insert(a.id);
  return Ok{};
}

Status StoreWriter::apply_op(const PoseRecord& p) {
  SIGHTLINE_TRY(ensure_agent(p.agent));
  const Eigen::Quaterniond& q = p.orientation;
  SIGHTLINE_TRY(bind_all(upsert_pose_, p.agent, p.id, p.stamp_s, p.position.x(), p.position.y(),
                         p.position.z(), q.w(), q.x(), q.y(), q.z(), p.corrected));
  return upsert_pose_.run();
}

Status StoreWriter::apply_op(const detail::RemovePose& r) {
  SIGHTLINE_TRY(bind_all(remove_pose_, r.agent, r.id));
  return remove_pose_.run();
}

Status StoreWriter::apply_op(const ViewpointRecord& v) {
  SIGHTLINE_TRY(ensure_agent(v.agent));
  SIGHTLINE_TRY(bind_all(upsert_viewpoint_, v.agent, v.id, v.anchor, v.stamp_s, v.position.x(),
                         v.position.y(), v.position.z(), codec::blob_of(v.vertices),
                         codec::blob_of(v.triangles)));
  return upsert_viewpoint_.run();
}

Status StoreWriter::apply_op(const detail::RemoveViewpoint& r) {
  SIGHTLINE_TRY(bind_all(remove_viewpoint_, r.agent, r.id));
  return remove_viewpoint_.run();
}

Status StoreWriter::apply_op(const TopoNodeRecord& n) {
  SIGHTLINE_TRY(ensure_agent(n.agent));
  SIGHTLINE_TRY(bind_all(upsert_topo_node_, n.agent, n.id, codec::to_sql(n.kind), n.pose, n.stamp_s,
                         n.position.x(), n.position.y(), n.position.z(), n.frontier.owner,
                         n.frontier.uid));
  return upsert_topo_node_.run();
}

Status StoreWriter::apply_op(const detail::RemoveTopoNode& r) {
  SIGHTLINE_TRY(bind_all(remove_topo_node_, r.agent, r.id));
  return remove_topo_node_.run();
}

Status StoreWriter::apply_op(const TopoEdgeRecord& e) {
  SIGHTLINE_TRY(ensure_agent(e.key.agent));
  SIGHTLINE_TRY(bind_all(upsert_topo_edge_, e.key.agent, e.key.from, e.key.to_agent, e.key.to,
                         codec::to_sql(e.kind)));
  return upsert_topo_edge_.run();
}

Status StoreWriter::apply_op(const detail::RemoveTopoEdge& r) {
  SIGHTLINE_TRY(bind_all(remove_topo_edge_, r.key.agent, r.key.from, r.key.to_agent, r.key.to));
  return remove_topo_edge_.run();
}

Status StoreWriter::apply_op(const core::FrontierSummary& f) {
  SIGHTLINE_TRY(ensure_agent(f.owner));
  SIGHTLINE_TRY(bind_frontier(upsert_frontier_, f));
  SIGHTLINE_TRY(upsert_frontier_.run());
  if (db_->changes() == 0) return Ok{};  // a resend or a late, older version
  SIGHTLINE_TRY(bind_frontier(insert_frontier_version_, f));
  return insert_frontier_version_.run();
}

Status StoreWriter::apply_op(const detail::RemoveFrontier& r) {
  SIGHTLINE_TRY(bind_all(mark_frontier_removed_, r.owner, r.uid, r.stamp_s));
  SIGHTLINE_TRY(mark_frontier_removed_.run());
  if (db_->changes() == 0) return Ok{};  // absent or already removed
  SIGHTLINE_TRY(bind_all(insert_frontier_removal_, r.owner, r.uid));
  return insert_frontier_removal_.run();
}

Status StoreWriter::apply_op(const EventRecord& e) {
  SIGHTLINE_TRY(bind_all(insert_event_, e.stamp_s, to_string(e.severity), e.source, e.message,
                         e.detail_json));
  return insert_event_.run();
}

Result<CommandRecord> StoreWriter::select_command(CommandId id) {
  if (auto s = bind_all(select_command_, id); !s) return s.error();
  auto rows = codec::collect(select_command_, "commands", codec::read_command);
  if (!rows) return rows.error();
  if (rows->empty()) {
    return make_error(ErrorCode::kNotFound, "no command " + std::to_string(id));
  }
  return std::move(rows->front());
}

Status StoreWriter::create_command(const NewCommand& command, Result<CommandRecord>& answer) {
  SIGHTLINE_TRY(bind_all(agent_exists_, command.agent));
  auto exists = agent_exists_.step();
  if (!exists) return exists.error();
  SIGHTLINE_TRY(agent_exists_.reset());
  if (!*exists) {
    answer = make_error(ErrorCode::kNotFound,
                        "no agent " + std::to_string(command.agent) + " to command");
    return Ok{};
  }
  SIGHTLINE_TRY(
      bind_all(insert_command_, command.agent, command.kind, command.params_json, command.stamp_s));
  SIGHTLINE_TRY(insert_command_.run());
  const CommandId id = db_->last_insert_rowid();
  SIGHTLINE_TRY(bind_all(insert_transition_, id, nullptr, to_string(CommandState::kCreated),
                         command.stamp_s, std::string_view()));
  SIGHTLINE_TRY(insert_transition_.run());
  auto record = select_command(id);
  if (!record) return record.error();  // just inserted: any failure is SQLite's
  answer = std::move(*record);
  return Ok{};
}

Status StoreWriter::transition_command(CommandId id, CommandState to, double stamp_s,
                                       const std::string& reason, Result<CommandRecord>& answer) {
  SIGHTLINE_TRY(bind_all(command_state_, id));
  auto states = codec::collect(command_state_, "commands",
                               [](sqlite::RowReader& row) { return row.text(0); });
  if (!states) return states.error();
  if (states->empty()) {
    answer = make_error(ErrorCode::kNotFound, "no command " + std::to_string(id));
    return Ok{};
  }
  const auto from = command_state_from_string(states->front());
  if (!from) {
    return make_error(ErrorCode::kCorrupt, "command " + std::to_string(id) +
                                               " has an unknown state '" + states->front() + "'");
  }
  if (!is_legal_transition(*from, to)) {
    answer = make_error(ErrorCode::kIllegalTransition, "command " + std::to_string(id) +
                                                           " cannot go from " + to_string(*from) +
                                                           " to " + to_string(to));
    return Ok{};
  }
  SIGHTLINE_TRY(bind_all(update_command_, id, to_string(to), reason, stamp_s));
  SIGHTLINE_TRY(update_command_.run());
  SIGHTLINE_TRY(bind_all(insert_transition_, id, to_string(*from), to_string(to), stamp_s, reason));
  SIGHTLINE_TRY(insert_transition_.run());
  auto record = select_command(id);
  if (!record) return record.error();
  answer = std::move(*record);
  return Ok{};
}

Status StoreWriter::set_server_token_hash(const std::optional<std::string>& hash) {
  SIGHTLINE_TRY(bind_all(set_token_hash_, hash));
  return set_token_hash_.run();
}

#undef SIGHTLINE_TRY

}  // namespace sightline::storage
