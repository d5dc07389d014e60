#pragma once

// The read half of the store: queries on the read connection. Not
// thread-safe; the store serialises calls. Statements are prepared per call:
// reads are loads and REST pages, not a hot path.

#include <cstdint>
#include <vector>

#include "sightline/storage/records.h"
#include "sightline/storage/result.h"
#include "sqlite.h"

namespace sightline::storage {

class StoreReader {
 public:
  explicit StoreReader(sqlite::Database& db) : db_(&db) {}

  Result<MissionSnapshot> load_mission();
  Result<MissionMeta> meta();
  Result<std::vector<AgentRecord>> agents();
  Result<std::vector<PoseRecord>> poses();
  Result<std::vector<ViewpointRecord>> viewpoints();
  Result<std::vector<TopoNodeRecord>> topo_nodes();
  Result<std::vector<TopoEdgeRecord>> topo_edges();
  Result<std::vector<FrontierRecord>> frontiers(bool include_removed);
  Result<std::vector<FrontierRecord>> frontier_history(core::AgentId owner, std::uint64_t uid);
  Result<CommandRecord> command(CommandId id);
  Result<std::vector<CommandRecord>> commands(const CommandQuery& query);
  Result<std::vector<CommandTransition>> command_history(CommandId id);
  Result<EventPage> events(const EventQuery& query);
  Status integrity();

 private:
  sqlite::Database* db_;
};

/// PRAGMA integrity_check on `db`: Ok for "ok", else kCorrupt with the first
/// messages.
Status run_integrity_check(sqlite::Database& db);

}  // namespace sightline::storage
