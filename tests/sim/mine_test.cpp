// The procedural mine, checked by ray casting through it: closed surface,
// walkable floors, ramps within the UGV's slope, loops that are really open,
// capped dead ends; and its graph (junction degrees, cycles, lengths).

#include "sightline/sim/mine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "sightline/sim/random.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/vehicle_limits.h"

namespace sightline::sim {
namespace {

using core::Vec3;

const Vec3 kUp = Vec3::UnitZ();
const Vec3 kDown = -Vec3::UnitZ();

double cast_or_inf(const RayCaster& c, const Vec3& origin, const Vec3& dir, double range = 1e3) {
  const auto d = c.cast(origin, dir, range);
  return d ? *d : std::numeric_limits<double>::infinity();
}

bool same_mesh(const core::TriangleMesh& a, const core::TriangleMesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.triangles != b.triangles) return false;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    if (!(a.vertices[i].array() == b.vertices[i].array()).all()) return false;
  }
  return true;
}

// Directed edges that are not matched by exactly one reversed edge (0 for a
// closed, consistently oriented, edge-manifold surface).
std::size_t unpaired_edges(const core::TriangleMesh& m) {
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const core::Triangle& t : m.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  }
  std::size_t bad = 0;
  for (const auto& [edge, count] : edges) {
    const auto reverse = edges.find({edge.second, edge.first});
    if (count != 1 || reverse == edges.end() || reverse->second != 1) ++bad;
  }
  return bad;
}

// Unit plan direction from a to b.
Vec3 plan_direction(const Vec3& a, const Vec3& b) {
  Vec3 d = b - a;
  d.z() = 0.0;
  return d.normalized();
}

// The tunnels of one cycle of the (multi)graph, found by depth-first search;
// empty if the graph is a forest.
std::vector<std::size_t> find_cycle(const Mine& mine) {
  const std::size_t n = mine.nodes.size();
  std::vector<std::vector<std::pair<int, std::size_t>>> adjacent(n);  // (node, tunnel)
  for (std::size_t t = 0; t < mine.tunnels.size(); ++t) {
    adjacent[static_cast<std::size_t>(mine.tunnels[t].from)].push_back({mine.tunnels[t].to, t});
    adjacent[static_cast<std::size_t>(mine.tunnels[t].to)].push_back({mine.tunnels[t].from, t});
  }
  std::vector<int> parent(n, -1);
  std::vector<std::size_t> parent_tunnel(n, 0);
  std::vector<int> state(n, 0);  // 0 new, 1 on the stack, 2 done
  std::vector<std::size_t> cycle;
  // Iterative DFS: the first edge back to a node on the stack closes a cycle.
  for (std::size_t root = 0; root < n && cycle.empty(); ++root) {
    if (state[root] != 0) continue;
    std::vector<std::pair<std::size_t, std::size_t>> stack{{root, 0}};  // node, next neighbour
    state[root] = 1;
    while (!stack.empty() && cycle.empty()) {
      auto& [u, next] = stack.back();
      if (next == adjacent[u].size()) {
        state[u] = 2;
        stack.pop_back();
        continue;
      }
      const auto [v_int, tunnel] = adjacent[u][next++];
      const auto v = static_cast<std::size_t>(v_int);
      if (parent[u] >= 0 && tunnel == parent_tunnel[u]) continue;  // the way we came
      if (state[v] == 1) {
        cycle.push_back(tunnel);
        for (std::size_t w = u; w != v; w = static_cast<std::size_t>(parent[w])) {
          cycle.push_back(parent_tunnel[w]);
        }
      } else if (state[v] == 0) {
        parent[v] = static_cast<int>(u);
        parent_tunnel[v] = tunnel;
        state[v] = 1;
        stack.push_back({v, 0});
      }
    }
  }
  return cycle;
}

// One mine per seed for the whole binary: generating one takes a while.
struct Generated {
  Mine mine;
  std::unique_ptr<RayCaster> caster;
};

const Generated& generated(std::uint64_t seed) {
  static std::map<std::uint64_t, std::unique_ptr<Generated>> cache;
  auto& slot = cache[seed];
  if (!slot) {
    auto made = std::make_unique<Generated>();
    made->mine = make_mine_with_graph(MineOptions{}, seed);
    made->caster = std::make_unique<RayCaster>(RayCaster::create(made->mine.world.mesh).value());
    slot = std::move(made);  // only once it all worked
  }
  return *slot;
}

void expect_rejected(const MineOptions& o, const std::string& field) {
  const core::Status s = validate(o);
  ASSERT_FALSE(s.ok()) << field;
  EXPECT_EQ(s.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message.rfind(field, 0), 0u) << s.error().message;
  EXPECT_THROW(make_mine(o, 1), std::invalid_argument);
}

TEST(Mine, OptionsValidate) {
  EXPECT_TRUE(validate(MineOptions{}).ok());
  MineOptions o;
  o.level_count = 1;
  expect_rejected(o, "level_count");
  o = MineOptions{};
  o.ramp_slope_deg = 20.0;  // steeper than the 15 degrees a ramp may have
  expect_rejected(o, "ramp_slope_deg");
  o = MineOptions{};
  o.max_width_m = 2.5;  // below min_width_m
  expect_rejected(o, "max_width_m");
  o = MineOptions{};
  o.cell_size_m = 0.9;  // too coarse for 3 m tunnels
  expect_rejected(o, "cell_size_m");
  o = MineOptions{};
  o.junction_columns = 2;
  o.dead_end_count = 30;  // a 2 x 2 grid on two levels has 11 outward slots
  expect_rejected(o, "dead_end_count");
  o = MineOptions{};
  o.wall_roughness_m = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(o, "wall_roughness_m");
  o = MineOptions{};
  o.junction_spacing_m = 12.0;  // 6 m tunnels and 2 m jitter do not fit
  o.junction_jitter_m = 2.0;
  expect_rejected(o, "junction_spacing_m");
  o = MineOptions{};
  o.cell_size_m = 0.1;
  o.junction_spacing_m = 60.0;
  o.level_count = 4;
  o.junction_columns = 5;
  o.junction_rows = 5;  // far more than 6e7 cells
  expect_rejected(o, "cell_size_m");
}

TEST(Mine, IsDeterministicForASeed) {
  const Mine a = make_mine_with_graph({}, 5);
  const Generated& b = generated(5);
  const Generated& c = generated(1);
  EXPECT_EQ(a.world.name, "mine");
  EXPECT_TRUE(same_mesh(a.world.mesh, b.mine.world.mesh));
  EXPECT_EQ(a.total_length_m, b.mine.total_length_m);
  EXPECT_FALSE(same_mesh(a.world.mesh, c.mine.world.mesh));
  EXPECT_NE(a.nodes.front().floor_position, c.mine.nodes.front().floor_position);
}

class MineSeeds : public ::testing::TestWithParam<std::uint64_t> {
 protected:
  const Mine& mine() const { return generated(GetParam()).mine; }
  const World& world() const { return mine().world; }
  const RayCaster& caster() const { return *generated(GetParam()).caster; }
  const MineOptions options_;
  const UgvLimits ugv_;
};

TEST_P(MineSeeds, MeshIsClosedAndClean) {
  const core::TriangleMesh& m = world().mesh;
  ASSERT_FALSE(m.triangles.empty());
  EXPECT_EQ(unpaired_edges(m), 0u);
  for (const Vec3& v : m.vertices) {
    ASSERT_TRUE(v.allFinite());
    ASSERT_TRUE(world().bounds.contains(v));
  }
  std::size_t tiny = 0;
  for (const core::Triangle& t : m.triangles) {
    const double area = core::triangle_area(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
    ASSERT_GT(area, 1e-10);
    tiny += area < 1e-6 ? 1 : 0;
  }
  EXPECT_LT(tiny, m.triangles.size() / 1000);
  // Faces point into the free space: by the divergence theorem the enclosed
  // volume comes out negative, about the tunnels' length times their section.
  double volume = 0.0;
  for (const core::Triangle& t : m.triangles) {
    volume += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  EXPECT_LT(volume, -mine().total_length_m * options_.min_width_m * options_.min_height_m * 0.8);
  EXPECT_GT(volume, -mine().total_length_m * options_.max_width_m * options_.max_height_m * 1.5);
  // Closed: from every junction and dead end, rays in any direction hit rock.
  std::mt19937_64 rng(GetParam());
  for (const Landmark& l : world().landmarks) {
    if (l.kind != "junction" && l.kind != "dead_end") continue;
    for (int k = 0; k < 32; ++k) {
      const Vec3 dir(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
      EXPECT_TRUE(caster().cast(l.position, dir, 1e4).has_value()) << l.kind << " " << l.index;
    }
  }
}

TEST_P(MineSeeds, GraphHasJunctionsLoopsDeadEndsAndLevels) {
  const Mine& m = mine();
  std::vector<int> degree(m.nodes.size(), 0);
  std::set<int> levels;
  for (const MineTunnel& t : m.tunnels) {
    ++degree[static_cast<std::size_t>(t.from)];
    ++degree[static_cast<std::size_t>(t.to)];
    EXPECT_NE(t.from, t.to);
    EXPECT_GE(t.width_m, options_.min_width_m);
    EXPECT_LE(t.width_m, options_.max_width_m);
    EXPECT_GE(t.height_m, options_.min_height_m);
    EXPECT_LE(t.height_m, options_.max_height_m);
  }
  int three_way = 0, four_way = 0, dead_ends = 0;
  for (std::size_t n = 0; n < m.nodes.size(); ++n) {
    EXPECT_EQ(degree[n], m.nodes[n].degree);
    three_way += degree[n] == 3 ? 1 : 0;
    four_way += degree[n] == 4 ? 1 : 0;
    dead_ends += degree[n] == 1 ? 1 : 0;
    levels.insert(m.nodes[n].level);
  }
  EXPECT_GE(three_way, 1);
  EXPECT_GE(four_way, 1);
  EXPECT_EQ(dead_ends, options_.dead_end_count + 1);  // and the portal
  EXPECT_EQ(degree[static_cast<std::size_t>(m.portal)], 1);
  EXPECT_EQ(static_cast<int>(levels.size()), options_.level_count);
  EXPECT_FALSE(find_cycle(m).empty());
  // A few hundred metres of tunnel; the cross-sections vary.
  EXPECT_GE(m.total_length_m, 300.0);
  EXPECT_LE(m.total_length_m, 500.0);
  double min_w = 1e9, max_w = 0.0;
  int arched = 0, rectangular = 0, ramps = 0;
  for (const MineTunnel& t : m.tunnels) {
    min_w = std::min(min_w, t.width_m);
    max_w = std::max(max_w, t.width_m);
    arched += t.profile == TunnelProfile::kArched ? 1 : 0;
    rectangular += t.profile == TunnelProfile::kRectangular ? 1 : 0;
    ramps += t.ramp ? 1 : 0;
  }
  EXPECT_GT(max_w - min_w, 1.0);
  EXPECT_GE(arched, 1);
  EXPECT_GE(rectangular, 1);
  EXPECT_EQ(ramps, options_.ramps_per_level_pair * (options_.level_count - 1));
  // Landmarks match the graph.
  EXPECT_EQ(world().landmarks_of("junction").size(),
            static_cast<std::size_t>(
                std::count_if(degree.begin(), degree.end(), [](int d) { return d >= 3; })));
  EXPECT_EQ(world().landmarks_of("dead_end").size(), static_cast<std::size_t>(dead_ends));
  EXPECT_EQ(world().landmarks_of("floor").size(), static_cast<std::size_t>(options_.level_count));
}

TEST_P(MineSeeds, LoopsAndEveryTunnelAreOpenAlongTheirCentreline) {
  const std::vector<std::size_t> cycle = find_cycle(mine());
  ASSERT_GE(cycle.size(), 3u);
  std::set<std::size_t> in_cycle(cycle.begin(), cycle.end());
  // Along the cycle first (the loop is really open), then every other tunnel.
  std::vector<std::size_t> order(cycle.begin(), cycle.end());
  for (std::size_t t = 0; t < mine().tunnels.size(); ++t) {
    if (in_cycle.count(t) == 0) order.push_back(t);
  }
  const Vec3 lift = 1.2 * kUp;
  for (const std::size_t t : order) {
    const MineTunnel& tunnel = mine().tunnels[t];
    ASSERT_GE(tunnel.centreline.size(), 2u);
    EXPECT_EQ(tunnel.centreline.front(),
              mine().nodes[static_cast<std::size_t>(tunnel.from)].floor_position);
    EXPECT_EQ(tunnel.centreline.back(),
              mine().nodes[static_cast<std::size_t>(tunnel.to)].floor_position);
    for (std::size_t i = 1; i < tunnel.centreline.size(); ++i) {
      EXPECT_FALSE(caster().occluded(tunnel.centreline[i - 1] + lift, tunnel.centreline[i] + lift))
          << "tunnel " << t << (in_cycle.count(t) != 0 ? " (in the loop)" : "") << " segment " << i;
    }
  }
}

TEST_P(MineSeeds, FloorsAreLevelAcrossEveryTunnel) {
  for (std::size_t t = 0; t < mine().tunnels.size(); ++t) {
    const MineTunnel& tunnel = mine().tunnels[t];
    const MineNode& a = mine().nodes[static_cast<std::size_t>(tunnel.from)];
    const MineNode& b = mine().nodes[static_cast<std::size_t>(tunnel.to)];
    const Vec3 along = plan_direction(a.floor_position, b.floor_position);
    const Vec3 across = kUp.cross(along);
    const double plan_length =
        (b.floor_position - a.floor_position).cwiseProduct(Vec3(1, 1, 0)).norm();
    // From chamber edge to chamber edge, every metre: three points across the
    // floor agree (cross slope far below 5 degrees), and a level tunnel's
    // floor is its level's.
    for (double s = a.radius_m + 0.5; s < plan_length - b.radius_m - 0.5; s += 1.0) {
      double centre_z = a.floor_position.z();
      if (tunnel.ramp) {
        const double slope_run = plan_length - a.radius_m - b.radius_m;
        centre_z += (b.floor_position.z() - a.floor_position.z()) *
                    std::clamp((s - a.radius_m) / slope_run, 0.0, 1.0);
      }
      const Vec3 centre = a.floor_position + s * along + (centre_z - a.floor_position.z()) * kUp;
      std::vector<double> h;
      for (const double c : {-0.3, 0.0, 0.3}) {
        const Vec3 p = centre + c * tunnel.width_m * across + 1.0 * kUp;
        h.push_back(p.z() - caster().cast(p, kDown, 3.0).value());
      }
      const double cross_slope_deg =
          std::atan(std::abs(h[2] - h[0]) / (0.6 * tunnel.width_m)) * 180.0 / std::numbers::pi;
      EXPECT_LE(cross_slope_deg, 0.1) << "tunnel " << t << " at " << s;
      if (!tunnel.ramp) {
        EXPECT_NEAR(h[1], a.floor_position.z(), 1e-3) << "tunnel " << t;
      }
    }
  }
}

TEST_P(MineSeeds, RampsAreWithinFifteenDegrees) {
  const std::vector<Landmark> tops = world().landmarks_of("ramp_top");
  const std::vector<Landmark> bottoms = world().landmarks_of("ramp_bottom");
  ASSERT_EQ(tops.size(), bottoms.size());
  ASSERT_GE(tops.size(), 1u);
  const double max_tan = std::tan(15.0 * std::numbers::pi / 180.0);
  for (std::size_t r = 0; r < tops.size(); ++r) {
    const Vec3& top = tops[r].position;
    const Vec3& bottom = bottoms[r].position;
    EXPECT_EQ(tops[r].level, bottoms[r].level);
    EXPECT_NEAR(top.z() - bottom.z(), options_.level_drop_m, 1e-9);
    // Both ends on the floor.
    EXPECT_NEAR(caster().cast(top + 0.5 * kUp, kDown, 2.0).value(), 0.5, 1e-3);
    EXPECT_NEAR(caster().cast(bottom + 0.5 * kUp, kDown, 2.0).value(), 0.5, 1e-3);
    const Vec3 along = plan_direction(top, bottom);
    const double length = (bottom - top).cwiseProduct(Vec3(1, 1, 0)).norm();
    const Vec3 across = kUp.cross(along);
    // The floor under a line 1.5 m above the straight line from top to bottom,
    // every 0.25 m: it only goes down, never steeper than 15 degrees over a
    // UGV's length (1 m) or over the whole ramp, and level across.
    std::vector<double> h;
    const double step = 0.25;
    for (double s = 0.0; s <= length; s += step) {
      const Vec3 p = top + s * along + (-(top.z() - bottom.z()) * s / length + 1.5) * kUp;
      h.push_back(p.z() - caster().cast(p, kDown, 4.0).value());
      // Level across (a walkable floor has a cross slope of at most 5 degrees;
      // here the meshing's rounding of the slope's ends gives a few mm).
      for (const double c : {-1.0, 1.0}) {
        const Vec3 q = p + c * across;
        const double dh = q.z() - caster().cast(q, kDown, 4.0).value() - h.back();
        EXPECT_LE(std::atan(std::abs(dh) / 1.0) * 180.0 / std::numbers::pi, 1.0)
            << "ramp " << r << " at " << s;
      }
    }
    EXPECT_NEAR(h.front(), top.z(), 1e-3);
    EXPECT_NEAR(h.back(), bottom.z(), 0.05);
    for (std::size_t i = 1; i < h.size(); ++i) EXPECT_LE(h[i] - h[i - 1], 1e-3) << "ramp " << r;
    for (std::size_t i = 4; i < h.size(); ++i) {
      EXPECT_LE((h[i - 4] - h[i]) / (4 * step), max_tan + 1e-3) << "ramp " << r << " at " << i;
    }
    // The slope itself, from where it leaves the top's flat to where it
    // reaches the bottom's, stays within 15 degrees too.
    const auto first = static_cast<std::size_t>(
        std::find_if(h.begin(), h.end(), [&](double z) { return z < top.z() - 0.01; }) - h.begin());
    const auto last = static_cast<std::size_t>(
        std::find_if(h.begin(), h.end(), [&](double z) { return z < bottom.z() + 0.01; }) -
        h.begin());
    ASSERT_LT(first, last);
    EXPECT_LE((h[first] - h[last]) / (static_cast<double>(last - first) * step), max_tan);
  }
}

TEST_P(MineSeeds, JunctionsAndDeadEndsAreFreeSpaceAndEndsAreCapped) {
  for (const std::string kind : {"junction", "dead_end"}) {
    for (const Landmark& l : world().landmarks_of(kind)) {
      EXPECT_NEAR(caster().cast(l.position, kDown, 3.0).value(), 1.0, 1e-3) << kind;
      EXPECT_GE(cast_or_inf(caster(), l.position, kUp), 1.0) << kind;
      for (int a = 0; a < 8; ++a) {
        const double angle = a * std::numbers::pi / 4.0;
        EXPECT_GE(cast_or_inf(caster(), l.position, Vec3(std::cos(angle), std::sin(angle), 0.0)),
                  1.0)
            << kind << " " << l.level << "/" << l.index;
      }
    }
  }
  // A ray along a dead end's axis, away from the junction it leaves, meets
  // its cap about a radius away; towards the junction it runs free.
  for (std::size_t n = 0; n < mine().nodes.size(); ++n) {
    const MineNode& node = mine().nodes[n];
    if (node.degree != 1) continue;
    const auto tunnel =
        std::find_if(mine().tunnels.begin(), mine().tunnels.end(), [&](const MineTunnel& t) {
          return static_cast<std::size_t>(t.from) == n || static_cast<std::size_t>(t.to) == n;
        });
    ASSERT_NE(tunnel, mine().tunnels.end());
    const int other = static_cast<std::size_t>(tunnel->from) == n ? tunnel->to : tunnel->from;
    const Vec3& far = mine().nodes[static_cast<std::size_t>(other)].floor_position;
    const Vec3 inward = plan_direction(node.floor_position, far);
    const Vec3 eye = node.floor_position + 1.0 * kUp;
    const double to_cap = cast_or_inf(caster(), eye, -inward);
    EXPECT_LE(to_cap, node.radius_m + options_.wall_roughness_m + options_.cell_size_m)
        << "dead end " << n;
    EXPECT_GE(to_cap, node.radius_m - options_.wall_roughness_m - options_.cell_size_m);
    EXPECT_GT(cast_or_inf(caster(), eye, inward), tunnel->length_m - 10.0) << "dead end " << n;
  }
}

TEST_P(MineSeeds, StartsAreInThePortalDrive) {
  const std::vector<Pose>& starts = world().ugv_starts;
  ASSERT_GE(starts.size(), 5u);
  const Vec3& portal = mine().nodes[static_cast<std::size_t>(mine().portal)].floor_position;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const Pose& s = starts[i];
    EXPECT_LE(caster().cast(s.position + 0.05 * kUp, kDown, 1.0).value(), 0.05 + 1e-3);
    EXPECT_GE(cast_or_inf(caster(), s.position + 0.01 * kUp, kUp), ugv_.height_m);
    EXPECT_LT((s.position - portal).norm(), options_.portal_length_m);
    const Vec3 ahead(std::cos(s.yaw_rad), std::sin(s.yaw_rad), 0.0);
    EXPECT_GT(cast_or_inf(caster(), s.position + 0.5 * kUp, ahead), 5.0) << "start " << i;
    EXPECT_GT(ahead.dot(s.position - portal), 0.0);  // facing away from the portal's cap
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((s.position - starts[j].position).norm(), 1.5 - 1e-9);
    }
  }
  ASSERT_GE(world().uav_starts.size(), 2u);
  const UavLimits uav;
  for (const Pose& s : world().uav_starts) {
    EXPECT_NEAR(caster().cast(s.position, kDown, 3.0).value(), 1.0, 1e-3);
    for (const Vec3& dir : {Vec3(kUp), Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitX()),
                            Vec3(Vec3::UnitY()), Vec3(-Vec3::UnitY())}) {
      EXPECT_GT(cast_or_inf(caster(), s.position, dir), uav.radius_m);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, MineSeeds, ::testing::Values(1u, 2u, 7u));

TEST(Mine, ThreeLevelsOneRampEachSmoothWalls) {
  MineOptions o;
  o.level_count = 3;
  o.ramps_per_level_pair = 1;
  o.wall_roughness_m = 0.0;
  o.junction_columns = 2;
  o.dead_end_count = 2;
  const Mine m = make_mine_with_graph(o, 11);
  EXPECT_EQ(unpaired_edges(m.world.mesh), 0u);
  EXPECT_EQ(m.world.landmarks_of("floor").size(), 3u);
  EXPECT_EQ(m.world.landmarks_of("ramp_top").size(), 2u);
  // One ramp per level pair: the loops lie within the levels.
  EXPECT_FALSE(find_cycle(m).empty());
  const RayCaster caster = RayCaster::create(m.world.mesh).value();
  for (const Landmark& f : m.world.landmarks_of("floor")) {
    EXPECT_DOUBLE_EQ(f.position.z(), -o.level_drop_m * f.level);
    EXPECT_NEAR(caster.cast(f.position + 0.5 * kUp, kDown, 2.0).value(), 0.5, 1e-3);
  }
  for (const MineTunnel& t : m.tunnels) {
    for (std::size_t i = 1; i < t.centreline.size(); ++i) {
      EXPECT_FALSE(caster.occluded(t.centreline[i - 1] + 1.2 * kUp, t.centreline[i] + 1.2 * kUp));
    }
  }
}

}  // namespace
}  // namespace sightline::sim
