// Topometric map (paper IV-C): spacing, frontier attachment, merging, A*.
#include "sightline/core/topometric_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace sightline::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Drives `agent` along the polyline `corners` in 0.1 m steps at 1 m/s,
// feeding every pose; returns the last pose id used.
PoseId drive(TopometricMap& map, AgentId agent, const std::vector<Vec3>& corners, double t0 = 0.0,
             PoseId first_pose = 0) {
  PoseId pose = first_pose;
  double t = t0;
  for (std::size_t i = 0; i + 1 < corners.size(); ++i) {
    const Vec3 d = corners[i + 1] - corners[i];
    const int steps = static_cast<int>(std::ceil(d.norm() / 0.1));
    for (int s = (i == 0 ? 0 : 1); s <= steps; ++s) {
      (void)map.add_pose(agent, pose++, t, corners[i] + d * (static_cast<double>(s) / steps));
      t += 0.1;
    }
  }
  return pose;
}

// Plain O(n^2) Dijkstra over the map's adjacency, independent of the class.
std::vector<double> oracle_dijkstra(const TopometricMap& m, TopoNodeId from) {
  const std::size_t n = m.node_count();
  std::vector<double> d(n, kInf);
  std::vector<char> done(n, 0);
  d[from] = 0;
  for (std::size_t it = 0; it < n; ++it) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i) {
      if (!done[i] && d[i] < kInf && (u == n || d[i] < d[u])) u = i;
    }
    if (u == n) break;
    done[u] = 1;
    for (const TopoEdge& e : m.edges(static_cast<TopoNodeId>(u))) {
      const double len =
          (m.node(static_cast<TopoNodeId>(u)).position - m.node(e.to).position).norm();
      d[e.to] = std::min(d[e.to], d[u] + len);
    }
  }
  return d;
}

TEST(TopometricMap, OptionsValidate) {
  EXPECT_TRUE(validate(TopometricOptions{}).ok());
  TopometricOptions o;
  o.node_spacing_m = 0;
  auto s = validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("node_spacing_m"), std::string::npos);
  o = {};
  o.link_radius_m = -1;
  EXPECT_NE(validate(o).error().message.find("link_radius_m"), std::string::npos);
  EXPECT_THROW(TopometricMap{o}, std::invalid_argument);
}

TEST(TopometricMap, TrajectoryNodesAreSpacedAndChained) {
  TopometricMap map;
  // 20 m east, then 10 m north.
  drive(map, 1, {Vec3(0, 0, 0), Vec3(20, 0, 0), Vec3(20, 10, 0)});
  ASSERT_GE(map.node_count(), 9u);
  EXPECT_LE(map.node_count(), 11u);
  for (TopoNodeId i = 0; i + 1 < map.node_count(); ++i) {
    const double gap = map.edge_length(i, i + 1);
    EXPECT_GE(gap, 3.0 - 1e-9);
    EXPECT_LT(gap, 3.0 + 0.1 + 1e-9);
    EXPECT_TRUE(map.connected(i, i + 1));
    EXPECT_EQ(map.edges(i + 1).front().kind, TopoEdgeKind::kTrajectory);
    EXPECT_LT(map.node(i).time_s, map.node(i + 1).time_s);
  }
  EXPECT_EQ(map.edge_count(), map.node_count() - 1);
  EXPECT_EQ(map.node(0).position, Vec3(0, 0, 0));
  EXPECT_EQ(map.latest_node(1).value(), map.node_count() - 1);
  // Poses going back in time or repeated are not added.
  EXPECT_FALSE(map.add_pose(1, 99999, 0.0, Vec3(100, 0, 0)).has_value());
  EXPECT_FALSE(map.add_pose(1, 0, 1e6, Vec3(100, 0, 0)).has_value());
  // A finer spacing gives more nodes.
  TopometricOptions fine;
  fine.node_spacing_m = 1.0;
  TopometricMap dense(fine);
  drive(dense, 1, {Vec3(0, 0, 0), Vec3(20, 0, 0), Vec3(20, 10, 0)});
  EXPECT_GE(dense.node_count(), 29u);
}

TEST(TopometricMap, NodeInsertedBetweenTwoInTimeSplitsTheirEdge) {
  TopometricMap map;
  const TopoNodeId a = map.add_trajectory_node(1, 10, 0.0, Vec3(0, 0, 0)).value();
  const TopoNodeId c = map.add_trajectory_node(1, 30, 10.0, Vec3(6, 0, 0)).value();
  ASSERT_TRUE(map.connected(a, c));
  const TopoNodeId b = map.add_trajectory_node(1, 20, 5.0, Vec3(3, 1, 0)).value();
  EXPECT_FALSE(map.connected(a, c));
  EXPECT_TRUE(map.connected(a, b));
  EXPECT_TRUE(map.connected(b, c));
  EXPECT_EQ(map.edge_count(), 2u);
  EXPECT_FALSE(map.add_trajectory_node(1, 20, 7.0, Vec3(0, 0, 0)).ok());  // pose taken
  EXPECT_FALSE(map.add_trajectory_node(1, 21, 7.0, Vec3(NAN, 0, 0)).ok());
}

TEST(TopometricMap, FrontierHangsFromTheNodeClosestInTimeAndMovesWhenUpdated) {
  TopometricMap map;
  // Nodes at t = 0, 3, 6, ... (x = t), one every 3 m at 1 m/s.
  drive(map, 1, {Vec3(0, 0, 0), Vec3(30, 0, 0)});
  const FrontierKey key{1, 7};
  const Vec3 goal(7.5, 4, 0);
  const TopoNodeId f = map.set_frontier(key, goal, 7.4).value();
  EXPECT_EQ(map.node(f).kind, TopoNodeKind::kFrontier);
  const TopoNodeId anchor = map.frontier_anchor(key).value();
  EXPECT_NEAR(map.node(anchor).time_s, 6.0, 0.05);
  // Updated later: re-hung from the node closest to the new time, and moved.
  const Vec3 moved(16, 4, 0);
  EXPECT_EQ(map.set_frontier(key, moved, 16.8).value(), f);
  EXPECT_NEAR(map.node(map.frontier_anchor(key).value()).time_s, 18.0, 0.05);
  EXPECT_EQ(map.node(f).position, moved);
  EXPECT_EQ(map.edges(f).size(), 1u);
  // Before the first or after the last node: the end nodes.
  map.set_frontier(FrontierKey{1, 8}, goal, -5.0).value();
  EXPECT_EQ(map.frontier_anchor(FrontierKey{1, 8}).value(), 0u);
  map.set_frontier(FrontierKey{1, 9}, goal, 1e4).value();
  EXPECT_EQ(map.frontier_anchor(FrontierKey{1, 9}).value(), map.latest_node(1).value());
  // A frontier of an agent this map has no trajectory of: the nearest node.
  map.set_frontier(FrontierKey{5, 1}, Vec3(24.4, -2, 0), 3.0).value();
  EXPECT_NEAR(map.node(map.frontier_anchor(FrontierKey{5, 1}).value()).position.x(), 24.0, 0.15);
  // Removal.
  EXPECT_TRUE(map.remove_frontier(key));
  EXPECT_FALSE(map.frontier_node(key).has_value());
  EXPECT_FALSE(map.remove_frontier(key));
  EXPECT_FALSE(map.path_to_frontier(Vec3(0, 0, 0), key).has_value());
  // No trajectory at all: an error, not a crash.
  TopometricMap empty;
  EXPECT_FALSE(empty.set_frontier(key, goal, 1.0).ok());
}

TEST(TopometricMap, PathDistanceToAFrontier) {
  TopometricMap map;
  drive(map, 1, {Vec3(0, 0, 0), Vec3(12, 0, 0), Vec3(12, 12, 0)});
  const FrontierKey key{1, 1};
  // Updated when the agent was at (12, 9): the frontier is hung there.
  map.set_frontier(key, Vec3(14, 9, 0), 21.0).value();
  const Vec3 from(0.5, 0.5, 0);
  const auto path = map.path_to_frontier(from, key, AgentId{1});
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(path->nodes.front(), 0u);
  EXPECT_EQ(path->nodes.back(), map.frontier_node(key).value());
  double along = (map.node(path->nodes.front()).position - from).norm();
  for (std::size_t i = 0; i + 1 < path->nodes.size(); ++i) {
    EXPECT_TRUE(map.connected(path->nodes[i], path->nodes[i + 1]));
    along += map.edge_length(path->nodes[i], path->nodes[i + 1]);
  }
  EXPECT_NEAR(path->length_m, along, 1e-9);
  EXPECT_NEAR(path->length_m, std::hypot(0.5, 0.5) + 12 + 9 + 2, 1e-6);
  ASSERT_EQ(path->waypoints.size(), path->nodes.size());
  EXPECT_EQ(path->waypoints.back(), Vec3(14, 9, 0));
  EXPECT_NEAR(map.distance_to_frontier(from, key).value(), path->length_m, 1e-12);
  // A detected edge (a shortcut found traversable) shortens it.
  const TopoNodeId start = map.nearest_node(Vec3(0, 0, 0)).value();
  const TopoNodeId corner_far = map.nearest_node(Vec3(12, 9, 0)).value();
  ASSERT_TRUE(map.add_detected_edge(start, corner_far).ok());
  EXPECT_NEAR(map.distance_to_frontier(from, key).value(),
              std::hypot(0.5, 0.5) + std::hypot(12, 9) + 2, 1e-6);
  // A pose correction moves the node and the path with it.
  const TopoNode& n = map.node(corner_far);
  ASSERT_TRUE(map.move_pose(n.agent, n.pose, Vec3(12, 9, 3)));
  EXPECT_NEAR(map.distance_to_frontier(from, key).value(),
              std::hypot(0.5, 0.5) + Vec3(12, 9, 3).norm() + Vec3(2, 0, -3).norm(), 1e-6);
  EXPECT_EQ(map.nearest_node(Vec3(12, 9, 3)).value(), corner_far);
  EXPECT_FALSE(map.move_pose(1, 123456, Vec3::Zero()));
  // Bad detected edges are errors.
  EXPECT_FALSE(map.add_detected_edge(start, start).ok());
  EXPECT_FALSE(map.add_detected_edge(start, 100000).ok());
  EXPECT_FALSE(map.add_detected_edge(start, map.frontier_node(key).value()).ok());
}

TEST(TopometricMap, TwoAgentsMergeThroughASharedPlace) {
  // Agent 1 drives east along y = 0; agent 2 drives north along x = 15,
  // crossing agent 1's path at (15, 0). Each builds its own map.
  TopometricMap a;
  TopometricMap b;
  drive(a, 1, {Vec3(0, 0, 0), Vec3(30, 0, 0)});
  drive(b, 2, {Vec3(15.3, -15, 0), Vec3(15.3, 15, 0)});
  const FrontierKey fb{2, 1};
  b.set_frontier(fb, Vec3(16, 16, 0), 1e4).value();  // at agent 2's end
  EXPECT_FALSE(a.frontier_node(fb).has_value());

  // A veto that refuses every link leaves the maps joined in one object but
  // not connected.
  TopometricMap vetoed = a;
  vetoed.merge(b, [](const TopoNode&, const TopoNode&) { return false; });
  EXPECT_EQ(vetoed.node_count(), a.node_count() + b.node_count());
  EXPECT_FALSE(vetoed.distance_to_frontier(Vec3(0, 0, 0), fb, AgentId{1}).has_value());

  const std::size_t before = a.node_count();
  const std::size_t added = a.merge(b);
  EXPECT_EQ(added, b.node_count());
  EXPECT_EQ(a.node_count(), before + b.node_count());
  // Inter-agent edges only where the trajectories meet, each shorter than
  // the link radius.
  std::size_t links = 0;
  for (TopoNodeId i = 0; i < a.node_count(); ++i) {
    for (const TopoEdge& e : a.edges(i)) {
      if (e.kind != TopoEdgeKind::kAgentLink || e.to < i) continue;
      ++links;
      EXPECT_NE(a.node(i).agent, a.node(e.to).agent);
      EXPECT_LT(a.edge_length(i, e.to), 2.0);
      EXPECT_NEAR(a.node(i).position.x(), 15.3, 1.6);
      EXPECT_NEAR(a.node(i).position.y(), 0.0, 1.6);
    }
  }
  EXPECT_GE(links, 1u);
  // Agent 1 can now reach agent 2's frontier through the crossing.
  const auto d = a.distance_to_frontier(Vec3(0, 0, 0), fb, AgentId{1});
  ASSERT_TRUE(d.has_value());
  EXPECT_GT(*d, 15.0 + 15.0);
  EXPECT_LT(*d, 15.3 + 15.0 + 4.0);
  const auto path = a.path_to_frontier(Vec3(0, 0, 0), fb, AgentId{1});
  ASSERT_TRUE(path.has_value());
  bool crossed = false;
  for (std::size_t i = 0; i + 1 < path->nodes.size(); ++i) {
    crossed = crossed || a.node(path->nodes[i]).agent != a.node(path->nodes[i + 1]).agent;
  }
  EXPECT_TRUE(crossed);
  // Merging again adds nothing; links are not duplicated.
  const std::size_t edges = a.edge_count();
  EXPECT_EQ(a.merge(b), 0u);
  EXPECT_EQ(a.edge_count(), edges);
}

// counts[a] trajectory nodes of agent a at random places and times.
void add_random_nodes(TopometricMap& map, std::mt19937& rng, const std::vector<int>& counts) {
  std::uniform_real_distribution<double> u(-10, 10);
  for (std::size_t a = 0; a < counts.size(); ++a) {
    for (int k = 0; k < counts[a]; ++k) {
      ASSERT_TRUE(map.add_trajectory_node(static_cast<AgentId>(a), static_cast<PoseId>(k),
                                          static_cast<double>(rng() % 100),
                                          Vec3(u(rng), u(rng), 0.2 * u(rng)))
                      .ok());
    }
  }
}

TEST(TopometricMap, AStarMatchesDijkstraOnRandomGraphs) {
  std::mt19937 rng(2024);
  int compared = 0;
  int unreachable = 0;
  for (int g = 0; g < 300; ++g) {
    TopometricOptions o;
    o.link_radius_m = std::uniform_real_distribution<double>(0.0, 3.0)(rng);
    o.link_same_agent = (g % 2) == 0;
    TopometricMap map(o);
    const int agents = 1 + g % 4;
    const int per_agent = 3 + static_cast<int>(rng() % 15);
    ASSERT_NO_FATAL_FAILURE(add_random_nodes(map, rng, std::vector<int>(agents, per_agent)));
    const auto n = static_cast<TopoNodeId>(map.node_count());
    const int extra = static_cast<int>(rng() % 10);
    for (int e = 0; e < extra; ++e) {
      const TopoNodeId x = rng() % n;
      const TopoNodeId y = rng() % n;
      if (x != y) {
        ASSERT_TRUE(map.add_detected_edge(x, y).ok());
      }
    }
    map.link_agents();
    for (int q = 0; q < 10; ++q) {
      const TopoNodeId from = rng() % n;
      const TopoNodeId to = rng() % n;
      const std::vector<double> oracle = oracle_dijkstra(map, from);
      const std::vector<double> dijkstra = map.distances_from(from);
      ASSERT_EQ(dijkstra.size(), oracle.size());
      for (std::size_t i = 0; i < oracle.size(); ++i) {
        if (std::isinf(oracle[i])) {
          EXPECT_TRUE(std::isinf(dijkstra[i]));
        } else {
          EXPECT_NEAR(dijkstra[i], oracle[i], 1e-9);
        }
      }
      const auto path = map.shortest_path(from, to);
      if (std::isinf(oracle[to])) {
        EXPECT_FALSE(path.has_value()) << "graph " << g;
        ++unreachable;
        continue;
      }
      ASSERT_TRUE(path.has_value()) << "graph " << g;
      ++compared;
      EXPECT_NEAR(path->length_m, oracle[to], 1e-9) << "graph " << g;
      ASSERT_FALSE(path->nodes.empty());
      EXPECT_EQ(path->nodes.front(), from);
      EXPECT_EQ(path->nodes.back(), to);
      double sum = 0;
      for (std::size_t i = 0; i + 1 < path->nodes.size(); ++i) {
        ASSERT_TRUE(map.connected(path->nodes[i], path->nodes[i + 1])) << "graph " << g;
        sum += map.edge_length(path->nodes[i], path->nodes[i + 1]);
      }
      EXPECT_NEAR(sum, path->length_m, 1e-9);
    }
  }
  // Both outcomes were exercised.
  EXPECT_GT(compared, 1000);
  EXPECT_GT(unreachable, 50);
}

TEST(TopometricMap, OneSearchGivesEveryFrontiersDistanceAsAStarDoes) {
  std::mt19937 rng(77);
  int compared = 0;
  int absent = 0;
  int positions = 0;
  for (int g = 0; g < 200; ++g) {
    TopometricOptions o;
    o.link_radius_m = std::uniform_real_distribution<double>(0.0, 3.0)(rng);
    TopometricMap map(o);
    std::uniform_real_distribution<double> u(-10, 10);
    const int agents = 1 + g % 3;
    std::vector<int> counts;
    for (int a = 0; a < agents; ++a) counts.push_back(2 + static_cast<int>(rng() % 12));
    ASSERT_NO_FATAL_FAILURE(add_random_nodes(map, rng, counts));
    map.link_agents();
    std::vector<FrontierKey> keys;
    for (int f = 0; f < 12; ++f) {
      const FrontierKey key{static_cast<AgentId>(rng() % agents), static_cast<std::uint64_t>(f)};
      ASSERT_TRUE(
          map.set_frontier(key, Vec3(u(rng), u(rng), 0.0), static_cast<double>(rng() % 100)).ok());
      keys.push_back(key);
    }
    ASSERT_TRUE(map.remove_frontier(keys[3]));  // a removed frontier has no distance
    keys.push_back(FrontierKey{9, 1});          // nor has one never added
    for (int q = 0; q < 4; ++q) {
      const Vec3 from(u(rng), u(rng), 0.0);
      const std::optional<AgentId> who =
          q % 2 == 0 ? std::nullopt : std::optional<AgentId>(static_cast<AgentId>(rng() % agents));
      TopometricMap::FrontierDistances many(map, from, who);
      for (const FrontierKey& key : keys) {
        const std::optional<double> one = map.distance_to_frontier(from, key, who);
        const std::optional<double> got = many(key);
        ASSERT_EQ(one.has_value(), got.has_value()) << "graph " << g;
        if (one) {
          EXPECT_NEAR(*got, *one, 1e-9) << "graph " << g;
          ++compared;
        } else {
          ++absent;
        }
      }
      // A position's distance: A* between the two nearest nodes, plus the
      // straight legs at both ends.
      const Vec3 to(u(rng), u(rng), 0.0);
      const std::optional<TopoNodeId> a = map.nearest_node(from, who);
      const std::optional<TopoNodeId> b = map.nearest_node(to);
      ASSERT_TRUE(a && b);
      const std::optional<TopoPath> path = map.shortest_path(*a, *b);
      const std::optional<double> got = many.to_position(to);
      ASSERT_EQ(path.has_value(), got.has_value()) << "graph " << g;
      if (path) {
        EXPECT_NEAR(*got,
                    (map.node(*a).position - from).norm() + path->length_m +
                        (map.node(*b).position - to).norm(),
                    1e-9)
            << "graph " << g;
        ++positions;
      }
      EXPECT_FALSE(many.to_position(Vec3(std::nan(""), 0, 0)));
    }
  }
  EXPECT_GT(compared, 4000);
  EXPECT_GT(absent, 1000);
  EXPECT_GT(positions, 400);
}

TEST(TopometricMap, NearestNodeMatchesBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50, 50);
  TopometricMap map;
  for (int k = 0; k < 400; ++k) {
    ASSERT_TRUE(map.add_trajectory_node(static_cast<AgentId>(k % 3), static_cast<PoseId>(k), k,
                                        Vec3(u(rng), u(rng), 0.1 * u(rng)))
                    .ok());
  }
  for (int q = 0; q < 500; ++q) {
    // Some queries far outside the nodes' extent.
    const double scale = q % 10 == 0 ? 20.0 : 1.0;
    const Vec3 p(scale * u(rng), scale * u(rng), u(rng));
    const std::optional<AgentId> agent =
        q % 3 == 0 ? std::optional<AgentId>(static_cast<AgentId>(q % 2)) : std::nullopt;
    double best = kInf;
    for (TopoNodeId i = 0; i < map.node_count(); ++i) {
      if (agent && map.node(i).agent != *agent) continue;
      best = std::min(best, (map.node(i).position - p).norm());
    }
    const auto got = map.nearest_node(p, agent);
    ASSERT_TRUE(got.has_value());
    EXPECT_NEAR((map.node(*got).position - p).norm(), best, 1e-12) << p.transpose();
  }
  EXPECT_FALSE(TopometricMap{}.nearest_node(Vec3::Zero()).has_value());
}

TEST(TopometricMap, NodesWithinMatchBruteForceNearestFirst) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-20, 20);
  TopometricMap map;
  for (int k = 0; k < 300; ++k) {
    ASSERT_TRUE(map.add_trajectory_node(static_cast<AgentId>(k % 2), static_cast<PoseId>(k), k,
                                        Vec3(u(rng), u(rng), 0.2 * u(rng)))
                    .ok());
  }
  ASSERT_TRUE(
      map.set_frontier(FrontierKey{0, 1}, Vec3(0, 0, 0), 1.0).ok());  // not a trajectory node
  for (int q = 0; q < 200; ++q) {
    const Vec3 p(u(rng), u(rng), 0.2 * u(rng));
    const double radius = 0.25 * std::abs(u(rng));
    const std::optional<AgentId> agent =
        q % 2 == 0 ? std::optional<AgentId>(static_cast<AgentId>(q % 4 / 2)) : std::nullopt;
    std::vector<std::pair<double, TopoNodeId>> want;
    for (TopoNodeId i = 0; i < map.node_count(); ++i) {
      const TopoNode& n = map.node(i);
      if (n.kind != TopoNodeKind::kTrajectory || (agent && n.agent != *agent)) continue;
      const double d = (n.position - p).norm();
      if (d <= radius) want.emplace_back(d, i);
    }
    std::sort(want.begin(), want.end());
    const std::vector<TopoNodeId> got = map.nodes_within(p, radius, agent);
    ASSERT_EQ(got.size(), want.size()) << p.transpose() << " r " << radius;
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], want[i].second);
  }
  EXPECT_TRUE(map.nodes_within(Vec3(std::nan(""), 0, 0), 5.0).empty());
  EXPECT_TRUE(map.nodes_within(Vec3::Zero(), -1.0).empty());
}

TEST(WaypointsBehind, NodesBehindTheRobotAreSkippedWhenTheGroundLeadsOnDirectly) {
  // A corridor along x; the robot at x = 4 drove past nodes at 0 and 3.
  const Vec3 base(4, 0, 0);
  const std::vector<Vec3> route = {Vec3(3, 0, 0), Vec3(6, 0, 0), Vec3(9, 0, 0), Vec3(30, 0, 0)};
  std::vector<std::pair<Vec3, double>> asked;
  // Open ground: a path as long as the straight line.
  auto open = [&](const Vec3& to, double max_length_m) {
    asked.emplace_back(to, max_length_m);
    return (to - base).norm() <= max_length_m;
  };
  // 3 behind (via it 1 + 3 = 4 m against 2 m straight), 6 then skipped too
  // (via 6: 2 + 3 = 5 m against 5 m); 30 is beyond the 12 m leg limit.
  EXPECT_EQ(waypoints_behind(route, base, 12.0, open), 2u);
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_DOUBLE_EQ(asked[0].second, 4.0);
  EXPECT_DOUBLE_EQ(asked[1].second, 5.0);
  // A wall between the robot and the next node: the ground path is longer
  // than the way through the first node, which is kept.
  auto walled = [&](const Vec3& to, double max_length_m) {
    return (to - base).norm() + 10.0 <= max_length_m;
  };
  EXPECT_EQ(waypoints_behind(route, base, 12.0, walled), 0u);
  // No ground path at all, or a next node out of reach of one leg.
  EXPECT_EQ(waypoints_behind(route, base, 12.0, [](const Vec3&, double) { return false; }), 0u);
  EXPECT_EQ(waypoints_behind(route, base, 1.0, open), 0u);
  // The last waypoint (the goal) is never dropped, nor one alone.
  EXPECT_EQ(waypoints_behind({Vec3(3, 0, 0), Vec3(5, 0, 0)}, base, 12.0, open), 1u);
  EXPECT_EQ(waypoints_behind({Vec3(3, 0, 0)}, base, 12.0, open), 0u);
  EXPECT_EQ(waypoints_behind({}, base, 12.0, open), 0u);
}

}  // namespace
}  // namespace sightline::core
