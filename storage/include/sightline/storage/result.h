#pragma once

// Error values of the storage module. Storage fails in ways core does not
// (a file that is not a database, a schema from a newer build, a full write
// queue, an illegal command transition) and the server maps them to different
// answers (exit at startup, 404, 409, 503), so the module has its own codes.
// Results are core::Result with this module's Error: a value or an Error,
// and reading the wrong alternative is a bug that throws std::logic_error.

#include <string>
#include <utility>

#include "sightline/core/result.h"

namespace sightline::storage {

/// Why a storage operation failed. Stable: the server maps these to answers.
enum class ErrorCode {
  kInvalidArgument,  ///< A record or option is out of its documented range.
  kNonFinite,        ///< A record holds NaN or an infinity.
  kLimitExceeded,    ///< A size limit (mesh BLOB, JSON, text, batch) was exceeded.
  kIo,            ///< The file cannot be created, opened or written (missing directory, disk full).
  kReadOnly,      ///< The file or its directory is not writable.
  kNotADatabase,  ///< The file is not an SQLite database, or not a Sightline mission database.
  kCorrupt,       ///< SQLite reports corruption, or a stored value breaks the schema's contract.
  kSchemaTooNew,  ///< The database was written by a newer build (higher schema version).
  kMigrationFailed,  ///< Upgrading an older schema failed; the database is left at its old version.
  kBusy,             ///< Another connection held a lock beyond the busy timeout.
  kNotFound,         ///< No such command, agent or file.
  kIllegalTransition,  ///< A command lifecycle transition that the state machine forbids.
  kQueueFull,          ///< The write queue stayed full until the enqueue deadline.
  kTimeout,            ///< flush() did not see its writes committed before the deadline.
  kClosed,             ///< The store stopped after a failed commit, or is shutting down.
  kInternal,           ///< Any other SQLite failure (its message is kept).
};

/// Short stable name of an error code, e.g. "schema_too_new".
const char* to_string(ErrorCode code);

/// An expected failure: a code and a message that names the problem.
struct Error {
  ErrorCode code;
  std::string message;
};

inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

/// Either a value or a storage Error: core's Result with this module's codes.
template <typename T>
using Result = core::Result<T, Error>;

/// Result of an operation that yields nothing on success.
using Ok = core::Ok;
using Status = Result<Ok>;

}  // namespace sightline::storage
