// Global planning at the base station (issue 6): A* on a large merged
// topometric map against Dijkstra (the baseline: what a planner without a
// heuristic does), and the team assignment of agents to frontiers, both on
// seeded synthetic missions. Prints Markdown tables.
//
//   sightline-bench-planning [--nodes N] [--queries Q] [--agents A]
//                            [--frontiers F] [--repeats R] [--seed S]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

#include "sightline/core/assignment.h"
#include "sightline/core/topometric_map.h"
#include "sightline/server/team_planner.h"

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;
using core::Vec3;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// A mission's merged map: `agents` walks of `per_agent` nodes on a 3 m
// lattice (a network of tunnels: every lattice step is a corridor leg) with
// 0.3 m jitter, each agent stepping to the least visited neighbour so that
// the team spreads out; nodes of different agents at the same place are
// linked (link_radius_m 2 m), as the server's map links them.
struct Mission {
  server::MissionState state;
};

Mission make_mission(int agents, int per_agent, int lattice, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::uniform_int_distribution<int> dir(0, 3);
  Mission m;
  std::vector<int> visits(static_cast<std::size_t>(lattice) * static_cast<std::size_t>(lattice), 0);
  for (int a = 0; a < agents; ++a) {
    const auto id = static_cast<core::AgentId>(a + 1);
    // Agents start at the entrance and spread out.
    int x = lattice / 2;
    int y = 0;
    double t = 0.0;
    for (int i = 0; i < per_agent; ++i) {
      api::TopoNode n;
      n.agent = id;
      n.node_id = static_cast<std::uint32_t>(i);
      n.kind = core::TopoNodeKind::kTrajectory;
      n.position = Vec3(3.0 * x + jitter(rng), 3.0 * y + jitter(rng), 0.0);
      n.stamp_s = t;
      n.pose = static_cast<core::PoseId>(i + 1);
      m.state.topo_nodes[{id, n.node_id}] = n;
      t += 2.0;
      // A step to the least visited neighbour (ties at random), as robots
      // that explore: they spread out and come back through known places
      // only when the region around them is done.
      visits[static_cast<std::size_t>(y * lattice + x)] += 1;
      int best = -1;
      int best_visits = 0;
      const int first = dir(rng);
      for (int k = 0; k < 4; ++k) {
        const int d = (first + k) % 4;
        const int nx = x + (d == 0) - (d == 1);
        const int ny = y + (d == 2) - (d == 3);
        if (nx < 0 || ny < 0 || nx >= lattice || ny >= lattice) continue;
        const int v = visits[static_cast<std::size_t>(ny * lattice + nx)];
        if (best < 0 || v < best_visits) {
          best = d;
          best_visits = v;
        }
      }
      x += (best == 0) - (best == 1);
      y += (best == 2) - (best == 3);
    }
    server::AgentState st;
    st.id = id;
    core::TrajectoryPose pose;
    pose.pose.translation() =
        m.state.topo_nodes.at({id, static_cast<std::uint32_t>(per_agent - 1)}).position;
    st.latest_pose = pose;
    m.state.agents[id] = st;
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  int nodes = 100000;
  int queries = 200;
  int agents = 20;
  int frontiers = 2000;
  int repeats = 20;
  std::uint32_t seed = 7;
  CLI::App app{"A* and team assignment on synthetic missions (issue 6)"};
  app.add_option("--nodes", nodes, "trajectory nodes in the merged map")
      ->check(CLI::Range(100, 10000000));
  app.add_option("--queries", queries, "random A* queries")->check(CLI::Range(1, 100000));
  app.add_option("--agents", agents, "agents")->check(CLI::Range(1, 1024));
  app.add_option("--frontiers", frontiers, "alive frontiers")->check(CLI::Range(1, 100000));
  app.add_option("--repeats", repeats, "assignment repetitions")->check(CLI::Range(1, 10000));
  app.add_option("--seed", seed, "random seed");
  CLI11_PARSE(app, argc, argv);

  // ---- A* vs Dijkstra on the merged map of `nodes` nodes (10 agents).
  const int map_agents = 10;
  const int lattice = static_cast<int>(std::sqrt(static_cast<double>(nodes) / 2.5));
  Mission big = make_mission(map_agents, nodes / map_agents, std::max(lattice, 4), seed);
  auto t0 = Clock::now();
  auto planner = server::TeamPlanner::build(big.state);
  const double build_ms = ms_since(t0);
  if (!planner) {
    std::fprintf(stderr, "build: %s\n", planner.error().message.c_str());
    return 1;
  }
  const core::TopometricMap& map = planner->map();
  std::printf(
      "merged map: %zu nodes, %zu edges (lattice %d x %d, 3 m), built from the state in %.0f "
      "ms\n\n",
      map.node_count(), map.edge_count(), lattice, lattice, build_ms);
  std::mt19937 rng(seed + 1);
  std::uniform_int_distribution<core::TopoNodeId> pick(
      0, static_cast<core::TopoNodeId>(map.node_count() - 1));
  std::vector<double> astar_ms;
  std::vector<double> dijkstra_ms;
  std::size_t mismatches = 0;
  std::size_t unreachable = 0;
  for (int q = 0; q < queries; ++q) {
    const core::TopoNodeId a = pick(rng);
    const core::TopoNodeId b = pick(rng);
    t0 = Clock::now();
    const auto path = map.shortest_path(a, b);
    astar_ms.push_back(ms_since(t0));
    t0 = Clock::now();
    const std::vector<double> d = map.distances_from(a);
    dijkstra_ms.push_back(ms_since(t0));
    if (!path) {
      ++unreachable;
      if (std::isfinite(d[b])) ++mismatches;
    } else if (std::abs(path->length_m - d[b]) > 1e-6 * std::max(1.0, d[b])) {
      ++mismatches;
    }
  }
  std::printf("| %d random queries | median ms | p90 ms | max ms |\n|---|---|---|---|\n", queries);
  std::printf("| A* (Euclidean heuristic) | %.2f | %.2f | %.2f |\n", percentile(astar_ms, 0.5),
              percentile(astar_ms, 0.9), percentile(astar_ms, 1.0));
  std::printf("| Dijkstra, whole map (baseline) | %.2f | %.2f | %.2f |\n",
              percentile(dijkstra_ms, 0.5), percentile(dijkstra_ms, 0.9),
              percentile(dijkstra_ms, 1.0));
  std::printf("\nlengths differing from Dijkstra: %zu; unreachable pairs: %zu\n\n", mismatches,
              unreachable);

  // ---- Team assignment: `agents` x `frontiers` on a 20,000-node mission.
  // About 1.5 nodes per lattice point: agents' paths cross and overlap in
  // places, as in a mission where they spread out.
  Mission team = make_mission(agents, std::max(20000 / agents, 10), 120, seed + 2);
  std::uniform_real_distribution<double> reward(0.5, 10.0);
  std::vector<const api::TopoNode*> all;
  for (const auto& [ref, n] : team.state.topo_nodes) all.push_back(&n);
  std::uniform_int_distribution<std::size_t> node_pick(0, all.size() - 1);
  for (int j = 0; j < frontiers; ++j) {
    const api::TopoNode& n = *all[node_pick(rng)];
    core::FrontierSummary f;
    f.owner = n.agent;
    f.uid = static_cast<std::uint64_t>(j + 1);
    f.version = 1;
    f.observer = n.position + Vec3(1.0, 0.5, 0.0);
    f.gaussian.mean = *f.observer + Vec3(1.0, 0.0, 0.0);
    f.gaussian.covariance = core::Mat3::Identity() * 0.2;
    f.reward = reward(rng);
    f.updated_s = n.stamp_s;
    team.state.frontiers[core::key_of(f)] = f;
  }
  t0 = Clock::now();
  auto tp = server::TeamPlanner::build(team.state);
  const double team_build_ms = ms_since(t0);
  if (!tp) return 1;
  std::vector<core::AgentId> ids;
  for (const auto& [id, a] : team.state.agents) ids.push_back(id);
  std::vector<double> assign_ms;
  std::size_t tasks = 0;
  for (int r = 0; r < repeats; ++r) {
    t0 = Clock::now();
    auto result = tp->assign(ids);
    assign_ms.push_back(ms_since(t0));
    if (!result) return 1;
    tasks = result->tasks.size();
  }
  server::TeamPlannerOptions one_thread;
  one_thread.threads = 1;
  auto tp1 = server::TeamPlanner::build(team.state, one_thread);
  if (!tp1) return 1;
  std::vector<double> assign1_ms;
  for (int r = 0; r < repeats; ++r) {
    t0 = Clock::now();
    auto result = tp1->assign(ids);
    assign1_ms.push_back(ms_since(t0));
    if (!result) return 1;
  }
  // The solver alone on a dense random matrix of the same shape.
  core::CostMatrix costs(static_cast<std::size_t>(agents), static_cast<std::size_t>(frontiers));
  std::uniform_real_distribution<double> u(-10.0, -0.01);
  for (double& c : costs.cost) c = u(rng);
  std::vector<double> solve_ms;
  for (int r = 0; r < repeats; ++r) {
    t0 = Clock::now();
    auto s = core::solve_assignment(costs, 0.0);
    solve_ms.push_back(ms_since(t0));
    if (!s) return 1;
  }
  std::printf(
      "team mission: %zu map nodes (%zu after contracting corridors), %zu edges, %d agents, %d "
      "frontiers, planner built in %.0f ms\n\n",
      tp->map().node_count(), tp->junction_count(), tp->map().edge_count(), agents, frontiers,
      team_build_ms);
  std::printf("| assignment, %d repetitions | median ms | max ms |\n|---|---|---|\n", repeats);
  std::printf(
      "| TeamPlanner::assign (Dijkstra per agent + discount + solve), %zu tasks, %u threads | %.2f "
      "| %.2f |\n",
      tasks, std::max(1U, std::thread::hardware_concurrency()), percentile(assign_ms, 0.5),
      percentile(assign_ms, 1.0));
  std::printf("| the same on 1 thread | %.2f | %.2f |\n", percentile(assign1_ms, 0.5),
              percentile(assign1_ms, 1.0));
  std::printf("| solve_assignment alone, %d x %d dense | %.2f | %.2f |\n", agents, frontiers,
              percentile(solve_ms, 0.5), percentile(solve_ms, 1.0));
  return mismatches == 0 ? 0 : 1;
}
