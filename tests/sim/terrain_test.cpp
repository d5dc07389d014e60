// Walkable surface on hand-made scenes (stairs, ramps, steps, doors, gaps,
// storeys, shafts), the ramp and stair building blocks, and build time on an
// office floor and a three-storey building.

#include "sightline/sim/terrain.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "sightline/sim/worlds.h"
#include "terrain_scenes.h"

namespace sightline::sim {
namespace {

using core::Vec3;
using test::Scene;

WalkableSurface build(const Scene& s, const RayCaster& caster, const UgvLimits& limits = {}) {
  core::Result<WalkableSurface> w = WalkableSurface::build(caster, s.bounds, limits);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  return std::move(w).value();
}

double signed_volume(const core::TriangleMesh& m) {
  double v = 0.0;
  for (const core::Triangle& t : m.triangles) {
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  return v;
}

bool closed_and_oriented(const core::TriangleMesh& m) {
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const core::Triangle& t : m.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [edge, count] : edges) {
    if (count != 1 || edges.count({edge.second, edge.first}) != 1) return false;
  }
  return true;
}

// Height of the first surface straight below (x, y, from_z).
double surface_z(const RayCaster& c, double x, double y, double from_z) {
  const std::optional<double> t = c.cast(Vec3(x, y, from_z), -Vec3::UnitZ(), 100.0);
  EXPECT_TRUE(t.has_value());
  return t ? from_z - *t : -1e9;
}

TEST(AppendRamp, ClosedWedgeRisingEachWay) {
  const Vec3 lo(1, 2, 0.5);
  const Vec3 hi(4, 3, 2.5);  // run 3 (x) or 1 (y), rise 2
  for (const Uphill u : {Uphill::kPlusX, Uphill::kMinusX, Uphill::kPlusY, Uphill::kMinusY}) {
    core::TriangleMesh m;
    append_ramp(m, lo, hi, u);
    EXPECT_EQ(m.triangles.size(), 8u);
    EXPECT_TRUE(closed_and_oriented(m));
    EXPECT_NEAR(signed_volume(m), 0.5 * 3.0 * 1.0 * 2.0, 1e-12);  // outward
    const RayCaster c = RayCaster::create(m).value();
    // A quarter of the way up the slope the top is a quarter of the rise high.
    const bool x = u == Uphill::kPlusX || u == Uphill::kMinusX;
    const bool plus = u == Uphill::kPlusX || u == Uphill::kPlusY;
    const double f = plus ? 0.25 : 0.75;
    const double px = x ? lo.x() + f * 3.0 : 2.5;
    const double py = x ? 2.5 : lo.y() + f * 1.0;
    EXPECT_NEAR(surface_z(c, px, py, 10.0), 0.5 + 0.25 * 2.0, 1e-5);
  }
  core::TriangleMesh m;
  EXPECT_THROW(append_ramp(m, hi, lo, Uphill::kPlusX), std::invalid_argument);
}

TEST(AppendStairs, TreadsAndRisers) {
  core::TriangleMesh m;
  append_stairs(m, {0, 0, 0}, {2.8, 1.0, 1.8}, 10, Uphill::kPlusX);
  EXPECT_EQ(m.triangles.size(), 120u);
  // Blocks of 0.28 x 1 x 0.18 k for k = 1..10: 0.0504 * 55.
  EXPECT_NEAR(signed_volume(m), 0.28 * 0.18 * 55.0, 1e-9);
  const RayCaster c = RayCaster::create(m).value();
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(surface_z(c, 0.28 * k + 0.14, 0.5, 5.0), 0.18 * (k + 1), 1e-5) << k;
  }
  core::TriangleMesh down;
  append_stairs(down, {0, 0, 0}, {1.0, 2.0, 1.0}, 4, Uphill::kMinusY);
  const RayCaster cd = RayCaster::create(down).value();
  EXPECT_NEAR(surface_z(cd, 0.5, 1.9, 5.0), 0.25, 1e-5);
  EXPECT_NEAR(surface_z(cd, 0.5, 0.1, 5.0), 1.0, 1e-5);
  EXPECT_THROW(append_stairs(m, {0, 0, 0}, {1, 1, 1}, 0, Uphill::kPlusX), std::invalid_argument);
}

TEST(WalkableSurface, RejectsBadOptions) {
  const Scene s = test::step_scene(0.1);
  const RayCaster c = s.caster();
  UgvLimits bad;
  bad.width_m = 0.0;
  core::Result<WalkableSurface> w = WalkableSurface::build(c, s.bounds, bad);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(w.error().message.find("width_m"), std::string::npos);
  bad = UgvLimits{};
  bad.max_slope_deg = std::nan("");
  EXPECT_FALSE(WalkableSurface::build(c, s.bounds, bad).ok());
  EXPECT_FALSE(WalkableSurface::build(c, s.bounds, UgvLimits{}, 0.0).ok());
  EXPECT_FALSE(WalkableSurface::build(c, s.bounds, UgvLimits{}, 0.5).ok());  // > width / 2
  Bounds empty{Vec3::Zero(), Vec3(1, 0, 1)};
  EXPECT_FALSE(WalkableSurface::build(c, empty, UgvLimits{}).ok());
  Bounds huge{Vec3::Zero(), Vec3(1e6, 1e6, 1)};
  core::Result<WalkableSurface> big = WalkableSurface::build(c, huge, UgvLimits{});
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().code, core::ErrorCode::kLimitExceeded);
}

TEST(WalkableSurface, FlatFloorAndItsEdges) {
  const Scene s = test::step_scene(0.1);  // a 0.1 m step is just a bump
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  EXPECT_EQ(w.component_count(), 1u);
  const std::optional<Vec3> g = w.ground_below(Vec3(2.03, 1.47, 0.7), 1.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->z(), 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(g->x(), 2.03);
  EXPECT_NEAR(w.ground_below(Vec3(6.0, 1.5, 0.5), 1.0)->z(), 0.1, 1e-6);
  EXPECT_FALSE(w.ground_below(Vec3(2.0, 1.5, 0.7), 0.5).has_value());   // too far down
  EXPECT_FALSE(w.ground_below(Vec3(2.0, 1.5, -0.5), 5.0).has_value());  // nothing under it
  EXPECT_FALSE(w.ground_below(Vec3(9.0, 1.5, 0.5), 1.0).has_value());   // outside
  EXPECT_TRUE(w.connected(s.start, s.goal));
  // The floor's edges (drops) are not traversable: a vehicle keeps its
  // footprint on the ground.
  const std::vector<std::size_t> edge = w.column_cells(Vec3(2.0, 0.05, 0.0));
  ASSERT_EQ(edge.size(), 1u);
  EXPECT_EQ(w.cells()[edge[0]].state, SurfaceState::kUnsupported);
  const std::vector<std::size_t> mid = w.column_cells(Vec3(2.0, 1.5, 0.0));
  ASSERT_EQ(mid.size(), 1u);
  EXPECT_EQ(w.cells()[mid[0]].state, SurfaceState::kTraversable);
  EXPECT_NEAR(w.cells()[mid[0]].slope_deg, 0.0, 1e-6);
  EXPECT_NEAR(w.cells()[mid[0]].headroom_m, 3.0, 1e-6);  // to the bounds' top
  EXPECT_STREQ(to_string(SurfaceState::kUnsupported), "unsupported");
}

TEST(WalkableSurface, StairsClimbedStepByStep) {
  const Scene s = test::stairs_scene(10, 0.18, 0.28);
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  EXPECT_TRUE(w.connected(s.start, s.goal));
  // Every tread has traversable cells at its height; the fitted slope is the
  // flight's mean slope, atan(0.18 / 0.28) = 32.7 degrees, give or take.
  for (int k = 0; k < 10; ++k) {
    const Vec3 on_tread(3.0 + 0.28 * k + 0.14, 1.0, 0.18 * (k + 1) + 0.3);
    const std::optional<std::size_t> cell = w.cell_below(on_tread, 0.5);
    ASSERT_TRUE(cell.has_value()) << "tread " << k;
    EXPECT_NEAR(w.cells()[*cell].point.z(), 0.18 * (k + 1), 1e-5);
    if (k >= 2 && k <= 7) {
      EXPECT_NEAR(w.cells()[*cell].slope_deg, 32.7, 4.0) << "tread " << k;
    }
  }
  const std::optional<std::vector<Vec3>> path = w.path(s.start, s.goal);
  ASSERT_TRUE(path.has_value());
  EXPECT_NEAR(path->front().x(), s.start.x(), 1e-12);
  EXPECT_NEAR(path->back().z(), 1.8, 1e-5);
  // It hugs the surface: every point has ground right under it, and it
  // climbs one riser at a time.
  for (std::size_t i = 0; i < path->size(); ++i) {
    const std::optional<Vec3> g = w.ground_below((*path)[i] + Vec3(0, 0, 0.01), 0.1);
    ASSERT_TRUE(g.has_value()) << i;
    EXPECT_NEAR(g->z(), (*path)[i].z(), 0.06) << i;
    if (i > 0) {
      EXPECT_LE((*path)[i].z() - (*path)[i - 1].z(), 0.18 + 1e-5);
    }
  }
}

TEST(WalkableSurface, RisersTooHighAreNotClimbed) {
  const Scene s = test::stairs_scene(6, 0.25, 0.35);  // 35.5 degrees but 0.25 m risers
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  EXPECT_FALSE(w.connected(s.start, s.goal));
  EXPECT_TRUE(w.cell_below(s.goal, 0.1).has_value());
}

TEST(WalkableSurface, StepTooHighIsNotConnected) {
  const Scene s = test::step_scene(0.4);
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  EXPECT_TRUE(w.cell_below(s.start, 0.1).has_value());
  EXPECT_TRUE(w.cell_below(s.goal, 0.1).has_value());
  EXPECT_FALSE(w.connected(s.start, s.goal));
  EXPECT_FALSE(w.path(s.start, s.goal).has_value());
  EXPECT_EQ(w.component_count(), 2u);
  const Scene low = test::step_scene(0.2);
  const RayCaster cl = low.caster();
  EXPECT_TRUE(build(low, cl).connected(low.start, low.goal));
}

TEST(WalkableSurface, NarrowGapBlocksButDoorPasses) {
  {
    const Scene s = test::gap_scene(0.5);
    const RayCaster c = s.caster();
    const WalkableSurface w = build(s, c);
    EXPECT_FALSE(w.connected(s.start, s.goal));
    const std::vector<std::size_t> in_gap = w.column_cells(Vec3(4.0, 2.0, 0.0));
    ASSERT_EQ(in_gap.size(), 1u);
    EXPECT_EQ(w.cells()[in_gap[0]].state, SurfaceState::kObstructed);
  }
  {
    const Scene s = test::gap_scene(0.8);
    const RayCaster c = s.caster();
    EXPECT_TRUE(build(s, c).connected(s.start, s.goal));
  }
  // A 0.8 m door passes wherever it sits on the grid; no door, no way.
  for (const double y0 : {1.6, 1.625, 1.65, 1.675, 1.7, 1.733}) {
    const Scene s = test::door_scene(0.8, y0);
    const RayCaster c = s.caster();
    EXPECT_TRUE(build(s, c).connected(s.start, s.goal)) << y0;
  }
  const Scene wall = test::door_scene(0.0);
  const RayCaster cw = wall.caster();
  EXPECT_FALSE(build(wall, cw).connected(wall.start, wall.goal));
  // A 0.6 m door fits a 0.5 m wide vehicle but not the default 0.6 m one.
  const Scene narrow = test::door_scene(0.6);
  const RayCaster cn = narrow.caster();
  EXPECT_FALSE(build(narrow, cn).connected(narrow.start, narrow.goal));
  UgvLimits slim;
  slim.width_m = 0.5;
  EXPECT_TRUE(build(narrow, cn, slim).connected(narrow.start, narrow.goal));
}

TEST(WalkableSurface, RampOf30DegreesClimbedButNot45) {
  {
    const Scene s = test::ramp_scene(30.0);
    const RayCaster c = s.caster();
    const WalkableSurface w = build(s, c);
    EXPECT_TRUE(w.connected(s.start, s.goal));
    const std::optional<std::size_t> mid = w.cell_below(Vec3(3.0 + 0.866, 1.0, 1.0), 1.0);
    ASSERT_TRUE(mid.has_value());
    EXPECT_NEAR(w.cells()[*mid].slope_deg, 30.0, 0.5);
    // ground_below follows the slope inside a column too.
    const Vec3 p(3.0 + 0.8123, 1.0312, 0.9);
    EXPECT_NEAR(w.ground_below(p, 1.0)->z(), 0.8123 * std::tan(std::numbers::pi / 6), 1e-4);
  }
  {
    const Scene s = test::ramp_scene(45.0);
    const RayCaster c = s.caster();
    const WalkableSurface w = build(s, c);
    EXPECT_FALSE(w.connected(s.start, s.goal));
    const std::vector<std::size_t> on_ramp = w.column_cells(Vec3(3.5, 1.0, 0.0));
    ASSERT_FALSE(on_ramp.empty());
    EXPECT_EQ(w.cells()[on_ramp[0]].state, SurfaceState::kTooSteep);
  }
}

TEST(WalkableSurface, TwoStoreysOverlap) {
  const Scene s = test::two_storey_scene();
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  // Two surfaces over one column, each found from above it.
  const std::vector<std::size_t> column = w.column_cells(s.start);
  ASSERT_EQ(column.size(), 2u);
  EXPECT_NEAR(w.cells()[column[0]].point.z(), 3.0, 1e-5);
  EXPECT_NEAR(w.cells()[column[1]].point.z(), 0.0, 1e-5);
  EXPECT_NEAR(w.cells()[column[1]].headroom_m, 2.8, 1e-5);
  EXPECT_NEAR(w.ground_below(Vec3(9.0, 3.0, 3.5), 1.0)->z(), 3.0, 1e-5);
  EXPECT_NEAR(w.ground_below(Vec3(9.0, 3.0, 1.0), 1.5)->z(), 0.0, 1e-5);
  EXPECT_FALSE(w.ground_below(Vec3(9.0, 3.0, 2.0), 1.5).has_value());
  // The stairs join them; the path goes round by them.
  EXPECT_TRUE(w.connected(s.start, s.goal));
  const std::optional<std::vector<Vec3>> path = w.path(s.start, s.goal);
  ASSERT_TRUE(path.has_value());
  double length = 0.0;
  double min_x = 1e9;
  for (std::size_t i = 1; i < path->size(); ++i) {
    length += ((*path)[i] - (*path)[i - 1]).norm();
    min_x = std::min(min_x, (*path)[i].x());
  }
  EXPECT_GT(length, 2.0 * (9.0 - 5.76));
  EXPECT_LT(min_x, 1.5);  // down to the foot of the stairs
  EXPECT_EQ(w.reachable_cells(s.start), w.reachable_cells(s.goal));
}

TEST(WalkableSurface, ShaftAndHoleAreNotConnected) {
  const Scene s = test::shaft_scene();
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  const Vec3 lower_outside(1.5, 2.0, 0.0);
  EXPECT_TRUE(w.cell_below(s.start, 0.1).has_value());  // the shaft's floor
  EXPECT_TRUE(w.cell_below(s.goal, 0.1).has_value());
  EXPECT_FALSE(w.connected(s.start, s.goal));
  EXPECT_FALSE(w.connected(s.start, lower_outside));
  EXPECT_FALSE(w.connected(s.goal, lower_outside));
  // Over the hole there is no ground near; far down is the shaft's floor.
  EXPECT_FALSE(w.ground_below(Vec3(4.0, 2.0, 3.5), 1.0).has_value());
  EXPECT_NEAR(w.ground_below(Vec3(4.0, 2.0, 3.5), 4.0)->z(), 0.0, 1e-5);
  EXPECT_LT(w.reachable_cells(s.start).size(), w.reachable_cells(s.goal).size());
  EXPECT_TRUE(w.reachable_cells(Vec3(4.0, 2.0, 2.0)).empty());  // too far above the floor
}

TEST(WalkableSurface, StepToFollowsTheGraph) {
  const Scene s = test::step_scene(0.4);
  const RayCaster c = s.caster();
  const WalkableSurface w = build(s, c);
  const std::size_t from = *w.cell_below(s.start, 0.1);
  EXPECT_EQ(w.step_to(from, s.start + Vec3(0.01, 0, 0)), from);
  const std::optional<std::size_t> next = w.step_to(from, s.start + Vec3(0.1, 0.1, 0));
  ASSERT_TRUE(next.has_value());
  EXPECT_NE(*next, from);
  EXPECT_FALSE(w.step_to(from, s.start + Vec3(0.25, 0, 0)).has_value());  // two columns on
  EXPECT_FALSE(w.step_to(from, Vec3(3.99, 1.5, 0)).has_value());
}

// A three-storey building, 40 x 15 x 10 m: slabs with a stair opening, outer
// walls, a straight flight from each floor to the next.
Scene three_storey_building() {
  Scene s;
  const double storey = 3.3;
  const double run = 19 * 0.28;  // 19 risers of 0.174 m
  for (int k = 0; k <= 3; ++k) {
    const double top = storey * k;
    if (k == 0 || k == 3) {
      test::slab(s.mesh, 0.0, 0.0, 40.0, 15.0, k == 3 ? 10.0 : 0.0, 0.3);
      continue;
    }
    // Opening over the flight from floor k - 1: x in [2, 2 + run], y in [y0, y0 + 1.5].
    const double y0 = k == 1 ? 1.0 : 3.0;
    test::slab(s.mesh, 0.0, 0.0, 2.0, 15.0, top, 0.3);
    test::slab(s.mesh, 2.0 + run, 0.0, 40.0, 15.0, top, 0.3);
    test::slab(s.mesh, 2.0, 0.0, 2.0 + run, y0, top, 0.3);
    test::slab(s.mesh, 2.0, y0 + 1.5, 2.0 + run, 15.0, top, 0.3);
    append_stairs(s.mesh, {2.0, y0, storey * (k - 1)}, {2.0 + run, y0 + 1.5, top}, 19,
                  Uphill::kPlusX);
  }
  for (const auto& [axis, offset, u_max] :
       {std::tuple{WallAxis::kX, 0.1, 40.0}, std::tuple{WallAxis::kX, 14.9, 40.0},
        std::tuple{WallAxis::kY, 0.1, 15.0}, std::tuple{WallAxis::kY, 39.9, 15.0}}) {
    append_thick_wall(s.mesh, WallSpec{axis, offset, 0.0, u_max, -0.3, 10.0, {}}, 0.2);
  }
  s.bounds = {{0.0, 0.0, -0.3}, {40.0, 15.0, 10.0}};
  s.start = {20.0, 7.5, 0.0};
  s.goal = {20.0, 7.5, 2.0 * storey};
  return s;
}

// Builds the surface and says how long it took, seconds.
std::pair<std::optional<WalkableSurface>, double> timed_build(const RayCaster& c, const Bounds& b) {
  const auto t0 = std::chrono::steady_clock::now();
  core::Result<WalkableSurface> w = WalkableSurface::build(c, b, UgvLimits{});
  const auto t1 = std::chrono::steady_clock::now();
  std::optional<WalkableSurface> out;
  if (w.ok()) out.emplace(std::move(w).value());
  return {std::move(out), std::chrono::duration<double>(t1 - t0).count()};
}

TEST(WalkableSurfaceBuild, ThreeStoreyBuilding) {
  const Scene s = three_storey_building();
  const RayCaster c = s.caster();
  auto [built, seconds] = timed_build(c, s.bounds);
  ASSERT_TRUE(built.has_value());
  const WalkableSurface& w = *built;
  std::printf(
      "[ measure  ] WalkableSurface build, 3-storey 40 x 15 x 10 m box: %.3f s, %zu cells, "
      "%zu traversable\n",
      seconds, w.cells().size(), w.traversable_count());
  RecordProperty("build_ms", static_cast<int>(seconds * 1000.0));
  for (int k = 0; k < 3; ++k) {
    const Vec3 p(30.0, 10.0, 3.3 * k);
    ASSERT_TRUE(w.cell_below(p, 0.1).has_value()) << "floor " << k;
    EXPECT_TRUE(w.connected(s.start, p)) << "floor " << k;
  }
  EXPECT_TRUE(w.path(s.start, s.goal).has_value());
}

TEST(WalkableSurfaceBuild, OfficeFloorRoomsReachable) {
  const OfficeFloor f = make_office_floor(OfficeFloorOptions{}, 7);
  const RayCaster c = RayCaster::create(f.mesh).value();
  const Bounds b{f.bounds_min, f.bounds_max};
  auto [built, seconds] = timed_build(c, b);
  ASSERT_TRUE(built.has_value());
  const WalkableSurface& w = *built;
  std::printf(
      "[ measure  ] WalkableSurface build, office floor 40 x 15 m: %.3f s, %zu cells, "
      "%zu traversable\n",
      seconds, w.cells().size(), w.traversable_count());
  RecordProperty("build_ms", static_cast<int>(seconds * 1000.0));
  const Vec3 corridor = f.corridor_path.front();
  for (const Vec3& p : f.corridor_path) EXPECT_TRUE(w.connected(corridor, p));
  for (const OfficeDoor& d : f.doors) {
    const Vec3 inside = d.center + (0.5 * d.wall_thickness_m + 0.8) * d.into_room;
    EXPECT_TRUE(w.connected(corridor, Vec3(inside.x(), inside.y(), 0.0)))
        << "room " << d.room << " door width " << d.width_m;
  }
}

}  // namespace
}  // namespace sightline::sim
