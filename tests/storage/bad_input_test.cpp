// Bad input from outside gets an error value, never a crash: files that are
// not databases or are damaged, paths that cannot be written, records with
// NaN, oversized meshes, malformed text, out-of-range options.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>

#include "sightline/storage/mission_store.h"
#include "storage_test_support.h"

namespace sightline::storage {
namespace {

using testing::make_agent;
using testing::make_event;
using testing::make_frontier;
using testing::make_pose;
using testing::make_viewpoint;
using testing::StorageTest;

class BadInputTest : public StorageTest {
 protected:
  void write_file(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  ErrorCode open_error(const std::filesystem::path& path, const StoreOptions& options = {}) {
    auto store = open_mission_store(path, options);
    EXPECT_FALSE(store.ok());
    if (store.ok()) return ErrorCode::kInternal;
    EXPECT_FALSE(store.error().message.empty());
    std::cout << "  " << path << ": " << store.error().message << "\n";
    return store.error().code;
  }
};

TEST_F(BadInputTest, TextFileIsNotADatabase) {
  write_file(db_path(), "this is a mission log, not a database\n");
  EXPECT_EQ(open_error(db_path()), ErrorCode::kNotADatabase);
}

TEST_F(BadInputTest, RandomBytesAreNotADatabase) {
  std::mt19937 rng(5);
  std::string bytes(8192, '\0');
  for (char& c : bytes) c = static_cast<char>(rng() & 0xFF);
  write_file(db_path(), bytes);
  EXPECT_EQ(open_error(db_path()), ErrorCode::kNotADatabase);
}

TEST_F(BadInputTest, EmptyFileBecomesANewMission) {
  // SQLite treats a zero-length file as an empty database.
  write_file(db_path(), "");
  auto store = open_store();
  ASSERT_TRUE(store);
  auto meta = store->meta();
  SL_ASSERT_OK(meta);
  EXPECT_EQ(meta->schema_version, kSchemaVersion);
}

TEST_F(BadInputTest, DamagedPagesGiveErrorsNotCrashes) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
    WriteBatch batch;
    for (int i = 0; i < 3000; ++i) {
      ASSERT_TRUE(batch.upsert_pose(make_pose(1, static_cast<core::PoseId>(i))).ok());
    }
    for (int i = 0; i < 300; ++i) ASSERT_TRUE(batch.append_event(make_event(i)).ok());
    SL_ASSERT_OK(store->write(std::move(batch)));
    SL_ASSERT_OK(store->close());  // checkpoints the WAL into the file
  }
  SL_ASSERT_OK(check_database_integrity(db_path()));
  constexpr std::uintmax_t kPage = 4096;  // SQLite's default page size
  const std::uintmax_t pages = std::filesystem::file_size(db_path()) / kPage;
  ASSERT_GT(pages, 20U);
  // Whole pages of random bytes (page headers included), never page 1 (the
  // file header and schema, whose damage is the not-a-database case).
  std::mt19937 rng(11);
  for (std::uintmax_t page : {pages - 1, pages / 2, std::uintmax_t{4}, std::uintmax_t{2}}) {
    SCOPED_TRACE("page " + std::to_string(page + 1));
    {
      std::fstream file(db_path(), std::ios::in | std::ios::out | std::ios::binary);
      file.seekp(static_cast<std::streamoff>(page * kPage));
      for (std::uintmax_t i = 0; i < kPage; ++i) file.put(static_cast<char>(rng() & 0xFF));
    }
    auto integrity = check_database_integrity(db_path());
    ASSERT_FALSE(integrity.ok());
    EXPECT_EQ(integrity.error().code, ErrorCode::kCorrupt) << integrity.error().message;
    auto store = open_mission_store(db_path());
    if (!store.ok()) {
      EXPECT_FALSE(store.error().message.empty());
      continue;
    }
    // Opening may succeed (the schema page is intact); reading the damaged
    // pages gives error values.
    auto mission = (*store)->load_mission();
    auto check = (*store)->check_integrity();
    EXPECT_FALSE(check.ok());
    if (!mission.ok()) {
      EXPECT_FALSE(mission.error().message.empty());
    }
  }
}

TEST_F(BadInputTest, TruncatedDatabaseGivesAnError) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
    WriteBatch batch;
    for (int i = 0; i < 3000; ++i) {
      ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, static_cast<std::uint64_t>(i), 1)).ok());
    }
    SL_ASSERT_OK(store->write(std::move(batch)));
    SL_ASSERT_OK(store->close());
  }
  std::filesystem::resize_file(db_path(), std::filesystem::file_size(db_path()) / 2);
  auto store = open_mission_store(db_path());
  if (store.ok()) {
    auto frontiers = (*store)->load_frontiers();
    auto check = (*store)->check_integrity();
    EXPECT_FALSE(frontiers.ok() && check.ok());
  } else {
    EXPECT_FALSE(store.error().message.empty());
  }
}

TEST_F(BadInputTest, StoredValuesOfTheWrongTypeAreCorruption) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
    WriteBatch batch;
    ASSERT_TRUE(batch.upsert_viewpoint(make_viewpoint(1, 1, 4)).ok());
    SL_ASSERT_OK(store->write(std::move(batch)));
  }
  // Someone edits the file: a triangle pointing past the vertices.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE viewpoints SET triangles = x'090000000000000001000000'",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_close(db), SQLITE_OK);
  auto store = open_store();
  ASSERT_TRUE(store);
  auto viewpoints = store->load_viewpoints();
  ASSERT_FALSE(viewpoints.ok());
  EXPECT_EQ(viewpoints.error().code, ErrorCode::kCorrupt);
  EXPECT_NE(viewpoints.error().message.find("triangles"), std::string::npos)
      << viewpoints.error().message;
}

TEST_F(BadInputTest, MissingDirectoryIsNamed) {
  const auto path = dir_ / "no" / "such" / "dir" / "mission.db";
  auto store = open_mission_store(path);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kIo);
  EXPECT_NE(store.error().message.find("does not exist"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "no"));
}

TEST_F(BadInputTest, PathsThatAreNotFiles) {
  EXPECT_EQ(open_error(dir_), ErrorCode::kInvalidArgument);  // a directory
  EXPECT_EQ(open_error(""), ErrorCode::kInvalidArgument);
  EXPECT_EQ(open_error(":memory:"), ErrorCode::kInvalidArgument);
  EXPECT_EQ(open_error("/dev/null"), ErrorCode::kInvalidArgument);
  StoreOptions no_create;
  no_create.create_if_missing = false;
  EXPECT_EQ(open_error(db_path(), no_create), ErrorCode::kNotFound);
  EXPECT_FALSE(std::filesystem::exists(db_path()));
}

TEST_F(BadInputTest, UnwritableSystemPathsAreRefused) {
  // Root may open /proc/version for writing, but nothing can be created
  // beside it; other users cannot open it for writing at all.
  ErrorCode code = open_error("/proc/version");
  EXPECT_TRUE(code == ErrorCode::kIo || code == ErrorCode::kReadOnly) << to_string(code);
  code = open_error("/proc/sightline-mission.db");
  EXPECT_TRUE(code == ErrorCode::kIo || code == ErrorCode::kReadOnly) << to_string(code);
}

// Runs `fn` in a child process as an unprivileged user (when the tests run
// as root, which ignores permissions) and returns its exit code.
template <typename Fn>
int run_unprivileged(Fn fn) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(100);
    ::_exit(fn());
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST_F(BadInputTest, ReadOnlyPermissionsAreRefused) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
  }
  namespace fs = std::filesystem;
  const auto everyone = fs::perms::owner_all | fs::perms::group_all | fs::perms::others_all;
  const auto read_only = fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read;
  const auto read_exec =
      read_only | fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec;
  const auto open_code = [](const fs::path& path) {
    return [path] {
      auto store = open_mission_store(path);
      return store.ok() ? 99 : static_cast<int>(store.error().code);
    };
  };
  // A database file nobody may write, in a directory everyone may.
  fs::permissions(dir_, everyone);
  for (const char* suffix : {"", "-wal", "-shm"}) {
    std::error_code ec;
    fs::permissions(db_path().string() + suffix, read_only, ec);
  }
  EXPECT_EQ(run_unprivileged(open_code(db_path())), static_cast<int>(ErrorCode::kReadOnly));
  // A directory nobody may write: no database can be created there.
  fs::permissions(dir_, read_exec);
  EXPECT_EQ(run_unprivileged(open_code(dir_ / "other.db")), static_cast<int>(ErrorCode::kReadOnly));
  fs::permissions(dir_, fs::perms::owner_all);
}

TEST_F(BadInputTest, NonFiniteValuesAreRefusedBeforeTheQueue) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  WriteBatch batch;
  auto f = make_frontier(1, 1, 1);
  f.gaussian.mean.y() = nan;
  EXPECT_EQ(batch.upsert_frontier(f).error().code, ErrorCode::kNonFinite);
  f = make_frontier(1, 1, 1);
  f.gaussian.covariance(2, 1) = inf;
  EXPECT_EQ(batch.upsert_frontier(f).error().code, ErrorCode::kNonFinite);
  f = make_frontier(1, 1, 1);
  f.observer->z() = nan;
  EXPECT_EQ(batch.upsert_frontier(f).error().code, ErrorCode::kNonFinite);
  f = make_frontier(1, 1, 1);
  f.reward = nan;
  EXPECT_EQ(batch.upsert_frontier(f).error().code, ErrorCode::kNonFinite);
  auto p = make_pose(1, 1);
  p.stamp_s = nan;
  EXPECT_EQ(batch.upsert_pose(p).error().code, ErrorCode::kNonFinite);
  p = make_pose(1, 1);
  p.orientation.x() = nan;
  EXPECT_EQ(batch.upsert_pose(p).error().code, ErrorCode::kNonFinite);
  p = make_pose(1, 1);
  p.orientation.coeffs() *= 2.0;
  EXPECT_EQ(batch.upsert_pose(p).error().code, ErrorCode::kInvalidArgument);
  auto v = make_viewpoint(1, 1, 10);
  v.vertices[3][1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(batch.upsert_viewpoint(v).error().code, ErrorCode::kNonFinite);
  TopoNodeRecord n;
  n.position.x() = inf;
  EXPECT_EQ(batch.upsert_topo_node(n).error().code, ErrorCode::kNonFinite);
  auto e = make_event(1);
  e.stamp_s = nan;
  EXPECT_EQ(batch.append_event(e).error().code, ErrorCode::kNonFinite);
  auto a = make_agent(1, AgentKind::kUgv);
  a.last_heard_s = nan;
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kNonFinite);
  EXPECT_EQ(batch.remove_frontier(1, 1, nan).error().code, ErrorCode::kNonFinite);
  EXPECT_TRUE(batch.empty());
}

TEST_F(BadInputTest, OversizedAndMalformedRecordsAreRefused) {
  WriteBatch batch;
  ViewpointRecord big;
  big.vertices.resize(kMaxBlobBytes / 12 + 1);
  auto refused = batch.upsert_viewpoint(big);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kLimitExceeded);
  EXPECT_NE(refused.error().message.find("vertices"), std::string::npos);
  ViewpointRecord at_limit;
  at_limit.vertices.resize(kMaxBlobBytes / 12);
  EXPECT_TRUE(batch.upsert_viewpoint(at_limit).ok());
  batch.clear();

  auto v = make_viewpoint(1, 1, 5);
  v.triangles.push_back({0, 1, 5});
  EXPECT_EQ(batch.upsert_viewpoint(v).error().code, ErrorCode::kInvalidArgument);

  auto a = make_agent(1, AgentKind::kUgv);
  a.status_json = "{\"mode\": ";
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kInvalidArgument);
  a = make_agent(1, AgentKind::kUgv);
  a.status_json = "\"" + std::string(kMaxJsonBytes, 'x') + "\"";
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kLimitExceeded);
  a = make_agent(1, AgentKind::kUgv);
  a.name = "bad \xff utf-8";
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kInvalidArgument);
  a.name = std::string("nul\0inside", 10);
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kInvalidArgument);
  a = make_agent(1, static_cast<AgentKind>(9));
  EXPECT_EQ(batch.upsert_agent(a).error().code, ErrorCode::kInvalidArgument);

  auto e = make_event(1);
  e.source.clear();
  EXPECT_EQ(batch.append_event(e).error().code, ErrorCode::kInvalidArgument);
  e = make_event(1);
  e.message = std::string(kMaxTextBytes + 1, 'm');
  EXPECT_EQ(batch.append_event(e).error().code, ErrorCode::kLimitExceeded);
  e = make_event(1);
  e.detail_json = "[1, 2";
  EXPECT_EQ(batch.append_event(e).error().code, ErrorCode::kInvalidArgument);

  auto f = make_frontier(1, std::uint64_t{1} << 63, 1);
  EXPECT_EQ(batch.upsert_frontier(f).error().code, ErrorCode::kLimitExceeded);
  EXPECT_EQ(batch.remove_pose(1, ~std::uint64_t{0}).error().code, ErrorCode::kLimitExceeded);
  TopoEdgeRecord edge;
  edge.kind = static_cast<core::TopoEdgeKind>(42);
  EXPECT_EQ(batch.upsert_topo_edge(edge).error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(batch.empty());
}

TEST_F(BadInputTest, OversizedMeshRoundTripsAtTheLimit) {
  auto store = open_store();
  ASSERT_TRUE(store);
  WriteBatch batch;
  ViewpointRecord v = make_viewpoint(1, 1, 0);
  v.vertices.assign(kMaxBlobBytes / 12, {1.0f, 2.0f, 3.0f});
  v.triangles.assign(kMaxBlobBytes / 12, {0, 1, 2});
  ASSERT_TRUE(batch.upsert_viewpoint(v).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->flush());
  auto loaded = store->load_viewpoints();
  SL_ASSERT_OK(loaded);
  ASSERT_EQ(loaded->size(), 1U);
  testing::expect_same((*loaded)[0], v);
}

TEST_F(BadInputTest, OptionsOutOfRangeAreNamed) {
  StoreOptions o;
  o.max_batch_ops = 0;
  auto store = open_mission_store(db_path(), o);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(store.error().message.find("max_batch_ops"), std::string::npos);
  o = {};
  o.busy_timeout_ms = -1;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.max_queue_bytes = 10;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.mission_name = "\xc0\xaf";  // overlong UTF-8
  EXPECT_FALSE(validate(o).ok());
  EXPECT_FALSE(std::filesystem::exists(db_path()));
}

}  // namespace
}  // namespace sightline::storage
