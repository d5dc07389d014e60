// MissionStore through a real SQLite file: round trips of every record kind,
// reload after reopening, frontier history, the command lifecycle, event
// paging and the write queue's limits.

#include "sightline/storage/mission_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <thread>

#include "storage_test_support.h"

namespace sightline::storage {
namespace {

using testing::expect_same;
using testing::expect_same_lists;
using testing::make_agent;
using testing::make_event;
using testing::make_frontier;
using testing::make_pose;
using testing::make_viewpoint;
using testing::StorageTest;

class MissionStoreTest : public StorageTest {};

// Fills a store with some of every kind and returns what was written.
MissionSnapshot fill(MissionStore& store) {
  MissionSnapshot expected;
  WriteBatch batch;
  for (core::AgentId id : {1U, 2U}) {
    AgentRecord a = make_agent(id, id == 1 ? AgentKind::kUgv : AgentKind::kUav);
    EXPECT_TRUE(batch.upsert_agent(a).ok());
    expected.agents.push_back(a);
  }
  for (core::AgentId agent : {1U, 2U}) {
    for (core::PoseId id = 0; id < 20; ++id) {
      PoseRecord p = make_pose(agent, id);
      EXPECT_TRUE(batch.upsert_pose(p).ok());
      expected.poses.push_back(p);
    }
  }
  for (ViewpointId id : {3U, 4U}) {
    ViewpointRecord v = make_viewpoint(1, id, 50 * id);
    EXPECT_TRUE(batch.upsert_viewpoint(v).ok());
    expected.viewpoints.push_back(v);
  }
  ViewpointRecord empty = make_viewpoint(2, 9, 0);  // an empty mesh is a mesh
  EXPECT_TRUE(batch.upsert_viewpoint(empty).ok());
  expected.viewpoints.push_back(empty);
  for (core::TopoNodeId id = 0; id < 5; ++id) {
    TopoNodeRecord n;
    n.agent = 1;
    n.id = id;
    n.kind = id == 4 ? core::TopoNodeKind::kFrontier : core::TopoNodeKind::kTrajectory;
    n.pose = 10 * id;
    n.stamp_s = 3.0 * id;
    n.position = core::Vec3(3.0 * id, 0.1, 0.0);
    if (id == 4) n.frontier = core::FrontierKey{2, 77};
    EXPECT_TRUE(batch.upsert_topo_node(n).ok());
    expected.topo_nodes.push_back(n);
  }
  for (core::TopoNodeId id = 0; id + 1 < 5; ++id) {
    TopoEdgeRecord e{{1, id, 1, id + 1},
                     id == 3 ? core::TopoEdgeKind::kFrontier : core::TopoEdgeKind::kTrajectory};
    EXPECT_TRUE(batch.upsert_topo_edge(e).ok());
    expected.topo_edges.push_back(e);
  }
  TopoEdgeRecord link{{1, 2, 2, 0}, core::TopoEdgeKind::kAgentLink};  // to a teammate's node
  EXPECT_TRUE(batch.upsert_topo_edge(link).ok());
  expected.topo_edges.insert(expected.topo_edges.begin() + 3, link);  // key order
  for (std::uint64_t uid = 1; uid <= 3; ++uid) {
    const auto f = make_frontier(2, uid, 1, uid != 2);
    EXPECT_TRUE(batch.upsert_frontier(f).ok());
    expected.frontiers.push_back(FrontierRecord{f, FrontierState::kAlive, std::nullopt});
  }
  EXPECT_TRUE(store.write(std::move(batch)).ok());
  EXPECT_TRUE(store.flush().ok());
  return expected;
}

TEST_F(MissionStoreTest, EveryRecordKindRoundTripsExactly) {
  auto store = open_store();
  ASSERT_TRUE(store);
  const MissionSnapshot expected = fill(*store);

  auto agents = store->load_agents();
  SL_ASSERT_OK(agents);
  expect_same_lists(*agents, expected.agents);
  auto poses = store->load_poses();
  SL_ASSERT_OK(poses);
  expect_same_lists(*poses, expected.poses);
  auto viewpoints = store->load_viewpoints();
  SL_ASSERT_OK(viewpoints);
  expect_same_lists(*viewpoints, expected.viewpoints);
  auto nodes = store->load_topo_nodes();
  SL_ASSERT_OK(nodes);
  expect_same_lists(*nodes, expected.topo_nodes);
  auto edges = store->load_topo_edges();
  SL_ASSERT_OK(edges);
  expect_same_lists(*edges, expected.topo_edges);
  auto frontiers = store->load_frontiers();
  SL_ASSERT_OK(frontiers);
  expect_same_lists(*frontiers, expected.frontiers);
  SL_ASSERT_OK(store->check_integrity());
}

TEST_F(MissionStoreTest, ReopenedStoreLoadsTheIdenticalMission) {
  MissionSnapshot before;
  {
    StoreOptions options;
    options.mission_name = "garage run 3";
    auto store = open_store(options);
    ASSERT_TRUE(store);
    fill(*store);
    auto command = store->create_command({1, "goto", R"({"point":[1,2,0]})", 50.0});
    SL_ASSERT_OK(command);
    SL_ASSERT_OK(store->transition_command(command->id, CommandState::kSent, 50.5));
    SL_ASSERT_OK(store->set_server_token_hash("sha256:abc"));
    WriteBatch events;
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(events.append_event(make_event(i)).ok());
    SL_ASSERT_OK(store->write(std::move(events)));
    SL_ASSERT_OK(store->flush());
    auto snapshot = store->load_mission();
    SL_ASSERT_OK(snapshot);
    before = std::move(*snapshot);
    SL_ASSERT_OK(store->close());
  }
  EXPECT_EQ(before.meta.mission_name, "garage run 3");
  EXPECT_EQ(before.meta.mission_id.size(), 32U);
  EXPECT_EQ(before.meta.schema_version, kSchemaVersion);
  EXPECT_EQ(before.meta.server_token_hash, "sha256:abc");
  EXPECT_EQ(before.commands.size(), 1U);
  EXPECT_EQ(before.last_event_id, 5);

  StoreOptions other;
  other.mission_name = "ignored on reopen";
  auto store = open_store(other);
  ASSERT_TRUE(store);
  auto after = store->load_mission();
  SL_ASSERT_OK(after);
  expect_same(*after, before);
}

TEST_F(MissionStoreTest, UpsertReplacesAndRemoveDeletes) {
  auto store = open_store();
  ASSERT_TRUE(store);
  fill(*store);
  WriteBatch batch;
  PoseRecord corrected = make_pose(1, 5);
  corrected.position.x() += 0.25;
  corrected.corrected = true;
  ASSERT_TRUE(batch.upsert_pose(corrected).ok());
  ASSERT_TRUE(batch.remove_pose(1, 6).ok());
  ASSERT_TRUE(batch.remove_viewpoint(1, 3).ok());
  ASSERT_TRUE(batch.remove_topo_node(1, 0).ok());
  ASSERT_TRUE(batch.remove_topo_edge({1, 0, 1, 1}).ok());
  ASSERT_TRUE(batch.upsert_topo_edge({{1, 1, 1, 2}, core::TopoEdgeKind::kDetected}).ok());
  AgentRecord renamed = make_agent(2, AgentKind::kUav);
  renamed.name = "uav two";
  renamed.status_json = R"({"mode":"return_home"})";
  ASSERT_TRUE(batch.upsert_agent(renamed).ok());
  ASSERT_TRUE(batch.remove_pose(9, 9).ok());  // absent: ignored
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->flush());

  auto poses = store->load_poses();
  SL_ASSERT_OK(poses);
  EXPECT_EQ(poses->size(), 39U);
  expect_same((*poses)[5], corrected);
  EXPECT_EQ((*poses)[6].id, 7U);
  auto viewpoints = store->load_viewpoints();
  SL_ASSERT_OK(viewpoints);
  ASSERT_EQ(viewpoints->size(), 2U);
  EXPECT_EQ((*viewpoints)[0].id, 4U);
  auto nodes = store->load_topo_nodes();
  SL_ASSERT_OK(nodes);
  EXPECT_EQ(nodes->size(), 4U);
  auto edges = store->load_topo_edges();
  SL_ASSERT_OK(edges);
  ASSERT_EQ(edges->size(), 4U);
  EXPECT_EQ((*edges)[0].key.from, 1U);
  EXPECT_EQ((*edges)[0].kind, core::TopoEdgeKind::kDetected);
  auto agents = store->load_agents();
  SL_ASSERT_OK(agents);
  expect_same((*agents)[1], renamed);
}

TEST_F(MissionStoreTest, DataBeforeStatusCreatesAPlaceholderAgent) {
  auto store = open_store();
  ASSERT_TRUE(store);
  WriteBatch batch;
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(7, 1, 1)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->flush());
  auto agents = store->load_agents();
  SL_ASSERT_OK(agents);
  ASSERT_EQ(agents->size(), 1U);
  EXPECT_EQ((*agents)[0].id, 7U);
  EXPECT_EQ((*agents)[0].kind, AgentKind::kUnknown);
  EXPECT_FALSE((*agents)[0].last_heard_s.has_value());

  // The status arriving later fills the row in.
  WriteBatch status;
  ASSERT_TRUE(status.upsert_agent(make_agent(7, AgentKind::kUgv)).ok());
  SL_ASSERT_OK(store->write(std::move(status)));
  SL_ASSERT_OK(store->flush());
  agents = store->load_agents();
  SL_ASSERT_OK(agents);
  expect_same((*agents)[0], make_agent(7, AgentKind::kUgv));
}

TEST_F(MissionStoreTest, FrontierVersionsHistoryAndRemoval) {
  auto store = open_store();
  ASSERT_TRUE(store);
  WriteBatch batch;
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 10, 1)).ok());
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 10, 2)).ok());
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 10, 3, false)).ok());
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 10, 3, false)).ok());  // duplicate
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 10, 2)).ok());         // late, stale
  ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, 11, 1)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->flush());

  auto current = store->load_frontiers();
  SL_ASSERT_OK(current);
  ASSERT_EQ(current->size(), 2U);
  expect_same((*current)[0].summary, make_frontier(1, 10, 3, false));

  WriteBatch removal;
  ASSERT_TRUE(removal.remove_frontier(1, 10, 99.5).ok());
  ASSERT_TRUE(removal.remove_frontier(1, 10, 100.0).ok());             // already removed: no-op
  ASSERT_TRUE(removal.remove_frontier(1, 12, 100.0).ok());             // absent: no-op
  ASSERT_TRUE(removal.upsert_frontier(make_frontier(1, 10, 3)).ok());  // late duplicate
  SL_ASSERT_OK(store->write(std::move(removal)));
  SL_ASSERT_OK(store->flush());

  current = store->load_frontiers();
  SL_ASSERT_OK(current);
  ASSERT_EQ(current->size(), 1U);
  EXPECT_EQ((*current)[0].summary.uid, 11U);
  auto all = store->load_frontiers(/*include_removed=*/true);
  SL_ASSERT_OK(all);
  ASSERT_EQ(all->size(), 2U);
  EXPECT_EQ((*all)[0].state, FrontierState::kRemoved);
  EXPECT_EQ((*all)[0].removed_s, 99.5);
  expect_same((*all)[0].summary, make_frontier(1, 10, 3, false));

  auto history = store->frontier_history(1, 10);
  SL_ASSERT_OK(history);
  ASSERT_EQ(history->size(), 4U);
  for (std::uint32_t v = 1; v <= 3; ++v) {
    EXPECT_EQ((*history)[v - 1].summary.version, v);
    EXPECT_EQ((*history)[v - 1].state, FrontierState::kAlive);
  }
  expect_same((*history)[1].summary, make_frontier(1, 10, 2));
  EXPECT_EQ((*history)[3].state, FrontierState::kRemoved);
  EXPECT_EQ((*history)[3].summary.version, 3U);
  EXPECT_EQ((*history)[3].removed_s, 99.5);

  // A newer version brings it back.
  WriteBatch revival;
  ASSERT_TRUE(revival.upsert_frontier(make_frontier(1, 10, 4)).ok());
  SL_ASSERT_OK(store->write(std::move(revival)));
  SL_ASSERT_OK(store->flush());
  current = store->load_frontiers();
  SL_ASSERT_OK(current);
  ASSERT_EQ(current->size(), 2U);
  EXPECT_EQ((*current)[0].summary.version, 4U);
  EXPECT_FALSE((*current)[0].removed_s.has_value());
}

TEST_F(MissionStoreTest, CommandLifecycleRecordsEveryTransition) {
  auto store = open_store();
  ASSERT_TRUE(store);
  WriteBatch batch;
  ASSERT_TRUE(batch.upsert_agent(make_agent(3, AgentKind::kUgv)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));

  // Queued behind the agent's row, so the agent exists by then.
  auto created = store->create_command({3, "explore_sync", R"({"duration_s":180})", 10.0});
  SL_ASSERT_OK(created);
  EXPECT_EQ(created->state, CommandState::kCreated);
  EXPECT_EQ(created->created_s, 10.0);
  EXPECT_EQ(created->updated_s, 10.0);
  const CommandId id = created->id;

  SL_ASSERT_OK(store->transition_command(id, CommandState::kSent, 10.5));
  SL_ASSERT_OK(store->transition_command(id, CommandState::kAccepted, 11.0));
  auto done = store->transition_command(id, CommandState::kCompleted, 200.0, "synced");
  SL_ASSERT_OK(done);
  EXPECT_EQ(done->state, CommandState::kCompleted);
  EXPECT_EQ(done->sent_s, 10.5);
  EXPECT_EQ(done->accepted_s, 11.0);
  EXPECT_EQ(done->completed_s, 200.0);
  EXPECT_FALSE(done->rejected_s.has_value());
  EXPECT_FALSE(done->failed_s.has_value());
  EXPECT_EQ(done->reason, "synced");
  EXPECT_EQ(done->updated_s, 200.0);

  // Terminal: nothing moves it, and the refusal changes nothing.
  auto again = store->transition_command(id, CommandState::kFailed, 201.0);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, ErrorCode::kIllegalTransition);
  auto stored = store->get_command(id);
  SL_ASSERT_OK(stored);
  expect_same(*stored, *done);

  auto history = store->command_history(id);
  SL_ASSERT_OK(history);
  ASSERT_EQ(history->size(), 4U);
  EXPECT_FALSE((*history)[0].from.has_value());
  EXPECT_EQ((*history)[0].to, CommandState::kCreated);
  EXPECT_EQ((*history)[1].from, CommandState::kCreated);
  EXPECT_EQ((*history)[1].to, CommandState::kSent);
  EXPECT_EQ((*history)[3].to, CommandState::kCompleted);
  EXPECT_EQ((*history)[3].reason, "synced");
  EXPECT_EQ((*history)[3].stamp_s, 200.0);

  // A rejection, and illegal moves from created.
  auto second = store->create_command({3, "goto", R"({"frontier":[2,77]})", 20.0});
  SL_ASSERT_OK(second);
  EXPECT_GT(second->id, id);
  for (CommandState to : {CommandState::kAccepted, CommandState::kCompleted,
                          CommandState::kRejected, CommandState::kCreated}) {
    auto illegal = store->transition_command(second->id, to, 21.0);
    ASSERT_FALSE(illegal.ok()) << to_string(to);
    EXPECT_EQ(illegal.error().code, ErrorCode::kIllegalTransition);
  }
  SL_ASSERT_OK(store->transition_command(second->id, CommandState::kSent, 21.0));
  auto rejected = store->transition_command(second->id, CommandState::kRejected, 21.5, "no path");
  SL_ASSERT_OK(rejected);
  EXPECT_EQ(rejected->rejected_s, 21.5);

  auto active = store->create_command({3, "stop", "{}", 30.0});
  SL_ASSERT_OK(active);
  auto all = store->list_commands();
  SL_ASSERT_OK(all);
  EXPECT_EQ(all->size(), 3U);
  CommandQuery active_only;
  active_only.active_only = true;
  auto open = store->list_commands(active_only);
  SL_ASSERT_OK(open);
  ASSERT_EQ(open->size(), 1U);
  EXPECT_EQ((*open)[0].id, active->id);
  CommandQuery paged;
  paged.after_id = id;
  paged.limit = 1;
  auto page = store->list_commands(paged);
  SL_ASSERT_OK(page);
  ASSERT_EQ(page->size(), 1U);
  EXPECT_EQ((*page)[0].id, second->id);
  CommandQuery other_agent;
  other_agent.agent = 4;
  auto none = store->list_commands(other_agent);
  SL_ASSERT_OK(none);
  EXPECT_TRUE(none->empty());
}

TEST_F(MissionStoreTest, CommandErrorsAreValues) {
  auto store = open_store();
  ASSERT_TRUE(store);
  auto unknown_agent = store->create_command({5, "stop", "{}", 1.0});
  ASSERT_FALSE(unknown_agent.ok());
  EXPECT_EQ(unknown_agent.error().code, ErrorCode::kNotFound);
  auto unknown_command = store->transition_command(12345, CommandState::kSent, 1.0);
  ASSERT_FALSE(unknown_command.ok());
  EXPECT_EQ(unknown_command.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(store->get_command(12345).error().code, ErrorCode::kNotFound);
  EXPECT_EQ(store->command_history(12345).error().code, ErrorCode::kNotFound);

  WriteBatch batch;
  ASSERT_TRUE(batch.upsert_agent(make_agent(5, AgentKind::kUav)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  EXPECT_EQ(store->create_command({5, "Go To", "{}", 1.0}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(store->create_command({5, "goto", "{not json", 1.0}).error().code,
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(store->create_command({5, "goto", "{}", std::nan("")}).error().code,
            ErrorCode::kNonFinite);
  // The refusals did not stop the store.
  SL_ASSERT_OK(store->create_command({5, "goto", "{}", 1.0}));
}

TEST_F(MissionStoreTest, EventsPageBothWaysAndFilterBySeverity) {
  auto store = open_store();
  ASSERT_TRUE(store);
  WriteBatch batch;
  for (int i = 1; i <= 25; ++i) {
    ASSERT_TRUE(
        batch.append_event(make_event(i, i % 5 == 0 ? Severity::kWarning : Severity::kInfo)).ok());
  }
  SL_ASSERT_OK(store->write(std::move(batch)));
  SL_ASSERT_OK(store->flush());

  std::vector<EventRecord> seen;
  EventQuery query;
  query.limit = 10;
  for (int pages = 0; pages < 10; ++pages) {
    auto page = store->list_events(query);
    SL_ASSERT_OK(page);
    seen.insert(seen.end(), page->events.begin(), page->events.end());
    if (!page->next_cursor) break;
    query.cursor = *page->next_cursor;
  }
  ASSERT_EQ(seen.size(), 25U);
  for (int i = 0; i < 25; ++i) {
    EventRecord expected =
        make_event(i + 1, (i + 1) % 5 == 0 ? Severity::kWarning : Severity::kInfo);
    expected.id = i + 1;
    expect_same(seen[static_cast<std::size_t>(i)], expected);
  }

  EventQuery newest;
  newest.order = EventQuery::Order::kNewestFirst;
  newest.limit = 3;
  auto latest = store->list_events(newest);
  SL_ASSERT_OK(latest);
  ASSERT_EQ(latest->events.size(), 3U);
  EXPECT_EQ(latest->events[0].id, 25);
  EXPECT_EQ(latest->events[2].id, 23);
  ASSERT_TRUE(latest->next_cursor.has_value());
  newest.cursor = *latest->next_cursor;
  auto older = store->list_events(newest);
  SL_ASSERT_OK(older);
  EXPECT_EQ(older->events[0].id, 22);

  EventQuery warnings;
  warnings.min_severity = Severity::kWarning;
  warnings.limit = 100;
  auto filtered = store->list_events(warnings);
  SL_ASSERT_OK(filtered);
  ASSERT_EQ(filtered->events.size(), 5U);
  EXPECT_EQ(filtered->events[4].id, 25);
  EXPECT_FALSE(filtered->next_cursor.has_value());

  EventQuery bad;
  bad.limit = 0;
  EXPECT_EQ(store->list_events(bad).error().code, ErrorCode::kInvalidArgument);
}

TEST_F(MissionStoreTest, ManySmallWritesAreGroupedIntoFewTransactions) {
  StoreOptions options;
  options.max_batch_ops = 500;
  auto store = open_store(options);
  ASSERT_TRUE(store);
  constexpr int kWrites = 3000;
  for (int i = 0; i < kWrites; ++i) {
    WriteBatch batch;
    ASSERT_TRUE(batch.upsert_frontier(make_frontier(1, static_cast<std::uint64_t>(i), 1)).ok());
    SL_ASSERT_OK(store->write(std::move(batch)));
  }
  SL_ASSERT_OK(store->flush());
  const StoreStats stats = store->stats();
  EXPECT_EQ(stats.queued_ops, static_cast<std::uint64_t>(kWrites));
  EXPECT_EQ(stats.committed_ops, static_cast<std::uint64_t>(kWrites));
  EXPECT_GE(stats.transactions, static_cast<std::uint64_t>(kWrites / 500));
  EXPECT_LE(stats.transactions, static_cast<std::uint64_t>(kWrites));
  EXPECT_EQ(stats.lost_ops, 0U);
  EXPECT_EQ(stats.queue_ops, 0U);
  auto frontiers = store->load_frontiers();
  SL_ASSERT_OK(frontiers);
  EXPECT_EQ(frontiers->size(), static_cast<std::size_t>(kWrites));
}

TEST_F(MissionStoreTest, BatchLargerThanTheQueueIsRefusedWhole) {
  StoreOptions options;
  options.max_queue_ops = 10;
  auto store = open_store(options);
  ASSERT_TRUE(store);
  WriteBatch batch;
  for (int i = 0; i < 11; ++i) ASSERT_TRUE(batch.append_event(make_event(i)).ok());
  auto refused = store->write(std::move(batch));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kLimitExceeded);
  SL_ASSERT_OK(store->flush());
  auto page = store->list_events();
  SL_ASSERT_OK(page);
  EXPECT_TRUE(page->events.empty());
}

TEST_F(MissionStoreTest, FullQueueGivesQueueFullAfterTheDeadline) {
  // Another connection holds the write lock, so the writer cannot commit and
  // the queue fills up.
  StoreOptions options;
  options.max_queue_ops = 4;
  options.enqueue_timeout_ms = 50;
  options.busy_timeout_ms = 60000;
  auto store = open_store(options);
  ASSERT_TRUE(store);
  sqlite3* blocker = nullptr;
  ASSERT_EQ(sqlite3_open(db_path().c_str(), &blocker), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(blocker, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);

  Status last = Ok{};
  int accepted = 0;
  // The writer takes at most one batch out of the queue before it blocks, so
  // at most 4 + 4 single writes fit; the next one must be refused.
  for (int i = 0; i < 20 && last.ok(); ++i) {
    WriteBatch batch;
    ASSERT_TRUE(batch.append_event(make_event(i)).ok());
    last = store->write(std::move(batch));
    if (last.ok()) ++accepted;
  }
  ASSERT_FALSE(last.ok());
  EXPECT_EQ(last.error().code, ErrorCode::kQueueFull);
  EXPECT_LE(accepted, 8);
  EXPECT_EQ(store->stats().rejected_queue_full, 1U);
  EXPECT_EQ(store->flush(std::chrono::milliseconds(20)).error().code, ErrorCode::kTimeout);

  // Once the lock is released every accepted write is committed.
  ASSERT_EQ(sqlite3_exec(blocker, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_close(blocker), SQLITE_OK);
  SL_ASSERT_OK(store->flush());
  EventQuery all;
  all.limit = 100;
  auto page = store->list_events(all);
  SL_ASSERT_OK(page);
  EXPECT_EQ(page->events.size(), static_cast<std::size_t>(accepted));
}

TEST_F(MissionStoreTest, FailedCommitStopsTheStoreLoudly) {
  // With no busy timeout, a lock held elsewhere makes the commit fail.
  StoreOptions options;
  options.busy_timeout_ms = 0;
  auto store = open_store(options);
  ASSERT_TRUE(store);
  sqlite3* blocker = nullptr;
  ASSERT_EQ(sqlite3_open(db_path().c_str(), &blocker), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(blocker, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  WriteBatch batch;
  ASSERT_TRUE(batch.append_event(make_event(1)).ok());
  SL_ASSERT_OK(store->write(std::move(batch)));
  auto flushed = store->flush();
  ASSERT_FALSE(flushed.ok());
  EXPECT_EQ(flushed.error().code, ErrorCode::kClosed);
  EXPECT_NE(flushed.error().message.find("locked"), std::string::npos) << flushed.error().message;
  EXPECT_EQ(store->stats().lost_ops, 1U);
  WriteBatch more;
  ASSERT_TRUE(more.append_event(make_event(2)).ok());
  EXPECT_EQ(store->write(std::move(more)).error().code, ErrorCode::kClosed);
  EXPECT_EQ(store->create_command({1, "stop", "{}", 1.0}).error().code, ErrorCode::kClosed);
  ASSERT_EQ(sqlite3_exec(blocker, "ROLLBACK", nullptr, nullptr, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_close(blocker), SQLITE_OK);
  EXPECT_EQ(store->close().error().code, ErrorCode::kBusy);
  EXPECT_EQ(store->load_agents().error().code, ErrorCode::kClosed);
}

TEST_F(MissionStoreTest, WritesFromSeveralThreadsAreAllCommitted) {
  auto store = open_store();
  ASSERT_TRUE(store);
  constexpr int kThreads = 4;
  constexpr int kPerThread = 500;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&store, t] {
      for (int i = 0; i < kPerThread; ++i) {
        WriteBatch batch;
        EXPECT_TRUE(batch
                        .upsert_frontier(make_frontier(static_cast<core::AgentId>(t),
                                                       static_cast<std::uint64_t>(i), 1))
                        .ok());
        EXPECT_TRUE(store->write(std::move(batch)).ok());
      }
    });
  }
  // Reads run alongside the writes (a REST handler).
  for (int i = 0; i < 20; ++i) SL_ASSERT_OK(store->load_frontiers());
  for (auto& t : threads) t.join();
  SL_ASSERT_OK(store->flush());
  auto frontiers = store->load_frontiers();
  SL_ASSERT_OK(frontiers);
  EXPECT_EQ(frontiers->size(), static_cast<std::size_t>(kThreads * kPerThread));
}

TEST_F(MissionStoreTest, CloseCommitsWhatIsQueued) {
  {
    auto store = open_store();
    ASSERT_TRUE(store);
    WriteBatch batch;
    for (int i = 0; i < 100; ++i) ASSERT_TRUE(batch.append_event(make_event(i)).ok());
    SL_ASSERT_OK(store->write(std::move(batch)));
    // No flush: the destructor commits.
  }
  auto store = open_store();
  ASSERT_TRUE(store);
  auto snapshot = store->load_mission();
  SL_ASSERT_OK(snapshot);
  EXPECT_EQ(snapshot->last_event_id, 100);
}

}  // namespace
}  // namespace sightline::storage
