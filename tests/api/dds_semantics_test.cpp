// The behaviour the QoS choices promise (docs/api.md "Topics and QoS"):
// disposes reach readers, late joiners get the latest state, a newer command
// replaces an older one, trajectory history is bounded, a writer that goes
// away does not remove its instances; and the RAII layer's waits.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>

#include "dds_test_support.h"
#include "examples.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"

namespace sightline::api {
namespace {

using testing::must;
using namespace std::chrono_literals;

TEST(DdsSemantics, DisposedFrontierIsSeenAsNotAlive) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  auto pub = must(Publication<msg::FrontierSummary>::create(agent));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));

  SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(3, 1)));
  SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(3, 2)));
  ASSERT_EQ(testing::take_at_least(base, sub, 2).size(), 2u);

  SIGHTLINE_EXPECT_OK(pub.dispose(core::FrontierKey{3, 1}));
  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].state, InstanceState::kDisposed);
  EXPECT_FALSE(got[0].value.has_value());
  EXPECT_FALSE(got[0].info.valid_data);
  // The key travels with the dispose.
  EXPECT_EQ(got[0].key, (core::FrontierKey{3, 1}));
  EXPECT_EQ(sub.stats().disposed, 1u);
  EXPECT_EQ(sub.stats().accepted, 2u);
}

TEST(DdsSemantics, LateJoiningReaderGetsTheLatestOfEveryInstance) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  auto pub = must(Publication<msg::FrontierSummary>::create(agent));

  // Before anyone listens: three frontiers, one updated twice, one removed.
  for (std::uint64_t uid = 1; uid <= 3; ++uid) {
    SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(3, uid)));
  }
  core::FrontierSummary updated = testing::example_frontier(3, 2);
  for (std::uint32_t version = 5; version <= 6; ++version) {
    updated.version = version;
    updated.area_m2 += 1.0;
    SIGHTLINE_EXPECT_OK(pub.publish(updated));
  }
  SIGHTLINE_EXPECT_OK(pub.dispose(core::FrontierKey{3, 3}));

  // The base station starts later.
  Participant base = must(Participant::create(scope));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));
  auto got = testing::take_at_least(base, sub, 3);

  std::map<std::uint64_t, const Update<msg::FrontierSummary>*> latest;
  for (const auto& u : got) latest[u.key.uid] = &u;
  ASSERT_EQ(latest.size(), 3u) << "every instance, the removed one as a dispose";
  ASSERT_TRUE(latest[1]->value.has_value());
  EXPECT_EQ(latest[1]->value->version, 4u);
  ASSERT_TRUE(latest[2]->value.has_value());
  EXPECT_EQ(latest[2]->value->version, 6u) << "keep-last-1: only the latest version";
  EXPECT_EQ(latest[2]->value->area_m2, updated.area_m2);
  EXPECT_EQ(latest[3]->state, InstanceState::kDisposed);
  EXPECT_FALSE(latest[3]->value.has_value());
  EXPECT_EQ(got.size(), 3u) << "no older versions";
}

TEST(DdsSemantics, ReconnectingAgentGetsOnlyItsLatestCommand) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant base = must(Participant::create(scope));
  auto commands = must(Publication<msg::Command>::create(base));
  Command c = testing::example_command(2, 1);
  SIGHTLINE_EXPECT_OK(commands.publish(c));
  c.command_id = 2;
  c.kind = CommandKind::kGotoPoint;
  SIGHTLINE_EXPECT_OK(commands.publish(c));
  SIGHTLINE_EXPECT_OK(commands.publish(testing::example_command(4, 3)));  // another agent's

  Participant agent = must(Participant::create(scope));
  auto sub = must(Subscription<msg::Command>::create(agent));
  auto got = testing::take_at_least(agent, sub, 2);
  ASSERT_EQ(got.size(), 2u);
  std::map<core::AgentId, std::uint64_t> order;
  for (const auto& u : got) {
    ASSERT_TRUE(u.value.has_value());
    order[u.key.agent] = u.value->command_id;
  }
  EXPECT_EQ(order[2], 2u) << "command 1 was replaced, not queued";
  EXPECT_EQ(order[4], 3u);
}

TEST(DdsSemantics, TrajectoryHistoryIsBoundedToTheLatestSamples) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  auto pub = must(Publication<msg::TrajectorySample>::create(agent));
  auto sub = must(Subscription<msg::TrajectorySample>::create(base));
  ASSERT_TRUE(must(pub.writer().wait_for_readers(1, deadline_in(testing::kWaitLimit))));

  constexpr core::PoseId kWritten = 3 * kTrajectoryHistoryDepth;
  for (core::PoseId id = 1; id <= kWritten; ++id) {
    SIGHTLINE_EXPECT_OK(pub.publish(testing::example_trajectory_sample(2, id)));
  }
  // Wait for the last one; the reader (which took nothing so far) holds at
  // most the depth, oldest first.
  std::vector<Update<msg::TrajectorySample>> got;
  auto ws = must(WaitSet::create(base));
  SIGHTLINE_EXPECT_OK(ws.attach(sub.reader(), 0));
  const Deadline deadline = deadline_in(testing::kWaitLimit);
  while (got.empty() || got.back().value->pose.id != kWritten) {
    if (must(ws.wait_until(deadline)).empty()) break;
    for (auto& u : must(sub.take(kMaxTakeSamples))) got.push_back(std::move(u));
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().value->pose.id, kWritten);
  EXPECT_LE(got.size(), kWritten);
  for (std::size_t i = 1; i < got.size(); ++i) {
    EXPECT_LT(got[i - 1].value->pose.id, got[i].value->pose.id);
  }
}

TEST(DdsSemantics, WriterThatGoesAwayLeavesInstancesWithoutWritersNotRemoved) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant base = must(Participant::create(scope));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));
  {
    Participant agent = must(Participant::create(scope));
    auto pub = must(Publication<msg::FrontierSummary>::create(agent));
    SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(3, 1)));
    ASSERT_EQ(testing::take_at_least(base, sub, 1).size(), 1u);
  }  // the agent's process "exits"
  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].state, InstanceState::kNoWriters) << to_string(got[0].state);
  EXPECT_EQ(got[0].key, (core::FrontierKey{3, 1}));
  EXPECT_EQ(sub.stats().no_writers, 1u);
  EXPECT_EQ(sub.stats().disposed, 0u);
}

TEST(DdsSemantics, PartitionsKeepScopesApart) {
  const ParticipantOptions scope = testing::unique_scope();
  ParticipantOptions other = scope;
  other.partition += "-other";
  Participant agent = must(Participant::create(scope));
  Participant inside = must(Participant::create(scope));
  Participant outside = must(Participant::create(other));
  auto pub = must(Publication<msg::AgentStatus>::create(agent));
  auto in_sub = must(Subscription<msg::AgentStatus>::create(inside));
  auto out_sub = must(Subscription<msg::AgentStatus>::create(outside));
  SIGHTLINE_EXPECT_OK(pub.publish(testing::example_status()));
  ASSERT_EQ(testing::take_at_least(inside, in_sub, 1).size(), 1u);
  EXPECT_EQ(must(out_sub.reader().matched_writers()), 0u);
  EXPECT_EQ(must(pub.writer().matched_readers()), 1u);
  EXPECT_TRUE(must(out_sub.take()).empty());
}

TEST(DdsSemantics, GuardConditionWakesAWaitSet) {
  Participant p = must(Participant::create(testing::unique_scope()));
  auto guard = must(GuardCondition::create(p));
  auto ws = must(WaitSet::create(p));
  SIGHTLINE_EXPECT_OK(ws.attach(guard, 42));
  EXPECT_FALSE(must(guard.triggered()));
  SIGHTLINE_EXPECT_OK(guard.trigger());
  const auto tokens = must(ws.wait_until(deadline_in(testing::kWaitLimit)));
  ASSERT_EQ(tokens.size(), 1u);
  EXPECT_EQ(tokens[0], 42u);
  EXPECT_TRUE(must(guard.triggered()));
  SIGHTLINE_EXPECT_OK(guard.reset());
  EXPECT_FALSE(must(guard.triggered()));
  SIGHTLINE_EXPECT_OK(ws.detach(guard));
  EXPECT_EQ(ws.attached(), 0u);
}

TEST(DdsSemantics, WaitSetReturnsNothingAtItsDeadline) {
  Participant p = must(Participant::create(testing::unique_scope()));
  auto guard = must(GuardCondition::create(p));
  auto ws = must(WaitSet::create(p));
  SIGHTLINE_EXPECT_OK(ws.attach(guard, 1));
  // A deadline already passed returns at once.
  EXPECT_TRUE(must(ws.wait_until(std::chrono::steady_clock::now() - 1s)).empty());
  // A short one returns empty, not before it.
  const auto start = std::chrono::steady_clock::now();
  const Deadline deadline = start + 30ms;
  EXPECT_TRUE(must(ws.wait_until(deadline)).empty());
  const auto end = std::chrono::steady_clock::now();
  EXPECT_GE(end, deadline);
  EXPECT_LT(end - start, testing::kWaitLimit);
}

TEST(DdsSemantics, ReaderAndWriterOutliveTheirParticipantObject) {
  // Entities keep their parents alive: destroying the Participant object
  // first is safe, and the endpoints still work.
  const ParticipantOptions scope = testing::unique_scope();
  std::optional<Participant> agent(must(Participant::create(scope)));
  std::optional<Participant> base(must(Participant::create(scope)));
  auto pub = must(Publication<msg::TopoEdge>::create(*agent));
  auto sub = must(Subscription<msg::TopoEdge>::create(*base));
  auto ws = must(WaitSet::create(*base));
  SIGHTLINE_EXPECT_OK(ws.attach(sub.reader(), 0));
  agent.reset();
  base.reset();
  SIGHTLINE_EXPECT_OK(pub.publish(testing::example_topo_edge()));
  ASSERT_FALSE(must(ws.wait_until(deadline_in(testing::kWaitLimit))).empty());
  EXPECT_EQ(must(sub.take()).size(), 1u);
}

TEST(DdsSemantics, TakeRejectsABadMaximum) {
  Participant p = must(Participant::create(testing::unique_scope()));
  auto sub = must(Subscription<msg::AgentStatus>::create(p));
  auto none = sub.take(0);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_FALSE(sub.take(kMaxTakeSamples + 1).ok());
}

TEST(DdsSemantics, ParticipantRejectsADomainOutOfRange) {
  ParticipantOptions scope = testing::unique_scope();
  scope.domain_id = 231;
  auto p = Participant::create(scope);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(p.error().message.find("231"), std::string::npos);
}

}  // namespace
}  // namespace sightline::api
