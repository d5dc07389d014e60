#pragma once

// A small RAII layer over SQLite's C API, private to the storage module:
// Database (a connection), Statement (prepared, with bind/step/reset),
// Transaction (rolled back unless committed) and RowReader (typed column
// access that turns a stored value of the wrong type into kCorrupt). Every
// return code is checked and becomes an Error carrying SQLite's message.

#include <sqlite3.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "sightline/storage/result.h"

namespace sightline::storage::sqlite {

/// The storage error code for an SQLite result code.
ErrorCode code_for(int rc);

/// An Error for result `rc` of `db` (may be null), prefixed by `context`.
Error error_from(int rc, sqlite3* db, std::string_view context);

class Statement;

class Database {
 public:
  /// sqlite3_open_v2 with `flags` (SQLITE_OPEN_*). On failure the half-open
  /// handle is closed and the error says which file.
  static Result<Database> open(const std::string& path, int flags);

  Database() = default;
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  bool is_open() const { return db_ != nullptr; }
  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }

  /// Runs one or more statements with no results (DDL, PRAGMA settings).
  Status exec(const std::string& sql, std::string_view context);
  /// Prepares exactly one statement; `persistent` for statements kept for
  /// the connection's life (SQLITE_PREPARE_PERSISTENT).
  Result<Statement> prepare(std::string_view sql, bool persistent = false);
  /// Runs a single-row query and returns its first column as an integer /
  /// text (PRAGMA user_version, journal_mode).
  Result<std::int64_t> query_int(std::string_view sql);
  Result<std::string> query_text(std::string_view sql);

  std::int64_t last_insert_rowid() const;
  /// Rows changed by the latest INSERT / UPDATE / DELETE.
  std::int64_t changes() const;
  bool in_transaction() const;

  /// Closes now (the destructor does the same); an error when statements of
  /// this connection are still alive, which is a bug.
  Status close();

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

class Statement {
 public:
  Statement() = default;
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite.
  Status bind_int64(int index, std::int64_t value);
  Status bind_double(int index, double value);
  Status bind_optional_double(int index, std::optional<double> value);
  /// Copies the text (SQLITE_TRANSIENT): the statement may outlive it.
  Status bind_text(int index, std::string_view text);
  Status bind_optional_text(int index, const std::optional<std::string>& text);
  /// Does not copy: `data` must stay valid until the next reset().
  Status bind_blob(int index, std::span<const std::byte> data);
  Status bind_null(int index);

  /// Steps once: true when a row is ready, false when the statement is done.
  /// On an error the statement is reset (its bindings stay).
  Result<bool> step();
  /// Steps a statement that returns no rows to completion, then resets it and
  /// clears its bindings.
  Status run();
  /// Resets after the last row (or to abandon a query) and clears bindings.
  Status reset();

  int column_count() const;
  int column_type(int column) const;  ///< SQLITE_INTEGER, SQLITE_FLOAT, ...
  std::int64_t column_int64(int column) const;
  double column_double(int column) const;
  std::string_view column_text(int column) const;
  std::span<const std::byte> column_blob(int column) const;
  const char* column_name(int column) const;

  sqlite3_stmt* get() const { return stmt_; }

 private:
  friend class Database;
  Statement(sqlite3_stmt* stmt, sqlite3* db) : stmt_(stmt), db_(db) {}
  Status check_bind(int rc, int index);

  sqlite3_stmt* stmt_ = nullptr;
  sqlite3* db_ = nullptr;
};

// -- binding many parameters at once ------------------------------------------

inline Status bind_value(Statement& s, int i, std::int64_t v) { return s.bind_int64(i, v); }
inline Status bind_value(Statement& s, int i, std::uint32_t v) { return s.bind_int64(i, v); }
/// Ids are checked to be at most 2^63 - 1 before they get here (validation.h).
inline Status bind_value(Statement& s, int i, std::uint64_t v) {
  return s.bind_int64(i, static_cast<std::int64_t>(v));
}
inline Status bind_value(Statement& s, int i, bool v) { return s.bind_int64(i, v ? 1 : 0); }
inline Status bind_value(Statement& s, int i, double v) { return s.bind_double(i, v); }
inline Status bind_value(Statement& s, int i, std::optional<double> v) {
  return s.bind_optional_double(i, v);
}
inline Status bind_value(Statement& s, int i, std::optional<std::int64_t> v) {
  return v ? s.bind_int64(i, *v) : s.bind_null(i);
}
inline Status bind_value(Statement& s, int i, std::string_view v) { return s.bind_text(i, v); }
inline Status bind_value(Statement& s, int i, const std::string& v) { return s.bind_text(i, v); }
inline Status bind_value(Statement& s, int i, const char* v) { return s.bind_text(i, v); }
inline Status bind_value(Statement& s, int i, const std::optional<std::string>& v) {
  return s.bind_optional_text(i, v);
}
inline Status bind_value(Statement& s, int i, std::span<const std::byte> v) {
  return s.bind_blob(i, v);
}
inline Status bind_value(Statement& s, int i, std::nullptr_t) { return s.bind_null(i); }

/// Binds `values` to parameters 1, 2, ... in order; stops at the first error.
template <typename... Values>
Status bind_all(Statement& stmt, const Values&... values) {
  Status status = Ok{};
  int index = 0;
  const auto one = [&](const auto& value) {
    ++index;
    if (status) status = bind_value(stmt, index, value);
  };
  (one(values), ...);
  return status;
}

/// BEGIN on construction (begin()), ROLLBACK on destruction unless commit()
/// succeeded.
class Transaction {
 public:
  enum class Kind : std::uint8_t {
    kDeferred,   ///< BEGIN: a read snapshot, upgraded on the first write
    kImmediate,  ///< BEGIN IMMEDIATE: takes the write lock now (waits busy_timeout)
  };
  static Result<Transaction> begin(Database& db, Kind kind);

  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  Status commit();
  /// Rolls back now; the destructor does it when neither was called.
  Status rollback();

 private:
  explicit Transaction(Database* db) : db_(db) {}
  Database* db_ = nullptr;  // null once committed or rolled back
};

/// Typed access to the current row of a query. The first column of an
/// unexpected type (NULL where the schema says NOT NULL, a NaN that SQLite
/// stored as NULL, text where a number belongs) is remembered and reported by
/// status() as kCorrupt naming the table and column; the accessors then
/// return zeros.
class RowReader {
 public:
  RowReader(const Statement& stmt, std::string_view table) : stmt_(stmt), table_(table) {}

  std::int64_t integer(int column);
  double real(int column);
  std::optional<double> optional_real(int column);
  std::string text(int column);
  std::optional<std::string> optional_text(int column);
  std::span<const std::byte> blob(int column);

  /// Reports a violated contract of the stored data (a bad enum text, a BLOB
  /// of the wrong size) found by the caller.
  void fail(int column, std::string_view what);

  bool ok() const { return !error_.has_value(); }
  Status status() const;

 private:
  bool expect(int column, int type, bool allow_integer_for_float);
  const Statement& stmt_;
  std::string_view table_;
  std::optional<Error> error_;
};

}  // namespace sightline::storage::sqlite
