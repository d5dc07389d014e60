#include "schema.h"

#include <array>
#include <string>

#include "sightline/storage/mission_store.h"

namespace sightline::storage::schema {
namespace {

// Version 1: the initial tables. Frontiers and commands hold their current
// state only.
constexpr const char* kVersion1 = R"sql(
PRAGMA application_id = 1397181518;

CREATE TABLE meta (
  id             INTEGER PRIMARY KEY CHECK (id = 1),
  schema_version INTEGER NOT NULL,
  mission_id     TEXT    NOT NULL,
  mission_name   TEXT    NOT NULL,
  created_unix_s REAL    NOT NULL
);

CREATE TABLE agents (
  agent_id     INTEGER PRIMARY KEY CHECK (agent_id BETWEEN 0 AND 4294967295),
  kind         TEXT    NOT NULL CHECK (kind IN ('unknown', 'ugv', 'uav')),
  name         TEXT    NOT NULL,
  status_json  TEXT    NOT NULL CHECK (json_valid(status_json)),
  last_heard_s REAL
);

CREATE TABLE poses (
  agent_id  INTEGER NOT NULL REFERENCES agents (agent_id),
  pose_id   INTEGER NOT NULL CHECK (pose_id >= 0),
  stamp_s   REAL    NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  corrected INTEGER NOT NULL CHECK (corrected IN (0, 1)),
  PRIMARY KEY (agent_id, pose_id)
) WITHOUT ROWID;

CREATE TABLE viewpoints (
  agent_id     INTEGER NOT NULL REFERENCES agents (agent_id),
  viewpoint_id INTEGER NOT NULL CHECK (viewpoint_id >= 0),
  anchor_pose  INTEGER NOT NULL CHECK (anchor_pose >= 0),
  stamp_s      REAL    NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  -- float32 x y z per vertex, uint32 a b c per triangle, little-endian.
  vertices     BLOB    NOT NULL CHECK (length(vertices) % 12 = 0),
  triangles    BLOB    NOT NULL CHECK (length(triangles) % 12 = 0),
  PRIMARY KEY (agent_id, viewpoint_id)
);

CREATE TABLE topo_nodes (
  agent_id       INTEGER NOT NULL REFERENCES agents (agent_id),
  node_id        INTEGER NOT NULL CHECK (node_id BETWEEN 0 AND 4294967295),
  kind           TEXT    NOT NULL CHECK (kind IN ('trajectory', 'frontier')),
  pose_id        INTEGER NOT NULL CHECK (pose_id >= 0),
  stamp_s        REAL    NOT NULL,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  frontier_owner INTEGER NOT NULL CHECK (frontier_owner BETWEEN 0 AND 4294967295),
  frontier_uid   INTEGER NOT NULL CHECK (frontier_uid >= 0),
  PRIMARY KEY (agent_id, node_id)
) WITHOUT ROWID;

-- The node an edge points to may belong to a teammate and may not have
-- arrived yet (nodes and edges come on different topics): no foreign key.
CREATE TABLE topo_edges (
  agent_id  INTEGER NOT NULL REFERENCES agents (agent_id),
  from_node INTEGER NOT NULL CHECK (from_node BETWEEN 0 AND 4294967295),
  to_agent  INTEGER NOT NULL CHECK (to_agent BETWEEN 0 AND 4294967295),
  to_node   INTEGER NOT NULL CHECK (to_node BETWEEN 0 AND 4294967295),
  kind      TEXT    NOT NULL CHECK (kind IN ('trajectory', 'detected', 'agent_link', 'frontier')),
  PRIMARY KEY (agent_id, from_node, to_agent, to_node)
) WITHOUT ROWID;

CREATE TABLE frontiers (
  owner       INTEGER NOT NULL REFERENCES agents (agent_id),
  uid         INTEGER NOT NULL CHECK (uid >= 0),
  version     INTEGER NOT NULL CHECK (version BETWEEN 0 AND 4294967295),
  mx REAL NOT NULL, my REAL NOT NULL, mz REAL NOT NULL,
  cxx REAL NOT NULL, cxy REAL NOT NULL, cxz REAL NOT NULL,
  cyx REAL NOT NULL, cyy REAL NOT NULL, cyz REAL NOT NULL,
  czx REAL NOT NULL, czy REAL NOT NULL, czz REAL NOT NULL,
  area_m2     REAL    NOT NULL,
  reward      REAL    NOT NULL,
  ox REAL, oy REAL, oz REAL,
  anchor_pose INTEGER NOT NULL CHECK (anchor_pose >= 0),
  updated_s   REAL    NOT NULL,
  state       TEXT    NOT NULL CHECK (state IN ('alive', 'removed')),
  removed_s   REAL,
  CHECK ((ox IS NULL) = (oy IS NULL) AND (oy IS NULL) = (oz IS NULL)),
  CHECK ((state = 'removed') = (removed_s IS NOT NULL)),
  PRIMARY KEY (owner, uid)
) WITHOUT ROWID;

CREATE TABLE commands (
  command_id  INTEGER PRIMARY KEY AUTOINCREMENT,
  agent_id    INTEGER NOT NULL REFERENCES agents (agent_id),
  kind        TEXT    NOT NULL,
  params_json TEXT    NOT NULL CHECK (json_valid(params_json)),
  state       TEXT    NOT NULL
              CHECK (state IN ('created', 'sent', 'accepted', 'rejected', 'completed', 'failed')),
  reason      TEXT    NOT NULL DEFAULT '',
  created_s   REAL    NOT NULL,
  updated_s   REAL    NOT NULL
);
CREATE INDEX commands_by_agent ON commands (agent_id, command_id);

CREATE TABLE events (
  event_id    INTEGER PRIMARY KEY AUTOINCREMENT,
  stamp_s     REAL NOT NULL,
  severity    TEXT NOT NULL CHECK (severity IN ('debug', 'info', 'warning', 'error')),
  source      TEXT NOT NULL,
  message     TEXT NOT NULL,
  detail_json TEXT CHECK (detail_json IS NULL OR json_valid(detail_json))
);
)sql";

// Version 2: frontier history (every version), command transitions with a
// timestamp per state, an index for the dashboard's severity filter, and the
// meta slot for the server's token hash (issue 6). Existing rows are carried
// over: each frontier's current version becomes its first history entry, and
// each command gets its creation and, when it has moved on, its current state
// as transitions. Version 1 kept no intermediate states, so those stay unknown
// (NULL) rather than invented.
constexpr const char* kVersion2 = R"sql(
-- Append-only (rowid order is arrival order): new versions of many
-- frontiers land on the last page instead of all over a keyed table.
CREATE TABLE frontier_history (
  history_id  INTEGER PRIMARY KEY,
  owner       INTEGER NOT NULL,
  uid         INTEGER NOT NULL,
  version     INTEGER NOT NULL,
  mx REAL NOT NULL, my REAL NOT NULL, mz REAL NOT NULL,
  cxx REAL NOT NULL, cxy REAL NOT NULL, cxz REAL NOT NULL,
  cyx REAL NOT NULL, cyy REAL NOT NULL, cyz REAL NOT NULL,
  czx REAL NOT NULL, czy REAL NOT NULL, czz REAL NOT NULL,
  area_m2     REAL    NOT NULL,
  reward      REAL    NOT NULL,
  ox REAL, oy REAL, oz REAL,
  anchor_pose INTEGER NOT NULL,
  updated_s   REAL    NOT NULL,
  state       TEXT    NOT NULL CHECK (state IN ('alive', 'removed')),
  removed_s   REAL,
  FOREIGN KEY (owner, uid) REFERENCES frontiers (owner, uid) ON DELETE CASCADE
);
CREATE UNIQUE INDEX frontier_history_by_key ON frontier_history (owner, uid, version, state);

INSERT INTO frontier_history (owner, uid, version, mx, my, mz, cxx, cxy, cxz, cyx, cyy, cyz,
                              czx, czy, czz, area_m2, reward, ox, oy, oz, anchor_pose,
                              updated_s, state, removed_s)
  SELECT owner, uid, version, mx, my, mz, cxx, cxy, cxz, cyx, cyy, cyz, czx, czy, czz,
         area_m2, reward, ox, oy, oz, anchor_pose, updated_s, state, removed_s
  FROM frontiers ORDER BY owner, uid;

ALTER TABLE commands ADD COLUMN sent_s REAL;
ALTER TABLE commands ADD COLUMN accepted_s REAL;
ALTER TABLE commands ADD COLUMN rejected_s REAL;
ALTER TABLE commands ADD COLUMN completed_s REAL;
ALTER TABLE commands ADD COLUMN failed_s REAL;
UPDATE commands SET
  sent_s      = CASE state WHEN 'sent'      THEN updated_s END,
  accepted_s  = CASE state WHEN 'accepted'  THEN updated_s END,
  rejected_s  = CASE state WHEN 'rejected'  THEN updated_s END,
  completed_s = CASE state WHEN 'completed' THEN updated_s END,
  failed_s    = CASE state WHEN 'failed'    THEN updated_s END;

CREATE TABLE command_transitions (
  transition_id INTEGER PRIMARY KEY,
  command_id    INTEGER NOT NULL REFERENCES commands (command_id) ON DELETE CASCADE,
  from_state    TEXT CHECK (from_state IS NULL OR
                            from_state IN ('created', 'sent', 'accepted', 'rejected', 'completed',
                                           'failed')),
  to_state      TEXT NOT NULL
                CHECK (to_state IN ('created', 'sent', 'accepted', 'rejected', 'completed',
                                    'failed')),
  stamp_s       REAL NOT NULL,
  reason        TEXT NOT NULL DEFAULT ''
);
CREATE INDEX command_transitions_by_command ON command_transitions (command_id, transition_id);

INSERT INTO command_transitions (command_id, from_state, to_state, stamp_s, reason)
  SELECT command_id, NULL, 'created', created_s, '' FROM commands ORDER BY command_id;
INSERT INTO command_transitions (command_id, from_state, to_state, stamp_s, reason)
  SELECT command_id, NULL, state, updated_s, reason FROM commands
  WHERE state <> 'created' ORDER BY command_id;

CREATE INDEX events_by_severity ON events (severity, event_id);

ALTER TABLE meta ADD COLUMN server_token_hash TEXT;
UPDATE meta SET schema_version = 2;
)sql";

// Version 3: the frontier history becomes an append-only log without an
// index. Version 2's unique index (owner, uid, version, state) cut write
// throughput 3.7 times (55,000 against 204,000 upserts/s,
// `sightline-bench-storage --frontiers 2000000`): its inserts land all over a
// B-tree that outgrows the page cache. Duplicates cannot arise without it:
// a history row is written only when the current row changed (a strictly
// newer version, or alive -> removed). Reading one frontier's history scans
// the log (rare: the operator inspecting one frontier; about 0.2 s per
// million rows here).
constexpr const char* kVersion3 = R"sql(
DROP INDEX frontier_history_by_key;
UPDATE meta SET schema_version = 3;
)sql";

struct Step {
  int version;  // the version the step produces
  const char* sql;
};

constexpr std::array<Step, 3> kSteps = {{{1, kVersion1}, {2, kVersion2}, {3, kVersion3}}};
static_assert(kSteps.back().version == kSchemaVersion, "kSchemaVersion must be the last step");

Status insert_meta(sqlite::Database& db, const NewMission& mission) {
  auto stmt = db.prepare(
      "INSERT INTO meta (id, schema_version, mission_id, mission_name, created_unix_s) "
      "VALUES (1, 1, ?1, ?2, ?3)");
  if (!stmt) return stmt.error();
  if (auto s = stmt->bind_text(1, mission.mission_id); !s) return s;
  if (auto s = stmt->bind_text(2, mission.mission_name); !s) return s;
  if (auto s = stmt->bind_double(3, mission.created_unix_s); !s) return s;
  return stmt->run();
}

Error migration_error(int version, const Error& cause, int left_at) {
  return make_error(ErrorCode::kMigrationFailed,
                    "migrating the mission database to schema version " + std::to_string(version) +
                        " failed, it stays at version " + std::to_string(left_at) + ": " +
                        cause.message);
}

}  // namespace

Result<int> read_version(sqlite::Database& db) {
  auto version = db.query_int("PRAGMA user_version");
  if (!version) return version.error();
  return static_cast<int>(*version);
}

namespace {

// The schema version of `db` after checking that it is empty or a Sightline
// mission database this build can open. Reads only.
Result<int> inspect_version(sqlite::Database& db) {
  // Reading the header is the first access to the file: a file that is not
  // SQLite fails here with kNotADatabase.
  auto application_id = db.query_int("PRAGMA application_id");
  if (!application_id) return application_id.error();
  auto version = read_version(db);
  if (!version) return version.error();
  auto tables = db.query_int("SELECT count(*) FROM sqlite_schema");
  if (!tables) return tables.error();

  const std::string& file = db.path();
  if (*application_id != kApplicationId && (*application_id != 0 || *tables != 0)) {
    return make_error(ErrorCode::kNotADatabase,
                      "'" + file +
                          "' is an SQLite database but not a Sightline mission database "
                          "(application_id " +
                          std::to_string(*application_id) + ", " + std::to_string(*tables) +
                          " schema objects)");
  }
  if (*version > kSchemaVersion) {
    return make_error(ErrorCode::kSchemaTooNew,
                      "mission database '" + file + "' has schema version " +
                          std::to_string(*version) +
                          " but this build of Sightline reads versions "
                          "up to " +
                          std::to_string(kSchemaVersion) + ": open it with a newer build");
  }
  if (*version < 0) {
    return make_error(ErrorCode::kCorrupt, "mission database '" + file +
                                               "' has a negative schema version " +
                                               std::to_string(*version));
  }
  return *version;
}

}  // namespace

Status inspect(sqlite::Database& db) {
  auto version = inspect_version(db);
  if (!version) return version.error();
  return Ok{};
}

Status migrate(sqlite::Database& db, const NewMission& mission) {
  auto version = inspect_version(db);
  if (!version) return version.error();
  const std::string& file = db.path();

  for (const Step& step : kSteps) {
    if (step.version <= *version) continue;
    auto txn = sqlite::Transaction::begin(db, sqlite::Transaction::Kind::kImmediate);
    if (!txn) return migration_error(step.version, txn.error(), *version);
    // Another process may have migrated while this one waited for the lock.
    auto current = read_version(db);
    if (!current) return migration_error(step.version, current.error(), *version);
    if (*current >= step.version) {
      *version = *current;
      continue;
    }
    if (auto s = db.exec(step.sql, "schema step " + std::to_string(step.version)); !s) {
      return migration_error(step.version, s.error(), *version);
    }
    if (step.version == 1) {
      if (auto s = insert_meta(db, mission); !s) {
        return migration_error(step.version, s.error(), *version);
      }
    }
    if (auto s = db.exec("PRAGMA user_version = " + std::to_string(step.version), "user_version");
        !s) {
      return migration_error(step.version, s.error(), *version);
    }
    if (auto s = txn->commit(); !s) return migration_error(step.version, s.error(), *version);
    *version = step.version;
  }

  // The meta row repeats the version for people reading the file with the
  // sqlite3 shell; the two are written in one transaction, so a mismatch
  // means the file was edited or damaged.
  auto meta_version = db.query_int("SELECT schema_version FROM meta WHERE id = 1");
  if (!meta_version) {
    return make_error(ErrorCode::kCorrupt,
                      "mission database '" + file +
                          "' has no readable meta row: " + meta_version.error().message);
  }
  if (*meta_version != *version) {
    return make_error(ErrorCode::kCorrupt, "mission database '" + file + "': meta.schema_version " +
                                               std::to_string(*meta_version) +
                                               " disagrees with user_version " +
                                               std::to_string(*version));
  }
  return Ok{};
}

}  // namespace sightline::storage::schema
