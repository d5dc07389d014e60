// Schema versions: a database written by schema version 1 (made here by
// hand, as the version-1 code wrote it) is migrated with its data; newer,
// foreign and inconsistent databases are refused without being changed.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <string>

#include "sightline/storage/mission_store.h"
#include "storage_test_support.h"

namespace sightline::storage {
namespace {

using testing::StorageTest;

// Frozen copy of schema version 1: what a database written by that version
// holds. Never edit it to follow the current schema.
constexpr const char* kVersion1Schema = R"sql(
PRAGMA application_id = 1397181518;
CREATE TABLE meta (
  id INTEGER PRIMARY KEY CHECK (id = 1), schema_version INTEGER NOT NULL,
  mission_id TEXT NOT NULL, mission_name TEXT NOT NULL, created_unix_s REAL NOT NULL);
CREATE TABLE agents (
  agent_id INTEGER PRIMARY KEY CHECK (agent_id BETWEEN 0 AND 4294967295),
  kind TEXT NOT NULL CHECK (kind IN ('unknown', 'ugv', 'uav')), name TEXT NOT NULL,
  status_json TEXT NOT NULL CHECK (json_valid(status_json)), last_heard_s REAL);
CREATE TABLE poses (
  agent_id INTEGER NOT NULL REFERENCES agents (agent_id),
  pose_id INTEGER NOT NULL CHECK (pose_id >= 0), stamp_s REAL NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  corrected INTEGER NOT NULL CHECK (corrected IN (0, 1)),
  PRIMARY KEY (agent_id, pose_id)) WITHOUT ROWID;
CREATE TABLE viewpoints (
  agent_id INTEGER NOT NULL REFERENCES agents (agent_id),
  viewpoint_id INTEGER NOT NULL CHECK (viewpoint_id >= 0),
  anchor_pose INTEGER NOT NULL CHECK (anchor_pose >= 0), stamp_s REAL NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  vertices BLOB NOT NULL CHECK (length(vertices) % 12 = 0),
  triangles BLOB NOT NULL CHECK (length(triangles) % 12 = 0),
  PRIMARY KEY (agent_id, viewpoint_id));
CREATE TABLE topo_nodes (
  agent_id INTEGER NOT NULL REFERENCES agents (agent_id),
  node_id INTEGER NOT NULL CHECK (node_id BETWEEN 0 AND 4294967295),
  kind TEXT NOT NULL CHECK (kind IN ('trajectory', 'frontier')),
  pose_id INTEGER NOT NULL CHECK (pose_id >= 0), stamp_s REAL NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  frontier_owner INTEGER NOT NULL CHECK (frontier_owner BETWEEN 0 AND 4294967295),
  frontier_uid INTEGER NOT NULL CHECK (frontier_uid >= 0),
  PRIMARY KEY (agent_id, node_id)) WITHOUT ROWID;
CREATE TABLE topo_edges (
  agent_id INTEGER NOT NULL REFERENCES agents (agent_id),
  from_node INTEGER NOT NULL CHECK (from_node BETWEEN 0 AND 4294967295),
  to_agent INTEGER NOT NULL CHECK (to_agent BETWEEN 0 AND 4294967295),
  to_node INTEGER NOT NULL CHECK (to_node BETWEEN 0 AND 4294967295),
  kind TEXT NOT NULL CHECK (kind IN ('trajectory', 'detected', 'agent_link', 'frontier')),
  PRIMARY KEY (agent_id, from_node, to_agent, to_node)) WITHOUT ROWID;
CREATE TABLE frontiers (
  owner INTEGER NOT NULL REFERENCES agents (agent_id),
  uid INTEGER NOT NULL CHECK (uid >= 0),
  version INTEGER NOT NULL CHECK (version BETWEEN 0 AND 4294967295),
  mx REAL NOT NULL, my REAL NOT NULL, mz REAL NOT NULL,
  cxx REAL NOT NULL, cxy REAL NOT NULL, cxz REAL NOT NULL,
  cyx REAL NOT NULL, cyy REAL NOT NULL, cyz REAL NOT NULL,
  czx REAL NOT NULL, czy REAL NOT NULL, czz REAL NOT NULL,
  area_m2 REAL NOT NULL, reward REAL NOT NULL, ox REAL, oy REAL, oz REAL,
  anchor_pose INTEGER NOT NULL CHECK (anchor_pose >= 0), updated_s REAL NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('alive', 'removed')), removed_s REAL,
  CHECK ((ox IS NULL) = (oy IS NULL) AND (oy IS NULL) = (oz IS NULL)),
  CHECK ((state = 'removed') = (removed_s IS NOT NULL)),
  PRIMARY KEY (owner, uid)) WITHOUT ROWID;
CREATE TABLE commands (
  command_id INTEGER PRIMARY KEY AUTOINCREMENT,
  agent_id INTEGER NOT NULL REFERENCES agents (agent_id), kind TEXT NOT NULL,
  params_json TEXT NOT NULL CHECK (json_valid(params_json)),
  state TEXT NOT NULL
    CHECK (state IN ('created', 'sent', 'accepted', 'rejected', 'completed', 'failed')),
  reason TEXT NOT NULL DEFAULT '', created_s REAL NOT NULL, updated_s REAL NOT NULL);
CREATE INDEX commands_by_agent ON commands (agent_id, command_id);
CREATE TABLE events (
  event_id INTEGER PRIMARY KEY AUTOINCREMENT, stamp_s REAL NOT NULL,
  severity TEXT NOT NULL CHECK (severity IN ('debug', 'info', 'warning', 'error')),
  source TEXT NOT NULL, message TEXT NOT NULL,
  detail_json TEXT CHECK (detail_json IS NULL OR json_valid(detail_json)));
)sql";

constexpr const char* kVersion1Data = R"sql(
INSERT INTO meta VALUES (1, 1, '0123456789abcdef0123456789abcdef', 'old mission', 1700000000.5);
INSERT INTO agents VALUES (1, 'ugv', 'husky', '{"mode":"explore"}', 12.5);
INSERT INTO agents VALUES (2, 'uav', 'drone', '{}', NULL);
INSERT INTO poses VALUES (1, 0, 0.0, 0, 0, 0, 1, 0, 0, 0, 0);
INSERT INTO poses VALUES (1, 1, 0.1, 0.5, 0, 0, 1, 0, 0, 0, 1);
INSERT INTO viewpoints VALUES (1, 0, 1, 0.1, 0.5, 0, 1, zeroblob(36), zeroblob(12));
INSERT INTO topo_nodes VALUES (1, 0, 'trajectory', 0, 0.0, 0, 0, 0, 0, 0);
INSERT INTO topo_edges VALUES (1, 0, 2, 5, 'agent_link');
INSERT INTO frontiers VALUES (1, 10, 4, 1, 2, 3, 1, 0, 0, 0, 1, 0, 0, 0, 1, 2.5, 9.0,
                              4, 5, 6, 1, 8.0, 'alive', NULL);
INSERT INTO frontiers VALUES (1, 11, 2, 1, 2, 3, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5, 1.0,
                              NULL, NULL, NULL, 0, 7.0, 'removed', 9.5);
INSERT INTO commands (agent_id, kind, params_json, state, reason, created_s, updated_s)
  VALUES (1, 'goto', '{"point":[1,2,0]}', 'accepted', '', 20.0, 21.0);
INSERT INTO commands (agent_id, kind, params_json, state, reason, created_s, updated_s)
  VALUES (1, 'stop', '{}', 'created', '', 30.0, 30.0);
INSERT INTO commands (agent_id, kind, params_json, state, reason, created_s, updated_s)
  VALUES (2, 'explore', '{}', 'rejected', 'battery low', 40.0, 41.0);
INSERT INTO events (stamp_s, severity, source, message, detail_json)
  VALUES (1.0, 'info', 'server', 'mission started', NULL);
INSERT INTO events (stamp_s, severity, source, message, detail_json)
  VALUES (2.0, 'warning', 'agent/1', 'link lost', '{"for_s":30}');
PRAGMA user_version = 1;
)sql";

class SchemaTest : public StorageTest {
 protected:
  // Runs SQL on the file with a plain connection (no store).
  void exec(const std::string& sql) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path().c_str(), &db), SQLITE_OK);
    char* message = nullptr;
    const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
    const std::string text = message != nullptr ? message : "";
    sqlite3_free(message);
    ASSERT_EQ(sqlite3_close(db), SQLITE_OK);
    ASSERT_EQ(rc, SQLITE_OK) << text;
  }
  std::int64_t query(const std::string& sql) {
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(db_path().c_str(), &db), SQLITE_OK);
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW) << sql;
    const std::int64_t value = sqlite3_column_int64(stmt, 0);
    EXPECT_EQ(sqlite3_finalize(stmt), SQLITE_OK);
    EXPECT_EQ(sqlite3_close(db), SQLITE_OK);
    return value;
  }
  void make_version1() {
    exec(kVersion1Schema);
    exec(kVersion1Data);
  }
};

TEST_F(SchemaTest, Version1DatabaseIsMigratedWithItsData) {
  make_version1();
  ASSERT_EQ(query("PRAGMA user_version"), 1);

  auto store = open_store();
  ASSERT_TRUE(store);
  auto mission = store->load_mission();
  SL_ASSERT_OK(mission);
  EXPECT_EQ(mission->meta.schema_version, kSchemaVersion);
  EXPECT_EQ(mission->meta.mission_id, "0123456789abcdef0123456789abcdef");
  EXPECT_EQ(mission->meta.mission_name, "old mission");
  EXPECT_EQ(mission->meta.created_unix_s, 1700000000.5);
  EXPECT_FALSE(mission->meta.server_token_hash.has_value());

  ASSERT_EQ(mission->agents.size(), 2U);
  EXPECT_EQ(mission->agents[0].name, "husky");
  EXPECT_EQ(mission->agents[0].status_json, R"({"mode":"explore"})");
  EXPECT_EQ(mission->agents[1].kind, AgentKind::kUav);
  ASSERT_EQ(mission->poses.size(), 2U);
  EXPECT_TRUE(mission->poses[1].corrected);
  ASSERT_EQ(mission->viewpoints.size(), 1U);
  EXPECT_EQ(mission->viewpoints[0].vertices.size(), 3U);
  EXPECT_EQ(mission->viewpoints[0].triangles.size(), 1U);
  ASSERT_EQ(mission->topo_nodes.size(), 1U);
  ASSERT_EQ(mission->topo_edges.size(), 1U);
  EXPECT_EQ(mission->topo_edges[0].kind, core::TopoEdgeKind::kAgentLink);
  ASSERT_EQ(mission->frontiers.size(), 1U);  // the alive one
  EXPECT_EQ(mission->frontiers[0].summary.version, 4U);
  EXPECT_TRUE(*mission->frontiers[0].summary.observer == core::Vec3(4, 5, 6));

  // v1 -> v2 carried each frontier's current version into the history.
  auto history = store->frontier_history(1, 10);
  SL_ASSERT_OK(history);
  ASSERT_EQ(history->size(), 1U);
  EXPECT_EQ((*history)[0].summary.version, 4U);
  EXPECT_EQ((*history)[0].state, FrontierState::kAlive);
  auto removed_history = store->frontier_history(1, 11);
  SL_ASSERT_OK(removed_history);
  ASSERT_EQ(removed_history->size(), 1U);
  EXPECT_EQ((*removed_history)[0].state, FrontierState::kRemoved);
  EXPECT_EQ((*removed_history)[0].removed_s, 9.5);

  // ... and each command's state into its per-state time and transitions;
  // what version 1 never recorded stays unknown.
  ASSERT_EQ(mission->commands.size(), 3U);
  const CommandRecord& accepted = mission->commands[0];
  EXPECT_EQ(accepted.state, CommandState::kAccepted);
  EXPECT_EQ(accepted.accepted_s, 21.0);
  EXPECT_FALSE(accepted.sent_s.has_value());
  const CommandRecord& rejected = mission->commands[2];
  EXPECT_EQ(rejected.rejected_s, 41.0);
  EXPECT_EQ(rejected.reason, "battery low");
  auto transitions = store->command_history(accepted.id);
  SL_ASSERT_OK(transitions);
  ASSERT_EQ(transitions->size(), 2U);
  EXPECT_EQ((*transitions)[0].to, CommandState::kCreated);
  EXPECT_EQ((*transitions)[0].stamp_s, 20.0);
  EXPECT_FALSE((*transitions)[1].from.has_value());
  EXPECT_EQ((*transitions)[1].to, CommandState::kAccepted);
  EXPECT_EQ((*transitions)[1].stamp_s, 21.0);
  auto created_only = store->command_history(mission->commands[1].id);
  SL_ASSERT_OK(created_only);
  EXPECT_EQ(created_only->size(), 1U);

  EventQuery all;
  auto events = store->list_events(all);
  SL_ASSERT_OK(events);
  ASSERT_EQ(events->events.size(), 2U);
  EXPECT_EQ(events->events[1].detail_json, R"({"for_s":30})");

  // The migrated mission carries on under the new schema.
  auto completed = store->transition_command(accepted.id, CommandState::kCompleted, 60.0);
  SL_ASSERT_OK(completed);
  EXPECT_EQ(completed->completed_s, 60.0);
  WriteBatch batch;
  ASSERT_TRUE(batch.upsert_frontier(testing::make_frontier(1, 10, 5)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->set_server_token_hash("sha256:0f"));
  SL_ASSERT_OK(store->flush());
  history = store->frontier_history(1, 10);
  SL_ASSERT_OK(history);
  EXPECT_EQ(history->size(), 2U);
  SL_ASSERT_OK(store->check_integrity());
  SL_ASSERT_OK(store->close());

  EXPECT_EQ(query("PRAGMA user_version"), 3);
  EXPECT_EQ(query("SELECT schema_version FROM meta"), 3);
  EXPECT_EQ(query("SELECT count(*) FROM command_transitions"), 6);  // 3 + 2 migrated, 1 new
  // v2 -> v3 dropped the history's index.
  EXPECT_EQ(query("SELECT count(*) FROM sqlite_schema WHERE name = 'frontier_history_by_key'"), 0);
}

TEST_F(SchemaTest, NewDatabaseIsBuiltByTheMigrationSteps) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
  }
  EXPECT_EQ(query("PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(query("PRAGMA application_id"), 0x53474C4E);
  EXPECT_EQ(query("SELECT count(*) FROM sqlite_schema WHERE name = 'frontier_history'"), 1);
  EXPECT_EQ(query("SELECT count(*) FROM meta"), 1);
  // The file stays in WAL mode (the setting is persistent).
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "wal");
  ASSERT_EQ(sqlite3_finalize(stmt), SQLITE_OK);
  ASSERT_EQ(sqlite3_close(db), SQLITE_OK);
}

TEST_F(SchemaTest, NewerSchemaIsRefusedAndLeftAlone) {
  make_version1();
  exec("PRAGMA user_version = 4");
  auto store = open_mission_store(db_path());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kSchemaTooNew);
  EXPECT_NE(store.error().message.find("schema version 4"), std::string::npos)
      << store.error().message;
  EXPECT_NE(store.error().message.find("up to 3"), std::string::npos);
  EXPECT_EQ(query("PRAGMA user_version"), 4);
  EXPECT_EQ(query("SELECT count(*) FROM sqlite_schema WHERE name = 'frontier_history'"), 0);
}

TEST_F(SchemaTest, FailedMigrationLeavesTheOldVersion) {
  make_version1();
  // Something the v2 step cannot cope with: its table name already taken.
  exec("CREATE TABLE command_transitions (x INTEGER)");
  auto store = open_mission_store(db_path());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kMigrationFailed);
  EXPECT_NE(store.error().message.find("stays at version 1"), std::string::npos)
      << store.error().message;
  // The step's transaction rolled back whole.
  EXPECT_EQ(query("PRAGMA user_version"), 1);
  EXPECT_EQ(query("SELECT count(*) FROM sqlite_schema WHERE name = 'frontier_history'"), 0);
  EXPECT_EQ(query("SELECT count(*) FROM pragma_table_info('commands') WHERE name = 'sent_s'"), 0);
}

TEST_F(SchemaTest, ForeignSqliteDatabaseIsRefused) {
  exec(
      "CREATE TABLE photos (id INTEGER PRIMARY KEY, path TEXT); INSERT INTO photos VALUES (1, "
      "'a')");
  auto store = open_mission_store(db_path());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kNotADatabase);
  EXPECT_NE(store.error().message.find("not a Sightline mission database"), std::string::npos);
  EXPECT_EQ(query("SELECT count(*) FROM photos"), 1);
}

TEST_F(SchemaTest, DisagreeingVersionsAreCorruption) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
  }
  exec("UPDATE meta SET schema_version = 1");
  auto store = open_mission_store(db_path());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kCorrupt);
}

}  // namespace
}  // namespace sightline::storage
