// The built sightline-server as a child process: ingest seen over its REST
// API, clean shutdown on SIGTERM, and SIGKILL in the middle of ingest
// followed by a restart. The test ends
// only the children it started, by pid.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "../api/dds_test_support.h"
#include "../api/examples.h"
#include "../api/expect_ok.h"
#include "child_process.h"
#include "http_client.h"
#include "sightline/api/publication.h"
#include "sightline/storage/mission_store.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

using api::testing::kWaitLimit;
using api::testing::must;
using test::ChildProcess;
namespace fs = std::filesystem;

class ServerProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sightline::test::fresh_test_dir("sightline_server_");
    scope_ = api::testing::unique_scope();
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // The REST API on a free port with the test token; the port it bound is
  // in http_port_.
  // Without a token (nullopt) the server chooses one; a token it prints is
  // in printed_token_.
  std::unique_ptr<ChildProcess> start_server(const std::string& log_name,
                                             std::optional<std::string> token = test::kTestToken) {
    std::vector<std::string> args{"--db",
                                  db().string(),
                                  "--domain",
                                  std::to_string(scope_.domain_id),
                                  "--partition",
                                  scope_.partition,
                                  "--progress",
                                  "--http-port",
                                  "0"};
    if (token) {
      args.push_back("--token");
      args.push_back(*token);
    }
    auto child =
        std::make_unique<ChildProcess>(SIGHTLINE_SERVER_BIN, args, (dir_ / log_name).string());
    EXPECT_TRUE(child->started());
    printed_token_.clear();
    http_port_ = 0;
    bool ready = false;
    // Lines before "ready": "token <hex>" (only when it made one), "http <port>".
    while (auto line = child->read_line(api::deadline_in(kWaitLimit))) {
      if (line->rfind("token ", 0) == 0) printed_token_ = line->substr(6);
      if (line->rfind("http ", 0) == 0) {
        http_port_ = static_cast<std::uint16_t>(std::stoul(line->substr(5)));
      }
      if (*line == "ready") {
        ready = true;
        break;
      }
    }
    EXPECT_TRUE(ready && http_port_ != 0) << test_log(log_name);
    return child;
  }
  std::uint16_t http_port_ = 0;
  std::string printed_token_;
  std::string test_log(const std::string& name) const {
    std::ifstream in(dir_ / name);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  fs::path db() const { return dir_ / "mission.db"; }

  // Reads "committed N" lines until N >= at_least; returns the last N seen.
  static std::uint64_t wait_committed(ChildProcess& c, std::uint64_t at_least) {
    std::uint64_t last = 0;
    const auto deadline = api::deadline_in(kWaitLimit);
    while (last < at_least) {
      auto line = c.wait_for_line("committed ", deadline);
      if (!line) break;
      last = std::stoull(line->substr(10));
    }
    return last;
  }

  fs::path dir_;
  api::ParticipantOptions scope_;
};

core::FrontierSummary frontier(std::uint64_t uid) {
  core::FrontierSummary f = api::testing::example_frontier(8, uid);
  f.version = 1;
  f.gaussian.mean.y() += 0.01 * static_cast<double>(uid);
  return f;
}

TEST_F(ServerProcess, IngestsAndStopsCleanlyOnSigterm) {
  auto server = start_server("server.log");
  api::Participant agent = must(api::Participant::create(scope_));
  auto status = must(api::Publication<api::msg::AgentStatus>::create(agent));
  auto pub = must(api::Publication<api::msg::FrontierSummary>::create(agent));
  SIGHTLINE_EXPECT_OK(status.publish(api::testing::example_status(8)));
  for (std::uint64_t uid = 1; uid <= 50; ++uid) SIGHTLINE_EXPECT_OK(pub.publish(frontier(uid)));
  EXPECT_GE(wait_committed(*server, 51), 51u) << test_log("server.log");
  // The same mission over REST, with the token only.
  ASSERT_NE(http_port_, 0);
  EXPECT_EQ(test::get(http_port_, "/healthz", std::nullopt).status, 200);
  EXPECT_EQ(test::get(http_port_, "/api/v1/frontiers", std::nullopt).status, 401);
  const auto deadline = api::deadline_in(kWaitLimit);
  test::Reply listed;
  do {  // the snapshot follows the commits within 50 ms
    listed = test::get(http_port_, "/api/v1/frontiers?limit=10");
  } while (listed.status == 200 && listed.doc().at("total") != 50 &&
           std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(listed.status, 200) << listed.body;
  EXPECT_EQ(listed.doc().at("total"), 50);
  EXPECT_EQ(listed.doc().at("items").size(), 10u);
  const test::Reply metrics = test::get(http_port_, "/metrics");
  EXPECT_NE(metrics.body.find("sightline_frontiers 50\n"), std::string::npos) << metrics.body;
  EXPECT_NE(metrics.body.find("sightline_http_requests_total"), std::string::npos);
  // The stream: its snapshot holds the same 50, then a new frontier comes
  // as a delta; the server stops with the client still connected.
  test::WsClient::Options wo;
  wo.subprotocol = std::string("bearer.") + test::kTestToken;
  test::WsClient stream(http_port_, wo);
  ASSERT_TRUE(stream.connected()) << stream.error();
  const auto snapshot = stream.read();
  ASSERT_TRUE(snapshot);
  EXPECT_EQ(test::json::parse(*snapshot).at("frontiers").size(), 50u) << test_log("server.log");
  SIGHTLINE_EXPECT_OK(pub.publish(frontier(51)));
  const auto delta = stream.read();
  ASSERT_TRUE(delta);
  const test::json d = test::json::parse(*delta);
  EXPECT_EQ(d.at("type"), "delta");
  ASSERT_TRUE(d.contains("frontiers")) << *delta;
  EXPECT_EQ(d.at("frontiers")[0].at("uid"), 51);
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0) << test_log("server.log");
  SIGHTLINE_EXPECT_OK(storage::check_database_integrity(db()));
  auto store = storage::open_mission_store(db(), {.create_if_missing = false});
  ASSERT_TRUE(store.ok()) << store.error().message;
  auto frontiers = (*store)->load_frontiers();
  ASSERT_TRUE(frontiers.ok());
  EXPECT_EQ(frontiers->size(), 51u);
  auto agents = (*store)->load_agents();
  ASSERT_TRUE(agents.ok());
  ASSERT_EQ(agents->size(), 1u);
  EXPECT_EQ((*agents)[0].kind, storage::AgentKind::kUav);  // example_status
}

TEST_F(ServerProcess, SigkillDuringIngestLosesNothingCommittedAndRestartCatchesUp) {
  constexpr std::uint64_t kFrontiers = 3000;
  api::Participant agent = must(api::Participant::create(scope_));
  auto pub = must(api::Publication<api::msg::FrontierSummary>::create(agent));
  std::uint64_t committed = 0;
  std::uint64_t published = 0;
  {
    auto server = start_server("server1.log");
    ASSERT_TRUE(must(pub.writer().wait_for_readers(1, api::deadline_in(kWaitLimit))));
    // Publish until the server has committed some, then kill it while the
    // rest is still arriving.
    while (published < kFrontiers) {
      SIGHTLINE_EXPECT_OK(pub.publish(frontier(++published)));
      if (published % 100 == 0 && committed == 0 && published >= 500) {
        committed = wait_committed(*server, 1);
      }
      if (committed > 0 && published >= 1000) break;
    }
    ASSERT_GT(committed, 0u) << test_log("server1.log");
    ASSERT_TRUE(server->signal(SIGKILL));
    EXPECT_EQ(server->wait_exit(), -SIGKILL);
  }
  // Every operation the server saw committed is in the file, which is sound.
  SIGHTLINE_EXPECT_OK(storage::check_database_integrity(db()));
  std::size_t after_kill = 0;
  {
    auto store = storage::open_mission_store(db(), {.create_if_missing = false});
    ASSERT_TRUE(store.ok()) << store.error().message;
    auto frontiers = (*store)->load_frontiers();
    ASSERT_TRUE(frontiers.ok());
    after_kill = frontiers->size();
    EXPECT_GE(after_kill, committed);
    SIGHTLINE_EXPECT_OK((*store)->close());
  }
  for (; published < kFrontiers;) SIGHTLINE_EXPECT_OK(pub.publish(frontier(++published)));

  // Restarted, it reloads what was committed and gets the rest from the
  // writer's transient-local history (the same versions are not stored twice).
  auto server = start_server("server2.log");
  EXPECT_GE(wait_committed(*server, kFrontiers - after_kill), kFrontiers - after_kill)
      << test_log("server2.log");
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0) << test_log("server2.log");
  SIGHTLINE_EXPECT_OK(storage::check_database_integrity(db()));
  auto store = storage::open_mission_store(db(), {.create_if_missing = false});
  ASSERT_TRUE(store.ok());
  auto frontiers = (*store)->load_frontiers();
  ASSERT_TRUE(frontiers.ok());
  EXPECT_EQ(frontiers->size(), kFrontiers);
  auto history = (*store)->frontier_history(8, 1);
  ASSERT_TRUE(history.ok());
  EXPECT_EQ(history->size(), 1u);  // version 1 once, though delivered twice
}

// The token is made at the mission's first start, printed once, and kept
// with the mission only as its hash: a restart checks the same token
// without printing it; a token given later becomes the mission's.
TEST_F(ServerProcess, TheTokenIsMadeOnceAndKeptAsItsHash) {
  ::unsetenv("SIGHTLINE_TOKEN");
  auto server = start_server("first.log", std::nullopt);
  const std::string token = printed_token_;
  ASSERT_EQ(token.size(), 32u) << test_log("first.log");
  EXPECT_EQ(test::get(http_port_, "/api/v1/agents", token).status, 200);
  EXPECT_EQ(test::get(http_port_, "/api/v1/agents", std::string(32, '0')).status, 401);
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0) << test_log("first.log");
  {
    auto store = storage::open_mission_store(db(), {.create_if_missing = false});
    ASSERT_TRUE(store.ok());
    auto meta = (*store)->meta();
    ASSERT_TRUE(meta.ok());
    ASSERT_TRUE(meta->server_token_hash.has_value());
    EXPECT_EQ(meta->server_token_hash->rfind("sha256:", 0), 0u);
    EXPECT_EQ(meta->server_token_hash->find(token), std::string::npos) << "only its hash";
  }

  server = start_server("second.log", std::nullopt);
  EXPECT_TRUE(printed_token_.empty()) << "printed once only";
  EXPECT_EQ(test::get(http_port_, "/api/v1/agents", token).status, 200);
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0);

  server = start_server("third.log", std::string("another-token-of-the-operator"));
  EXPECT_EQ(test::get(http_port_, "/api/v1/agents", token).status, 401);
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0);
  server = start_server("fourth.log", std::nullopt);
  EXPECT_EQ(
      test::get(http_port_, "/api/v1/agents", std::string("another-token-of-the-operator")).status,
      200);
  ASSERT_TRUE(server->signal(SIGTERM));
  EXPECT_EQ(server->wait_exit(), 0);
  // A token too short to be one is refused at start.
  ChildProcess bad(SIGHTLINE_SERVER_BIN,
                   {"--db", db().string(), "--domain", std::to_string(scope_.domain_id),
                    "--partition", scope_.partition, "--http-port", "0", "--token", "short"},
                   (dir_ / "bad.log").string());
  EXPECT_EQ(bad.wait_exit(), 1);
}

}  // namespace
}  // namespace sightline::server
