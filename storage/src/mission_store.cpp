// The SQLite MissionStore: opening a mission file, the bounded write queue
// and its writer thread, and the serialised read connection. The why of the
// durability and queue policies is in mission_store.h and
// docs/architecture.md "storage".

#include "sightline/storage/mission_store.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <random>
#include <system_error>
#include <thread>
#include <utility>
#include <variant>

#include "schema.h"
#include "sqlite.h"
#include "store_reader.h"
#include "store_writer.h"
#include "validation.h"
#include "write_op.h"

namespace sightline::storage {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Bounds the write-ahead log after a checkpoint (it otherwise keeps its
/// largest size): 64 MiB.
constexpr std::int64_t kJournalSizeLimitBytes = std::int64_t{64} << 20;
/// Page cache of the write connection, KiB (SQLite's default is 2 MiB): the
/// frontier tables and the hot end of the indexes stay in memory.
constexpr int kWriterCacheKiB = 64 << 10;

Status check_range(bool ok, const char* field, const char* range) {
  if (ok) return Ok{};
  return make_error(ErrorCode::kInvalidArgument,
                    std::string("StoreOptions.") + field + " must be in " + range);
}

std::string random_mission_id() {
  std::random_device device;
  std::string id;
  static constexpr char kHex[] = "0123456789abcdef";
  for (int i = 0; i < 4; ++i) {
    std::uint32_t word = device();
    for (int k = 0; k < 8; ++k) {
      id += kHex[word & 0xFU];
      word >>= 4U;
    }
  }
  return id;
}

// The checks SQLite would otherwise answer with "unable to open database
// file", each with the reason spelt out.
Status check_path(const fs::path& file, bool create_if_missing) {
  const std::string name = file.string();
  if (name.empty()) return make_error(ErrorCode::kInvalidArgument, "empty database path");
  if (name == ":memory:" || name.starts_with("file:")) {
    return make_error(ErrorCode::kInvalidArgument,
                      "'" + name + "': a mission database must be a plain file path");
  }
  const fs::path parent = file.has_parent_path() ? file.parent_path() : fs::path(".");
  std::error_code ec;
  const fs::file_status dir = fs::status(parent, ec);
  if (!fs::exists(dir)) {
    return make_error(ErrorCode::kIo, "cannot create mission database '" + name + "': directory '" +
                                          parent.string() + "' does not exist");
  }
  if (!fs::is_directory(dir)) {
    return make_error(ErrorCode::kIo, "cannot create mission database '" + name + "': '" +
                                          parent.string() + "' is not a directory");
  }
  const fs::file_status st = fs::status(file, ec);
  if (fs::exists(st)) {
    if (fs::is_directory(st)) {
      return make_error(ErrorCode::kInvalidArgument, "'" + name + "' is a directory");
    }
    if (!fs::is_regular_file(st)) {
      return make_error(ErrorCode::kInvalidArgument, "'" + name + "' is not a regular file");
    }
  } else if (!create_if_missing) {
    return make_error(ErrorCode::kNotFound, "mission database '" + name + "' does not exist");
  }
  // WAL mode keeps two more files (-wal, -shm) beside the database.
  if (::access(parent.c_str(), W_OK) != 0) {
    return make_error(ErrorCode::kReadOnly, "directory '" + parent.string() +
                                                "' is not writable (the mission database '" + name +
                                                "' and its WAL files live there)");
  }
  return Ok{};
}

Result<sqlite::Database> open_connection(const fs::path& file, bool create, int busy_timeout_ms) {
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX | (create ? SQLITE_OPEN_CREATE : 0);
  auto db = sqlite::Database::open(file.string(), flags);
  if (!db) return db.error();
  // SQLite falls back to read-only when the file cannot be opened for
  // writing; a mission store must write.
  if (sqlite3_db_readonly(db->get(), "main") == 1) {
    return make_error(ErrorCode::kReadOnly,
                      "mission database '" + file.string() + "' is read-only (permissions)");
  }
  const int rc = sqlite3_busy_timeout(db->get(), busy_timeout_ms);
  if (rc != SQLITE_OK) return sqlite::error_from(rc, db->get(), "busy_timeout");
  return db;
}

// Settings of the write connection. synchronous is per connection and
// cannot change inside a transaction; the writer switches it between
// transactions (NORMAL for bulk data, FULL for durable commits).
Status configure_writer(sqlite::Database& db) {
  auto mode = db.query_text("PRAGMA journal_mode = WAL");
  if (!mode) {
    return make_error(mode.error().code, "cannot use WAL mode for '" + db.path() + "' (it needs '" +
                                             db.path() +
                                             "-wal' and '-shm' "
                                             "files beside it): " +
                                             mode.error().message);
  }
  if (*mode != "wal") {
    return make_error(ErrorCode::kIo, "cannot put '" + db.path() +
                                          "' in WAL mode (journal mode stays '" + *mode + "')");
  }
  if (auto s = db.exec("PRAGMA synchronous = NORMAL", "synchronous"); !s) return s;
  if (auto s = db.exec("PRAGMA foreign_keys = ON", "foreign_keys"); !s) return s;
  auto fk = db.query_int("PRAGMA foreign_keys");
  if (!fk) return fk.error();
  if (*fk != 1) return make_error(ErrorCode::kInternal, "this SQLite has no foreign key support");
  if (auto s = db.exec("PRAGMA cache_size = -" + std::to_string(kWriterCacheKiB), "cache_size");
      !s) {
    return s;
  }
  auto limit =
      db.query_int("PRAGMA journal_size_limit = " + std::to_string(kJournalSizeLimitBytes));
  if (!limit) return limit.error();
  return Ok{};
}

class SqliteMissionStore final : public MissionStore {
 public:
  SqliteMissionStore(fs::path file, const StoreOptions& options, sqlite::Database write_db,
                     sqlite::Database read_db)
      : file_(std::move(file)),
        options_(options),
        write_db_(std::move(write_db)),
        read_db_(std::move(read_db)),
        reader_(read_db_) {}

  /// Prepares the writer's statements and starts its thread.
  Status start() {
    auto writer = StoreWriter::create(write_db_);
    if (!writer) return writer.error();
    writer_.emplace(std::move(*writer));
    thread_ = std::thread([this] { run_writer(); });
    return Ok{};
  }

  ~SqliteMissionStore() override { (void)close(); }

  SqliteMissionStore(const SqliteMissionStore&) = delete;
  SqliteMissionStore& operator=(const SqliteMissionStore&) = delete;

  Status write(WriteBatch batch) override {
    std::vector<detail::WriteOp> ops = detail::WriteBatchAccess::take(batch);
    if (ops.empty()) return Ok{};
    std::vector<Item> items;
    items.reserve(ops.size());
    for (auto& op : ops) items.emplace_back(std::move(op));
    return enqueue(std::move(items));
  }

  Status flush(std::chrono::milliseconds timeout) override {
    std::unique_lock lock(mutex_);
    const std::uint64_t target = last_seq_;
    const auto deadline = Clock::now() + timeout;
    const bool done = done_cv_.wait_until(
        lock, deadline, [&] { return committed_seq_ >= target || failure_.has_value(); });
    if (committed_seq_ >= target) return Ok{};
    if (failure_) return closed_error();
    if (!done) {
      return make_error(ErrorCode::kTimeout, "flush: " + std::to_string(target - committed_seq_) +
                                                 " queued operations not committed within " +
                                                 std::to_string(timeout.count()) + " ms");
    }
    return closed_error();
  }

  Result<CommandRecord> create_command(NewCommand command) override {
    if (auto s = validation::check(command); !s) return s.error();
    CreateCommand op{std::move(command), {}};
    auto answer = op.done.get_future();
    std::vector<Item> items;
    items.emplace_back(std::move(op));
    if (auto s = enqueue(std::move(items)); !s) return s.error();
    return answer.get();
  }

  Result<CommandRecord> transition_command(CommandId id, CommandState to, double stamp_s,
                                           std::string reason) override {
    if (auto s = validation::check_finite(stamp_s, "transition stamp_s"); !s) return s.error();
    if (auto s = validation::check_text(reason, "transition reason", kMaxTextBytes); !s) {
      return s.error();
    }
    if (!command_state_from_string(to_string(to))) {
      return make_error(ErrorCode::kInvalidArgument, "unknown command state");
    }
    TransitionCommand op{id, to, stamp_s, std::move(reason), {}};
    auto answer = op.done.get_future();
    std::vector<Item> items;
    items.emplace_back(std::move(op));
    if (auto s = enqueue(std::move(items)); !s) return s.error();
    return answer.get();
  }

  Status set_server_token_hash(std::optional<std::string> hash) override {
    if (hash) {
      if (auto s = validation::check_text(*hash, "server token hash", kMaxTextBytes, 1); !s) {
        return s;
      }
    }
    SetTokenHash op{std::move(hash), {}};
    auto answer = op.done.get_future();
    std::vector<Item> items;
    items.emplace_back(std::move(op));
    if (auto s = enqueue(std::move(items)); !s) return s;
    return answer.get();
  }

  Result<MissionSnapshot> load_mission() override {
    return read([](StoreReader& r) { return r.load_mission(); });
  }
  Result<MissionMeta> meta() override {
    return read([](StoreReader& r) { return r.meta(); });
  }
  Result<std::vector<AgentRecord>> load_agents() override {
    return read([](StoreReader& r) { return r.agents(); });
  }
  Result<std::vector<PoseRecord>> load_poses() override {
    return read([](StoreReader& r) { return r.poses(); });
  }
  Result<std::vector<ViewpointRecord>> load_viewpoints() override {
    return read([](StoreReader& r) { return r.viewpoints(); });
  }
  Result<std::vector<TopoNodeRecord>> load_topo_nodes() override {
    return read([](StoreReader& r) { return r.topo_nodes(); });
  }
  Result<std::vector<TopoEdgeRecord>> load_topo_edges() override {
    return read([](StoreReader& r) { return r.topo_edges(); });
  }
  Result<std::vector<FrontierRecord>> load_frontiers(bool include_removed) override {
    return read([&](StoreReader& r) { return r.frontiers(include_removed); });
  }
  Result<std::vector<FrontierRecord>> frontier_history(core::AgentId owner,
                                                       std::uint64_t uid) override {
    return read([&](StoreReader& r) { return r.frontier_history(owner, uid); });
  }
  Result<CommandRecord> get_command(CommandId id) override {
    return read([&](StoreReader& r) { return r.command(id); });
  }
  Result<std::vector<CommandRecord>> list_commands(const CommandQuery& query) override {
    return read([&](StoreReader& r) { return r.commands(query); });
  }
  Result<std::vector<CommandTransition>> command_history(CommandId id) override {
    return read([&](StoreReader& r) { return r.command_history(id); });
  }
  Result<EventPage> list_events(const EventQuery& query) override {
    return read([&](StoreReader& r) { return r.events(query); });
  }
  Status check_integrity() override {
    return read([](StoreReader& r) { return r.integrity(); });
  }

  StoreStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }

  fs::path path() const override { return file_; }

  Status close() override {
    // A second caller waits for the first to finish and gets its result.
    std::lock_guard closing(close_mutex_);
    {
      std::lock_guard lock(mutex_);
      if (closed_) return close_result_;
      closed_ = true;
      stopping_ = true;
    }
    work_cv_.notify_all();
    space_cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    Status result = Ok{};
    {
      std::lock_guard lock(mutex_);
      if (failure_) result = *failure_;
    }
    writer_.reset();  // its statements before the connection
    if (auto s = write_db_.close(); !s && result) result = s;
    {
      std::lock_guard lock(read_mutex_);
      read_closed_ = true;
      if (auto s = read_db_.close(); !s && result) result = s;
    }
    std::lock_guard lock(mutex_);
    close_result_ = result;
    return result;
  }

 private:
  struct CreateCommand {
    NewCommand command;
    std::promise<Result<CommandRecord>> done;
  };
  struct TransitionCommand {
    CommandId id = 0;
    CommandState to = CommandState::kCreated;
    double stamp_s = 0.0;
    std::string reason;
    std::promise<Result<CommandRecord>> done;
  };
  struct SetTokenHash {
    std::optional<std::string> hash;
    std::promise<Status> done;
  };
  using Item = std::variant<detail::WriteOp, CreateCommand, TransitionCommand, SetTokenHash>;

  struct Entry {
    Item item;
    std::size_t bytes = 0;
    std::uint64_t seq = 0;
    bool group_end = false;  // the last item of one write() or durable call
  };

  static std::size_t bytes_of(const Item& item) {
    if (const auto* op = std::get_if<detail::WriteOp>(&item)) return op->bytes;
    return sizeof(Entry) + 64;
  }

  Error closed_error() const {
    if (failure_) {
      return make_error(ErrorCode::kClosed,
                        "mission store stopped after a failed commit: " + failure_->message);
    }
    return make_error(ErrorCode::kClosed, "mission store is closed");
  }

  Status enqueue(std::vector<Item> items) {
    std::size_t bytes = 0;
    for (const Item& item : items) bytes += bytes_of(item);
    const std::size_t n = items.size();
    if (n > options_.max_queue_ops || bytes > options_.max_queue_bytes) {
      return make_error(ErrorCode::kLimitExceeded,
                        "a write batch of " + std::to_string(n) + " operations and " +
                            std::to_string(bytes) + " bytes exceeds the queue's limits (" +
                            std::to_string(options_.max_queue_ops) + " operations, " +
                            std::to_string(options_.max_queue_bytes) + " bytes)");
    }
    std::unique_lock lock(mutex_);
    const auto fits = [&] {
      return stopping_ || failure_.has_value() ||
             (queue_.size() + n <= options_.max_queue_ops &&
              queue_bytes_ + bytes <= options_.max_queue_bytes);
    };
    if (!fits()) {
      const auto deadline = Clock::now() + std::chrono::milliseconds(options_.enqueue_timeout_ms);
      if (!space_cv_.wait_until(lock, deadline, fits)) {
        ++stats_.rejected_queue_full;
        return make_error(ErrorCode::kQueueFull,
                          "write queue full for " + std::to_string(options_.enqueue_timeout_ms) +
                              " ms (" + std::to_string(queue_.size()) + " operations, " +
                              std::to_string(queue_bytes_) +
                              " bytes waiting): the database cannot keep up");
      }
    }
    if (stopping_ || failure_) return closed_error();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t b = bytes_of(items[i]);
      queue_.push_back(Entry{std::move(items[i]), b, ++last_seq_, i + 1 == n});
    }
    queue_bytes_ += bytes;
    stats_.queued_ops += n;
    stats_.queue_ops = queue_.size();
    stats_.queue_bytes = queue_bytes_;
    stats_.max_queue_ops_seen = std::max(stats_.max_queue_ops_seen, queue_.size());
    lock.unlock();
    work_cv_.notify_one();
    return Ok{};
  }

  template <typename Fn>
  auto read(Fn fn) -> decltype(fn(std::declval<StoreReader&>())) {
    std::lock_guard lock(read_mutex_);
    if (read_closed_) return make_error(ErrorCode::kClosed, "mission store is closed");
    return fn(reader_);
  }

  // -- the writer thread --------------------------------------------------------

  void run_writer() {
    for (;;) {
      std::vector<Entry> batch;
      {
        std::unique_lock lock(mutex_);
        work_cv_.wait(lock, [&] { return !queue_.empty() || stopping_; });
        if (queue_.empty()) return;  // stopping, and everything is written
        std::size_t bytes = 0;
        // Never split a group: a WriteBatch commits all or nothing.
        while (!queue_.empty() &&
               (batch.size() < options_.max_batch_ops || !batch.back().group_end)) {
          bytes += queue_.front().bytes;
          batch.push_back(std::move(queue_.front()));
          queue_.pop_front();
        }
        queue_bytes_ -= bytes;
        stats_.queue_ops = queue_.size();
        stats_.queue_bytes = queue_bytes_;
      }
      space_cv_.notify_all();
      commit(batch);
    }
  }

  // Answers of durable operations, delivered only after the commit.
  struct Answers {
    std::vector<std::pair<std::promise<Result<CommandRecord>>*, Result<CommandRecord>>> commands;
    std::vector<std::promise<Status>*> token;
  };

  void commit(std::vector<Entry>& batch) {
    bool failed_before;
    {
      std::lock_guard lock(mutex_);
      failed_before = failure_.has_value();
    }
    Answers answers;
    Status status = failed_before ? Status(closed_error()) : apply(batch, answers);
    const bool durable = std::any_of(batch.begin(), batch.end(), [](const Entry& e) {
      return !std::holds_alternative<detail::WriteOp>(e.item);
    });
    {
      std::lock_guard lock(mutex_);
      if (status) {
        committed_seq_ = batch.back().seq;
        stats_.committed_ops += batch.size();
        ++stats_.transactions;
        if (durable) ++stats_.durable_commits;
      } else {
        if (!failure_) failure_ = status.error();
        stats_.lost_ops += batch.size();
      }
    }
    // Every waiter gets an answer: on failure, the error (nothing of the
    // transaction is on disk, successful-looking answers included).
    if (status) {
      for (auto& [promise, answer] : answers.commands) promise->set_value(std::move(answer));
      for (auto* promise : answers.token) promise->set_value(Ok{});
    } else {
      const Error error = closed_error_locked();
      for (Entry& e : batch) {
        if (auto* c = std::get_if<CreateCommand>(&e.item)) c->done.set_value(error);
        if (auto* t = std::get_if<TransitionCommand>(&e.item)) t->done.set_value(error);
        if (auto* h = std::get_if<SetTokenHash>(&e.item)) h->done.set_value(error);
      }
    }
    done_cv_.notify_all();
    space_cv_.notify_all();
  }

  Error closed_error_locked() {
    std::lock_guard lock(mutex_);
    return closed_error();
  }

  Status set_synchronous(bool full) {
    if (full == synchronous_full_) return Ok{};
    if (auto s = write_db_.exec(full ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL",
                                "synchronous");
        !s) {
      return s;
    }
    synchronous_full_ = full;
    return Ok{};
  }

  Status apply(std::vector<Entry>& batch, Answers& answers) {
    const bool durable = std::any_of(batch.begin(), batch.end(), [](const Entry& e) {
      return !std::holds_alternative<detail::WriteOp>(e.item);
    });
    if (auto s = set_synchronous(durable); !s) return s;
    auto txn = sqlite::Transaction::begin(write_db_, sqlite::Transaction::Kind::kImmediate);
    if (!txn) return txn.error();
    for (Entry& e : batch) {
      Status s = Ok{};
      if (auto* op = std::get_if<detail::WriteOp>(&e.item)) {
        s = writer_->apply(op->op);
      } else if (auto* c = std::get_if<CreateCommand>(&e.item)) {
        Result<CommandRecord> answer = make_error(ErrorCode::kInternal, "no answer");
        s = writer_->create_command(c->command, answer);
        answers.commands.emplace_back(&c->done, std::move(answer));
      } else if (auto* t = std::get_if<TransitionCommand>(&e.item)) {
        Result<CommandRecord> answer = make_error(ErrorCode::kInternal, "no answer");
        s = writer_->transition_command(t->id, t->to, t->stamp_s, t->reason, answer);
        answers.commands.emplace_back(&t->done, std::move(answer));
      } else if (auto* h = std::get_if<SetTokenHash>(&e.item)) {
        s = writer_->set_server_token_hash(h->hash);
        answers.token.push_back(&h->done);
      }
      if (!s) {
        writer_->forget_agents();
        return s;  // the transaction rolls back
      }
    }
    if (auto s = txn->commit(); !s) {
      writer_->forget_agents();
      return s;
    }
    return Ok{};
  }

  const fs::path file_;
  const StoreOptions options_;

  // Owned by the writer thread once it runs.
  sqlite::Database write_db_;
  std::optional<StoreWriter> writer_;
  bool synchronous_full_ = false;

  std::mutex close_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_;   // the writer waits for entries
  std::condition_variable space_cv_;  // write() waits for room
  std::condition_variable done_cv_;   // flush() waits for commits
  std::deque<Entry> queue_;
  std::size_t queue_bytes_ = 0;
  std::uint64_t last_seq_ = 0;       // of the newest queued entry
  std::uint64_t committed_seq_ = 0;  // every entry up to it is committed
  std::optional<Error> failure_;
  bool stopping_ = false;
  bool closed_ = false;
  Status close_result_ = Ok{};
  StoreStats stats_;
  std::thread thread_;

  std::mutex read_mutex_;
  sqlite::Database read_db_;
  StoreReader reader_;
  bool read_closed_ = false;
};

}  // namespace

Status validate(const StoreOptions& o) {
  if (auto s = validation::check_text(o.mission_name, "StoreOptions.mission_name", kMaxTextBytes);
      !s) {
    return s;
  }
  if (auto s = check_range(o.busy_timeout_ms >= 0 && o.busy_timeout_ms <= 600000, "busy_timeout_ms",
                           "[0, 600000]");
      !s) {
    return s;
  }
  if (auto s = check_range(o.max_batch_ops >= 1 && o.max_batch_ops <= 1000000, "max_batch_ops",
                           "[1, 1000000]");
      !s) {
    return s;
  }
  if (auto s = check_range(o.max_queue_ops >= 1 && o.max_queue_ops <= 100000000, "max_queue_ops",
                           "[1, 100000000]");
      !s) {
    return s;
  }
  if (auto s = check_range(o.max_queue_bytes >= (std::size_t{1} << 20) &&
                               o.max_queue_bytes <= (std::size_t{64} << 30),
                           "max_queue_bytes", "[1 MiB, 64 GiB]");
      !s) {
    return s;
  }
  return check_range(o.enqueue_timeout_ms >= 0 && o.enqueue_timeout_ms <= 600000,
                     "enqueue_timeout_ms", "[0, 600000]");
}

Result<std::unique_ptr<MissionStore>> open_mission_store(const fs::path& file,
                                                         const StoreOptions& options) {
  if (auto s = validate(options); !s) return s.error();
  // The store uses its two connections from different threads.
  if (sqlite3_threadsafe() == 0) {
    return make_error(ErrorCode::kInternal, "this SQLite library was built without thread support");
  }
  if (auto s = check_path(file, options.create_if_missing); !s) return s.error();

  auto write_db = open_connection(file, options.create_if_missing, options.busy_timeout_ms);
  if (!write_db) return write_db.error();
  // Refuse a foreign or newer file before changing anything in it.
  if (auto s = schema::inspect(*write_db); !s) return s.error();
  if (auto s = configure_writer(*write_db); !s) return s.error();

  const auto now = std::chrono::system_clock::now().time_since_epoch();
  schema::NewMission mission{random_mission_id(), options.mission_name,
                             std::chrono::duration<double>(now).count()};
  if (auto s = schema::migrate(*write_db, mission); !s) return s.error();

  auto read_db = open_connection(file, /*create=*/false, options.busy_timeout_ms);
  if (!read_db) return read_db.error();
  if (auto s = read_db->exec("PRAGMA query_only = 1", "query_only"); !s) return s.error();

  auto store = std::make_unique<SqliteMissionStore>(file, options, std::move(*write_db),
                                                    std::move(*read_db));
  if (auto s = store->start(); !s) return s.error();
  return std::unique_ptr<MissionStore>(std::move(store));
}

Status check_database_integrity(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    return make_error(ErrorCode::kNotFound, "'" + file.string() + "' is not a file");
  }
  // Read-write so that a WAL left by a crashed writer can be recovered into
  // the shared-memory index; query_only keeps this connection from writing.
  auto db = sqlite::Database::open(file.string(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX);
  if (!db) return db.error();
  if (auto s = db->exec("PRAGMA query_only = 1", "query_only"); !s) return s;
  return run_integrity_check(*db);
}

}  // namespace sightline::storage
