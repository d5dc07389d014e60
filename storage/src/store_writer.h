#pragma once

// The writer thread's half of the store: the write connection's prepared
// statements and how each operation changes the tables. Every function runs
// inside the transaction the caller opened. A returned Error is fatal for
// that transaction (an SQLite failure); an expected refusal (no such command,
// an illegal transition) is reported through `answer` before anything is
// written, so the transaction carries on.

#include <optional>
#include <string>
#include <unordered_set>

#include "sightline/storage/records.h"
#include "sightline/storage/result.h"
#include "sqlite.h"
#include "write_op.h"

namespace sightline::storage {

class StoreWriter {
 public:
  /// Prepares every statement on `db` (which must outlive the writer).
  static Result<StoreWriter> create(sqlite::Database& db);

  Status apply(const detail::BulkOp& op);
  Status create_command(const NewCommand& command, Result<CommandRecord>& answer);
  Status transition_command(CommandId id, CommandState to, double stamp_s,
                            const std::string& reason, Result<CommandRecord>& answer);
  Status set_server_token_hash(const std::optional<std::string>& hash);

  /// Forgets which agents are known to have a row (after a rollback).
  void forget_agents() { known_agents_.clear(); }

 private:
  explicit StoreWriter(sqlite::Database& db) : db_(&db) {}

  Status ensure_agent(core::AgentId agent);
  Status apply_op(const AgentRecord& a);
  Status apply_op(const PoseRecord& p);
  Status apply_op(const detail::RemovePose& r);
  Status apply_op(const ViewpointRecord& v);
  Status apply_op(const detail::RemoveViewpoint& r);
  Status apply_op(const TopoNodeRecord& n);
  Status apply_op(const detail::RemoveTopoNode& r);
  Status apply_op(const TopoEdgeRecord& e);
  Status apply_op(const detail::RemoveTopoEdge& r);
  Status apply_op(const core::FrontierSummary& f);
  Status apply_op(const detail::RemoveFrontier& r);
  Status apply_op(const EventRecord& e);
  Result<CommandRecord> select_command(CommandId id);

  sqlite::Database* db_;
  // Agents with a row: every agent-owned row refers to one (foreign key), so
  // the first row of an unseen agent creates a placeholder for it.
  std::unordered_set<core::AgentId> known_agents_;

  sqlite::Statement ensure_agent_;
  sqlite::Statement upsert_agent_;
  sqlite::Statement upsert_pose_;
  sqlite::Statement remove_pose_;
  sqlite::Statement upsert_viewpoint_;
  sqlite::Statement remove_viewpoint_;
  sqlite::Statement upsert_topo_node_;
  sqlite::Statement remove_topo_node_;
  sqlite::Statement upsert_topo_edge_;
  sqlite::Statement remove_topo_edge_;
  sqlite::Statement upsert_frontier_;
  sqlite::Statement insert_frontier_version_;
  sqlite::Statement mark_frontier_removed_;
  sqlite::Statement insert_frontier_removal_;
  sqlite::Statement insert_event_;
  sqlite::Statement agent_exists_;
  sqlite::Statement insert_command_;
  sqlite::Statement command_state_;
  sqlite::Statement update_command_;
  sqlite::Statement insert_transition_;
  sqlite::Statement select_command_;
  sqlite::Statement set_token_hash_;
};

}  // namespace sightline::storage
