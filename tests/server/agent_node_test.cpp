// AgentNode's command handling without a process around it: commands over
// real DDS (own domain and partition), positions fed by hand.

#include "agent_node.h"
#include "boot_counter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../api/dds_test_support.h"
#include "../api/expect_ok.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"
#include "test_dir.h"

namespace sightline::tools {
namespace {

using api::testing::kWaitLimit;
using api::testing::must;

// Serves commands until the node has received `count` in all.
void serve_until(AgentNode& node, std::size_t count, double time_s) {
  const auto deadline = api::deadline_in(kWaitLimit);
  while (node.stats().commands_received < count && std::chrono::steady_clock::now() < deadline) {
    node.serve_commands(time_s, std::chrono::steady_clock::now() + std::chrono::milliseconds(100));
  }
  ASSERT_EQ(node.stats().commands_received, count);
}

// A node for `agent` in `scope`, its link up, after a first scan at the origin.
std::unique_ptr<AgentNode> started_node(agent::Agent& agent, const api::ParticipantOptions& scope) {
  AgentNodeOptions o;
  o.domain_id = scope.domain_id;
  o.partition = scope.partition;
  auto node = must(AgentNode::create(agent, o));
  node->set_link(0.0, true);
  node->after_scan(0.0, core::Vec3::Zero(), 0.0);
  return node;
}

// A goto-point command.
api::Command goto_point(std::uint64_t command_id, core::AgentId target, const core::Vec3& p) {
  api::Command go;
  go.command_id = command_id;
  go.target = target;
  go.kind = api::CommandKind::kGotoPoint;
  go.target_point = p;
  return go;
}

TEST(AgentNode, AGotoPointWithExploreAfterExploresOnArrivalAndAPlainOneDoesNot) {
  const api::ParticipantOptions scope = api::testing::unique_scope();
  agent::Agent agent(5, agent::AgentOptions{}, core::Vec3::Zero());
  auto node = started_node(agent, scope);
  auto base = must(api::Participant::create(scope));
  auto commands = must(api::Publication<api::msg::Command>::create(base));

  // The operator's point: the agent waits there.
  api::Command go = goto_point(1, 5, core::Vec3(0.5, 0, 0));
  SIGHTLINE_EXPECT_OK(commands.publish(go));
  serve_until(*node, 1, 1.0);
  node->after_scan(2.0, core::Vec3(0.5, 0, 0), 0.0);  // arrived
  EXPECT_NE(agent.mode(), agent::Mode::kExplore);

  // A teammate's frontier, as its observer point: explored from on arrival.
  go.command_id = 2;
  go.target_point = core::Vec3(0.8, 0, 0);
  go.explore_after = true;
  SIGHTLINE_EXPECT_OK(commands.publish(go));
  serve_until(*node, 2, 3.0);
  EXPECT_NE(agent.mode(), agent::Mode::kExplore) << "not before it is there";
  node->after_scan(4.0, core::Vec3(0.8, 0, 0), 0.0);
  EXPECT_EQ(agent.mode(), agent::Mode::kExplore);
}

// A goto to a point on the floor completes where the agent stops: its base
// 0.75 m from it, within its goal tolerance (0.8 m), though its sensor, 0.7 m higher,
// is 1.03 m from the point, beyond the node's arrive_tolerance_m; the node
// judged by the sensor alone and acknowledged such gotos as failed.
TEST(AgentNode, AGotoToAFloorPointCompletesWhereTheAgentStops) {
  const api::ParticipantOptions scope = api::testing::unique_scope();
  const agent::AgentOptions ao;
  agent::Agent agent(7, ao, core::Vec3::Zero());
  auto node = started_node(agent, scope);
  auto base = must(api::Participant::create(scope));
  auto commands = must(api::Publication<api::msg::Command>::create(base));
  auto acks = must(api::Subscription<api::msg::CommandAck>::create(base));
  const api::Command go = goto_point(1, 7, core::Vec3(0.75, 0, 0));
  SIGHTLINE_EXPECT_OK(commands.publish(go));
  serve_until(*node, 1, 1.0);
  const core::Vec3 sensor(0, 0, ao.sensor_height_m);
  ASSERT_GT((sensor - go.target_point).norm(), AgentNodeOptions{}.arrive_tolerance_m);
  (void)agent.on_scan(2.0, {}, {}, sensor, 0.0);  // the agent is there: it stops
  EXPECT_EQ(agent.mode(), agent::Mode::kIdle);
  node->after_scan(2.0, sensor, 0.0);
  std::optional<api::AckState> last;
  const auto deadline = api::deadline_in(kWaitLimit);
  while (std::chrono::steady_clock::now() < deadline &&
         !(last && (*last == api::AckState::kCompleted || *last == api::AckState::kFailed))) {
    for (const auto& u : api::testing::take_at_least(base, acks, 1)) {
      if (u.value && u.value->command_id == 1) last = u.value->state;
    }
  }
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(*last, api::AckState::kCompleted);
}

// The agent's geofence goes out with its status, so that the base station's
// assignment keeps to it too.
TEST(AgentNode, TheStatusCarriesTheMissionArea) {
  const api::ParticipantOptions scope = api::testing::unique_scope();
  agent::AgentOptions ao;
  ao.mission_area = std::make_pair(core::Vec3(-1, -2, -3), core::Vec3(10, 20, 30));
  agent::Agent agent(6, ao, core::Vec3::Zero());
  auto base = must(api::Participant::create(scope));
  auto statuses = must(api::Subscription<api::msg::AgentStatus>::create(base));
  auto node = started_node(agent, scope);
  const auto got = api::testing::take_at_least(base, statuses, 1);
  ASSERT_FALSE(got.empty());
  ASSERT_TRUE(got.back().value.has_value());
  EXPECT_EQ(got.back().value->agent, 6u);
  EXPECT_EQ(got.back().value->mission_area, ao.mission_area);
}

// The boot counter: each start takes the next boot of its agent and leaves
// the one after it on disk; a damaged or exhausted counter is refused with
// the file named, never silently restarted at 0 (whose ids the base station
// may hold).
TEST(BootCounter, EachStartTakesTheNextBootAndABadCounterIsRefused) {
  const auto dir = sightline::test::fresh_test_dir("sightline_boot_") / "state";
  EXPECT_EQ(must(take_boot(dir, 4)), 0u);  // the directory is made
  EXPECT_EQ(must(take_boot(dir, 4)), 1u);
  EXPECT_EQ(must(take_boot(dir, 4)), 2u);
  EXPECT_EQ(must(take_boot(dir, 5)), 0u);  // per agent
  const auto file = dir / "agent-4.boot";
  auto contents = [&] {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(contents(), "3\n");
  for (const std::string bad : {"", "x", "-1", "12 ", "99999999999", "4097"}) {
    std::ofstream(file, std::ios::trunc) << bad;
    auto r = take_boot(dir, 4);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().code, core::ErrorCode::kParse) << bad;
    EXPECT_NE(r.error().message.find("agent-4.boot"), std::string::npos) << r.error().message;
    EXPECT_EQ(contents(), bad) << "a refused counter is left as it was";
  }
  std::ofstream(file, std::ios::trunc) << core::kMaxBoot << "\n";
  EXPECT_EQ(must(take_boot(dir, 4)), core::kMaxBoot);
  auto r = take_boot(dir, 4);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kLimitExceeded);
  // A state directory that is a file cannot hold counters.
  std::ofstream(dir / "file") << "x";
  EXPECT_FALSE(take_boot(dir / "file", 4).ok());
}

// The ids an agent sends carry its boot: its poses and its topometric nodes
// on the wire, and the boot in its status.
TEST(AgentNode, TheWireIdsCarryTheBoot) {
  const api::ParticipantOptions scope = api::testing::unique_scope();
  agent::AgentOptions ao;
  ao.boot = 7;
  agent::Agent agent(6, ao, core::Vec3::Zero());
  auto base = must(api::Participant::create(scope));
  auto statuses = must(api::Subscription<api::msg::AgentStatus>::create(base));
  auto nodes = must(api::Subscription<api::msg::TopoNode>::create(base));
  (void)agent.on_scan(0.0, {}, {}, core::Vec3(0, 0, ao.sensor_height_m), 0.0);
  auto node = started_node(agent, scope);
  EXPECT_EQ(agent.latest_pose_id(), core::boot_id_base(7) + 1);
  const auto status = api::testing::take_at_least(base, statuses, 1);
  ASSERT_FALSE(status.empty());
  ASSERT_TRUE(status.back().value.has_value());
  EXPECT_EQ(status.back().value->boot, 7u);
  const auto got = api::testing::take_at_least(base, nodes, 1);
  ASSERT_FALSE(got.empty());
  ASSERT_TRUE(got.front().value.has_value());
  EXPECT_EQ(got.front().value->node_id, 7u << core::kBootShift32);
  EXPECT_EQ(got.front().value->pose, core::boot_id_base(7) + 1);
}

// A loop closure while the link is down is held, and sent (the latest per
// pose) when the link comes back; the trajectory node placed at a corrected
// pose goes out again in its new place.
TEST(AgentNode, CorrectionsWaitForTheLinkAndMoveTheNodes) {
  const api::ParticipantOptions scope = api::testing::unique_scope();
  agent::AgentOptions ao;
  agent::Agent agent(8, ao, core::Vec3::Zero());
  auto base = must(api::Participant::create(scope));
  auto corrections = must(api::Subscription<api::msg::PoseCorrection>::create(base));
  auto nodes = must(api::Subscription<api::msg::TopoNode>::create(base));
  const core::Vec3 eye(0, 0, ao.sensor_height_m);
  (void)agent.on_scan(0.0, {}, {}, eye, 0.0);
  auto node = started_node(agent, scope);
  const core::PoseId first = agent.latest_pose_id();
  ASSERT_FALSE(api::testing::take_at_least(base, nodes, 1).empty());

  node->set_link(1.0, false);
  auto closure = [&](double y) {
    std::vector<core::PoseCorrection> c{
        {first, Eigen::Isometry3d(Eigen::Translation3d(eye + core::Vec3(0, y, 0)))}};
    SIGHTLINE_EXPECT_OK(agent.correct_poses(c));
    node->on_corrections(2.0, c);
  };
  closure(0.25);
  closure(0.5);  // the latest for the pose wins
  EXPECT_EQ(node->stats().corrections_published, 0u) << "held while the link is down";
  node->set_link(3.0, true);
  EXPECT_EQ(node->stats().corrections_published, 1u);
  const auto got = api::testing::take_at_least(base, corrections, 1);
  ASSERT_EQ(got.size(), 1u);
  ASSERT_TRUE(got.front().value.has_value());
  EXPECT_EQ(got.front().value->correction.id, first);
  EXPECT_NEAR(got.front().value->correction.pose.translation().y(), 0.5, 1e-12);
  bool moved = false;
  const auto deadline = api::deadline_in(kWaitLimit);
  while (!moved && std::chrono::steady_clock::now() < deadline) {
    for (const auto& u : api::testing::take_at_least(base, nodes, 1)) {
      moved |= u.value && u.value->pose == first && std::abs(u.value->position.y() - 0.5) < 1e-12;
    }
  }
  EXPECT_TRUE(moved);
}

}  // namespace
}  // namespace sightline::tools
