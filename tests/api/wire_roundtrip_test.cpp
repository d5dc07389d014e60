// Every topic end to end: a Publication in one participant (an agent), a
// Subscription in another (the base station), the value compared field by
// field after it crossed DDS.

#include <gtest/gtest.h>

#include "compare.h"
#include "dds_test_support.h"
#include "examples.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"

namespace sightline::api {
namespace {

using testing::expect_equal;
using testing::must;

template <typename Msg>
void expect_round_trip(const typename MessageTraits<Msg>::Value& value) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  auto pub = must(Publication<Msg>::create(agent));
  auto sub = must(Subscription<Msg>::create(base));
  // Best-effort samples written before the reader matched are lost; state
  // topics would deliver them anyway (transient-local), but waiting costs
  // nothing here.
  ASSERT_TRUE(must(pub.writer().wait_for_readers(1, deadline_in(testing::kWaitLimit))));
  SIGHTLINE_EXPECT_OK(pub.publish(value));

  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].state, InstanceState::kAlive);
  ASSERT_TRUE(got[0].value.has_value());
  expect_equal(*got[0].value, value);
  EXPECT_EQ(sub.stats().accepted, 1u);
  EXPECT_EQ(sub.stats().rejected, 0u);
}

TEST(WireRoundTrip, AgentStatus) {
  expect_round_trip<msg::AgentStatus>(testing::example_status());
  AgentStatus restarted = testing::example_status();
  restarted.boot = core::kMaxBoot;
  expect_round_trip<msg::AgentStatus>(restarted);
  AgentStatus no_goal = testing::example_status();
  no_goal.goal.reset();
  no_goal.goal_frontier.reset();
  expect_round_trip<msg::AgentStatus>(no_goal);
}

TEST(WireRoundTrip, TrajectorySample) {
  expect_round_trip<msg::TrajectorySample>(testing::example_trajectory_sample());
}

TEST(WireRoundTrip, PoseCorrection) {
  expect_round_trip<msg::PoseCorrection>(testing::example_pose_correction());
}

TEST(WireRoundTrip, FrontierSummary) {
  expect_round_trip<msg::FrontierSummary>(testing::example_frontier());
  core::FrontierSummary unobserved = testing::example_frontier();
  unobserved.observer.reset();
  unobserved.reward = 0.0;
  expect_round_trip<msg::FrontierSummary>(unobserved);
}

TEST(WireRoundTrip, Viewpoint) { expect_round_trip<msg::Viewpoint>(testing::example_viewpoint()); }

TEST(WireRoundTrip, ViewpointAtTheSizeLimits) {
  // kMaxViewpointVertices vertices on a grid and kMaxViewpointTriangles
  // triangles over them: about 720 kB, fragmented by DDS.
  Viewpoint v = testing::example_viewpoint();
  v.mesh.vertices.clear();
  v.mesh.triangles.clear();
  for (std::uint32_t i = 0; i < kMaxViewpointVertices; ++i) {
    v.mesh.vertices.emplace_back(0.01 * (i % 200), 0.01 * (i / 200), 0.001 * (i % 7));
  }
  for (std::uint32_t t = 0; t < kMaxViewpointTriangles; ++t) {
    const auto a = static_cast<std::int32_t>(t % (kMaxViewpointVertices - 2));
    v.mesh.triangles.push_back({a, a + 1, a + 2});
  }
  expect_round_trip<msg::Viewpoint>(v);
}

TEST(WireRoundTrip, ViewpointWithoutMesh) {
  Viewpoint v = testing::example_viewpoint();
  v.mesh = {};
  expect_round_trip<msg::Viewpoint>(v);
}

TEST(WireRoundTrip, TopoNode) {
  expect_round_trip<msg::TopoNode>(testing::example_topo_node());
  TopoNode trajectory_node = testing::example_topo_node();
  trajectory_node.kind = core::TopoNodeKind::kTrajectory;
  expect_round_trip<msg::TopoNode>(trajectory_node);
}

TEST(WireRoundTrip, TopoEdge) { expect_round_trip<msg::TopoEdge>(testing::example_topo_edge()); }

TEST(WireRoundTrip, Command) { expect_round_trip<msg::Command>(testing::example_command()); }

TEST(WireRoundTrip, CommandAck) { expect_round_trip<msg::CommandAck>(testing::example_ack()); }

}  // namespace
}  // namespace sightline::api
