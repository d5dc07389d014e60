// MissionFolder and the state's round trip through storage records, without
// DDS (and but for the events' test, without a database): the rules the
// ingest applies to every sample.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "../api/examples.h"
#include "sightline/server/mission_state.h"
#include "sightline/storage/mission_store.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

core::FrontierSummary frontier(std::uint64_t uid, std::uint32_t version) {
  core::FrontierSummary f = api::testing::example_frontier(3, uid);
  f.version = version;
  return f;
}

// A mission database in a fresh directory (null, with a failure, if it
// cannot be opened).
std::unique_ptr<storage::MissionStore> fresh_store() {
  auto store = storage::open_mission_store(sightline::test::fresh_test_dir("sightline_folder_") /
                                           "mission.db");
  EXPECT_TRUE(store.ok()) << store.error().message;
  return store ? std::move(*store) : nullptr;
}

TEST(MissionFolder, OnlyANewerFrontierVersionChangesTheStateAndTheBatch) {
  MissionFolder folder;
  storage::WriteBatch batch;
  folder.on_frontier(frontier(1, 2), batch);
  EXPECT_EQ(batch.size(), 1u);
  folder.on_frontier(frontier(1, 2), batch);  // a resend
  folder.on_frontier(frontier(1, 1), batch);  // a late sample
  EXPECT_EQ(batch.size(), 1u);
  EXPECT_EQ(folder.stats().stale_frontiers, 2u);
  folder.on_frontier(frontier(1, 3), batch);
  EXPECT_EQ(batch.size(), 2u);
  EXPECT_EQ(folder.state().frontiers.at({3, 1}).version, 3u);
  // Data before status makes a placeholder agent.
  ASSERT_EQ(folder.state().agents.count(3), 1u);
  EXPECT_EQ(folder.state().agents.at(3).kind, storage::AgentKind::kUnknown);
  EXPECT_FALSE(folder.state().agents.at(3).status.has_value());
}

TEST(MissionFolder, RemovalErasesAndIsStored) {
  MissionFolder folder;
  storage::WriteBatch batch;
  folder.on_frontier(frontier(1, 1), batch);
  const auto revision = folder.state().revision;
  folder.on_frontier_removed({3, 1}, 100.0, batch);
  EXPECT_TRUE(folder.state().frontiers.empty());
  EXPECT_EQ(batch.size(), 2u);
  EXPECT_GT(folder.state().revision, revision);
}

TEST(MissionFolder, StatusMakesTheAgentReachableAndNoWritersMarksItUnreachable) {
  MissionFolder folder;
  storage::WriteBatch batch;
  folder.on_status(api::testing::example_status(2), 50.0, batch);
  const AgentState& a = folder.state().agents.at(2);
  EXPECT_TRUE(a.reachable);
  EXPECT_EQ(a.last_heard_s, 50.0);
  folder.on_agent_unreachable(2, 60.0, batch);
  EXPECT_FALSE(folder.state().agents.at(2).reachable);
  EXPECT_TRUE(folder.state().agents.at(2).status.has_value());  // kept
}

// The timeline's events from statuses: joining, and then only changes of the
// link, the mode and the explore-sync phase (a repeated status adds none).
TEST(MissionFolder, StatusChangesAreEvents) {
  auto store = fresh_store();
  ASSERT_TRUE(store);
  MissionFolder folder;
  storage::WriteBatch batch;
  api::AgentStatus s = api::testing::example_status(2);  // explore-sync, returning, link up
  folder.on_status(s, 50.0, batch);
  folder.on_status(s, 51.0, batch);  // nothing new
  s.sync_phase = api::SyncPhase::kSyncing;
  folder.on_status(s, 52.0, batch);
  s.link = api::LinkState::kDown;
  s.mode = api::AgentMode::kExplore;
  s.sync_phase = api::SyncPhase::kExploring;
  folder.on_status(s, 53.0, batch);
  ASSERT_TRUE(store->write(std::move(batch)).ok());
  ASSERT_TRUE(store->flush().ok());
  auto page = store->list_events();
  ASSERT_TRUE(page.ok()) << page.error().message;
  std::vector<std::string> messages;
  for (const auto& e : page->events) {
    messages.push_back(e.message);
    EXPECT_EQ(e.source, "agent/2");
  }
  EXPECT_EQ(messages, (std::vector<std::string>{"agent joined", "explore-sync: syncing",
                                                "link down", "mode explore_sync -> explore"}));
  ASSERT_EQ(page->events.size(), 4u);
  EXPECT_EQ(page->events[2].severity, storage::Severity::kWarning);  // the link lost
  EXPECT_EQ(page->events[3].severity, storage::Severity::kInfo);
}

TEST(MissionFolder, ACorrectionKeepsThePoseStampAndMarksItCorrected) {
  MissionFolder folder;
  storage::WriteBatch batch;
  api::TrajectorySample sample;
  sample.agent = 2;
  sample.pose.id = 9;
  sample.pose.time_s = 4.5;
  folder.on_trajectory(sample, batch);
  api::PoseCorrection c;
  c.agent = 2;
  c.correction.id = 9;
  c.correction.pose.translation() = core::Vec3(1, 2, 3);
  c.stamp_s = 60.0;
  folder.on_pose_correction(c, batch);
  const auto& latest = folder.state().agents.at(2).latest_pose;
  ASSERT_TRUE(latest.has_value());
  EXPECT_DOUBLE_EQ(latest->time_s, 4.5);
  EXPECT_TRUE(latest->pose.translation().isApprox(core::Vec3(1, 2, 3)));
  EXPECT_EQ(batch.size(), 2u);
  // The raw estimate arriving late (best-effort, read before corrections in
  // a round) does not undo the correction.
  folder.on_trajectory(sample, batch);
  EXPECT_EQ(folder.stats().stale_poses, 1u);
  EXPECT_EQ(batch.size(), 2u);
  EXPECT_TRUE(
      folder.state().agents.at(2).latest_pose->pose.translation().isApprox(core::Vec3(1, 2, 3)));
  // Nor after a restart of the server, which remembers the stored flag.
  MissionFolder reloaded;
  storage::PoseRecord stored;
  stored.agent = 2;
  stored.id = 9;
  stored.corrected = true;
  reloaded.remember_pose_stamps({stored});
  storage::WriteBatch later;
  reloaded.on_trajectory(sample, later);
  EXPECT_EQ(later.size(), 0u);
  EXPECT_EQ(reloaded.stats().stale_poses, 1u);
}

// Issue 5, agent restart identity: a later boot's status retires the agent's
// live frontiers of earlier boots (removed and stored as removed, with an
// event); a frontier or status of an earlier boot arriving afterwards is
// dropped; other agents' frontiers and the agent's map are untouched.
TEST(MissionFolder, ALaterBootRetiresTheEarlierBootsFrontiers) {
  auto store = fresh_store();
  ASSERT_TRUE(store);
  MissionFolder folder;
  storage::WriteBatch batch;
  api::AgentStatus s = api::testing::example_status(3);
  s.boot = 0;
  folder.on_status(s, 10.0, batch);
  folder.on_frontier(frontier(1, 4), batch);  // boot 0's uids 1 and 2
  folder.on_frontier(frontier(2, 1), batch);
  core::FrontierSummary other = frontier(1, 1);
  other.owner = 5;
  folder.on_frontier(other, batch);
  api::TopoNode node;
  node.agent = 3;
  node.node_id = 0;
  folder.on_topo_node(node, batch);

  s.boot = 1;  // the process restarted
  folder.on_status(s, 20.0, batch);
  const std::uint64_t first_of_boot1 = core::boot_id_base(1) + 1;
  folder.on_frontier(frontier(first_of_boot1, 1), batch);
  EXPECT_EQ(folder.stats().retired_frontiers, 2u);
  EXPECT_EQ(folder.state().agents.at(3).boot, 1u);
  EXPECT_EQ(folder.state().frontiers.count({3, 1}), 0u);
  EXPECT_EQ(folder.state().frontiers.count({3, 2}), 0u);
  EXPECT_EQ(folder.state().frontiers.count({3, first_of_boot1}), 1u);
  EXPECT_EQ(folder.state().frontiers.count({5, 1}), 1u);   // another agent's
  EXPECT_EQ(folder.state().topo_nodes.count({3, 0}), 1u);  // the map stays
  folder.on_frontier(frontier(2, 2), batch);               // boot 0, late
  s.boot = 0;
  folder.on_status(s, 21.0, batch);  // boot 0, late
  EXPECT_EQ(folder.stats().stale_boot, 2u);
  EXPECT_EQ(folder.state().frontiers.count({3, 2}), 0u);
  EXPECT_EQ(folder.state().agents.at(3).status->boot, 1u);

  ASSERT_TRUE(store->write(std::move(batch)).ok());
  ASSERT_TRUE(store->flush().ok());
  auto snap = store->load_mission();
  ASSERT_TRUE(snap.ok()) << snap.error().message;
  const MissionState reloaded = state_from_snapshot(*snap);
  EXPECT_EQ(reloaded.agents.at(3).boot, 1u);
  EXPECT_EQ(reloaded.frontiers.count({3, 1}), 0u);
  EXPECT_EQ(reloaded.frontiers.count({3, first_of_boot1}), 1u);
  auto page = store->list_events();
  ASSERT_TRUE(page.ok()) << page.error().message;
  std::vector<std::string> messages;
  for (const auto& e : page->events) messages.push_back(e.message);
  EXPECT_EQ(messages,
            (std::vector<std::string>{"agent joined",
                                      "agent restarted: boot 0 -> 1, 2 frontiers of earlier "
                                      "boots retired"}));
}

TEST(MissionState, StatusJsonRoundTrips) {
  api::AgentStatus s = api::testing::example_status(4);
  s.boot = 3;
  s.goal = core::Vec3(1, 2, 3);
  s.goal_frontier = core::FrontierKey{4, 99};
  const auto back = decode_status_json(encode_status_json(s), 4);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->kind, s.kind);
  EXPECT_EQ(back->mode, s.mode);
  EXPECT_EQ(back->sync_phase, s.sync_phase);
  EXPECT_EQ(back->link, s.link);
  EXPECT_TRUE(back->position.isApprox(s.position));
  EXPECT_DOUBLE_EQ(back->yaw_rad, s.yaw_rad);
  EXPECT_DOUBLE_EQ(back->distance_m, s.distance_m);
  ASSERT_TRUE(back->goal.has_value());
  EXPECT_TRUE(back->goal->isApprox(*s.goal));
  ASSERT_TRUE(back->goal_frontier.has_value());
  EXPECT_EQ(back->goal_frontier->uid, 99u);
  EXPECT_EQ(back->mission_area, s.mission_area);
  EXPECT_EQ(back->boot, 3u);
  // A row from before boots existed reads as boot 0; a bad boot is refused.
  const std::string row = encode_status_json(s);
  auto without_boot = nlohmann::json::parse(row);
  without_boot.erase("boot");
  EXPECT_EQ(decode_status_json(without_boot.dump(), 4)->boot, 0u);
  for (const char* bad : {"-1", "4096", "1.5", "\"2\""}) {
    auto j = nlohmann::json::parse(row);
    j["boot"] = nlohmann::json::parse(bad);
    EXPECT_FALSE(decode_status_json(j.dump(), 4).has_value()) << bad;
  }
  s.mission_area.reset();
  EXPECT_FALSE(decode_status_json(encode_status_json(s), 4)->mission_area.has_value());
  EXPECT_FALSE(decode_status_json("{}", 4).has_value());  // a placeholder's
  EXPECT_FALSE(decode_status_json("not json", 4).has_value());
}

TEST(MissionState, SnapshotRebuildsNodesEdgesAndLatestPose) {
  storage::MissionSnapshot snap;
  snap.agents.push_back({7, storage::AgentKind::kUav, "uav-7", "{}", std::nullopt});
  storage::PoseRecord p;
  p.agent = 7;
  for (core::PoseId id : {1u, 2u, 3u}) {
    p.id = id;
    p.stamp_s = static_cast<double>(id);
    p.position = core::Vec3(static_cast<double>(id), 0, 1);
    snap.poses.push_back(p);
  }
  storage::TopoNodeRecord n;
  n.agent = 7;
  n.id = 0;
  snap.topo_nodes.push_back(n);
  n.id = 1;
  n.position = core::Vec3(3, 4, 0);
  snap.topo_nodes.push_back(n);
  snap.topo_edges.push_back({{7, 0, 7, 1}, core::TopoEdgeKind::kDetected});
  const MissionState st = state_from_snapshot(snap);
  ASSERT_EQ(st.agents.count(7), 1u);
  EXPECT_EQ(st.agents.at(7).kind, storage::AgentKind::kUav);
  EXPECT_FALSE(st.agents.at(7).reachable);
  ASSERT_TRUE(st.agents.at(7).latest_pose.has_value());
  EXPECT_EQ(st.agents.at(7).latest_pose->id, 3u);
  ASSERT_EQ(st.topo_edges.size(), 1u);
  EXPECT_EQ(st.topo_edges.begin()->second.kind, api::TopoEdgeKind::kTraversable);
  EXPECT_DOUBLE_EQ(st.topo_edges.begin()->second.length_m, 5.0);
}

}  // namespace
}  // namespace sightline::server
