#include "sqlite.h"

#include <limits>
#include <utility>

namespace sightline::storage::sqlite {

ErrorCode code_for(int rc) {
  switch (rc & 0xff) {
    case SQLITE_NOTADB:
      return ErrorCode::kNotADatabase;
    case SQLITE_CORRUPT:
      return ErrorCode::kCorrupt;
    case SQLITE_READONLY:
      return ErrorCode::kReadOnly;
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return ErrorCode::kBusy;
    case SQLITE_CANTOPEN:
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_PERM:
    case SQLITE_PROTOCOL:
      return ErrorCode::kIo;
    case SQLITE_TOOBIG:
      return ErrorCode::kLimitExceeded;
    case SQLITE_CONSTRAINT:
    case SQLITE_MISMATCH:
    case SQLITE_RANGE:
      return ErrorCode::kInvalidArgument;
    default:
      return ErrorCode::kInternal;
  }
}

Error error_from(int rc, sqlite3* db, std::string_view context) {
  std::string message(context);
  message += ": ";
  // sqlite3_errmsg describes the connection's latest error, which is `rc`'s
  // when called right after the failing call; without a connection only the
  // code's generic text is available.
  message += db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  message += " (SQLite code " + std::to_string(rc) + ")";
  return make_error(code_for(rc), std::move(message));
}

// -- Database -------------------------------------------------------------------

Result<Database> Database::open(const std::string& path, int flags) {
  sqlite3* handle = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &handle, flags | SQLITE_OPEN_EXRESCODE, nullptr);
  if (rc != SQLITE_OK) {
    Error error = error_from(rc, handle, "cannot open database '" + path + "'");
    // sqlite3_open_v2 returns a handle even on failure (except out of memory)
    // and it must be closed; nothing else holds it.
    sqlite3_close_v2(handle);
    return error;
  }
  Database db;
  db.db_ = handle;
  db.path_ = path;
  return db;
}

Database::Database(Database&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), path_(std::move(other.path_)) {}

Database& Database::operator=(Database&& other) noexcept {
  if (this != &other) {
    (void)close();
    db_ = std::exchange(other.db_, nullptr);
    path_ = std::move(other.path_);
  }
  return *this;
}

Database::~Database() { (void)close(); }

Status Database::close() {
  if (db_ == nullptr) return Ok{};
  // close_v2 defers the close until the last statement is finalised instead
  // of failing; statements are owned by objects that die before their
  // connection, so SQLITE_OK is the only outcome in correct code.
  const int rc = sqlite3_close_v2(db_);
  if (rc != SQLITE_OK) return error_from(rc, db_, "closing '" + path_ + "'");
  db_ = nullptr;
  return Ok{};
}

Status Database::exec(const std::string& sql, std::string_view context) {
  char* message = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    std::string text(context);
    text += ": ";
    text += message != nullptr ? message : sqlite3_errstr(rc);
    text += " (SQLite code " + std::to_string(rc) + ")";
    sqlite3_free(message);
    return make_error(code_for(rc), std::move(text));
  }
  return Ok{};
}

Result<Statement> Database::prepare(std::string_view sql, bool persistent) {
  if (sql.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return make_error(ErrorCode::kLimitExceeded, "SQL text too long");
  }
  sqlite3_stmt* stmt = nullptr;
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                    persistent ? SQLITE_PREPARE_PERSISTENT : 0, &stmt, &tail);
  if (rc != SQLITE_OK) {
    return error_from(rc, db_, "preparing '" + std::string(sql.substr(0, 80)) + "'");
  }
  Statement statement(stmt, db_);
  if (stmt == nullptr) {
    return make_error(ErrorCode::kInternal, "preparing an empty statement");
  }
  for (const char* p = tail; p != nullptr && p < sql.data() + sql.size(); ++p) {
    if (*p != ' ' && *p != '\n' && *p != '\t' && *p != '\r' && *p != ';') {
      return make_error(ErrorCode::kInternal, "prepare() given more than one statement");
    }
  }
  return statement;
}

Result<std::int64_t> Database::query_int(std::string_view sql) {
  auto stmt = prepare(sql);
  if (!stmt) return stmt.error();
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return make_error(ErrorCode::kInternal, "no row from '" + std::string(sql) + "'");
  if (stmt->column_type(0) != SQLITE_INTEGER) {
    return make_error(ErrorCode::kCorrupt, "'" + std::string(sql) + "' did not return an integer");
  }
  const std::int64_t value = stmt->column_int64(0);
  if (auto reset = stmt->reset(); !reset) return reset.error();
  return value;
}

Result<std::string> Database::query_text(std::string_view sql) {
  auto stmt = prepare(sql);
  if (!stmt) return stmt.error();
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return make_error(ErrorCode::kInternal, "no row from '" + std::string(sql) + "'");
  std::string value(stmt->column_text(0));
  if (auto reset = stmt->reset(); !reset) return reset.error();
  return value;
}

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }
std::int64_t Database::changes() const { return sqlite3_changes64(db_); }
bool Database::in_transaction() const { return sqlite3_get_autocommit(db_) == 0; }

// -- Statement ------------------------------------------------------------------

Statement::Statement(Statement&& other) noexcept
    : stmt_(std::exchange(other.stmt_, nullptr)), db_(std::exchange(other.db_, nullptr)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    stmt_ = std::exchange(other.stmt_, nullptr);
    db_ = std::exchange(other.db_, nullptr);
  }
  return *this;
}

// sqlite3_finalize returns the error of the statement's latest step, which was
// already reported by step(); finalising itself cannot fail.
Statement::~Statement() { sqlite3_finalize(stmt_); }

Status Statement::check_bind(int rc, int index) {
  if (rc != SQLITE_OK) return error_from(rc, db_, "binding parameter " + std::to_string(index));
  return Ok{};
}

Status Statement::bind_int64(int index, std::int64_t value) {
  return check_bind(sqlite3_bind_int64(stmt_, index, value), index);
}

Status Statement::bind_double(int index, double value) {
  return check_bind(sqlite3_bind_double(stmt_, index, value), index);
}

Status Statement::bind_optional_double(int index, std::optional<double> value) {
  return value ? bind_double(index, *value) : bind_null(index);
}

Status Statement::bind_text(int index, std::string_view text) {
  if (text.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return make_error(ErrorCode::kLimitExceeded,
                      "text too long for parameter " + std::to_string(index));
  }
  // A null pointer would bind NULL, not an empty text.
  const char* data = text.data() != nullptr ? text.data() : "";
  return check_bind(
      sqlite3_bind_text(stmt_, index, data, static_cast<int>(text.size()), SQLITE_TRANSIENT),
      index);
}

Status Statement::bind_optional_text(int index, const std::optional<std::string>& text) {
  return text ? bind_text(index, *text) : bind_null(index);
}

Status Statement::bind_blob(int index, std::span<const std::byte> data) {
  if (data.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return make_error(ErrorCode::kLimitExceeded,
                      "BLOB too long for parameter " + std::to_string(index));
  }
  // A null pointer would bind NULL, not an empty BLOB.
  if (data.empty()) return check_bind(sqlite3_bind_zeroblob(stmt_, index, 0), index);
  return check_bind(
      sqlite3_bind_blob(stmt_, index, data.data(), static_cast<int>(data.size()), SQLITE_STATIC),
      index);
}

Status Statement::bind_null(int index) {
  return check_bind(sqlite3_bind_null(stmt_, index), index);
}

Result<bool> Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  Error error =
      error_from(rc, db_, "executing '" + std::string(sqlite3_sql(stmt_)).substr(0, 80) + "'");
  // Makes the statement reusable; sqlite3_reset repeats the step's error
  // code, which is the error being returned.
  sqlite3_reset(stmt_);
  return error;
}

Status Statement::run() {
  auto row = step();
  if (!row) return row.error();
  if (*row) {
    (void)reset();
    return make_error(ErrorCode::kInternal, "statement returned rows where none were expected");
  }
  return reset();
}

Status Statement::reset() {
  const int rc = sqlite3_reset(stmt_);
  if (rc != SQLITE_OK) return error_from(rc, db_, "resetting a statement");
  // Also releases BLOB pointers bound with SQLITE_STATIC.
  const int cleared = sqlite3_clear_bindings(stmt_);
  if (cleared != SQLITE_OK) return error_from(cleared, db_, "clearing bindings");
  return Ok{};
}

int Statement::column_count() const { return sqlite3_column_count(stmt_); }
int Statement::column_type(int column) const { return sqlite3_column_type(stmt_, column); }
std::int64_t Statement::column_int64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}
double Statement::column_double(int column) const { return sqlite3_column_double(stmt_, column); }

std::string_view Statement::column_text(int column) const {
  const auto* text = sqlite3_column_text(stmt_, column);
  const int size = sqlite3_column_bytes(stmt_, column);
  if (text == nullptr || size <= 0) return {};
  return {reinterpret_cast<const char*>(text), static_cast<std::size_t>(size)};
}

std::span<const std::byte> Statement::column_blob(int column) const {
  const void* data = sqlite3_column_blob(stmt_, column);
  const int size = sqlite3_column_bytes(stmt_, column);
  if (data == nullptr || size <= 0) return {};
  return {static_cast<const std::byte*>(data), static_cast<std::size_t>(size)};
}

const char* Statement::column_name(int column) const {
  const char* name = sqlite3_column_name(stmt_, column);
  return name != nullptr ? name : "?";
}

// -- Transaction ----------------------------------------------------------------

Result<Transaction> Transaction::begin(Database& db, Kind kind) {
  auto status = db.exec(kind == Kind::kImmediate ? "BEGIN IMMEDIATE" : "BEGIN", "BEGIN");
  if (!status) return status.error();
  return Transaction(&db);
}

Transaction::Transaction(Transaction&& other) noexcept : db_(std::exchange(other.db_, nullptr)) {}

Transaction::~Transaction() { (void)rollback(); }

Status Transaction::commit() {
  if (db_ == nullptr) return make_error(ErrorCode::kInternal, "commit() on a finished transaction");
  auto status = db_->exec("COMMIT", "COMMIT");
  if (!status) {
    // A failed COMMIT may leave the transaction open (SQLITE_BUSY) or rolled
    // back (I/O error); the destructor's ROLLBACK covers the first case.
    return status;
  }
  db_ = nullptr;
  return Ok{};
}

Status Transaction::rollback() {
  if (db_ == nullptr) return Ok{};
  Database* db = std::exchange(db_, nullptr);
  // SQLite may already have rolled back on its own (after an I/O error or
  // SQLITE_FULL); then there is nothing left to roll back.
  if (!db->in_transaction()) return Ok{};
  return db->exec("ROLLBACK", "ROLLBACK");
}

// -- RowReader ------------------------------------------------------------------

bool RowReader::expect(int column, int type, bool allow_integer_for_float) {
  if (error_) return false;
  const int actual = stmt_.column_type(column);
  if (actual == type || (allow_integer_for_float && actual == SQLITE_INTEGER)) return true;
  static constexpr const char* kNames[] = {"?", "INTEGER", "REAL", "TEXT", "BLOB", "NULL"};
  const char* expected_name = type >= 1 && type <= 5 ? kNames[type] : "?";
  const char* actual_name = actual >= 1 && actual <= 5 ? kNames[actual] : "?";
  fail(column, std::string("expected ") + expected_name + ", found " + actual_name);
  return false;
}

std::int64_t RowReader::integer(int column) {
  return expect(column, SQLITE_INTEGER, false) ? stmt_.column_int64(column) : 0;
}

double RowReader::real(int column) {
  return expect(column, SQLITE_FLOAT, true) ? stmt_.column_double(column) : 0.0;
}

std::optional<double> RowReader::optional_real(int column) {
  if (stmt_.column_type(column) == SQLITE_NULL) return std::nullopt;
  return real(column);
}

std::string RowReader::text(int column) {
  return expect(column, SQLITE_TEXT, false) ? std::string(stmt_.column_text(column))
                                            : std::string();
}

std::optional<std::string> RowReader::optional_text(int column) {
  if (stmt_.column_type(column) == SQLITE_NULL) return std::nullopt;
  return text(column);
}

std::span<const std::byte> RowReader::blob(int column) {
  return expect(column, SQLITE_BLOB, false) ? stmt_.column_blob(column)
                                            : std::span<const std::byte>();
}

void RowReader::fail(int column, std::string_view what) {
  if (error_) return;
  std::string message = "stored data breaks the schema: table ";
  message += table_;
  message += ", column ";
  message += stmt_.column_name(column);
  message += ": ";
  message += what;
  error_ = make_error(ErrorCode::kCorrupt, std::move(message));
}

Status RowReader::status() const {
  if (error_) return *error_;
  return Ok{};
}

}  // namespace sightline::storage::sqlite
