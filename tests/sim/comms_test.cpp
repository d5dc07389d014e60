// Comms model: range, wall penetration, relays around a corner, agents as
// relays, and the recorded link history.

#include "sightline/sim/comms.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <vector>

#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;

// A ground slab far below the radios (the caster needs some geometry) plus
// thick walls across the x axis at the given x positions, 0.2 m thick, 5 m
// tall, 100 m long.
RayCaster walls_at(const std::vector<double>& xs) {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(-500, -500, -2), Vec3(500, 500, -1));
  for (const double x : xs) append_box(mesh, Vec3(x - 0.1, -50, -1), Vec3(x + 0.1, 50, 5));
  return RayCaster::create(mesh).value();
}

CommsOptions with_penetration(int walls) {
  CommsOptions o;
  o.wall_penetration = walls;
  return o;
}

TEST(CommsOptions, DefaultsAreValidAndFieldsAreNamed) {
  EXPECT_TRUE(validate(CommsOptions{}).ok());
  CommsOptions o;
  o.range_m = 0.0;
  ASSERT_FALSE(validate(o).ok());
  EXPECT_NE(validate(o).error().message.find("range_m"), std::string::npos);
  o = {};
  o.wall_penetration = -1;
  EXPECT_NE(validate(o).error().message.find("wall_penetration"), std::string::npos);
  o = {};
  o.relay_range_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(o).error().message.find("relay_range_m"), std::string::npos);
  o = {};
  o.surface_margin_m = 1.0;
  EXPECT_NE(validate(o).error().message.find("surface_margin_m"), std::string::npos);
  const RayCaster world = walls_at({});
  EXPECT_THROW(CommsModel(world, Vec3::Zero(), o), std::invalid_argument);
  EXPECT_THROW(CommsModel(world, Vec3(std::numeric_limits<double>::infinity(), 0, 0)),
               std::invalid_argument);
}

TEST(CommsModel, LineOfSightIsUpWithinRangeAndDownBeyond) {
  const RayCaster world = walls_at({});
  const CommsModel comms(world, Vec3(0, 0, 1));
  EXPECT_TRUE(comms.link_up(Vec3(0, 0, 1), Vec3(79.9, 0, 1)));
  EXPECT_FALSE(comms.link_up(Vec3(0, 0, 1), Vec3(80.1, 0, 1)));
  EXPECT_TRUE(comms.link_up(Vec3(0, 0, 1), Vec3(0, 50, 40)));  // 64 m, diagonal
  EXPECT_TRUE(comms.connected_to_base(Vec3(60, 0, 1)));
  EXPECT_FALSE(comms.connected_to_base(Vec3(90, 0, 1)));
  EXPECT_FALSE(comms.link_up(Vec3(0, 0, 1), Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 1)));
}

TEST(CommsModel, OneWallBlocksWithoutPenetrationAndPassesWithOne) {
  const RayCaster world = walls_at({10.0});
  const Vec3 base(0, 0, 1);
  const Vec3 agent(20, 0, 1);
  EXPECT_EQ(CommsModel(world, base).walls_between(base, agent), 1);
  EXPECT_FALSE(CommsModel(world, base, with_penetration(0)).link_up(base, agent));
  EXPECT_TRUE(CommsModel(world, base, with_penetration(1)).link_up(base, agent));
  // Over the top of the wall there is line of sight.
  EXPECT_TRUE(CommsModel(world, base, with_penetration(0)).link_up(Vec3(0, 0, 6), Vec3(20, 0, 6)));
}

TEST(CommsModel, TwoWallsBlockWithPenetrationOne) {
  const RayCaster world = walls_at({10.0, 15.0});
  const Vec3 base(0, 0, 1);
  const Vec3 agent(20, 0, 1);
  EXPECT_EQ(CommsModel(world, base).walls_between(base, agent), 2);
  EXPECT_EQ(CommsModel(world, base).walls_between(agent, base), 2);
  EXPECT_FALSE(CommsModel(world, base, with_penetration(1)).link_up(base, agent));
  EXPECT_TRUE(CommsModel(world, base, with_penetration(2)).link_up(base, agent));
  // Between the walls, one wall away from each end.
  EXPECT_TRUE(CommsModel(world, base, with_penetration(1)).link_up(base, Vec3(12.5, 0, 1)));
}

TEST(CommsModel, SingleSidedSurfaceCountsAsOneWall) {
  core::TriangleMesh mesh;
  WallSpec wall;
  wall.axis = WallAxis::kY;
  wall.offset_m = 5.0;
  wall.u_min_m = -10;
  wall.u_max_m = 10;
  wall.z_min_m = 0;
  wall.z_max_m = 3;
  append_wall_rectangle(mesh, wall, WallSide::kNegative);
  const RayCaster world = RayCaster::create(mesh).value();
  const CommsModel comms(world, Vec3(0, 0, 1), with_penetration(0));
  EXPECT_EQ(comms.walls_between(Vec3(0, 0, 1), Vec3(10, 0, 1)), 1);
  EXPECT_FALSE(comms.link_up(Vec3(0, 0, 1), Vec3(10, 0, 1)));
  // An end that lies on the surface is not blocked by it.
  EXPECT_TRUE(comms.link_up(Vec3(0, 0, 1), Vec3(5, 0, 1)));
}

// A wall along x at y = 5 from x = -50 to x = 30: an agent north of it is cut
// off from a base south of it; a relay east of the wall's end sees both.
RayCaster corner_world() {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(-500, -500, -2), Vec3(500, 500, -1));
  append_box(mesh, Vec3(-50, 4.9, -1), Vec3(30, 5.1, 5));
  return RayCaster::create(mesh).value();
}

TEST(CommsModel, RelayAroundACornerConnectsACutOffAgent) {
  const RayCaster world = corner_world();
  CommsModel comms(world, Vec3(0, 0, 1), with_penetration(0));
  const Vec3 agent(20, 20, 1);
  EXPECT_FALSE(comms.connected_to_base(agent));
  comms.drop_relay(Vec3(40, 5, 1));
  ASSERT_EQ(comms.relays().size(), 1u);
  EXPECT_TRUE(comms.connected_to_base(agent));
  // Behind the wall's west end the relay does not help.
  EXPECT_FALSE(comms.connected_to_base(Vec3(-40, 20, 1)));
  EXPECT_THROW(comms.drop_relay(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)),
               std::invalid_argument);
}

TEST(CommsModel, RelayChainsUseTheRelayRange) {
  const RayCaster world = walls_at({});
  CommsOptions o;
  o.relay_range_m = 30.0;
  CommsModel comms(world, Vec3(0, 0, 1), o);
  const Vec3 agent(100, 0, 1);
  comms.drop_relay(Vec3(35, 0, 1));  // beyond relay range of the base: isolated
  EXPECT_FALSE(comms.connected_to_base(agent));
  comms.drop_relay(Vec3(25, 0, 1));
  EXPECT_FALSE(comms.connected_to_base(agent));  // relay at 35 is 65 m from the agent
  comms.drop_relay(Vec3(60, 0, 1));
  comms.drop_relay(Vec3(85, 0, 1));
  EXPECT_TRUE(comms.connected_to_base(agent));  // base-25-35-60-85-agent
}

TEST(CommsModel, AgentsForwardOnlyWhenEnabled) {
  const RayCaster world = walls_at({});
  const Vec3 near(70, 0, 1);
  const Vec3 far(140, 0, 1);  // 70 m from `near`, 140 m from the base
  const CommsModel plain(world, Vec3(0, 0, 1));
  EXPECT_FALSE(plain.connected_to_base(far, {near}));
  EXPECT_TRUE(plain.connected(near, far));  // a direct link is always allowed
  EXPECT_EQ(plain.connected_to_base_all({near, far}), (std::vector<bool>{true, false}));

  CommsOptions o;
  o.agents_as_relays = true;
  const CommsModel mesh(world, Vec3(0, 0, 1), o);
  EXPECT_TRUE(mesh.connected_to_base(far, {near}));
  EXPECT_FALSE(mesh.connected_to_base(far));
  EXPECT_EQ(mesh.connected_to_base_all({near, far}), (std::vector<bool>{true, true}));
  const Vec3 farther(210, 0, 1);
  EXPECT_FALSE(mesh.connected(near, farther));
  EXPECT_TRUE(mesh.connected(near, farther, {far}));
}

TEST(CommsModel, AgentsTalkThroughTheBaseAndRelays) {
  const RayCaster world = corner_world();
  CommsModel comms(world, Vec3(0, 0, 1), with_penetration(0));
  const Vec3 south(-20, -30, 1);
  const Vec3 north(20, 20, 1);
  EXPECT_FALSE(comms.connected(south, north));
  comms.drop_relay(Vec3(40, 5, 1));
  EXPECT_TRUE(comms.connected(south, north));  // south - base - relay - north
  EXPECT_TRUE(comms.connected(north, south));
}

TEST(CommsModel, HistoryRecordsTransitionsAtTheirTimes) {
  const RayCaster world = corner_world();
  CommsModel comms(world, Vec3(0, 0, 1), with_penetration(0));
  const Vec3 open(10, -10, 1);
  const Vec3 hidden(10, 20, 1);
  // Agent 0 goes behind the wall at t = 2 and back at t = 4; agent 1 stays.
  comms.record(0.0, {open, open});
  comms.record(1.0, {open, open});
  comms.record(2.0, {hidden, open});
  comms.record(3.0, {hidden, open});
  comms.record(4.0, {open, open});
  const std::vector<LinkInterval> h = comms.history(0);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].start_s, 0.0);
  EXPECT_EQ(h[0].end_s, 2.0);
  EXPECT_EQ(h[1].start_s, 4.0);
  EXPECT_EQ(h[1].end_s, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(comms.was_up(0, 1.99));
  EXPECT_FALSE(comms.was_up(0, 2.0));
  EXPECT_FALSE(comms.was_up(0, 3.5));
  EXPECT_TRUE(comms.was_up(0, 4.0));
  EXPECT_TRUE(comms.was_up(0, 100.0));
  EXPECT_FALSE(comms.was_up(0, -1.0));
  ASSERT_EQ(comms.history(1).size(), 1u);
  EXPECT_TRUE(comms.was_up(1, 3.0));
  EXPECT_TRUE(comms.history(7).empty());
  EXPECT_FALSE(comms.was_up(7, 1.0));

  // An agent missing from a record counts as down; a new one starts then.
  comms.record(5.0, {open});
  EXPECT_EQ(comms.history(1).back().end_s, 5.0);
  comms.record(6.0, {open, hidden, open});
  EXPECT_EQ(comms.history(2).size(), 1u);
  EXPECT_EQ(comms.history(2)[0].start_s, 6.0);
  EXPECT_FALSE(comms.was_up(2, 5.5));

  EXPECT_THROW(comms.record(5.0, {open}), std::invalid_argument);
  EXPECT_THROW(comms.record(std::numeric_limits<double>::quiet_NaN(), {open}),
               std::invalid_argument);
}

}  // namespace
}  // namespace sightline::sim
