#pragma once

// The mission database's schema as an ordered list of migration steps
// (PRAGMA user_version counts the steps applied). A new database is built by
// running every step from version 0, so the upgrade path is the path every
// database takes. Each step runs in its own IMMEDIATE transaction together
// with its user_version bump: a crash leaves the file at a whole version.

#include <cstdint>
#include <string>

#include "sightline/storage/result.h"
#include "sqlite.h"

namespace sightline::storage::schema {

/// PRAGMA application_id of a Sightline mission database ("SGLN").
inline constexpr std::int32_t kApplicationId = 0x53474C4E;

/// What the first step writes into a new mission's meta row.
struct NewMission {
  std::string mission_id;
  std::string mission_name;
  double created_unix_s = 0.0;
};

/// Checks, reading only, that `db` is empty or a Sightline mission database
/// of a version this build can open. Errors: kNotADatabase, kSchemaTooNew,
/// kCorrupt, kBusy, kIo.
Status inspect(sqlite::Database& db);

/// inspect(), then applies the missing steps. Errors: kNotADatabase, kSchemaTooNew,
/// kMigrationFailed, kCorrupt, kBusy, kIo.
Status migrate(sqlite::Database& db, const NewMission& mission);

/// The version of the schema in `db` (PRAGMA user_version).
Result<int> read_version(sqlite::Database& db);

}  // namespace sightline::storage::schema
