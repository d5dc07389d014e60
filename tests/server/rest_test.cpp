// REST contract (issue 6): every endpoint served so far and every error
// code, over a real HTTP server on 127.0.0.1 (an ephemeral port) with a
// Boost.Beast client, against a hand-built mission state.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "http_client.h"
#include "planning_scenes.h"

#include "sightline/server/http_server.h"
#include "sightline/server/rest_api.h"
#include "sightline/storage/mission_store.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

using nlohmann::json;
using sightline::test::get;
using sightline::test::Reply;
using sightline::test::request;

constexpr const char* kToken = sightline::test::kTestToken;

core::FrontierSummary frontier(core::AgentId owner, std::uint64_t uid, const core::Vec3& mean,
                               double reward, double updated_s) {
  core::FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = 2;
  f.gaussian.mean = mean;
  f.gaussian.covariance = core::Mat3::Identity() * 0.25;
  f.area_m2 = 1.5;
  f.reward = reward;
  f.observer = mean - core::Vec3(1.0, 0, 0);
  f.updated_s = updated_s;
  return f;
}

// Agent 1 drove x = 0 .. 30 along y = 0 (nodes every 3 m, one per second);
// agent 2 is known only by its status. Frontiers: three of agent 1, one of
// agent 2.
std::shared_ptr<const MissionState> mission() {
  auto s = std::make_shared<MissionState>();
  for (std::uint32_t i = 0; i <= 10; ++i) {
    api::TopoNode n;
    n.agent = 1;
    n.node_id = i;
    n.position = core::Vec3(3.0 * i, 0, 0);
    n.stamp_s = i;
    n.pose = i + 1;
    s->topo_nodes[{1, i}] = n;
    if (i > 0) s->topo_edges[{1, i - 1, i}] = api::TopoEdge{1, i - 1, i, {}, 3.0};
  }
  // Built in place: copying an AgentStatus with an empty optional goal trips
  // GCC 12's -Wmaybe-uninitialized under -O1 and the sanitizers.
  AgentState& a1 = s->agents[1];
  a1.id = 1;
  a1.kind = storage::AgentKind::kUgv;
  a1.reachable = true;
  a1.last_heard_s = 100.0;
  api::AgentStatus& st = a1.status.emplace();
  st.agent = 1;
  st.position = core::Vec3(30, 0, 0);
  st.mode = api::AgentMode::kExplore;
  st.link = api::LinkState::kUp;
  st.stamp_s = 10.0;
  st.mission_area = std::make_pair(core::Vec3(-5, -5, -1), core::Vec3(60, 20, 4));
  core::TrajectoryPose pose;
  pose.pose.translation() = core::Vec3(30, 0, 0);
  a1.latest_pose = pose;
  AgentState a2;
  a2.id = 2;
  a2.kind = storage::AgentKind::kUav;
  s->agents[2] = a2;
  for (const auto& f : {frontier(1, 1, core::Vec3(5, 1, 0), 2.0, 1.0),
                        frontier(1, 2, core::Vec3(20, 1, 0), 6.0, 7.0),
                        frontier(1, 3, core::Vec3(31, 0, 2), 0.5, 10.0),
                        frontier(2, 1, core::Vec3(-50, 40, 0), 9.0, 0.0)}) {
    s->frontiers[core::key_of(f)] = f;
  }
  s->revision = 42;
  return s;
}

class Rest : public ::testing::Test {
 protected:
  void TearDown() override {
    http_.reset();
    if (store_) (void)store_->close();
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  // Commands go to a real mission database; "sending" records them as sent
  // and remembers them (no DDS here: the round trip is in agent_process_test).
  void open_store() {
    dir_ = sightline::test::fresh_test_dir("sightline_rest_");
    auto s = storage::open_mission_store(dir_ / "mission.db");
    ASSERT_TRUE(s.ok()) << s.error().message;
    store_ = std::move(*s);
    storage::WriteBatch agents;  // the mission's agents, as the ingest stores them
    for (core::AgentId a : {1U, 2U}) {
      storage::AgentRecord r;
      r.id = a;
      ASSERT_TRUE(agents.upsert_agent(r).ok());
    }
    ASSERT_TRUE(store_->write(std::move(agents)).ok());
    ASSERT_TRUE(store_->flush().ok());
  }
  core::Result<storage::CommandRecord> send(const api::Command& c, const std::string& params) {
    storage::NewCommand nc;
    nc.agent = c.target;
    nc.kind = api::to_string(c.kind);
    nc.params_json = params;
    nc.stamp_s = 5.0;
    auto created = store_->create_command(nc);
    if (!created) return core::Error{core::ErrorCode::kIo, created.error().message};
    sent_.push_back(c);
    sent_.back().command_id = static_cast<std::uint64_t>(created->id);
    auto r = store_->transition_command(created->id, storage::CommandState::kSent, 5.5);
    if (!r) return core::Error{core::ErrorCode::kIo, r.error().message};
    return *r;
  }
  void start(RestOptions ro = {}, HttpServerOptions ho = {}) {
    if (ro.token.empty()) ro.token = kToken;
    RestBackend backend;
    backend.snapshot = [this] {
      const std::lock_guard<std::mutex> lock(state_mutex_);
      return state_;
    };
    backend.metrics = [] { return std::string("extra_metric 1\n"); };
    if (store_) {
      backend.send_command = [this](const api::Command& c, const std::string& p) {
        return send(c, p);
      };
      backend.store = store_.get();
    }
    api_ = std::make_unique<RestApi>(ro, std::move(backend));
    ho.port = 0;
    auto h = HttpServer::start(ho, [this](const HttpRequest& r) { return api_->handle(r); });
    ASSERT_TRUE(h.ok()) << h.error().message;
    http_ = std::move(*h);
    port_ = http_->port();
  }
  /// A new state while other threads read it (the planner's).
  void set_state(std::shared_ptr<const MissionState> s) {
    const std::lock_guard<std::mutex> lock(state_mutex_);
    state_ = std::move(s);
  }
  std::mutex state_mutex_;
  std::shared_ptr<const MissionState> state_ = mission();
  std::filesystem::path dir_;
  std::unique_ptr<storage::MissionStore> store_;
  std::vector<api::Command> sent_;
  std::unique_ptr<RestApi> api_;
  std::unique_ptr<HttpServer> http_;
  std::uint16_t port_ = 0;
};

TEST_F(Rest, HealthNeedsNoTokenAndEverythingElseDoes) {
  start();
  const Reply h = get(port_, "/healthz", std::nullopt);
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.doc().at("status"), "ok");
  const Reply none = get(port_, "/api/v1/agents", std::nullopt);
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(none.code(), "unauthorized");
  const Reply wrong = get(port_, "/api/v1/agents", std::string("nope"));
  EXPECT_EQ(wrong.status, 401);
  EXPECT_EQ(get(port_, "/metrics", std::nullopt).status, 401);
  EXPECT_EQ(get(port_, "/api/v1/agents").status, 200);
}

TEST_F(Rest, OpenReadsAllowGetsWithoutTheTokenButNotWrites) {
  RestOptions ro;
  ro.open_reads = true;
  start(ro);
  EXPECT_EQ(get(port_, "/api/v1/agents", std::nullopt).status, 200);
  const Reply post =
      request(port_, sightline::test::Method::kPost, "/api/v1/agents", std::nullopt, "{}");
  EXPECT_EQ(post.status, 401);
  // The stream needs the token always, and its plain GET tells a page
  // whether its token is good (426: upgrade, with it) or not (401).
  EXPECT_EQ(get(port_, "/api/v1/stream", std::nullopt).status, 401);
  EXPECT_EQ(get(port_, "/api/v1/stream", "wrong-token-0123456789").status, 401);
  EXPECT_EQ(get(port_, "/api/v1/stream").status, 426);
}

TEST_F(Rest, AgentsListAndOne) {
  start();
  const json list = get(port_, "/api/v1/agents").doc();
  ASSERT_EQ(list.at("total"), 2);
  const json& a1 = list.at("items").at(0);
  EXPECT_EQ(a1.at("id"), 1);
  EXPECT_EQ(a1.at("kind"), "ugv");
  EXPECT_EQ(a1.at("mode"), "explore");
  EXPECT_EQ(a1.at("link"), "up");
  EXPECT_EQ(a1.at("position"), json::array({30.0, 0.0, 0.0}));
  EXPECT_TRUE(a1.at("reachable").get<bool>());
  EXPECT_EQ(a1.at("mission_area"), (json{{"min", {-5.0, -5.0, -1.0}}, {"max", {60.0, 20.0, 4.0}}}));
  const json a2 = get(port_, "/api/v1/agents/2").doc();
  EXPECT_EQ(a2.at("kind"), "uav");
  EXPECT_TRUE(a2.at("mode").is_null());
  const Reply missing = get(port_, "/api/v1/agents/7");
  EXPECT_EQ(missing.status, 404);
  EXPECT_EQ(missing.code(), "not_found");
  EXPECT_EQ(get(port_, "/api/v1/agents/x").status, 400);
}

TEST_F(Rest, FrontiersFilterAndPage) {
  start();
  const json all = get(port_, "/api/v1/frontiers").doc();
  EXPECT_EQ(all.at("total"), 4);
  ASSERT_EQ(all.at("items").size(), 4u);
  const json& f = all.at("items").at(1);
  EXPECT_EQ(f.at("owner"), 1);
  EXPECT_EQ(f.at("uid"), 2);
  EXPECT_EQ(f.at("version"), 2);
  EXPECT_EQ(f.at("mean"), json::array({20.0, 1.0, 0.0}));
  EXPECT_EQ(f.at("covariance").size(), 9u);
  EXPECT_EQ(f.at("observer"), json::array({19.0, 1.0, 0.0}));
  // The list (written with fmt) and the single frontier (nlohmann) agree.
  for (const json& item : all.at("items")) {
    const std::string one = "/api/v1/frontiers/" + std::to_string(item.at("owner").get<int>()) +
                            "/" + std::to_string(item.at("uid").get<int>());
    EXPECT_EQ(get(port_, one).doc(), item) << one;
  }
  EXPECT_EQ(get(port_, "/api/v1/frontiers?owner=2").doc().at("total"), 1);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?min_reward=2").doc().at("total"), 3);
  // Means inside x in [0, 25], any y, z in [-1, 1]: uids 1 and 2 of agent 1.
  const json box = get(port_, "/api/v1/frontiers?bbox=0,-100,-1,25,100,1").doc();
  ASSERT_EQ(box.at("total"), 2);
  EXPECT_EQ(box.at("items").at(1).at("uid"), 2);
  // Pages of 3 keep the order and the total.
  const json p0 = get(port_, "/api/v1/frontiers?limit=3").doc();
  const json p1 = get(port_, "/api/v1/frontiers?limit=3&offset=3").doc();
  EXPECT_EQ(p0.at("items").size(), 3u);
  ASSERT_EQ(p1.at("items").size(), 1u);
  EXPECT_EQ(p1.at("total"), 4);
  EXPECT_EQ(p1.at("items").at(0).at("owner"), 2);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?state=alive").status, 200);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?state=open").doc().at("total"), 4);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?state=pruned").doc().at("total"), 0);
  EXPECT_TRUE(f.at("pruned_by").is_null());
  // Bad parameters: 400 with a message naming the parameter.
  for (const char* bad : {"limit=abc", "limit=0", "limit=1000000", "offset=-1", "owner=-2",
                          "min_reward=nan", "bbox=1,2,3", "bbox=5,0,0,1,1,1", "state=removed",
                          "colour=red", "limit=1&limit=2", "owner=%zz"}) {
    const Reply r = get(port_, std::string("/api/v1/frontiers?") + bad);
    EXPECT_EQ(r.status, 400) << bad;
    EXPECT_EQ(r.code(), "bad_request") << bad;
    EXPECT_FALSE(r.doc().at("error").at("message").get<std::string>().empty());
  }
}

// A frontier a teammate's viewpoint has observed is listed as pruned, with
// that viewpoint, and left out of the open ones.
TEST_F(Rest, FrontiersATeammateHasSeenAreMarkedPruned) {
  auto next = std::make_shared<MissionState>(*state_);
  // Agent 2 saw 8 m all round from beside agent 1's frontier 1/2 at (20, 1, 0).
  next->viewpoints[{2, 5}] = server::test::cube_view(2, 5, core::Vec3(17, 1, 0.5), 8.0);
  next->revision = 43;
  state_ = next;
  start();
  const json pruned = get(port_, "/api/v1/frontiers?state=pruned").doc();
  ASSERT_EQ(pruned.at("total"), 1) << pruned.dump();
  const json& item = pruned.at("items").at(0);
  EXPECT_EQ(item.at("uid"), 2);
  EXPECT_EQ(item.at("pruned_by"), json({{"agent", 2}, {"viewpoint", 5}}));
  EXPECT_EQ(get(port_, "/api/v1/frontiers/1/2").doc(), item);
  const json open = get(port_, "/api/v1/frontiers?state=open").doc();
  EXPECT_EQ(open.at("total"), 3);
  for (const json& f : open.at("items")) EXPECT_TRUE(f.at("pruned_by").is_null()) << f.dump();
  EXPECT_EQ(get(port_, "/api/v1/frontiers").doc().at("total"), 4);
}

// The marks come from the REST side's planner, rebuilt for a new revision
// at most once per min_planner_rebuild_s: within that they lag (the list is
// served from the older planner, and cached), and a rebuild replaces every
// cached response.
TEST_F(Rest, PrunedMarksFollowThePlannersRebuilds) {
  for (const double rebuild_s : {0.0, 3600.0}) {
    state_ = mission();
    RestOptions ro;
    ro.min_planner_rebuild_s = rebuild_s;
    start(ro);
    const std::string target = "/api/v1/frontiers?state=pruned";
    EXPECT_EQ(get(port_, target).doc().at("total"), 0);
    EXPECT_EQ(get(port_, target).doc().at("total"), 0);  // cached
    auto next = std::make_shared<MissionState>(*state_);
    next->viewpoints[{2, 5}] = server::test::cube_view(2, 5, core::Vec3(17, 1, 0.5), 8.0);
    next->revision = 43;
    state_ = next;
    EXPECT_EQ(get(port_, target).doc().at("total"), rebuild_s == 0.0 ? 1 : 0) << rebuild_s;
    EXPECT_EQ(get(port_, "/api/v1/frontiers/1/2").doc().at("pruned_by").is_null(),
              rebuild_s != 0.0);
    http_.reset();
  }
}

// The server's way: the planner is built on its own thread, requests read
// the latest one. Routes and pruned marks follow a new revision within the
// rebuild period (waited for with a deadline), and /metrics says which
// revision the planner has.
TEST_F(Rest, ThePlannerThreadFollowsTheState) {
  RestOptions ro;
  ro.min_planner_rebuild_s = 0.0;
  start(ro);
  api_->start_planner();
  api_->start_planner();  // idempotent
  const auto eventually = [](const std::function<bool()>& done) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!done()) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::yield();
    }
    return true;
  };
  const std::string route = "/api/v1/route?from=agent:1&to=frontier:1/2";
  // Before the first build a route is 503 with Retry-After; then 200.
  ASSERT_TRUE(eventually([&] {
    const Reply r = get(port_, route);
    EXPECT_TRUE(r.status == 200 || r.status == 503) << r.status << r.body;
    return r.status == 200 && r.doc().at("state_revision") == 42;
  }));
  EXPECT_EQ(get(port_, "/api/v1/frontiers?state=pruned").doc().at("total"), 0);
  auto next = std::make_shared<MissionState>(*state_);
  next->viewpoints[{2, 5}] = server::test::cube_view(2, 5, core::Vec3(17, 1, 0.5), 8.0);
  next->revision = 43;
  set_state(next);
  ASSERT_TRUE(eventually(
      [&] { return get(port_, "/api/v1/frontiers?state=pruned").doc().at("total") == 1; }));
  EXPECT_EQ(get(port_, route).doc().at("state_revision"), 43);
  const std::string metrics = get(port_, "/metrics").body;
  EXPECT_NE(metrics.find("sightline_route_planner_revision 43\n"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("sightline_route_planner_builds_total 2\n"), std::string::npos)
      << metrics;  // one per revision: an unchanged state is not rebuilt
  api_->stop_planner();
  api_->stop_planner();  // idempotent
  // Stopped, it keeps the last planner: a request never builds one (with
  // no rebuild period, one on the request's thread would).
  auto later = std::make_shared<MissionState>(*next);
  later->revision = 44;
  set_state(later);
  const Reply stale = get(port_, route);
  EXPECT_EQ(stale.status, 200);
  EXPECT_EQ(stale.doc().at("state_revision"), 43);
}

TEST_F(Rest, ANewStateRevisionIsServedAtOnce) {
  start();
  EXPECT_EQ(get(port_, "/api/v1/frontiers?limit=2").doc().at("total"), 4);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?limit=2").doc().at("total"), 4);  // cached
  auto next = std::make_shared<MissionState>(*state_);
  const auto f = frontier(2, 9, core::Vec3(1, 2, 3), 1.0, 0.0);
  next->frontiers[core::key_of(f)] = f;
  next->revision = 43;
  state_ = next;
  EXPECT_EQ(get(port_, "/api/v1/frontiers?limit=2").doc().at("total"), 5);
  EXPECT_EQ(get(port_, "/api/v1/frontiers/2/9").status, 200);
}

TEST_F(Rest, OneFrontierAndTheTopometricMap) {
  start();
  const json f = get(port_, "/api/v1/frontiers/1/3").doc();
  EXPECT_EQ(f.at("reward"), 0.5);
  EXPECT_EQ(get(port_, "/api/v1/frontiers/1/99").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/frontiers/1/x").status, 400);
  const json topo = get(port_, "/api/v1/topometric").doc();
  EXPECT_EQ(topo.at("nodes").size(), 11u);
  EXPECT_EQ(topo.at("edges").size(), 10u);
  EXPECT_EQ(topo.at("edges").at(0).at("length_m"), 3.0);
}

TEST_F(Rest, RoutesOnTheMergedMap) {
  start();
  // Agent 1 at x = 30 to frontier 1/2 (observer (19, 1, 0), hung from the
  // node at t = 7 s, x = 21): 9 m along the trajectory, then sqrt(4 + 1).
  const Reply r = get(port_, "/api/v1/route?from=agent:1&to=frontier:1/2");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NEAR(r.doc().at("length_m").get<double>(), 9.0 + std::sqrt(5.0), 1e-9);
  EXPECT_EQ(r.doc().at("waypoints").front(), json::array({30.0, 0.0, 0.0}));
  EXPECT_EQ(r.doc().at("state_revision"), 42);
  const Reply pts = get(port_, "/api/v1/route?from=point:0,0.5,0&to=point:30,0.5,0");
  ASSERT_EQ(pts.status, 200);
  EXPECT_NEAR(pts.doc().at("length_m").get<double>(), 31.0, 1e-9);
  EXPECT_EQ(get(port_, "/api/v1/route?from=agent:1&to=frontier:1/77").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/route?from=agent:9&to=frontier:1/1").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/route?from=agent:1").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/route?from=robot:1&to=frontier:1/1").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/route?from=point:1,2&to=frontier:1/1").status, 400);
}

TEST_F(Rest, MetricsAndOpenApi) {
  start();
  const Reply m = get(port_, "/metrics");
  ASSERT_EQ(m.status, 200);
  EXPECT_NE(m.content_type.find("text/plain"), std::string::npos);
  EXPECT_NE(m.body.find("sightline_frontiers 4\n"), std::string::npos) << m.body;
  EXPECT_NE(m.body.find("sightline_agents 2\n"), std::string::npos);
  EXPECT_NE(m.body.find("sightline_state_revision 42\n"), std::string::npos);
  EXPECT_NE(m.body.find("extra_metric 1\n"), std::string::npos);
  const json doc = get(port_, "/api/v1/openapi.json").doc();
  EXPECT_EQ(doc.at("openapi"), "3.0.3");
  for (const char* path :
       {"/healthz", "/metrics", "/api/v1/agents", "/api/v1/agents/{id}", "/api/v1/frontiers",
        "/api/v1/frontiers/{owner}/{uid}", "/api/v1/topometric", "/api/v1/route",
        "/api/v1/viewpoints", "/api/v1/viewpoints/{agent}/{id}", "/api/v1/events", "/api/v1/stream",
        "/api/v1/commands", "/api/v1/agents/{id}/commands"}) {
    EXPECT_TRUE(doc.at("paths").contains(path)) << path;
  }
}

TEST_F(Rest, ErrorsForPathsMethodsBodiesAndNoState) {
  HttpServerOptions ho;
  ho.max_body_bytes = 1024;
  start({}, ho);
  EXPECT_EQ(get(port_, "/api/v2/agents").status, 404);
  EXPECT_EQ(get(port_, "/nothing").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/agents/1/extra/parts").status, 404);
  // Bytes that are not UTF-8, bad percent-encoding: 400, never a 500.
  EXPECT_EQ(get(port_, "/api/v1/agents/%FF").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/frontiers?%FF=1").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/agents/%-1").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/agents/%4").status, 400);
  // The scheme is case-insensitive; the token is not.
  EXPECT_EQ(get(port_, "/api/v1/agents", std::nullopt).status, 401);
  EXPECT_EQ(sightline::test::request(port_, sightline::test::Method::kGet, "/api/v1/agents",
                                     std::nullopt, "", "bearer " + std::string(kToken))
                .status,
            200);
  EXPECT_EQ(sightline::test::request(port_, sightline::test::Method::kGet, "/api/v1/agents",
                                     std::nullopt, "", "Bearer 0123456789ABCDEF")
                .status,
            401);
  const Reply post = request(port_, sightline::test::Method::kPost, "/api/v1/agents", kToken, "{}");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.code(), "method_not_allowed");
  const Reply big = request(port_, sightline::test::Method::kPost, "/api/v1/agents", kToken,
                            std::string(4096, 'x'));
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(big.code(), "payload_too_large");
  state_ = nullptr;
  const Reply none = get(port_, "/api/v1/agents");
  EXPECT_EQ(none.status, 503);
  EXPECT_EQ(get(port_, "/healthz", std::nullopt).status, 200);
}

TEST_F(Rest, ConnectionsBeyondTheLimitAreRefused) {
  HttpServerOptions ho;
  ho.max_connections = 1;
  start({}, ho);
  // One client holds its connection open (keep-alive, after one request).
  sightline::test::Connection held(port_);
  ASSERT_EQ(held.get("/healthz").status, 200);
  const Reply refused = get(port_, "/healthz", std::nullopt);
  EXPECT_EQ(refused.status, 503);
  EXPECT_EQ(http_->stats().connections_refused, 1u);
}

Reply post(std::uint16_t port, const std::string& target, const std::string& body,
           std::optional<std::string> token = kToken) {
  return request(port, sightline::test::Method::kPost, target, std::move(token), body);
}

TEST_F(Rest, CommandsAreCreatedSentAndListedWithTheirLifecycle) {
  open_store();
  start();
  const Reply r =
      post(port_, "/api/v1/agents/1/commands", R"({"kind": "explore_sync", "duration_s": 600})");
  ASSERT_EQ(r.status, 201) << r.body;
  const json c = r.doc();
  EXPECT_EQ(c.at("agent"), 1);
  EXPECT_EQ(c.at("kind"), "explore_sync");
  EXPECT_EQ(c.at("state"), "sent");
  EXPECT_EQ(c.at("params").at("duration_s"), 600.0);
  ASSERT_EQ(sent_.size(), 1u);
  EXPECT_EQ(sent_[0].kind, api::CommandKind::kExploreSync);
  EXPECT_EQ(sent_[0].duration_s, 600.0);
  EXPECT_EQ(sent_[0].command_id, c.at("id").get<std::uint64_t>());

  // Its lifecycle as the acknowledgements move it (here: by hand).
  const auto id = c.at("id").get<storage::CommandId>();
  ASSERT_TRUE(store_->transition_command(id, storage::CommandState::kAccepted, 6.0).ok());
  const json one = get(port_, "/api/v1/commands/" + std::to_string(id)).doc();
  EXPECT_EQ(one.at("state"), "accepted");
  EXPECT_EQ(one.at("accepted_s"), 6.0);
  ASSERT_EQ(one.at("transitions").size(), 3u);
  EXPECT_EQ(one.at("transitions").at(2).at("from"), "sent");
  EXPECT_EQ(one.at("transitions").at(2).at("to"), "accepted");

  // goto: a point as given; the agent's own frontier as a frontier; a
  // teammate UGV's frontier as the point of its observer; not a UAV's.
  ASSERT_EQ(post(port_, "/api/v1/agents/1/commands", R"({"kind":"goto","point":[1,2,0.5]})").status,
            201);
  EXPECT_EQ(sent_.back().kind, api::CommandKind::kGotoPoint);
  EXPECT_EQ(sent_.back().target_point, core::Vec3(1, 2, 0.5));
  EXPECT_FALSE(sent_.back().explore_after) << "the operator's point: it waits there";
  ASSERT_EQ(
      post(port_, "/api/v1/agents/1/commands", R"({"kind":"goto","frontier":{"owner":1,"uid":2}})")
          .status,
      201);
  EXPECT_EQ(sent_.back().kind, api::CommandKind::kGotoFrontier);
  EXPECT_EQ(sent_.back().frontier, (core::FrontierKey{1, 2}));
  const std::string teammates = R"({"kind":"goto","frontier":{"owner":2,"uid":1}})";
  const Reply airborne = post(port_, "/api/v1/agents/1/commands", teammates);
  EXPECT_EQ(airborne.status, 409) << airborne.body;
  EXPECT_NE(airborne.body.find("airborne"), std::string::npos) << airborne.body;
  {
    auto s = std::make_shared<MissionState>(*state_);
    s->agents[2].kind = storage::AgentKind::kUgv;
    ++s->revision;
    state_ = s;
  }
  const Reply team = post(port_, "/api/v1/agents/1/commands", teammates);
  ASSERT_EQ(team.status, 201) << team.body;
  EXPECT_TRUE(sent_.back().explore_after) << "it explores from there, as from its own";
  EXPECT_EQ(team.doc().at("params").at("explore_after"), true);
  EXPECT_EQ(sent_.back().kind, api::CommandKind::kGotoPoint);
  EXPECT_EQ(sent_.back().target_point, core::Vec3(-51, 40, 0));
  EXPECT_EQ(team.doc().at("params").at("frontier").at("owner"), 2);
  for (const char* k : {"explore", "stop", "return_home"}) {
    const std::string body = std::string(R"({"kind":")") + k + R"("})";
    EXPECT_EQ(post(port_, "/api/v1/agents/1/commands", body).status, 201) << k;
  }
  const json list = get(port_, "/api/v1/commands?agent=1").doc();
  EXPECT_EQ(list.at("items").size(), 7u);
  EXPECT_EQ(
      get(port_, "/api/v1/commands?agent=1&after=" + std::to_string(id)).doc().at("items").size(),
      6u);
  EXPECT_EQ(get(port_, "/api/v1/commands?agent=2").doc().at("items").size(), 0u);
  EXPECT_EQ(get(port_, "/api/v1/commands/999").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/commands?active=maybe").status, 400);
}

TEST_F(Rest, BadCommandsAreRefusedAndNothingIsSent) {
  open_store();
  start();
  const std::string path = "/api/v1/agents/1/commands";
  for (const char* bad :
       {"not json", "[1,2]", "{}", R"({"kind": 3})", R"({"kind":"dance"})",
        R"({"kind":"explore","colour":"red"})", R"({"kind":"explore","duration_s":5})",
        R"({"kind":"explore_sync"})", R"({"kind":"explore_sync","duration_s":-1})",
        R"({"kind":"explore_sync","duration_s":1e9})", R"({"kind":"goto"})",
        R"({"kind":"goto","point":[1,2]})", R"({"kind":"goto","point":[1,2,"x"]})",
        R"({"kind":"goto","point":[1,2,1e300]})",
        R"({"kind":"goto","point":[1,2,3],"frontier":{"owner":1,"uid":1}})",
        R"({"kind":"goto","frontier":{"owner":-1,"uid":1}})",
        R"({"kind":"goto","frontier":{"owner":4294967297,"uid":1}})"}) {
    const Reply r = post(port_, path, bad);
    EXPECT_EQ(r.status, 400) << bad << ": " << r.body;
    EXPECT_EQ(r.code(), "bad_request") << bad;
  }
  EXPECT_EQ(post(port_, "/api/v1/agents/9/commands", R"({"kind":"stop"})").status, 404);
  EXPECT_EQ(post(port_, path, R"({"kind":"goto","frontier":{"owner":1,"uid":99}})").status, 404);
  // Agent 2 has no live writer: it cannot take a command now.
  const Reply conflict = post(port_, "/api/v1/agents/2/commands", R"({"kind":"stop"})");
  EXPECT_EQ(conflict.status, 409);
  EXPECT_EQ(conflict.code(), "conflict");
  EXPECT_EQ(post(port_, path, R"({"kind":"stop"})", std::nullopt).status, 401);
  EXPECT_EQ(get(port_, path).status, 405);
  EXPECT_TRUE(sent_.empty());
  EXPECT_EQ(get(port_, "/api/v1/commands").doc().at("items").size(), 0u);
}

TEST_F(Rest, WithoutAStoreCommandsAreUnavailable) {
  start();
  EXPECT_EQ(post(port_, "/api/v1/agents/1/commands", R"({"kind":"stop"})").status, 503);
  EXPECT_EQ(get(port_, "/api/v1/commands").status, 503);
}

TEST(HttpServerOptions, OutOfRangeIsAnError) {
  HttpServerOptions o;
  o.threads = 0;
  auto h = HttpServer::start(o, [](const HttpRequest&) { return HttpResponse{}; });
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error().code, core::ErrorCode::kInvalidArgument);
  o = {};
  o.address = "not an address";
  h = HttpServer::start(o, [](const HttpRequest&) { return HttpResponse{}; });
  ASSERT_FALSE(h.ok());
  EXPECT_NE(h.error().message.find("address"), std::string::npos);
}

TEST_F(Rest, ViewpointsByBoxAndOneWithItsMesh) {
  auto s = std::make_shared<MissionState>(*state_);
  for (std::uint64_t id : {1, 2}) {
    auto v = std::make_shared<api::Viewpoint>();
    v->agent = 1;
    v->viewpoint_id = id;
    v->anchor = id * 10;
    v->position = core::Vec3(10.0 * static_cast<double>(id), 0, 0);
    v->mesh.vertices = {core::Vec3(0, 0, 0), core::Vec3(1, 0, 0), core::Vec3(0, 1, 0)};
    v->mesh.triangles = {{0, 1, 2}};
    s->viewpoints[{1, id}] = v;
  }
  state_ = s;
  start();
  const json all = get(port_, "/api/v1/viewpoints").doc();
  ASSERT_EQ(all.at("items").size(), 2u);
  EXPECT_EQ(all.at("items")[0].at("triangle_count"), 1);
  EXPECT_FALSE(all.at("items")[0].contains("vertices")) << "lists carry no meshes";
  const json boxed = get(port_, "/api/v1/viewpoints?bbox=15,-1,-1,25,1,1").doc();
  ASSERT_EQ(boxed.at("items").size(), 1u);
  EXPECT_EQ(boxed.at("items")[0].at("id"), 2);
  EXPECT_EQ(get(port_, "/api/v1/viewpoints?agent=2").doc().at("total"), 0);
  const json one = get(port_, "/api/v1/viewpoints/1/2").doc();
  EXPECT_EQ(one.at("anchor_pose"), 20);
  EXPECT_EQ(one.at("vertices").size(), 9u);
  EXPECT_EQ(one.at("triangles"), json::array({0, 1, 2}));
  EXPECT_EQ(get(port_, "/api/v1/viewpoints/1/3").status, 404);
  EXPECT_EQ(get(port_, "/api/v1/viewpoints?bbox=1,2").status, 400);
}

TEST_F(Rest, CoverageOfASimulatedMissionIsPagedByIndex) {
  start();
  EXPECT_EQ(get(port_, "/api/v1/coverage").doc().at("items"), json::array())
      << "not a simulated mission";
  auto s = std::make_shared<MissionState>(*state_);
  ++s->revision;  // a new state: not the cached answer
  for (std::uint32_t i = 0; i < 5; ++i) {
    s->coverage[i] = {i, 10.0 * i, 100.0 * i, 1000.0, 3.0 * i};
  }
  state_ = s;
  const json first = get(port_, "/api/v1/coverage?limit=2").doc();
  ASSERT_EQ(first.at("items").size(), 2u);
  EXPECT_EQ(first.at("items")[1], (json{{"index", 1},
                                        {"t_s", 10.0},
                                        {"explored_m3", 100.0},
                                        {"reachable_m3", 1000.0},
                                        {"fraction", 0.1},
                                        {"distance_m", 3.0}}));
  EXPECT_EQ(first.at("next_cursor"), 1);
  const json rest = get(port_, "/api/v1/coverage?after=1").doc();
  ASSERT_EQ(rest.at("items").size(), 3u);
  EXPECT_EQ(rest.at("items")[0].at("index"), 2);
  EXPECT_TRUE(rest.at("next_cursor").is_null());
  EXPECT_EQ(get(port_, "/api/v1/coverage?limit=0").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/coverage?after=x").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/coverage?step=2").status, 400);
}

TEST_F(Rest, EventsArePagedBothWaysAndFilteredBySeverity) {
  open_store();
  storage::WriteBatch b;
  for (int i = 0; i < 5; ++i) {
    storage::EventRecord e;
    e.stamp_s = i;
    e.source = "test";
    e.severity = i == 3 ? storage::Severity::kWarning : storage::Severity::kInfo;
    e.message = "event " + std::to_string(i);
    ASSERT_TRUE(b.append_event(e).ok());
  }
  ASSERT_TRUE(store_->write(std::move(b)).ok());
  ASSERT_TRUE(store_->flush().ok());
  start();
  const json first = get(port_, "/api/v1/events?limit=2").doc();
  ASSERT_EQ(first.at("items").size(), 2u);
  EXPECT_EQ(first.at("items")[0].at("message"), "event 0");
  const auto cursor = first.at("next_cursor").get<std::int64_t>();
  const json rest = get(port_, "/api/v1/events?limit=10&after=" + std::to_string(cursor)).doc();
  ASSERT_EQ(rest.at("items").size(), 3u);
  EXPECT_TRUE(rest.at("next_cursor").is_null());
  const json newest = get(port_, "/api/v1/events?before=0&limit=1").doc();
  EXPECT_EQ(newest.at("items")[0].at("message"), "event 4");
  const json warnings = get(port_, "/api/v1/events?min_severity=warning").doc();
  ASSERT_EQ(warnings.at("items").size(), 1u);
  EXPECT_EQ(warnings.at("items")[0].at("severity"), "warning");
  EXPECT_EQ(get(port_, "/api/v1/events?min_severity=loud").status, 400);
  EXPECT_EQ(get(port_, "/api/v1/events?after=1&before=2").status, 400);
}

TEST_F(Rest, RequestsBeyondTheRateFromOneAddressGet429) {
  HttpServerOptions ho;
  ho.max_requests_per_s = 10;  // bursts of 20
  start({}, ho);
  int ok = 0;
  int limited = 0;
  sightline::test::Reply last;
  for (int i = 0; i < 40; ++i) {
    const sightline::test::Reply r = get(port_, "/healthz", std::nullopt);
    (r.status == 200 ? ok : limited) += 1;
    if (r.status == 429) last = r;
  }
  // 20 from the burst, plus what refilled while the 40 ran (10 a second).
  EXPECT_GE(ok, 20);
  EXPECT_LT(ok, 40);
  EXPECT_GT(limited, 0);
  EXPECT_EQ(last.code(), "rate_limited");
  EXPECT_EQ(http_->stats().rate_limited, static_cast<std::uint64_t>(limited));
  ho.max_requests_per_s = -1;
  EXPECT_FALSE(HttpServer::start(ho, [](const HttpRequest&) { return HttpResponse{}; }).ok());
}

}  // namespace
}  // namespace sightline::server
