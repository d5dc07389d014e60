// The server's ingest in process: an agent-side participant publishes, the
// IngestServer (its own participant) folds and stores. Every test has its
// own domain and partition (tests/api/dds_test_support.h) and waits on
// conditions with deadlines.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "../api/dds_test_support.h"
#include "../api/examples.h"
#include "../api/expect_ok.h"
#include "sightline/api/convert.h"
#include "sightline/api/publication.h"
#include "sightline/server/ingest_server.h"
#include "sightline/storage/mission_store.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

using api::testing::kWaitLimit;
using api::testing::must;
namespace fs = std::filesystem;

class Ingest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sightline::test::fresh_test_dir("sightline_ingest_");
    scope_ = api::testing::unique_scope();
    agent_.emplace(must(api::Participant::create(scope_)));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<IngestServer> start_server(const std::string& partition = {}) {
    IngestOptions o;
    o.db_path = db();
    o.domain_id = scope_.domain_id;
    o.partition = partition.empty() ? scope_.partition : partition;
    auto s = IngestServer::start(o);
    if (!s) throw std::runtime_error(s.error().message);
    return std::move(*s);
  }
  fs::path db() const { return dir_ / "mission.db"; }
  static bool wait(IngestServer& s, const std::function<bool(const MissionState&)>& done) {
    return s.wait_for(done, api::deadline_in(kWaitLimit));
  }
  std::unique_ptr<storage::MissionStore> reopen() const {
    auto s = storage::open_mission_store(db(), {.create_if_missing = false});
    if (!s) throw std::runtime_error(s.error().message);
    return std::move(*s);
  }

  fs::path dir_;
  api::ParticipantOptions scope_;
  std::optional<api::Participant> agent_;
};

core::FrontierSummary frontier(core::AgentId owner, std::uint64_t uid, std::uint32_t version = 1) {
  core::FrontierSummary f = api::testing::example_frontier(owner, uid);
  f.version = version;
  f.gaussian.mean.x() += static_cast<double>(uid);
  return f;
}

TEST_F(Ingest, AgentPublishesAndRowsAppearInTheDatabase) {
  auto server = start_server();
  auto status = must(api::Publication<api::msg::AgentStatus>::create(*agent_));
  auto traj = must(api::Publication<api::msg::TrajectorySample>::create(*agent_));
  auto frontiers = must(api::Publication<api::msg::FrontierSummary>::create(*agent_));
  auto viewpoints = must(api::Publication<api::msg::Viewpoint>::create(*agent_));
  auto nodes = must(api::Publication<api::msg::TopoNode>::create(*agent_));
  auto edges = must(api::Publication<api::msg::TopoEdge>::create(*agent_));
  SIGHTLINE_EXPECT_OK(status.publish(api::testing::example_status(2)));
  SIGHTLINE_EXPECT_OK(frontiers.publish(frontier(2, 1)));
  SIGHTLINE_EXPECT_OK(frontiers.publish(frontier(2, 2)));
  SIGHTLINE_EXPECT_OK(viewpoints.publish(api::testing::example_viewpoint(2, 5)));
  api::TopoNode a = api::testing::example_topo_node(2, 0);
  api::TopoNode b = api::testing::example_topo_node(2, 1);
  b.position.x() += 3.0;
  SIGHTLINE_EXPECT_OK(nodes.publish(a));
  SIGHTLINE_EXPECT_OK(nodes.publish(b));
  api::TopoEdge e = api::testing::example_topo_edge(2);
  e.from = 0;
  e.to = 1;
  SIGHTLINE_EXPECT_OK(edges.publish(e));
  // Trajectory samples are best effort: the reader must be matched first.
  ASSERT_TRUE(must(traj.writer().wait_for_readers(1, api::deadline_in(kWaitLimit))));
  SIGHTLINE_EXPECT_OK(traj.publish(api::testing::example_trajectory_sample(2, 9)));

  ASSERT_TRUE(wait(*server, [](const MissionState& s) {
    return s.agents.count(2) == 1 && s.agents.at(2).status && s.agents.at(2).latest_pose &&
           s.frontiers.size() == 2 && s.viewpoints.size() == 1 && s.topo_nodes.size() == 2 &&
           s.topo_edges.size() == 1;
  }));
  const auto snap = server->snapshot();
  EXPECT_TRUE(snap->agents.at(2).reachable);
  EXPECT_EQ(snap->agents.at(2).kind, storage::AgentKind::kUav);  // example_status
  SIGHTLINE_EXPECT_OK(server->stop());

  auto store = reopen();
  auto m = store->load_mission();
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_EQ(m->agents.size(), 1u);
  EXPECT_EQ(m->agents[0].id, 2u);
  EXPECT_EQ(m->agents[0].kind, storage::AgentKind::kUav);
  ASSERT_EQ(m->poses.size(), 1u);
  EXPECT_EQ(m->poses[0].id, 9u);
  ASSERT_EQ(m->frontiers.size(), 2u);
  EXPECT_EQ(m->frontiers[0].summary.uid, 1u);
  ASSERT_EQ(m->viewpoints.size(), 1u);
  EXPECT_EQ(m->viewpoints[0].triangles.size(),
            api::testing::example_viewpoint(2, 5).mesh.triangles.size());
  EXPECT_EQ(m->topo_nodes.size(), 2u);
  EXPECT_EQ(m->topo_edges.size(), 1u);
  auto events = store->list_events();
  ASSERT_TRUE(events.ok());
  ASSERT_EQ(events->events.size(), 1u);
  EXPECT_EQ(events->events[0].source, "agent/2");
  EXPECT_EQ(events->events[0].message, "agent joined");
  SIGHTLINE_EXPECT_OK(store->check_integrity());
}

TEST_F(Ingest, FrontierDisposedAtTheAgentDisappearsAtTheServer) {
  auto server = start_server();
  auto pub = must(api::Publication<api::msg::FrontierSummary>::create(*agent_));
  for (std::uint64_t uid = 1; uid <= 3; ++uid) SIGHTLINE_EXPECT_OK(pub.publish(frontier(4, uid)));
  ASSERT_TRUE(wait(*server, [](const MissionState& s) { return s.frontiers.size() == 3; }));
  SIGHTLINE_EXPECT_OK(pub.dispose(core::FrontierKey{4, 2}));
  ASSERT_TRUE(wait(*server, [](const MissionState& s) {
    return s.frontiers.size() == 2 && s.frontiers.count({4, 2}) == 0;
  }));
  SIGHTLINE_EXPECT_OK(server->stop());

  auto store = reopen();
  auto alive = store->load_frontiers();
  ASSERT_TRUE(alive.ok());
  EXPECT_EQ(alive->size(), 2u);
  auto all = store->load_frontiers(/*include_removed=*/true);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 3u);
  for (const auto& f : *all) {
    EXPECT_EQ(f.state == storage::FrontierState::kRemoved, f.summary.uid == 2) << f.summary.uid;
  }
  auto history = store->frontier_history(4, 2);
  ASSERT_TRUE(history.ok());
  ASSERT_EQ(history->size(), 2u);
  EXPECT_EQ(history->back().state, storage::FrontierState::kRemoved);
}

TEST_F(Ingest, ServerStartedAfterTheAgentReceivesEveryLiveFrontier) {
  auto pub = must(api::Publication<api::msg::FrontierSummary>::create(*agent_));
  for (std::uint64_t uid = 1; uid <= 40; ++uid) {
    SIGHTLINE_EXPECT_OK(pub.publish(frontier(6, uid, 1)));
  }
  for (std::uint64_t uid = 1; uid <= 40; uid += 4) SIGHTLINE_EXPECT_OK(pub.dispose({6, uid}));
  for (std::uint64_t uid = 2; uid <= 40; uid += 4) {
    SIGHTLINE_EXPECT_OK(pub.publish(frontier(6, uid, 2)));  // a newer version
  }
  auto server = start_server();  // transient-local: the writer's history arrives
  ASSERT_TRUE(wait(*server, [](const MissionState& s) { return s.frontiers.size() == 30; }));
  const auto snap = server->snapshot();
  for (std::uint64_t uid = 1; uid <= 40; ++uid) {
    const auto it = snap->frontiers.find({6, uid});
    if (uid % 4 == 1) {
      EXPECT_EQ(it, snap->frontiers.end()) << uid;
    } else {
      ASSERT_NE(it, snap->frontiers.end()) << uid;
      EXPECT_EQ(it->second.version, uid % 4 == 2 ? 2u : 1u) << uid;
    }
  }
}

TEST_F(Ingest, RestartedServerReportsTheSameMission) {
  std::shared_ptr<const MissionState> before;
  {
    auto server = start_server();
    auto status = must(api::Publication<api::msg::AgentStatus>::create(*agent_));
    auto frontiers = must(api::Publication<api::msg::FrontierSummary>::create(*agent_));
    auto viewpoints = must(api::Publication<api::msg::Viewpoint>::create(*agent_));
    auto nodes = must(api::Publication<api::msg::TopoNode>::create(*agent_));
    auto edges = must(api::Publication<api::msg::TopoEdge>::create(*agent_));
    SIGHTLINE_EXPECT_OK(status.publish(api::testing::example_status(3)));
    for (std::uint64_t uid = 1; uid <= 5; ++uid) {
      SIGHTLINE_EXPECT_OK(frontiers.publish(frontier(3, uid, 3)));
    }
    SIGHTLINE_EXPECT_OK(frontiers.dispose({3, 4}));
    SIGHTLINE_EXPECT_OK(viewpoints.publish(api::testing::example_viewpoint(3, 1)));
    SIGHTLINE_EXPECT_OK(nodes.publish(api::testing::example_topo_node(3, 0)));
    api::TopoNode n1 = api::testing::example_topo_node(3, 1);
    n1.position.y() += 2.0;
    SIGHTLINE_EXPECT_OK(nodes.publish(n1));
    api::TopoEdge e = api::testing::example_topo_edge(3);
    e.from = 0;
    e.to = 1;
    e.length_m = 2.0;
    SIGHTLINE_EXPECT_OK(edges.publish(e));
    ASSERT_TRUE(wait(*server, [](const MissionState& s) {
      return s.agents.count(3) == 1 && s.agents.at(3).status && s.frontiers.size() == 4 &&
             s.viewpoints.size() == 1 && s.topo_nodes.size() == 2 && s.topo_edges.size() == 1;
    }));
    before = server->snapshot();
    SIGHTLINE_EXPECT_OK(server->stop());
  }
  // A partition no agent is in: only the database speaks.
  auto server = start_server(scope_.partition + "-empty");
  const auto after = server->snapshot();
  ASSERT_EQ(after->agents.size(), before->agents.size());
  const AgentState& a0 = before->agents.at(3);
  const AgentState& a1 = after->agents.at(3);
  EXPECT_EQ(a1.kind, a0.kind);
  ASSERT_TRUE(a1.status.has_value());
  EXPECT_EQ(a1.status->mode, a0.status->mode);
  EXPECT_EQ(a1.status->link, a0.status->link);
  EXPECT_TRUE(a1.status->position.isApprox(a0.status->position));
  EXPECT_EQ(a1.status->goal.has_value(), a0.status->goal.has_value());
  EXPECT_FALSE(a1.reachable);  // until it speaks again
  ASSERT_EQ(after->frontiers.size(), before->frontiers.size());
  for (const auto& [key, f] : before->frontiers) {
    const auto it = after->frontiers.find(key);
    ASSERT_NE(it, after->frontiers.end());
    EXPECT_EQ(it->second.version, f.version);
    EXPECT_TRUE(it->second.gaussian.mean.isApprox(f.gaussian.mean));
    EXPECT_TRUE(it->second.gaussian.covariance.isApprox(f.gaussian.covariance));
    EXPECT_EQ(it->second.observer.has_value(), f.observer.has_value());
    EXPECT_DOUBLE_EQ(it->second.reward, f.reward);
  }
  ASSERT_EQ(after->viewpoints.size(), 1u);
  const auto& v0 = *before->viewpoints.begin()->second;
  const auto& v1 = *after->viewpoints.begin()->second;
  EXPECT_EQ(v1.anchor, v0.anchor);
  ASSERT_EQ(v1.mesh.vertices.size(), v0.mesh.vertices.size());
  EXPECT_EQ(v1.mesh.triangles, v0.mesh.triangles);
  for (std::size_t i = 0; i < v0.mesh.vertices.size(); ++i) {
    EXPECT_LT((v1.mesh.vertices[i] - v0.mesh.vertices[i]).norm(), 1e-4);  // float32 on the wire
  }
  ASSERT_EQ(after->topo_nodes.size(), 2u);
  for (const auto& [key, n] : before->topo_nodes) {
    EXPECT_TRUE(after->topo_nodes.at(key).position.isApprox(n.position));
  }
  ASSERT_EQ(after->topo_edges.size(), 1u);
  EXPECT_NEAR(after->topo_edges.begin()->second.length_m, 2.0, 1e-9);
}

TEST_F(Ingest, MalformedSamplesAreRejectedAndCounted) {
  auto server = start_server();
  auto topic = must(api::Topic<api::msg::FrontierSummary>::create(*agent_));
  auto raw = must(api::Writer<api::msg::FrontierSummary>::create(*agent_, topic));
  auto nan = api::to_msg(frontier(5, 1));
  nan.mean[0] = std::nan("");
  auto asymmetric = api::to_msg(frontier(5, 2));
  asymmetric.covariance[2] = 5.0;
  auto non_psd = api::to_msg(frontier(5, 3));
  non_psd.covariance[0] = -1.0;
  SIGHTLINE_EXPECT_OK(raw.write(nan));
  SIGHTLINE_EXPECT_OK(raw.write(asymmetric));
  SIGHTLINE_EXPECT_OK(raw.write(non_psd));
  auto status_topic = must(api::Topic<api::msg::AgentStatus>::create(*agent_));
  auto raw_status = must(api::Writer<api::msg::AgentStatus>::create(*agent_, status_topic));
  auto bad_status = api::to_msg(api::testing::example_status(5));
  bad_status.mode = 99;
  SIGHTLINE_EXPECT_OK(raw_status.write(bad_status));
  SIGHTLINE_EXPECT_OK(raw.write(api::to_msg(frontier(5, 4))));  // and one good one

  ASSERT_TRUE(wait(*server, [](const MissionState& s) { return s.frontiers.size() == 1; }));
  // The good one was written last, so the bad ones have been taken too.
  const IngestStats stats = server->stats();
  std::uint64_t frontier_rejects = 0, status_rejects = 0;
  for (const auto& t : stats.topics) {
    if (t.topic == api::topic_names::kFrontiers) frontier_rejects = t.rejected;
    if (t.topic == api::topic_names::kAgentStatus) status_rejects = t.rejected;
  }
  EXPECT_EQ(frontier_rejects, 3u);
  const auto snap = server->snapshot();
  EXPECT_EQ(snap->frontiers.count({5, 4}), 1u);
  SIGHTLINE_EXPECT_OK(server->stop());
  // The status topic is independent of the frontier one: its reject may
  // arrive in any order, so only an upper bound holds before stop() drained.
  EXPECT_LE(status_rejects, 1u);
  const IngestStats final_stats = server->stats();
  for (const auto& t : final_stats.topics) {
    if (t.topic == api::topic_names::kAgentStatus) {
      EXPECT_EQ(t.rejected, 1u);
      EXPECT_EQ(t.accepted, 0u);
    }
  }
  auto store = reopen();
  auto m = store->load_mission();
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(m->frontiers.size(), 1u);
  EXPECT_EQ(m->frontiers[0].summary.uid, 4u);
  for (const auto& a : m->agents) EXPECT_EQ(a.kind, storage::AgentKind::kUnknown);
}

}  // namespace
}  // namespace sightline::server
