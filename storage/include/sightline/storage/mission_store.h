#pragma once

// MissionStore: the base station's memory of one mission (DESIGN.md
// "storage: SQLite"), the repository the server writes everything it ingests
// to and reloads from after a restart. One SQLite file per mission, in WAL
// mode; see docs/architecture.md "storage" for the tables and the reasons.
//
// Writes go through one bounded queue to one writer thread that owns the
// write connection:
//
//   write(WriteBatch)           bulk data (agents, poses, viewpoints,
//                               topometric map, frontiers, events): queued,
//                               returns at once; many batches are grouped into
//                               one transaction, committed with
//                               synchronous=NORMAL.
//   create_command(),           durable: queued behind everything written
//   transition_command(),       before, committed with synchronous=FULL, and
//   set_server_token_hash()     return only once the commit is on disk.
//   flush(timeout)              returns when everything queued before it is
//                               committed.
//
// Durability: a commit survives a crash of the process (SIGKILL) in either
// mode. After a power loss or OS crash, bulk commits made since the latest
// durable commit or checkpoint may be lost (the agents resend their latest
// state on reconnect), but a command or transition that was returned to the
// caller is never lost: the FULL commit syncs the write-ahead log, and with
// it every commit before it.
//
// Queue limits: a WriteBatch is never split. When the queue lacks room for
// it (StoreOptions::max_queue_ops, max_queue_bytes), write() blocks until the
// writer makes room or enqueue_timeout_ms passes, then returns kQueueFull
// and nothing of the batch is queued: data is never dropped silently.
//
// Failure: if a commit fails (disk full, I/O error, lock held by another
// process beyond the busy timeout), its transaction is rolled back, the store
// stops writing (fail-stop): every later write, durable call and flush()
// returns kClosed naming the cause, close() returns the cause itself, and
// stats() counts the operations that were lost. Reads keep working.
//
// Reads use a second connection (WAL readers do not block the writer) and
// see committed data only: flush() first to read your own writes.
//
// Thread-safety: every member function may be called from any thread. The
// server's design is one writer thread (its mission state) calling the write
// functions, and REST handlers reading; reads are serialised on the read
// connection. The order of writes is the order of the calls.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sightline/storage/records.h"
#include "sightline/storage/result.h"
#include "sightline/storage/write_batch.h"

namespace sightline::storage {

/// The schema version this build writes (PRAGMA user_version). Opening an
/// older database migrates it; a newer one is refused with kSchemaTooNew.
inline constexpr int kSchemaVersion = 3;

struct StoreOptions {
  /// Create the file when it does not exist; otherwise that is kNotFound.
  bool create_if_missing = true;
  /// Name stored in a new mission's meta row (ignored on reopen), UTF-8, at
  /// most kMaxTextBytes.
  std::string mission_name = "mission";
  /// How long a statement waits for another connection's lock, ms. [0, 600000].
  int busy_timeout_ms = 5000;
  /// Most queued operations committed in one transaction (a larger
  /// WriteBatch still commits whole, alone). [1, 1000000].
  std::size_t max_batch_ops = 8192;
  /// Most operations waiting in the queue. [1, 100000000].
  std::size_t max_queue_ops = 262144;
  /// Most record bytes waiting in the queue (meshes dominate). [1 MiB, 64 GiB].
  std::size_t max_queue_bytes = std::size_t{512} << 20;
  /// How long write() waits for room in a full queue, ms; 0 fails at once.
  /// [0, 600000].
  int enqueue_timeout_ms = 1000;
};

Status validate(const StoreOptions& options);

/// Counters for /metrics. Monotonic except the queue gauges.
struct StoreStats {
  std::uint64_t queued_ops = 0;           ///< operations accepted into the queue
  std::uint64_t committed_ops = 0;        ///< operations in committed transactions
  std::uint64_t transactions = 0;         ///< committed transactions
  std::uint64_t durable_commits = 0;      ///< of which with synchronous=FULL
  std::uint64_t lost_ops = 0;             ///< queued but not committed (failed commit)
  std::uint64_t rejected_queue_full = 0;  ///< write() calls that got kQueueFull
  std::size_t queue_ops = 0;              ///< gauge: operations waiting now
  std::size_t queue_bytes = 0;            ///< gauge: bytes waiting now
  std::size_t max_queue_ops_seen = 0;
};

/// The repository interface the server uses. open_mission_store() returns
/// the SQLite implementation.
class MissionStore {
 public:
  virtual ~MissionStore() = default;

  // -- writes -----------------------------------------------------------------

  /// Queues a batch (see the header comment). Errors: kLimitExceeded when the
  /// batch alone is larger than the queue's limits, kQueueFull, kClosed.
  virtual Status write(WriteBatch batch) = 0;

  /// Waits until every write queued before the call is committed. Errors:
  /// kTimeout (the writes stay queued), kClosed (a commit failed).
  virtual Status flush(std::chrono::milliseconds timeout = std::chrono::seconds(30)) = 0;

  /// Creates a command in state kCreated and returns it with its id (ids are
  /// never reused, across restarts too). Durable. Errors: kInvalidArgument
  /// (kind, JSON, stamp), kNotFound (no such agent: write its data or status
  /// first), kClosed.
  virtual Result<CommandRecord> create_command(NewCommand command) = 0;

  /// Moves a command to `to` at `stamp_s` with an optional reason and returns
  /// the updated record. Durable. Errors: kNotFound, kIllegalTransition (see
  /// CommandState; nothing changes), kInvalidArgument, kClosed.
  virtual Result<CommandRecord> transition_command(CommandId id, CommandState to, double stamp_s,
                                                   std::string reason = {}) = 0;

  /// Stores (or clears, with nullopt) the hash of the server's bearer token
  /// in the meta row (issue 6). Durable. At most kMaxTextBytes.
  virtual Status set_server_token_hash(std::optional<std::string> hash) = 0;

  // -- reads (committed data) -------------------------------------------------

  /// The whole mission in one consistent read (one read transaction).
  virtual Result<MissionSnapshot> load_mission() = 0;

  virtual Result<MissionMeta> meta() = 0;
  virtual Result<std::vector<AgentRecord>> load_agents() = 0;
  virtual Result<std::vector<PoseRecord>> load_poses() = 0;
  virtual Result<std::vector<ViewpointRecord>> load_viewpoints() = 0;
  virtual Result<std::vector<TopoNodeRecord>> load_topo_nodes() = 0;
  virtual Result<std::vector<TopoEdgeRecord>> load_topo_edges() = 0;
  /// Current frontiers by (owner, uid); removed ones only when asked.
  virtual Result<std::vector<FrontierRecord>> load_frontiers(bool include_removed = false) = 0;
  /// Every applied version of one frontier, oldest first (a removal after
  /// the version it removed). Empty for an unknown frontier.
  virtual Result<std::vector<FrontierRecord>> frontier_history(core::AgentId owner,
                                                               std::uint64_t uid) = 0;

  /// kNotFound when there is no such command.
  virtual Result<CommandRecord> get_command(CommandId id) = 0;
  virtual Result<std::vector<CommandRecord>> list_commands(const CommandQuery& query = {}) = 0;
  /// The command's transitions, oldest first.
  virtual Result<std::vector<CommandTransition>> command_history(CommandId id) = 0;

  virtual Result<EventPage> list_events(const EventQuery& query = {}) = 0;

  /// Runs PRAGMA integrity_check: Ok when SQLite answers "ok", else kCorrupt
  /// with its first messages. Reads the whole file: not for a hot path.
  virtual Status check_integrity() = 0;

  virtual StoreStats stats() const = 0;
  virtual std::filesystem::path path() const = 0;

  /// Commits everything queued, stops the writer and closes the file; the
  /// destructor does the same. Returns the first commit error, if any; a
  /// second close() returns the same. Writes and reads after it return
  /// kClosed.
  virtual Status close() = 0;
};

/// Opens (creating when allowed) the mission database at `file`, migrating
/// an older schema. Errors: kIo (missing directory, cannot create),
/// kReadOnly, kNotFound, kNotADatabase (not SQLite, or another
/// application's database), kCorrupt, kSchemaTooNew, kMigrationFailed,
/// kBusy, kInvalidArgument (options).
Result<std::unique_ptr<MissionStore>> open_mission_store(const std::filesystem::path& file,
                                                         const StoreOptions& options = {});

/// PRAGMA integrity_check on a database file without opening it as a store
/// (no migration, no writes): Ok for "ok", else kCorrupt / kNotADatabase /
/// kIo with the reason.
Status check_database_integrity(const std::filesystem::path& file);

}  // namespace sightline::storage
