// Write throughput of the mission database (issue 5): frontier upserts per
// second into a real SQLite file, unbatched (one transaction per upsert),
// grouped by the store's queue (one upsert per write() call), and in
// WriteBatches; plus durable command creations per second (synchronous=FULL,
// one fsync each). Data: 2,000 live frontiers of 4 agents, each upsert a new
// version of one of them (the ingest pattern: current state replaced, one
// history row appended). Prints a Markdown table.
//
//   sightline-bench-storage [--frontiers N] [--commands N] [--dir DIR]
#include <stdlib.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sightline/storage/mission_store.h"

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

constexpr std::uint64_t kLiveFrontiers = 2000;

core::FrontierSummary frontier(std::uint64_t i) {
  core::FrontierSummary f;
  f.uid = i % kLiveFrontiers;
  f.owner = static_cast<core::AgentId>(f.uid % 4);
  f.version = static_cast<std::uint32_t>(i / kLiveFrontiers + 1);
  const double k = static_cast<double>(i);
  f.gaussian.mean = core::Vec3(0.001 * k, 2.0, 0.5);
  f.gaussian.covariance = core::Mat3::Identity() * 0.2;
  f.area_m2 = 1.5;
  f.reward = 3.0;
  f.observer = core::Vec3(1.0, 2.0, 0.0);
  f.anchor = i / 10;
  f.updated_s = 0.01 * k;
  return f;
}

[[noreturn]] void fail(const char* what, const storage::Error& e) {
  std::fprintf(stderr, "sightline-bench-storage: %s: %s\n", what, e.message.c_str());
  std::exit(1);
}

// User + system CPU seconds of the whole process (every thread): on a shared
// machine a steadier figure than the wall clock.
double cpu_seconds() {
  rusage u{};
  if (::getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  const auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
  return s(u.ru_utime) + s(u.ru_stime);
}

struct Row {
  std::string mode;
  std::uint64_t ops = 0;
  double seconds = 0.0;
  double cpu_s = 0.0;
  std::uint64_t transactions = 0;
  std::uintmax_t file_bytes = 0;
};

std::unique_ptr<storage::MissionStore> open(const fs::path& file, std::size_t max_batch_ops) {
  fs::remove(file);
  storage::StoreOptions options;
  options.max_batch_ops = max_batch_ops;
  options.enqueue_timeout_ms = 60000;
  auto store = storage::open_mission_store(file, options);
  if (!store) fail("open", store.error());
  return std::move(*store);
}

// `per_write` upserts per write() call; max_batch_ops 1 makes every call its
// own transaction.
Row upserts(const fs::path& file, const std::string& mode, std::uint64_t n, std::size_t per_write,
            std::size_t max_batch_ops) {
  auto store = open(file, max_batch_ops);
  const auto start = Clock::now();
  const double cpu0 = cpu_seconds();
  storage::WriteBatch batch;
  for (std::uint64_t i = 0; i < n; ++i) {
    if (auto s = batch.upsert_frontier(frontier(i)); !s) fail("upsert", s.error());
    if (batch.size() == per_write || i + 1 == n) {
      if (auto s = store->write(std::move(batch)); !s) fail("write", s.error());
      batch = storage::WriteBatch();
    }
  }
  if (auto s = store->flush(std::chrono::minutes(10)); !s) fail("flush", s.error());
  Row row{mode,
          n,
          std::chrono::duration<double>(Clock::now() - start).count(),
          cpu_seconds() - cpu0,
          store->stats().transactions,
          0};
  if (auto s = store->close(); !s) fail("close", s.error());
  row.file_bytes = fs::file_size(file);
  return row;
}

Row commands(const fs::path& file, std::uint64_t n) {
  auto store = open(file, 8192);
  storage::WriteBatch agent;
  storage::AgentRecord a;
  a.id = 1;
  a.kind = storage::AgentKind::kUgv;
  if (auto s = agent.upsert_agent(a); !s) fail("agent", s.error());
  if (auto s = store->write(std::move(agent)); !s) fail("write", s.error());
  if (auto s = store->flush(); !s) fail("flush", s.error());
  const auto start = Clock::now();
  const double cpu0 = cpu_seconds();
  for (std::uint64_t i = 0; i < n; ++i) {
    auto c = store->create_command({1, "goto", R"({"point":[1,2,0]})", static_cast<double>(i)});
    if (!c) fail("create_command", c.error());
  }
  Row row{"create_command (durable, FULL)",
          n,
          std::chrono::duration<double>(Clock::now() - start).count(),
          cpu_seconds() - cpu0,
          store->stats().durable_commits,
          0};
  if (auto s = store->close(); !s) fail("close", s.error());
  row.file_bytes = fs::file_size(file);
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Mission database write throughput (SQLite, WAL)"};
  std::uint64_t n = 300000;
  std::uint64_t n_unbatched = 20000;
  std::uint64_t n_commands = 300;
  std::string dir;
  app.add_option("--frontiers", n, "frontier upserts per batched run")->check(CLI::PositiveNumber);
  app.add_option("--unbatched", n_unbatched, "frontier upserts in the unbatched run")
      ->check(CLI::PositiveNumber);
  app.add_option("--commands", n_commands, "durable command creations")->check(CLI::PositiveNumber);
  app.add_option("--dir", dir, "directory for the database (default: a new temporary one)");
  CLI11_PARSE(app, argc, argv);

  fs::path where = dir;
  bool remove_dir = false;
  if (dir.empty()) {
    std::string pattern = (fs::temp_directory_path() / "sightline-bench-storage-XXXXXX");
    if (::mkdtemp(pattern.data()) == nullptr) {
      std::fprintf(stderr, "sightline-bench-storage: cannot create a temporary directory\n");
      return 1;
    }
    where = pattern;
    remove_dir = true;
  }
  const fs::path file = where / "bench.db";

  std::vector<Row> rows;
  rows.push_back(upserts(file, "unbatched: 1 upsert per transaction", n_unbatched, 1, 1));
  rows.push_back(upserts(file, "queue-grouped: 1 upsert per write()", n, 1, 8192));
  rows.push_back(upserts(file, "WriteBatch of 1000 per write()", n, 1000, 8192));
  rows.push_back(commands(file, n_commands));

  std::printf(
      "| mode | operations | wall s | operations/s (wall) | operations per CPU s | "
      "transactions | file MB |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("| %s | %llu | %.3f | %.0f | %.0f | %llu | %.1f |\n", r.mode.c_str(),
                static_cast<unsigned long long>(r.ops), r.seconds,
                static_cast<double>(r.ops) / r.seconds, static_cast<double>(r.ops) / r.cpu_s,
                static_cast<unsigned long long>(r.transactions),
                static_cast<double>(r.file_bytes) / 1e6);
  }
  if (remove_dir) fs::remove_all(where);
  return 0;
}
