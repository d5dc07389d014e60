// Observer planning (paper III-C, eq. 10-13) on analytic scenes through the
// single-viewpoint pipeline, and eq. 12 on hand-made triangles.
#include "sightline/core/observer_planning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "scenes.h"
#include "sightline/core/frontier_pipeline.h"

namespace sightline::test {
namespace {

using core::ObserverOptions;
using core::ObserverTriangle;
using core::TraversableGraph;
using core::ViewpointFrontiers;

// A 6 x 5 x 3 m room, floor at z = 0, a sensor 1.2 m above the floor.
const Box kRoom{Vec3(-3, -2.5, 0), Vec3(3, 2.5, 3)};
const Vec3 kEye(0.4, -0.3, 1.2);

ViewpointFrontiers run(const Scene& scene, const Vec3& eye) {
  const core::VoxelCache cache = cache_from(scene, eye);
  auto r = core::compute_viewpoint_frontiers(cache, eye, core::FrontierPipelineOptions{});
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

TraversableGraph graph_of(const ViewpointFrontiers& vf, const ObserverOptions& o = {}) {
  auto g = core::build_traversable_graph(vf.mesh, vf.viewpoint, o);
  EXPECT_TRUE(g.ok()) << (g.ok() ? "" : g.error().message);
  return std::move(g).value();
}

// Distance from p to the nearest wall of the room, horizontally.
double wall_clearance(const Vec3& p) {
  return std::min(
      {p.x() - kRoom.lo.x(), kRoom.hi.x() - p.x(), p.y() - kRoom.lo.y(), kRoom.hi.y() - p.y()});
}

// The largest frontier whose mean lies beyond x (towards the +x wall).
const core::Frontier* frontier_beyond_x(const ViewpointFrontiers& vf, double x) {
  const core::Frontier* best = nullptr;
  for (const core::Frontier& f : vf.frontiers) {
    if (f.gaussian.mean.x() > x && (!best || f.area_m2 > best->area_m2)) best = &f;
  }
  return best;
}

TEST(ObserverPlanning, OptionsValidateNamesTheField) {
  EXPECT_TRUE(core::validate(ObserverOptions{}).ok());
  ObserverOptions o;
  o.clearance_m = -1;
  auto s = core::validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("clearance_m"), std::string::npos);
  o = {};
  o.max_normal_angle_deg = 120;
  s = core::validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("max_normal_angle_deg"), std::string::npos);
  o = {};
  o.subsample_m = 0;
  EXPECT_FALSE(core::validate(o).ok());
  o = {};
  o.min_range_m = 0;
  EXPECT_FALSE(core::validate(o).ok());
  // Invalid options and a non-finite agent are errors, not crashes.
  core::FrontierMesh empty;
  o = {};
  o.start_radius_m = -1;
  EXPECT_FALSE(core::build_traversable_graph(empty, Vec3::Zero(), o).ok());
  EXPECT_FALSE(core::build_traversable_graph(empty, Vec3(NAN, 0, 0), {}).ok());
  auto g = core::build_traversable_graph(empty, Vec3::Zero(), {});
  ASSERT_TRUE(g.ok());
  EXPECT_TRUE(g->empty());
  EXPECT_EQ(g->start, -1);
}

TEST(ObserverPlanning, RewardFollowsEquation12) {
  ObserverTriangle t;
  t.centroid = Vec3(0, 0, 1);
  t.normal = Vec3(-1, 0, 0);
  t.area_m2 = 0.5;
  ObserverOptions o;
  // Straight in front at 3 m: A / 3 (d^2 / r - r).
  EXPECT_NEAR(core::observer_reward(Vec3(-3, 0, 1), t, o), 0.5 / 3 * (81.0 / 3 - 3), 1e-12);
  // The full dynamic range: A / 3 (d^3 / r^2 - r).
  o.reduced_dynamic_range = false;
  EXPECT_NEAR(core::observer_reward(Vec3(-3, 0, 1), t, o), 0.5 / 3 * (729.0 / 9 - 3), 1e-12);
  o = {};
  // cos+ of 60 degrees halves it.
  const Vec3 oblique =
      t.centroid + 3.0 * Vec3(-std::cos(std::numbers::pi / 3), std::sin(std::numbers::pi / 3), 0);
  EXPECT_NEAR(core::observer_reward(oblique, t, o), 0.5 * 0.5 / 3 * (81.0 / 3 - 3), 1e-12);
  // Behind the triangle, beyond d_max, or beyond the observer distance: nothing.
  EXPECT_EQ(core::observer_reward(Vec3(3, 0, 1), t, o), 0.0);
  EXPECT_EQ(core::observer_reward(Vec3(-9.5, 0, 1), t, o), 0.0);
  o.max_observer_distance_m = 2.0;
  EXPECT_EQ(core::observer_reward(Vec3(-3, 0, 1), t, o), 0.0);
  o = {};
  // Closer is better; below min_range_m it no longer grows.
  EXPECT_GT(core::observer_reward(Vec3(-2, 0, 1), t, o),
            core::observer_reward(Vec3(-4, 0, 1), t, o));
  EXPECT_DOUBLE_EQ(core::observer_reward(Vec3(-0.5, 0, 1), t, o),
                   core::observer_reward(Vec3(-1.0, 0, 1), t, o));
  // Twice the area, twice the reward.
  ObserverTriangle big = t;
  big.area_m2 = 1.0;
  EXPECT_NEAR(core::observer_reward(Vec3(-3, 0, 1), big, o),
              2 * core::observer_reward(Vec3(-3, 0, 1), t, o), 1e-12);
}

TEST(ObserverPlanning, TrianglesTakeTheirNormalFromTheWinding) {
  const std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(2, 0, 0)};
  const std::vector<core::Triangle> tris = {{0, 1, 2}, {0, 2, 1}, {0, 1, 3}};  // last degenerate
  const auto out = core::observer_triangles(v, tris);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR((out[0].normal - Vec3::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out[1].normal + Vec3::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(out[0].area_m2, 0.5, 1e-12);
  EXPECT_NEAR((out[0].centroid - Vec3(1.0 / 3, 1.0 / 3, 0)).norm(), 0.0, 1e-12);
  const std::vector<core::Triangle> bad = {{0, 1, 7}};
  EXPECT_THROW((void)core::observer_triangles(v, bad), std::logic_error);
}

TEST(ObserverPlanning, BestObserverIsTheArgmaxOverNodes) {
  // Brute force over the nodes of a hand-made graph.
  TraversableGraph g;
  for (int i = 0; i < 20; ++i) g.nodes.push_back(Vec3(-1.0 - 0.4 * i, 0.3 * (i % 5) - 0.6, 0));
  g.start = 0;
  std::vector<ObserverTriangle> tris;
  for (int k = 0; k < 5; ++k) {
    tris.push_back(ObserverTriangle{Vec3(0, 0.5 * k - 1.0, 1.0), Vec3(-1, 0, 0), 0.3});
  }
  const ObserverOptions o;
  const core::ObserverChoice c = core::best_observer(tris, g, o);
  ASSERT_TRUE(c.observer.has_value());
  double best = -1;
  int best_i = -1;
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    double s = 0;
    for (const auto& t : tris) s += core::observer_reward(g.nodes[i], t, o);
    if (s > best) {
      best = s;
      best_i = static_cast<int>(i);
    }
  }
  EXPECT_EQ(c.node, best_i);
  EXPECT_DOUBLE_EQ(c.reward, best);
  EXPECT_EQ(*c.observer, g.nodes[static_cast<std::size_t>(best_i)]);
  // No node: no observer.
  EXPECT_FALSE(core::best_observer(tris, TraversableGraph{}, o).observer.has_value());
  // Every node behind the frontier: no observer either.
  TraversableGraph behind;
  behind.nodes = {Vec3(2, 0, 0), Vec3(3, 0, 0)};
  const auto none = core::best_observer(tris, behind, o);
  EXPECT_FALSE(none.observer.has_value());
  EXPECT_EQ(none.reward, 0.0);
}

TEST(ObserverPlanning, RoomGraphLiesOnTheFloorClearOfWalls) {
  const Box door{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)};
  Scene scene;
  scene.add_box(kRoom, {door});
  const ViewpointFrontiers vf = run(scene, kEye);
  const TraversableGraph g = graph_of(vf);
  ASSERT_GE(g.start, 0);
  EXPECT_GT(g.nodes.size(), 8u);
  EXPECT_EQ(g.counts.reachable, g.nodes.size());
  EXPECT_GE(g.counts.traversable, g.counts.clear);
  for (const Vec3& p : g.nodes) {
    EXPECT_LT(std::abs(p.z()), 0.15) << "node off the floor " << p.transpose();
    EXPECT_GT(wall_clearance(p), 0.5 - 0.2) << "node at a wall " << p.transpose();
  }
  // The start node is under the agent.
  const Vec3& s = g.nodes[static_cast<std::size_t>(g.start)];
  EXPECT_LT(std::hypot(s.x() - kEye.x(), s.y() - kEye.y()), 1.0) << s.transpose();
  // Nodes of one patch are at least subsample_m apart.
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    for (std::size_t j = i + 1; j < g.nodes.size(); ++j) {
      EXPECT_GE((g.nodes[i] - g.nodes[j]).norm(), 0.8 - 1e-9);
    }
  }
  // Connected: every node reached from the start over the edges.
  std::vector<int> seen(g.nodes.size(), 0);
  std::vector<std::int32_t> stack = {g.start};
  seen[static_cast<std::size_t>(g.start)] = 1;
  while (!stack.empty()) {
    const std::int32_t u = stack.back();
    stack.pop_back();
    for (const auto& [a, b] : g.edges) {
      const std::int32_t v = a == u ? b : (b == u ? a : -1);
      if (v >= 0 && !seen[static_cast<std::size_t>(v)]) {
        seen[static_cast<std::size_t>(v)] = 1;
        stack.push_back(v);
      }
    }
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(g.nodes.size()));
  // The floor covers much of the room: a node within 1 m of most floor points
  // at least 0.7 m from the walls.
  int covered = 0;
  int total = 0;
  for (double x = -2.2; x <= 2.2; x += 0.4) {
    for (double y = -1.7; y <= 1.7; y += 0.4) {
      ++total;
      const Vec3 p(x, y, 0);
      covered += core::nearest_node(g, p, 1.0) >= 0 ? 1 : 0;
    }
  }
  EXPECT_GT(covered, total * 3 / 4) << covered << " of " << total;
}

TEST(ObserverPlanning, CeilingsAreNotGroundUnlessThePaperFormIsAsked) {
  Scene scene;
  scene.add_box(kRoom);
  const ViewpointFrontiers vf = run(scene, kEye);
  const TraversableGraph signed_test = graph_of(vf);
  ObserverOptions paper;
  paper.absolute_normal_test = true;
  const TraversableGraph absolute = graph_of(vf, paper);
  // |e_z . xi| also accepts the ceiling's vertices...
  EXPECT_GT(absolute.counts.traversable, signed_test.counts.traversable + 50);
  EXPECT_GT(absolute.counts.nodes, signed_test.counts.nodes);
  // ... which are not reachable from the floor, so the reachable graph agrees.
  EXPECT_EQ(absolute.nodes.size(), signed_test.nodes.size());
  for (const Vec3& p : signed_test.nodes) EXPECT_LT(p.z(), 0.15);
}

TEST(ObserverPlanning, DoorwayObserverIsOnTheFloorReachableAndSeesTheFrontier) {
  const Box door{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)};
  Scene scene;
  scene.add_box(kRoom, {door});
  const ViewpointFrontiers vf = run(scene, kEye);
  const core::Frontier* f = frontier_beyond_x(vf, 2.5);
  ASSERT_NE(f, nullptr);
  const TraversableGraph g = graph_of(vf);
  const auto tris = core::observer_triangles(*f);
  ASSERT_FALSE(tris.empty());
  const core::ObserverChoice c = core::best_observer(tris, g, {});
  ASSERT_TRUE(c.observer.has_value());
  const Vec3 o = *c.observer;
  EXPECT_GT(c.reward, 0.0);
  // On the floor, inside the room, in the graph (so reachable).
  EXPECT_LT(std::abs(o.z()), 0.15);
  EXPECT_TRUE(kRoom.contains(o, 1e-6));
  EXPECT_NE(std::find(g.nodes.begin(), g.nodes.end(), o), g.nodes.end());
  // A sensor 1 m above it sees through most of the doorway (a grid of points
  // just beyond the opening), so it would observe the space behind it.
  const Vec3 eye = o + Vec3(0, 0, 1.0);
  int seen = 0;
  int total = 0;
  for (double y = 0.3; y <= 1.1; y += 0.1) {
    for (double z = 0.1; z <= 1.9; z += 0.1) {
      ++total;
      seen += scene.occluded(eye, Vec3(3.2, y, z), 1e-6) ? 0 : 1;
    }
  }
  EXPECT_GT(seen, total * 3 / 4) << "observer " << o.transpose();
  // It is the best node: no other node of the graph does better (eq. 13).
  for (const Vec3& n : g.nodes) {
    double s = 0;
    for (const auto& t : tris) s += core::observer_reward(n, t, {});
    EXPECT_LE(s, c.reward + 1e-9);
  }
}

TEST(ObserverPlanning, LargerDoorwayEarnsMoreAndCloserNodesEarnMore) {
  const Box narrow{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.0, 2.0)};
  const Box wide{Vec3(2.9, -1.2, -0.1), Vec3(3.1, 1.2, 2.0)};
  Scene a;
  a.add_box(kRoom, {narrow});
  Scene b;
  b.add_box(kRoom, {wide});
  const ViewpointFrontiers va = run(a, kEye);
  const ViewpointFrontiers vb = run(b, kEye);
  const core::Frontier* fa = frontier_beyond_x(va, 2.5);
  const core::Frontier* fb = frontier_beyond_x(vb, 2.5);
  ASSERT_NE(fa, nullptr);
  ASSERT_NE(fb, nullptr);
  const auto ca = core::best_observer(core::observer_triangles(*fa), graph_of(va), {});
  const auto cb = core::best_observer(core::observer_triangles(*fb), graph_of(vb), {});
  ASSERT_TRUE(ca.observer && cb.observer);
  EXPECT_GT(cb.reward, 1.5 * ca.reward) << ca.reward << " vs " << cb.reward;

  // Along the room's axis towards the door, the reward grows.
  const auto tris = core::observer_triangles(*fb);
  double previous = 0;
  for (double x = -2.0; x <= 2.0; x += 1.0) {
    double s = 0;
    for (const auto& t : tris) s += core::observer_reward(Vec3(x, 0, 0), t, {});
    EXPECT_GT(s, previous) << "at x = " << x;
    previous = s;
  }
}

TEST(ObserverPlanning, LowWallCutsReachability) {
  // A 10 m long hall with a 0.5 m high, 0.2 m thick wall across it at x = 1:
  // the sensor sees the floor beyond it, but that floor is not reachable.
  const Box hall{Vec3(-3, -2.5, 0), Vec3(7, 2.5, 3)};
  const Vec3 eye(-1.0, 0.2, 1.2);
  Scene scene;
  scene.add_box(hall);
  scene.add_box(Box{Vec3(1.0, -2.5, 0), Vec3(1.2, 2.5, 0.5)});
  const ViewpointFrontiers vf = run(scene, eye);
  const TraversableGraph g = graph_of(vf);
  ASSERT_GE(g.start, 0);
  EXPECT_GT(g.counts.nodes, g.counts.reachable) << "no floor seen beyond the wall";
  EXPECT_GT(g.nodes.size(), 5u);
  for (const Vec3& p : g.nodes) EXPECT_LT(p.x(), 1.0) << p.transpose();
  // Without the wall, the same floor is reachable.
  Scene open;
  open.add_box(hall);
  const TraversableGraph all = graph_of(run(open, eye));
  const auto beyond =
      std::count_if(all.nodes.begin(), all.nodes.end(), [](const Vec3& p) { return p.x() > 2.5; });
  EXPECT_GT(beyond, 3);
}

TEST(ObserverPlanning, RaisedPlatformIsNotReachable) {
  // A 0.4 m step up onto a 2.4 x 2.4 m platform in the room's -x half.
  Scene scene;
  scene.add_box(kRoom);
  const Box platform{Vec3(-2.9, -1.2, 0), Vec3(-0.5, 1.2, 0.4)};
  scene.add_box(platform);
  const ViewpointFrontiers vf = run(scene, kEye);
  const TraversableGraph g = graph_of(vf);
  ASSERT_GE(g.start, 0);
  EXPECT_GT(g.counts.nodes, g.counts.reachable);
  for (const Vec3& p : g.nodes) EXPECT_LT(p.z(), 0.2) << "node on the platform " << p.transpose();
  // With the platform top as the only ground near the agent, the agent starts
  // there and the floor is the part cut off.
  const Vec3 up_eye(-1.7, 0.0, 1.6);
  const ViewpointFrontiers vu = run(scene, up_eye);
  const TraversableGraph gu = graph_of(vu);
  ASSERT_GE(gu.start, 0);
  for (const Vec3& p : gu.nodes) EXPECT_GT(p.z(), 0.2) << "node off the platform " << p.transpose();
  // From above, the step down shows no wall, only edges across its shadow:
  // without the step limit they join the platform to the floor.
  ObserverOptions no_step_limit;
  no_step_limit.max_step_m = 10.0;
  const TraversableGraph leak = graph_of(vu, no_step_limit);
  EXPECT_TRUE(
      std::any_of(leak.nodes.begin(), leak.nodes.end(), [](const Vec3& p) { return p.z() < 0.2; }));
}

TEST(ObserverPlanning, NothingIsReachableWithoutGroundNearTheAgent) {
  Scene scene;
  scene.add_box(kRoom);
  const ViewpointFrontiers vf = run(scene, kEye);
  ObserverOptions o;
  o.start_radius_m = 0.5;  // the floor is 1.2 m below the sensor
  const TraversableGraph g = graph_of(vf, o);
  EXPECT_TRUE(g.empty());
  EXPECT_EQ(g.start, -1);
  EXPECT_GT(g.counts.nodes, 0u);
}

TEST(ObserverPlanning, AppendJoinsGraphsOfSeveralUpdates) {
  TraversableGraph a;
  a.nodes = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  a.edges = {{0, 1}};
  a.start = 0;
  TraversableGraph b;
  b.nodes = {Vec3(5, 0, 0), Vec3(6, 0, 0), Vec3(7, 0, 0)};
  b.edges = {{0, 1}, {1, 2}};
  b.start = 2;
  a.append(b);
  ASSERT_EQ(a.nodes.size(), 5u);
  EXPECT_EQ(a.start, 0);
  ASSERT_EQ(a.edges.size(), 3u);
  EXPECT_EQ(a.edges[1], (std::pair<std::int32_t, std::int32_t>(2, 3)));
  EXPECT_EQ(a.edges[2], (std::pair<std::int32_t, std::int32_t>(3, 4)));
  TraversableGraph empty;
  empty.append(b);
  EXPECT_EQ(empty.start, 2);
  // An observer can now come from either update.
  const std::vector<ObserverTriangle> tris = {{Vec3(9, 0, 1), Vec3(-1, 0, 0), 1.0}};
  EXPECT_EQ(core::best_observer(tris, a, {}).node, 4);
}

}  // namespace
}  // namespace sightline::test
