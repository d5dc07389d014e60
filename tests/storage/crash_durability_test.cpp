// Durability under SIGKILL: a child process writes batches and commands in a
// loop and reports each one through a pipe once the store says it is
// committed; the parent kills it at an arbitrary point after enough reports
// (waiting on the pipe with a deadline, no sleeps) and reopens the file.
// Everything reported must be there, every batch must be whole or absent
// (a WriteBatch is one transaction), and integrity_check must pass.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "sightline/storage/mission_store.h"
#include "storage_test_support.h"

namespace sightline::storage {
namespace {

using testing::make_frontier;
using testing::StorageTest;

constexpr int kFrontiersPerBatch = 40;
constexpr int kBatchesPerFlush = 4;

enum class ReportKind : std::uint32_t { kBatch = 1, kCommand = 2 };
struct Report {
  ReportKind kind;
  std::uint32_t value;
};

bool send(int fd, ReportKind kind, std::uint32_t value) {
  const Report r{kind, value};
  return ::write(fd, &r, sizeof r) == static_cast<ssize_t>(sizeof r);
}

// The child: never returns. Batch k holds kFrontiersPerBatch frontiers of
// version k, the pose k and the event "batch k".
[[noreturn]] void run_child(const std::filesystem::path& file, int fd, std::uint32_t first) {
  auto opened = open_mission_store(file);
  if (!opened.ok()) ::_exit(10);
  MissionStore& store = **opened;
  WriteBatch agent;
  if (!agent.upsert_agent(testing::make_agent(1, AgentKind::kUgv)).ok()) ::_exit(11);
  if (!store.write(std::move(agent)).ok()) ::_exit(12);
  for (std::uint32_t k = first;; k += kBatchesPerFlush) {
    for (std::uint32_t b = k; b < k + kBatchesPerFlush; ++b) {
      WriteBatch batch;
      for (int j = 0; j < kFrontiersPerBatch; ++j) {
        const std::uint64_t uid = std::uint64_t{b} * kFrontiersPerBatch + j;
        if (!batch.upsert_frontier(make_frontier(1, uid, b)).ok()) ::_exit(13);
      }
      if (!batch.upsert_pose(testing::make_pose(1, b)).ok()) ::_exit(14);
      EventRecord event = testing::make_event(1);
      event.message = "batch " + std::to_string(b);
      if (!batch.append_event(event).ok()) ::_exit(15);
      if (!store.write(std::move(batch)).ok()) ::_exit(16);
    }
    if (!store.flush().ok()) ::_exit(17);
    for (std::uint32_t b = k; b < k + kBatchesPerFlush; ++b) {
      if (!send(fd, ReportKind::kBatch, b)) ::_exit(18);
    }
    auto command = store.create_command({1, "goto", "{\"batch\":" + std::to_string(k) + "}", 1.0});
    if (!command.ok()) ::_exit(19);
    if (!send(fd, ReportKind::kCommand, static_cast<std::uint32_t>(command->id))) ::_exit(20);
  }
}

class CrashDurabilityTest : public StorageTest {
 protected:
  struct Outcome {
    std::set<std::uint32_t> batches;
    std::set<CommandId> commands;
  };

  // Runs a child from batch `first`, kills it after at least `min_reports`
  // reports, and returns every report it made before dying.
  Outcome run_and_kill(std::uint32_t first, std::size_t min_reports) {
    Outcome out;
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      run_child(db_path(), fds[1], first);
    }
    EXPECT_GT(pid, 0);
    ::close(fds[1]);

    std::vector<char> buffer;
    const auto take_reports = [&] {
      while (buffer.size() >= sizeof(Report)) {
        Report r;
        std::memcpy(&r, buffer.data(), sizeof r);
        buffer.erase(buffer.begin(), buffer.begin() + sizeof r);
        if (r.kind == ReportKind::kBatch) out.batches.insert(r.value);
        if (r.kind == ReportKind::kCommand) out.commands.insert(r.value);
      }
    };
    const auto read_some = [&](int timeout_ms) {
      pollfd p{fds[0], POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return false;
      char chunk[256];
      const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
      if (n <= 0) return false;  // EOF: the child died on its own
      buffer.insert(buffer.end(), chunk, chunk + n);
      take_reports();
      return true;
    };

    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (out.batches.size() + out.commands.size() < min_reports) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || !read_some(static_cast<int>(left.count()))) break;
    }
    EXPECT_GE(out.batches.size() + out.commands.size(), min_reports)
        << "the child stopped reporting";
    EXPECT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    EXPECT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "child exit status " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    // Reports written before the kill are still in the pipe.
    while (read_some(0)) {
    }
    ::close(fds[0]);
    return out;
  }

  // Checks the file against everything reported so far.
  void verify(const Outcome& reported) {
    SL_ASSERT_OK(check_database_integrity(db_path()));
    auto store = open_store();
    ASSERT_TRUE(store);
    auto frontiers = store->load_frontiers();
    SL_ASSERT_OK(frontiers);
    std::map<std::uint32_t, int> per_batch;
    for (const FrontierRecord& f : *frontiers) {
      const std::uint32_t b = f.summary.version;
      ASSERT_EQ(f.summary.uid / kFrontiersPerBatch, b);
      testing::expect_same(f.summary, make_frontier(1, f.summary.uid, b));
      ++per_batch[b];
    }
    auto poses = store->load_poses();
    SL_ASSERT_OK(poses);
    std::set<std::uint32_t> posed;
    for (const PoseRecord& p : *poses) posed.insert(static_cast<std::uint32_t>(p.id));
    std::set<std::uint32_t> logged;
    EventQuery query;
    query.limit = 10000;
    auto events = store->list_events(query);
    SL_ASSERT_OK(events);
    for (const EventRecord& e : events->events) {
      logged.insert(static_cast<std::uint32_t>(std::stoul(e.message.substr(6))));
    }
    // Whole or absent.
    for (const auto& [b, n] : per_batch) {
      EXPECT_EQ(n, kFrontiersPerBatch) << "batch " << b << " is partly stored";
      EXPECT_TRUE(posed.contains(b)) << "batch " << b;
      EXPECT_TRUE(logged.contains(b)) << "batch " << b;
    }
    EXPECT_EQ(posed.size(), per_batch.size());
    ::testing::Test::RecordProperty("stored_batches", static_cast<int>(per_batch.size()));
    ::testing::Test::RecordProperty("reported_batches", static_cast<int>(reported.batches.size()));
    EXPECT_EQ(logged.size(), per_batch.size());
    // Everything reported committed is there.
    for (std::uint32_t b : reported.batches) {
      EXPECT_TRUE(per_batch.contains(b)) << "reported batch " << b << " was lost";
    }
    for (CommandId id : reported.commands) {
      auto command = store->get_command(id);
      EXPECT_TRUE(command.ok()) << "reported command " << id << " was lost";
    }
    SL_ASSERT_OK(store->check_integrity());
  }
};

TEST_F(CrashDurabilityTest, EverythingReportedCommittedSurvivesSigkill) {
  std::mt19937 rng(2024);
  Outcome all;
  std::uint32_t first = 1;
  // Twice: the second child opens the file the first one was killed on.
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::size_t min_reports = 40 + rng() % 40;
    Outcome got = run_and_kill(first, min_reports);
    ASSERT_FALSE(got.batches.empty());
    all.batches.insert(got.batches.begin(), got.batches.end());
    all.commands.insert(got.commands.begin(), got.commands.end());
    verify(all);
    // Past anything the killed child may have committed without reporting.
    first = *got.batches.rbegin() + 1000;
  }
}

}  // namespace
}  // namespace sightline::storage
