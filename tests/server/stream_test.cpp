// The operator's stream (issue 6): GET /api/v1/stream as a WebSocket. The
// hub on its own (snapshot, deltas, coalescing, limits, the token), then
// over real sockets through HttpServer, with events from a real mission
// database.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "http_client.h"
#include "sightline/server/http_server.h"
#include "sightline/server/rest_api.h"
#include "sightline/server/stream_hub.h"
#include "sightline/storage/mission_store.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

using nlohmann::json;
constexpr const char* kToken = test::kTestToken;

core::FrontierSummary frontier(core::AgentId owner, std::uint64_t uid, std::uint32_t version) {
  core::FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = version;
  f.gaussian.mean = core::Vec3(static_cast<double>(uid), 1, 0);
  f.gaussian.covariance = core::Mat3::Identity() * 0.25;
  f.area_m2 = 1.5;
  f.reward = 2.0;
  f.observer = core::Vec3(static_cast<double>(uid), 0, 0);
  f.updated_s = version;
  return f;
}

// Agent 1 with three frontiers and a two-node map.
std::shared_ptr<MissionState> mission() {
  auto s = std::make_shared<MissionState>();
  AgentState& a = s->agents[1];
  a.id = 1;
  a.kind = storage::AgentKind::kUgv;
  a.reachable = true;
  api::AgentStatus& st = a.status.emplace();
  st.agent = 1;
  st.position = core::Vec3(0, 0, 0);
  st.link = api::LinkState::kUp;
  for (std::uint64_t uid : {1, 2, 3}) s->frontiers[{1, uid}] = frontier(1, uid, 2);
  for (std::uint32_t i = 0; i < 2; ++i) {
    api::TopoNode n;
    n.agent = 1;
    n.node_id = i;
    n.position = core::Vec3(3.0 * i, 0, 0);
    s->topo_nodes[{1, i}] = n;
  }
  s->topo_edges[{1, 0, 1}] = api::TopoEdge{1, 0, 1, {}, 3.0};
  s->revision = 10;
  return s;
}

test::WsClient::Options with_token() {
  test::WsClient::Options o;
  o.token = kToken;
  return o;
}

test::WsClient::Options with_protocol(const std::string& p) {
  test::WsClient::Options o;
  o.subprotocol = p;
  return o;
}

bool has_frontier(const json& list, std::uint64_t uid, std::uint32_t version) {
  for (const json& f : list) {
    if (f.at("uid") == uid && f.value("version", version) == version) return true;
  }
  return false;
}

class Stream : public ::testing::Test {
 protected:
  void TearDown() override {
    http_.reset();
    hub_.reset();
    if (store_) (void)store_->close();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

  void make_hub(StreamOptions o = {}) {
    RestOptions ro;
    ro.token = kToken;
    RestBackend rb;
    rb.snapshot = [this] { return state(); };
    api_ = std::make_unique<RestApi>(ro, std::move(rb));
    StreamBackend b;
    b.snapshot = [this] { return state(); };
    b.authorize = [this](const std::string& a) { return api_->token_ok(a); };
    if (store_) {
      b.events = [this](const storage::EventQuery& q) { return store_->list_events(q); };
    }
    auto h = StreamHub::create(o, std::move(b));
    ASSERT_TRUE(h.ok()) << h.error().message;
    hub_ = std::move(*h);
  }

  void serve() {
    HttpServerOptions ho;
    ho.port = 0;
    auto h = HttpServer::start(
        ho, [this](const HttpRequest& r) { return api_->handle(r); },
        [this](const HttpRequest& r, std::function<void()> wake) {
          return hub_->accept(r, std::move(wake));
        });
    ASSERT_TRUE(h.ok()) << h.error().message;
    http_ = std::move(*h);
  }

  void open_store() {
    dir_ = sightline::test::fresh_test_dir("sightline_stream_");
    auto s = storage::open_mission_store(dir_ / "mission.db");
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(*s);
  }

  void log_event(const std::string& message) {
    storage::WriteBatch b;
    storage::EventRecord e;
    e.stamp_s = 1.0;
    e.source = "test";
    e.message = message;
    ASSERT_TRUE(b.append_event(e).ok());
    ASSERT_TRUE(store_->write(std::move(b)).ok());
    ASSERT_TRUE(store_->flush().ok());
  }

  // The next state: a copy of the current one, changed by `edit`.
  template <typename F>
  void change(F edit) {
    auto next = std::make_shared<MissionState>(*state());
    edit(*next);
    ++next->revision;
    const std::lock_guard<std::mutex> lock(mutex_);
    state_ = std::move(next);
  }

  std::shared_ptr<const MissionState> state() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return state_;
  }

  WsAccept accept(const std::string& authorization, const std::string& protocols = "",
                  const std::string& target = "/api/v1/stream") {
    HttpRequest r;
    r.method = "GET";
    r.target = target;
    r.authorization = authorization;
    r.websocket_upgrade = true;
    r.websocket_protocols = protocols;
    return hub_->accept(r, [this] { ++wakes_; });
  }

  std::mutex mutex_;
  std::shared_ptr<const MissionState> state_ = mission();
  std::unique_ptr<RestApi> api_;
  std::unique_ptr<StreamHub> hub_;
  std::unique_ptr<HttpServer> http_;
  std::unique_ptr<storage::MissionStore> store_;
  std::filesystem::path dir_;
  std::atomic<int> wakes_{0};
};

TEST_F(Stream, SnapshotThenDeltasOfWhatChanged) {
  make_hub();
  WsAccept a = accept(std::string("Bearer ") + kToken);
  ASSERT_FALSE(a.refusal) << a.refusal->body;
  WsChannel& ch = *a.channel;
  const json snap = json::parse(*ch.next());
  EXPECT_EQ(snap.at("type"), "snapshot");
  EXPECT_EQ(snap.at("revision"), 10);
  ASSERT_EQ(snap.at("agents").size(), 1u);
  EXPECT_EQ(snap.at("agents")[0].at("kind"), "ugv");
  EXPECT_EQ(snap.at("frontiers").size(), 3u);
  EXPECT_EQ(snap.at("topo_nodes").size(), 2u);
  EXPECT_EQ(snap.at("topo_edges").size(), 1u);
  EXPECT_EQ(snap.at("coverage"), json::array()) << "not a simulated mission (yet)";
  EXPECT_FALSE(ch.next()) << "nothing changed yet";
  hub_->tick();
  EXPECT_FALSE(ch.next()) << "a tick without a change sends nothing";

  change([](MissionState& s) {
    s.frontiers[{1, 1}] = frontier(1, 1, 3);  // updated
    s.frontiers.erase({1, 2});                // removed
    s.frontiers[{1, 9}] = frontier(1, 9, 1);  // added
    api::TopoNode n;
    n.agent = 1;
    n.node_id = 2;
    n.position = core::Vec3(6, 0, 0);
    s.topo_nodes[{1, 2}] = n;
    s.agents[1].status->position = core::Vec3(6, 0, 0);
    s.coverage[0] = {0, 0.0, 0.0, 800.0, 0.0};
    s.coverage[1] = {1, 10.0, 200.0, 800.0, 12.5};
  });
  storage::CommandRecord c;
  c.id = 7;
  c.agent = 1;
  c.kind = "stop";
  c.params_json = "{}";
  c.state = storage::CommandState::kAccepted;
  hub_->on_command(c);
  const int woken = wakes_.load();
  hub_->tick();
  EXPECT_GT(wakes_.load(), woken);
  const json d = json::parse(*ch.next());
  EXPECT_EQ(d.at("type"), "delta");
  EXPECT_EQ(d.at("revision"), 11);
  ASSERT_EQ(d.at("frontiers").size(), 2u) << d.dump();
  EXPECT_TRUE(has_frontier(d.at("frontiers"), 1, 3));
  EXPECT_TRUE(has_frontier(d.at("frontiers"), 9, 1));
  EXPECT_FALSE(has_frontier(d.at("frontiers"), 3, 2)) << "unchanged frontiers are not sent";
  ASSERT_EQ(d.at("frontiers_removed").size(), 1u);
  EXPECT_EQ(d.at("frontiers_removed")[0], (json{{"owner", 1}, {"uid", 2}}));
  ASSERT_EQ(d.at("topo_nodes").size(), 1u);
  EXPECT_EQ(d.at("topo_nodes")[0].at("id"), 2);
  ASSERT_EQ(d.at("agents").size(), 1u);
  EXPECT_EQ(d.at("agents")[0].at("position"), json::array({6.0, 0.0, 0.0}));
  ASSERT_EQ(d.at("commands").size(), 1u);
  EXPECT_EQ(d.at("commands")[0].at("state"), "accepted");
  ASSERT_EQ(d.at("coverage").size(), 2u);
  EXPECT_EQ(d.at("coverage")[1].at("t_s"), 10.0);
  EXPECT_EQ(d.at("coverage")[1].at("fraction"), 0.25);
  EXPECT_FALSE(d.contains("topo_edges")) << "only changed lists are sent";
  EXPECT_FALSE(ch.next());
  ch.on_closed();
}

TEST_F(Stream, ASlowClientGetsTheLatestOfEachKeyOnceAndIsClosedPastItsLimit) {
  StreamOptions o;
  o.max_pending_items = 16;
  make_hub(o);
  WsAccept a = accept(std::string("Bearer ") + kToken);
  ASSERT_TRUE(a.channel);
  ASSERT_TRUE(a.channel->next());  // the snapshot
  // Two updates of one frontier while the client does not read: it gets
  // the second only.
  change([](MissionState& s) { s.frontiers[{1, 1}] = frontier(1, 1, 3); });
  hub_->tick();
  change([](MissionState& s) { s.frontiers[{1, 1}] = frontier(1, 1, 4); });
  hub_->tick();
  EXPECT_EQ(hub_->stats().coalesced, 1u);
  const json d = json::parse(*a.channel->next());
  ASSERT_EQ(d.at("frontiers").size(), 1u) << d.dump();
  EXPECT_EQ(d.at("frontiers")[0].at("version"), 4);
  EXPECT_TRUE(a.channel->close_reason().empty());

  // 40 new frontiers at once: more than 16 changes queued.
  change([](MissionState& s) {
    for (std::uint64_t uid = 100; uid < 140; ++uid) s.frontiers[{1, uid}] = frontier(1, uid, 1);
  });
  hub_->tick();
  EXPECT_FALSE(a.channel->close_reason().empty());
  EXPECT_FALSE(a.channel->next());
  EXPECT_EQ(hub_->stats().dropped_slow, 1u);
}

TEST_F(Stream, NeedsTheTokenAndRefusesClientsBeyondItsLimit) {
  StreamOptions o;
  o.max_clients = 1;
  make_hub(o);
  EXPECT_EQ(accept("").refusal->status, 401);
  EXPECT_EQ(accept("Bearer nope").refusal->status, 401);
  EXPECT_EQ(accept("", "bearer.nope").refusal->status, 401);
  EXPECT_EQ(accept(std::string("Bearer ") + kToken, "", "/api/v1/other").refusal->status, 404);
  // A browser's way: the token as a subprotocol, which the server selects.
  WsAccept first = accept("", std::string("json, bearer.") + kToken);
  ASSERT_FALSE(first.refusal);
  EXPECT_EQ(first.subprotocol, std::string("bearer.") + kToken);
  const WsAccept second = accept(std::string("Bearer ") + kToken);
  ASSERT_TRUE(second.refusal);
  EXPECT_EQ(second.refusal->status, 503);
  first.channel->on_closed();
  EXPECT_FALSE(accept(std::string("Bearer ") + kToken).refusal);
  EXPECT_EQ(hub_->stats().refused, 4u);
}

TEST_F(Stream, OverAWebSocketWithEventsFromTheMissionDatabase) {
  open_store();
  log_event("before the client");
  make_hub();
  serve();
  const std::uint16_t port = http_->port();

  // Without the token the upgrade is refused; without an upgrade, 426.
  test::WsClient refused(port, {});
  EXPECT_FALSE(refused.connected());
  EXPECT_EQ(refused.status(), 401) << refused.error();
  EXPECT_EQ(test::get(port, "/api/v1/stream").status, 426);

  test::WsClient client(port, with_protocol(std::string("bearer.") + kToken));
  ASSERT_TRUE(client.connected()) << client.error();
  EXPECT_EQ(client.subprotocol(), std::string("bearer.") + kToken);
  const auto first = client.read();
  ASSERT_TRUE(first);
  const json snap = json::parse(*first);
  EXPECT_EQ(snap.at("type"), "snapshot");
  EXPECT_EQ(snap.at("frontiers").size(), 3u);
  ASSERT_EQ(snap.at("events").size(), 1u);
  EXPECT_EQ(snap.at("events")[0].at("message"), "before the client");

  change([](MissionState& s) { s.frontiers.erase({1, 3}); });
  log_event("after the snapshot");
  hub_->tick();
  const auto next = client.read();
  ASSERT_TRUE(next);
  const json d = json::parse(*next);
  EXPECT_EQ(d.at("frontiers_removed").size(), 1u);
  ASSERT_EQ(d.at("events").size(), 1u) << d.dump();
  EXPECT_EQ(d.at("events")[0].at("message"), "after the snapshot");

  // A second client starts from the state now, not from the first's.
  test::WsClient late(port, with_token());
  ASSERT_TRUE(late.connected()) << late.error();
  const json late_snap = json::parse(*late.read());
  EXPECT_EQ(late_snap.at("frontiers").size(), 2u);
  EXPECT_EQ(late_snap.at("events").size(), 2u);
  EXPECT_EQ(http_->stats().websockets_accepted, 2u);
}

TEST_F(Stream, AClientThatFallsBehindIsClosedWithPolicyAndMayReconnect) {
  StreamOptions o;
  o.max_pending_items = 16;
  make_hub(o);
  serve();
  test::WsClient client(http_->port(), with_token());
  ASSERT_TRUE(client.connected()) << client.error();
  // The hub queues 40 changes before the client reads: past its limit.
  change([](MissionState& s) {
    for (std::uint64_t uid = 100; uid < 140; ++uid) s.frontiers[{1, uid}] = frontier(1, uid, 1);
  });
  hub_->tick();
  // What was sent before the overflow arrives, then the close.
  for (int i = 0; i < 3 && client.read(); ++i) {
  }
  EXPECT_TRUE(client.closed());
  EXPECT_EQ(client.close_code(), 1008);
  EXPECT_EQ(hub_->stats().dropped_slow, 1u);
  // Reconnecting gives a fresh snapshot with everything.
  test::WsClient again(http_->port(), with_token());
  ASSERT_TRUE(again.connected()) << again.error();
  EXPECT_EQ(json::parse(*again.read()).at("frontiers").size(), 43u);
}

TEST_F(Stream, ADroppedConnectionLeavesTheHubAndTheServerStopsWithClientsOpen) {
  make_hub();
  serve();
  auto client = std::make_unique<test::WsClient>(http_->port(), with_token());
  ASSERT_TRUE(client->connected()) << client->error();
  ASSERT_TRUE(client->read());
  EXPECT_EQ(hub_->stats().clients, 1u);
  client->drop();
  // The server sees the drop when it next reads or writes.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (hub_->stats().clients != 0 && std::chrono::steady_clock::now() < deadline) {
    change([](MissionState& s) { s.frontiers[{1, 1}].version += 1; });
    hub_->tick();
    std::this_thread::yield();
  }
  EXPECT_EQ(hub_->stats().clients, 0u);
  test::WsClient open(http_->port(), with_token());
  ASSERT_TRUE(open.connected());
  hub_->start();
  http_->stop();  // closes the open client
  EXPECT_FALSE(open.read(std::chrono::seconds(5)) && open.read(std::chrono::seconds(5)));
  hub_->stop();
}

}  // namespace
}  // namespace sightline::server
