#pragma once

// The base station's ingest (issue 5): subscribes to every topic of the wire,
// folds what arrives into one MissionState on one thread, and writes every
// change through MissionStore in batches. On start it reloads the state from
// the mission database, so a restarted server reports the same agents,
// frontiers, viewpoints and graph as before; the agents' transient-local
// writers then bring it up to date.
//
// Threads: start() creates the ingest thread, the only writer of the state.
// Readers (tests, issue 6's REST handlers) call snapshot() or wait_for() from
// any thread and get an immutable copy. DDS stays inside ingest_server.cpp.
//
//   auto server = server::IngestServer::start({.db_path = "mission.db"});
//   auto state = (*server)->snapshot();   // shared_ptr<const MissionState>
//   (*server)->stop();                    // drain, flush, close the store

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sightline/api/types.h"
#include "sightline/core/result.h"
#include "sightline/server/mission_state.h"
#include "sightline/storage/mission_store.h"

namespace sightline::server {

struct IngestOptions {
  /// The mission database (created when missing).
  std::filesystem::path db_path;
  /// DDS domain id, [0, 230].
  std::uint32_t domain_id = 0;
  /// DDS partition; empty is the default one (production). Tests use their own.
  std::string partition;
  /// Rejected samples are logged at most once per this period per topic,
  /// seconds (the counters count every one).
  double rejection_log_period_s = 5.0;
  /// Most samples taken from one topic per round, [1, 4096].
  std::size_t take_per_round = 256;
  /// A new snapshot is published at most this often while data flows, ms.
  int snapshot_period_ms = 50;
  /// Called on the ingest thread whenever the store's committed operation
  /// count changed (the executable's --progress output). Optional.
  std::function<void(const storage::StoreStats&)> on_commit;
  /// Called whenever a command was created or moved on (sent, acknowledged,
  /// failed), after the database has it; on the thread that moved it (an
  /// HTTP thread for send_command, the ingest thread for acknowledgements).
  /// Optional: the stream's feed of commands.
  std::function<void(const storage::CommandRecord&)> on_command;
};

/// Reception counters of one topic (api::TopicStats, free of DDS).
struct TopicCounters {
  std::string topic;
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;
  std::uint64_t disposed = 0;
  std::uint64_t no_writers = 0;
  std::string last_rejection;
};

struct IngestStats {
  std::vector<TopicCounters> topics;  ///< in docs/api.md order, commands excluded
  FoldStats fold;
  storage::StoreStats store;
  std::uint64_t batches_failed = 0;  ///< store writes refused (queue full, closed)
  std::string last_store_error;
};

class IngestServer {
 public:
  /// Opens (or creates) the database, reloads the mission, creates the DDS
  /// participant and every subscription, and starts the ingest thread. On
  /// return, readers exist: samples written from now on are ingested.
  static core::Result<std::unique_ptr<IngestServer>> start(IngestOptions options);

  ~IngestServer();
  IngestServer(const IngestServer&) = delete;
  IngestServer& operator=(const IngestServer&) = delete;

  /// The latest state; any thread.
  std::shared_ptr<const MissionState> snapshot() const;
  /// Blocks until `done(state)` holds for a published snapshot or `deadline`
  /// passes; returns whether it held. Any thread.
  bool wait_for(const std::function<bool(const MissionState&)>& done,
                std::chrono::steady_clock::time_point deadline) const;

  /// Issues a command (issue 6): creates it in the mission database
  /// (durable; the database's id becomes its command_id), writes it to its
  /// target agent over DDS and records it as sent (durable). `params_json`
  /// is what the command table keeps as its parameters; issued_s is set to
  /// the mission clock (seconds since the mission database was created).
  /// Any thread. Errors:
  /// kIo (the database), kTransport (DDS), kInvalidArgument (a command the
  /// wire refuses; nothing is stored then).
  core::Result<storage::CommandRecord> send_command(api::Command command,
                                                    const std::string& params_json);

  IngestStats stats() const;
  /// The store, for reads (REST, tests). Writes belong to the ingest thread.
  storage::MissionStore& store();

  /// Stops the ingest thread after its current round, commits everything
  /// queued and closes the store. Returns the store's close status (its
  /// first commit error, if any). Idempotent; the destructor calls it.
  storage::Status stop();

 private:
  struct Impl;
  explicit IngestServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::server
