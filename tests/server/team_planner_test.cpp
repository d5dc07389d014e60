// Global planning at the base station (issue 6): the merged map, routes and
// the team assignment, on hand-built mission states.
#include "sightline/server/team_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <set>

#include "planning_scenes.h"

namespace sightline::server {
namespace {

using core::Vec3;
using test::cube_view;
using test::drive;
using test::frontier;
using test::plain;
using test::put_agent;

TeamPlanner must_build(const MissionState& s, const TeamPlannerOptions& o = plain()) {
  auto p = TeamPlanner::build(s, o);
  EXPECT_TRUE(p.ok()) << (p ? "" : p.error().message);
  return std::move(*p);
}

TEST(TeamPlanner, OptionsValidate) {
  EXPECT_TRUE(validate(TeamPlannerOptions{}).ok());
  TeamPlannerOptions o;
  o.min_distance_m = 0.0;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.max_frontiers = 0;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.discount.rho = 2.0;
  const auto s = validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("discount."), std::string::npos) << s.error().message;
  EXPECT_FALSE(TeamPlanner::build(MissionState{}, o).ok());
}

TEST(TeamPlanner, RoutesCrossFromOneAgentsMapToAnothers) {
  MissionState s;
  // Agent 1 drove east along y = 0, agent 2 came down from the north along
  // x = 30 and stopped at the corridor: the two maps meet near (30, 0).
  drive(s, 1, Vec3(0, 0, 0), Vec3(30, 0, 0));
  drive(s, 2, Vec3(30, 30, 0), Vec3(30, 1, 0));
  const auto f = frontier(s, 2, 7, Vec3(31, 29, 0), 3.0);
  const TeamPlanner p = must_build(s);
  EXPECT_GT(p.map().edge_count(), 0u);

  auto r = p.route(core::AgentId{1}, f);
  ASSERT_TRUE(r.ok()) << r.error().message;
  // From (30, 0) [agent 1's position] up to (30, 30) and over to the observer.
  EXPECT_NEAR(r->length_m, 1.0 + 29.0 + std::sqrt(2.0), 1e-6);
  EXPECT_LT((r->waypoints.front() - Vec3(30, 0, 0)).norm(), 1e-9);
  EXPECT_LT((r->waypoints.back() - Vec3(31, 29, 0)).norm(), 1e-9);
  // Between points, and the reverse.
  auto back = p.route(Vec3(31, 29, 0), Vec3(0.2, 0.1, 0));
  ASSERT_TRUE(back.ok()) << back.error().message;
  // Back down agent 2's path, across the link, west along agent 1's.
  EXPECT_NEAR(back->length_m, std::sqrt(2.0) + 29.0 + 1.0 + 30.0 + std::hypot(0.2, 0.1), 1e-6);

  // Errors name the problem.
  auto unknown = p.route(core::AgentId{1}, core::FrontierKey{2, 99});
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code, core::ErrorCode::kNotFound);
  auto nan = p.route(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0), f);
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().code, core::ErrorCode::kInvalidArgument);
  auto nobody = p.route(core::AgentId{5}, f);
  ASSERT_FALSE(nobody.ok());
  EXPECT_EQ(nobody.error().code, core::ErrorCode::kNotFound);
}

TEST(TeamPlanner, DisconnectedMapsGiveNoRouteAndNoTask) {
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(10, 0, 0));
  drive(s, 2, Vec3(0, 50, 0), Vec3(10, 50, 0));  // never met agent 1
  const auto f = frontier(s, 2, 1, Vec3(12, 50, 0), 5.0);
  const TeamPlanner p = must_build(s);
  auto r = p.route(core::AgentId{1}, f);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kNotFound);
  const std::vector<core::AgentId> team{1, 2};
  auto a = p.assign(team);
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a->tasks.size(), 1u);
  EXPECT_EQ(a->tasks[0].agent, 2u);  // only agent 2 can reach it
}

// One corridor x = -10 .. 30 (agent 1's nodes every metre, stamped x + 10);
// agent 1 at x = 0, agent 2 at x = 20.
MissionState corridor_of_two() {
  MissionState s;
  drive(s, 1, Vec3(-10, 0, 0), Vec3(30, 0, 0), 1.0);
  put_agent(s, 1, Vec3(0, 0, 0));
  put_agent(s, 2, Vec3(20, 0, 0));
  return s;
}

// Where each robot choosing greedily sends both to the same frontier, or the
// first to choose takes what the second needed, the team assignment is
// better.
TEST(TeamPlanner, AssignmentBeatsGreedyChoiceOnAHandBuiltCorridor) {
  MissionState s = corridor_of_two();
  // F1 at x = 9, reward 10: agent 1 sees 10/9 = 1.11, agent 2 10/11 = 0.91.
  // F2 at x = -2, reward 2: agent 1 sees 2/2 = 1.0, agent 2 2/22 = 0.09.
  // (Each hangs from the node at its own x: node stamps are x + 10.)
  const auto f1 = frontier(s, 1, 1, Vec3(9, 0, 0), 10.0, 19.0);
  const auto f2 = frontier(s, 1, 2, Vec3(-2, 0, 0), 2.0, 8.0);
  const TeamPlanner p = must_build(s);
  const std::vector<core::AgentId> team{1, 2};
  auto a = p.assign(team);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_EQ(a->tasks.size(), 2u);
  EXPECT_EQ(a->tasks[0].agent, 1u);
  EXPECT_EQ(a->tasks[0].frontier, f2);
  EXPECT_EQ(a->tasks[1].agent, 2u);
  EXPECT_EQ(a->tasks[1].frontier, f1);
  // Greedy: both want F1 (1.11 and 0.91); sequential greedy gives agent 1
  // F1 and agent 2 F2: 1.11 + 0.09 = 1.20 < 1.0 + 0.91.
  EXPECT_NEAR(a->total_utility, 2.0 / 2.0 + 10.0 / 11.0, 0.05);
  EXPECT_GT(a->total_utility, 10.0 / 9.0 + 2.0 / 22.0 + 0.5);
  EXPECT_NEAR(a->tasks[1].distance_m, 11.0, 0.2);
}

// An agent's geofence (its status' mission_area) binds the assignment as it
// binds the agent's own choice: the frontier outside goes to the teammate.
TEST(TeamPlanner, NoTaskLiesOutsideTheAgentsMissionArea) {
  MissionState s = corridor_of_two();
  // F at x = 22 (mean 22.5): agent 2's, by far, without a fence.
  const auto f = frontier(s, 1, 1, Vec3(22, 0, 0), 10.0, 32.0);
  const std::vector<core::AgentId> team{1, 2};
  auto a = must_build(s).assign(team);
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a->tasks.size(), 1u);
  EXPECT_EQ(a->tasks[0].agent, 2u);
  // Agent 2 fenced to x <= 22: the mean lies outside; agent 1 takes it.
  api::AgentStatus& st = s.agents[2].status.emplace();
  st.agent = 2;
  st.position = Vec3(20, 0, 0);
  st.mission_area = std::make_pair(Vec3(-50, -50, -50), Vec3(22, 50, 50));
  a = must_build(s).assign(team);
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a->tasks.size(), 1u);
  EXPECT_EQ(a->tasks[0].agent, 1u);
  EXPECT_EQ(a->tasks[0].frontier, f);
  EXPECT_EQ(a->outside_mission_area, 1u);
  // Both fenced out: nobody is sent.
  api::AgentStatus& one = s.agents[1].status.emplace();
  one.agent = 1;
  one.mission_area = st.mission_area;
  a = must_build(s).assign(team);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->tasks.empty());
  EXPECT_EQ(a->outside_mission_area, 2u);
}

TEST(TeamPlanner, NoUgvIsSentToAUavsAirborneObserver) {
  MissionState s;
  drive(s, 1, Vec3(-10, 0, 0), Vec3(30, 0, 0), 1.0);
  put_agent(s, 1, Vec3(0, 0, 0));   // a UGV
  put_agent(s, 2, Vec3(20, 0, 0));  // a UAV
  put_agent(s, 3, Vec3(10, 0, 0));  // kind not heard yet
  s.agents[1].kind = storage::AgentKind::kUgv;
  s.agents[2].kind = storage::AgentKind::kUav;
  // The UAV's frontier is next to the UGV (and far from the UAV): the UGV
  // would take it, were its observer not airborne.
  const auto uav_frontier = frontier(s, 2, 1, Vec3(1, 0, 0), 10.0, 11.0);
  const TeamPlanner p = must_build(s);
  const std::vector<core::AgentId> ugv{1};
  auto a = p.assign(ugv);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_TRUE(a->tasks.empty()) << "frontier " << a->tasks[0].frontier.owner << "/"
                                << a->tasks[0].frontier.uid;
  const std::vector<core::AgentId> team{1, 2, 3};
  a = p.assign(team);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_EQ(a->tasks.size(), 1u);
  EXPECT_EQ(a->tasks[0].frontier, uav_frontier);
  EXPECT_EQ(a->tasks[0].agent, 3u) << "the nearest agent that may take it";
  EXPECT_FALSE(can_reach_observer(storage::AgentKind::kUgv, storage::AgentKind::kUav));
  EXPECT_TRUE(can_reach_observer(storage::AgentKind::kUav, storage::AgentKind::kUgv));
  EXPECT_TRUE(can_reach_observer(storage::AgentKind::kUgv, storage::AgentKind::kUgv));
  EXPECT_TRUE(can_reach_observer(storage::AgentKind::kUgv, storage::AgentKind::kUnknown));
}

// The contracted search (leaves as spurs, corridors as chains) agrees with
// A* on the whole map also where no node branches: a closed ring with
// frontiers hanging from it, agents on it and on a frontier's spur.
TEST(TeamPlanner, ContractedDistancesMatchRoutesOnARingWithoutJunctions) {
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(20, 0, 0), 2.0);
  drive(s, 1, Vec3(20, 2, 0), Vec3(20, 20, 0), 2.0);
  drive(s, 1, Vec3(18, 20, 0), Vec3(0, 20, 0), 2.0);
  drive(s, 1, Vec3(0, 18, 0), Vec3(0, 2, 0), 2.0);
  // Close the ring: the last node back to the first.
  std::uint32_t last = 0;
  for (const auto& [ref, n] : s.topo_nodes) last = std::max(last, ref.node_id);
  api::TopoEdge closing;
  closing.agent = 1;
  closing.from = last;
  closing.to = 0;
  closing.kind = api::TopoEdgeKind::kTraversable;
  s.topo_edges[{1, last, 0}] = closing;
  std::vector<core::AgentId> team;
  const Vec3 places[] = {Vec3(3, 0.2, 0), Vec3(20.2, 11, 0), Vec3(9, 20, 0)};
  for (std::size_t i = 0; i < 3; ++i) {
    put_agent(s, static_cast<core::AgentId>(i + 2), places[i]);
    team.push_back(static_cast<core::AgentId>(i + 2));
  }
  std::uint64_t uid = 1;
  for (const Vec3& at : {Vec3(5, 0.5, 0), Vec3(19.5, 15, 0), Vec3(0.5, 9, 0), Vec3(12, 19.5, 0)}) {
    frontier(s, 1, uid++, at, 5.0);
  }
  const TeamPlanner p = must_build(s);
  ASSERT_EQ(p.skipped_reports(), 0u) << "the closing edge is on the map";
  for (std::size_t n = 1; n <= team.size(); ++n) {
    auto a = p.assign(std::span(team).first(n));
    ASSERT_TRUE(a.ok()) << a.error().message;
    ASSERT_EQ(a->tasks.size(), n);
    for (const TeamTask& t : a->tasks) {
      auto r = p.route(t.agent, t.frontier);
      ASSERT_TRUE(r.ok());
      EXPECT_NEAR(t.distance_m, r->length_m, 1e-6) << "agent " << t.agent;
    }
  }
}

// Random small teams: the assignment is the best over every injective
// choice (brute force), never gives a frontier to two agents, and is never
// worse than sequential greedy choice.
TEST(TeamPlanner, AssignmentIsOptimalOnRandomTeams) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> coord(-20.0, 20.0);
  std::uniform_real_distribution<double> reward(0.5, 10.0);
  int strictly_better_than_greedy = 0;
  for (int trial = 0; trial < 40; ++trial) {
    MissionState s;
    // A connected plus-shaped map driven by agent 1.
    drive(s, 1, Vec3(-20, 0, 0), Vec3(20, 0, 0), 2.0);
    drive(s, 1, Vec3(0, -20, 0), Vec3(0, 20, 0), 2.0);
    const int n_agents = 2 + trial % 3;
    const int n_frontiers = 2 + trial % 4;
    std::vector<core::AgentId> team;
    for (int i = 0; i < n_agents; ++i) {
      const bool on_x = rng() % 2 == 0;
      const double c = coord(rng);
      put_agent(s, static_cast<core::AgentId>(i + 1), on_x ? Vec3(c, 0, 0) : Vec3(0, c, 0));
      team.push_back(static_cast<core::AgentId>(i + 1));
    }
    for (int j = 0; j < n_frontiers; ++j) {
      const bool on_x = rng() % 2 == 0;
      const double c = coord(rng);
      frontier(s, 1, static_cast<std::uint64_t>(j + 1), on_x ? Vec3(c, 0.5, 0) : Vec3(0.5, c, 0),
               reward(rng));
    }
    const TeamPlanner p = must_build(s);
    auto a = p.assign(team);
    ASSERT_TRUE(a.ok());
    // Utilities as the planner defines them, from its own routes.
    std::vector<std::vector<double>> u(team.size(), std::vector<double>(n_frontiers, 0.0));
    for (std::size_t i = 0; i < team.size(); ++i) {
      for (int j = 0; j < n_frontiers; ++j) {
        const core::FrontierKey k{1, static_cast<std::uint64_t>(j + 1)};
        auto r = p.route(team[i], k);
        ASSERT_TRUE(r.ok());
        u[i][j] = s.frontiers.at(k).reward / std::max(r->length_m, 1.0);
      }
    }
    // Brute force over assignments (each agent a frontier or none).
    double best = 0.0;
    std::vector<int> choice(team.size(), -1);
    const auto search = [&](auto&& self, std::size_t i, std::vector<bool>& used, double total) {
      if (i == team.size()) {
        best = std::max(best, total);
        return;
      }
      self(self, i + 1, used, total);
      for (int j = 0; j < n_frontiers; ++j) {
        if (used[j]) continue;
        used[j] = true;
        self(self, i + 1, used, total + u[i][j]);
        used[j] = false;
      }
    };
    std::vector<bool> used(n_frontiers, false);
    search(search, 0, used, 0.0);
    EXPECT_NEAR(a->total_utility, best, 1e-6 * std::max(1.0, best)) << "trial " << trial;
    std::set<core::FrontierKey> given;
    for (const TeamTask& t : a->tasks) {
      EXPECT_TRUE(given.insert(t.frontier).second);
      // The contracted search agrees with A* on the map.
      auto r = p.route(t.agent, t.frontier);
      ASSERT_TRUE(r.ok());
      EXPECT_NEAR(t.distance_m, r->length_m, 1e-6) << "trial " << trial;
    }
    // Sequential greedy, agents in id order.
    std::vector<bool> taken(n_frontiers, false);
    double greedy = 0.0;
    for (std::size_t i = 0; i < team.size(); ++i) {
      int pick = -1;
      for (int j = 0; j < n_frontiers; ++j) {
        if (!taken[j] && (pick < 0 || u[i][j] > u[i][pick])) pick = j;
      }
      if (pick >= 0) {
        taken[pick] = true;
        greedy += u[i][pick];
      }
    }
    EXPECT_GE(a->total_utility, greedy - 1e-9);
    if (a->total_utility > greedy + 1e-6) ++strictly_better_than_greedy;
  }
  EXPECT_GT(strictly_better_than_greedy, 0);
}

// Eq. 14 at the server: trajectories discount, and so do the goals of agents
// that keep their own selection; an agent is not discounted by being assigned.
TEST(TeamPlanner, TrajectoriesAndOtherAgentsGoalsDiscount) {
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(30, 0, 0), 1.0);
  put_agent(s, 1, Vec3(0, 0, 0));
  put_agent(s, 2, Vec3(30, 0, 0));
  // 10 m off the corridor's nodes (eta_d = 6 m): only goals discount it.
  const auto far = frontier(s, 1, 1, Vec3(15, 10, 0), 5.0, 15.0);
  TeamPlannerOptions o;  // rho = 0.2, eta_d = 6 m
  {
    const TeamPlanner p = must_build(s, o);
    const std::vector<core::AgentId> one{1};
    auto a = p.assign(one);
    ASSERT_TRUE(a.ok());
    ASSERT_EQ(a->tasks.size(), 1u);
    EXPECT_NEAR(a->tasks[0].discount, 1.0, 1e-12);
  }
  // Agent 2 keeps its own goal at the frontier's observer: agent 1's
  // assignment sees it discounted once more.
  api::AgentStatus& st = s.agents[2].status.emplace();
  st.agent = 2;
  st.goal = Vec3(15, 10, 0);
  {
    const TeamPlanner p = must_build(s, o);
    const std::vector<core::AgentId> one{1};
    auto a = p.assign(one);
    ASSERT_TRUE(a.ok());
    ASSERT_EQ(a->tasks.size(), 1u);
    EXPECT_EQ(a->tasks[0].frontier, far);
    EXPECT_NEAR(a->tasks[0].discount, 0.2, 1e-9);  // rho: a goal at the observer
    // Assigning both: agent 2's goal is being replaced, so it does not count.
    const std::vector<core::AgentId> both{1, 2};
    auto b = p.assign(both);
    ASSERT_TRUE(b.ok());
    ASSERT_EQ(b->tasks.size(), 1u);
    EXPECT_NEAR(b->tasks[0].discount, 1.0, 1e-12);
  }
  // Agent 2's goal one storey over the observer (3.5 m up counts as 10.5 m,
  // DiscountOptions::vertical_weight): a slab between, it does not count;
  // with the paper's plain distance it does.
  st.goal = Vec3(15, 10, 3.5);
  for (const double w : {3.0, 1.0}) {
    o.discount.vertical_weight = w;
    const TeamPlanner p = must_build(s, o);
    const std::vector<core::AgentId> one{1};
    auto a = p.assign(one);
    ASSERT_TRUE(a.ok());
    ASSERT_EQ(a->tasks.size(), 1u);
    EXPECT_NEAR(a->tasks[0].discount, w > 1.0 ? 1.0 : core::discount_factor(0.2, 6.0, 3.5), 1e-9)
        << w;
  }
}

TEST(TeamPlanner, AFrontierATeammateHasSeenIsNotAssigned) {
  // Agents 1 and 2 on one corridor; agent 1's frontier at x = 10.
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(9, 0, 0));
  drive(s, 2, Vec3(9, 0, 0), Vec3(3, 0, 0));
  const core::FrontierKey f = frontier(s, 1, 1, Vec3(10, 0, 0), 1.0);
  const std::vector<core::AgentId> both{1, 2};
  ViewpointIndexCache cache;

  // Agent 1's own view around it does not prune it; a teammate's view that
  // ends before it does not either.
  s.viewpoints[{1, 1}] = cube_view(1, 1, Vec3(8, 0, 0), 6.0);
  s.viewpoints[{2, 1}] = cube_view(2, 1, Vec3(5, 0, 0), 3.0);
  TeamPlanner p = must_build(s, plain());
  EXPECT_FALSE(p.observed_by(f));
  auto a = p.assign(both);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->tasks.size(), 1u);
  EXPECT_EQ(a->frontiers_pruned, 0u);

  // Agent 2 saw past it (its mesh 8 m out, the frontier 5 m away).
  s.viewpoints[{2, 2}] = cube_view(2, 2, Vec3(5, 0, 0.5), 8.0);
  auto built = TeamPlanner::build(s, plain(), &cache);
  ASSERT_TRUE(built.ok());
  EXPECT_EQ(built->observed_by(f), (api::ViewpointKey{2, 2}));
  a = built->assign(both);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->tasks.empty());
  EXPECT_EQ(a->frontiers_pruned, 1u);
  EXPECT_TRUE(built->route(core::AgentId{2}, f).ok()) << "still on the map";
  EXPECT_GE(cache.size(), 1u);

  // Switched off, it is assigned again; the cache forgets dropped views.
  TeamPlannerOptions o = plain();
  o.prune_observed = false;
  EXPECT_EQ(must_build(s, o).assign(both)->tasks.size(), 1u);
  s.viewpoints.clear();
  built = TeamPlanner::build(s, plain(), &cache);
  cache.prune();
  EXPECT_EQ(cache.size(), 0u);
  o = plain();
  o.observe_range_m = 0.0;
  EXPECT_FALSE(validate(o).ok());
}

// A cap of the d_max sphere, the typical open frontier, as its owner
// summarises it: the Gaussian of points spread evenly over the cap (half
// angle `half_angle` around `axis`, radius `r` about `centre`).
core::Gaussian3 cap_gaussian(const Vec3& centre, const Vec3& axis, double r, double half_angle) {
  const Vec3 x = axis.normalized();
  const Vec3 y = x.unitOrthogonal();
  const Vec3 z = x.cross(y);
  std::vector<Vec3> pts;
  constexpr int rings = 40;
  constexpr int around = 72;
  for (int i = 0; i < rings; ++i) {
    // Even in cos(a): equal areas (Archimedes).
    const double c = 1.0 - (1.0 - std::cos(half_angle)) * (i + 0.5) / rings;
    const double s = std::sqrt(1.0 - c * c);
    for (int j = 0; j < around; ++j) {
      const double b = 2.0 * M_PI * j / around;
      pts.push_back(centre + r * (c * x + s * std::cos(b) * y + s * std::sin(b) * z));
    }
  }
  core::Gaussian3 g;
  g.mean = Vec3::Zero();
  for (const Vec3& p : pts) g.mean += p;
  g.mean /= static_cast<double>(pts.size());
  g.covariance = core::Mat3::Zero();
  for (const Vec3& p : pts) g.covariance += (p - g.mean) * (p - g.mean).transpose();
  g.covariance /= static_cast<double>(pts.size());
  return g;
}

TEST(TeamPlanner, TeammatesThatSawTheSameBoundaryDoNotPruneEachOther) {
  // Two robots at the start, 0.2 m apart, each with its first view: space
  // seen 8.8 m all round (the cube's faces stand for the range sphere).
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(3, 0, 0));
  drive(s, 2, Vec3(0.2, 0, 0), Vec3(3.2, 0, 0));
  s.viewpoints[{1, 1}] = cube_view(1, 1, Vec3(0, 0, 0), 8.8);
  s.viewpoints[{2, 1}] = cube_view(2, 1, Vec3(0.2, 0, 0), 8.8);
  // Each one's open frontier towards +y: a cap of its own sphere, 150 m^2
  // (half angle 48 degrees); its mean lies 1.3 m short of the sphere.
  const double half = std::acos(1.0 - 150.0 / (2.0 * M_PI * 8.8 * 8.8));
  const auto f1 = frontier(s, 1, 1, Vec3(0, 3, 0), 1.0);
  s.frontiers.at(f1).gaussian = cap_gaussian(Vec3(0, 0, 0), Vec3(0, 1, 0), 8.8, half);
  const auto f2 = frontier(s, 2, 1, Vec3(0.2, 3, 0), 1.0);
  s.frontiers.at(f2).gaussian = cap_gaussian(Vec3(0.2, 0, 0), Vec3(0, 1, 0), 8.8, half);
  ASSERT_LT(s.frontiers.at(f1).gaussian.mean.norm(), 8.8 - 1.0);
  // A small frontier 4 m out (a doorway seen face-on) that agent 2's view
  // saw through: that one is pruned.
  const auto door = frontier(s, 1, 2, Vec3(0, -3, 0), 1.0);
  s.frontiers.at(door).gaussian.mean = Vec3(0, -4, 0);
  s.frontiers.at(door).gaussian.covariance = core::Vec3(0.1, 0.01, 0.1).asDiagonal();

  const TeamPlanner p = must_build(s, plain());
  EXPECT_FALSE(p.observed_by(f1));
  EXPECT_FALSE(p.observed_by(f2));
  EXPECT_EQ(p.observed_by(door), (api::ViewpointKey{2, 1}));
  const std::vector<core::AgentId> both{1, 2};
  const auto a = p.assign(both);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->tasks.size(), 2u);
  EXPECT_EQ(a->frontiers_pruned, 1u);

  // Testing the mean alone (no extent) prunes both caps: each robot's
  // frontier "observed" by the other's identical view.
  TeamPlannerOptions mean_only = plain();
  mean_only.observe_extent_sigmas = 0.0;
  const TeamPlanner q = must_build(s, mean_only);
  EXPECT_TRUE(q.observed_by(f1));
  EXPECT_TRUE(q.observed_by(f2));
  mean_only.observe_extent_sigmas = -1.0;
  EXPECT_FALSE(validate(mean_only).ok());
}

TEST(TeamPlanner, FrontiersWithoutObserverAreNotAssignedAndLimitsHold) {
  MissionState s;
  drive(s, 1, Vec3(0, 0, 0), Vec3(10, 0, 0));
  const auto f = frontier(s, 1, 1, Vec3(5, 0, 0), 3.0);
  s.frontiers.at(f).observer.reset();
  const TeamPlanner p = must_build(s);
  const std::vector<core::AgentId> team{1};
  auto a = p.assign(team);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->tasks.empty());
  EXPECT_EQ(a->frontiers_considered, 0u);
  // Routable all the same (to its mean).
  EXPECT_TRUE(p.route(core::AgentId{1}, f).ok());

  TeamPlannerOptions o = plain();
  o.max_agents = 2;
  const TeamPlanner q = must_build(s, o);
  const std::vector<core::AgentId> three{1, 2, 3};
  auto too_many = q.assign(three);
  ASSERT_FALSE(too_many.ok());
  EXPECT_EQ(too_many.error().code, core::ErrorCode::kLimitExceeded);
  // An agent with no position is reported, not an error.
  const std::vector<core::AgentId> ghost{1, 9};
  auto g = q.assign(ghost);
  ASSERT_TRUE(g.ok());
  ASSERT_EQ(g->agents_not_on_map.size(), 1u);
  EXPECT_EQ(g->agents_not_on_map[0], 9u);
}

}  // namespace
}  // namespace sightline::server
