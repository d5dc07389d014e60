// Whole worlds against the vehicles that must explore them (issue 3): the
// generated building's floors are joined by stairs a UGV climbs and its shaft
// is for the UAV only; the generated mine's levels are joined by ramps; the
// real garage's decks are joined by its ramp; the real mine is one level.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "sightline/sim/building.h"
#include "sightline/sim/mesh_io.h"
#include "sightline/sim/mine.h"
#include "sightline/sim/reachability.h"
#include "sightline/sim/starts.h"
#include "sightline/sim/terrain.h"

namespace sightline::sim {
namespace {

struct Analysed {
  World world;
  RayCaster caster;
  WalkableSurface surface;
};

Analysed analyse(World w, double column_m = 0.1) {
  auto caster = RayCaster::create(w.mesh);
  EXPECT_TRUE(caster.ok());
  auto surface = WalkableSurface::build(*caster, w.bounds, UgvLimits{}, column_m);
  EXPECT_TRUE(surface.ok()) << (surface.ok() ? "" : surface.error().message);
  return {std::move(w), std::move(*caster), std::move(*surface)};
}

TEST(WorldConnectivity, BuildingFloorsAreJoinedByStairsAndTheShaftIsUavOnly) {
  for (const std::uint64_t seed : {1u, 2u, 7u}) {
    const Analysed a = analyse(make_building(BuildingOptions{}, seed));
    const auto floors = a.world.landmarks_of("floor");
    ASSERT_GE(floors.size(), 3u);
    const core::Vec3 start = a.world.ugv_starts.at(0).position;
    for (const Landmark& f : floors) {
      const auto path = a.surface.path(start, f.position);
      ASSERT_TRUE(path.has_value()) << "seed " << seed << ": no UGV path to floor " << f.level;
      // The path climbs: it reaches the floor's height.
      EXPECT_NEAR(path->back().z(), f.position.z(), 0.3);
    }
    // The shaft: the UAV reaches its top, the UGV never gets there.
    const auto tops = a.world.landmarks_of("shaft_top");
    ASSERT_FALSE(tops.empty());
    auto reach = analyse_reachability(a.world, a.caster, UgvLimits{}, UavLimits{});
    ASSERT_TRUE(reach.ok()) << reach.error().message;
    const Landmark& top = tops.front();
    EXPECT_TRUE(reach->uav.get(reach->uav.cell_of(top.position))) << "seed " << seed;
    EXPECT_FALSE(reach->ugv.get(reach->ugv.cell_of(top.position))) << "seed " << seed;
    EXPECT_FALSE(a.surface.ground_below(top.position, 2.0).has_value());
    EXPECT_GT(reach->ugv_m3, 0.5 * reach->free_m3);
    EXPECT_GT(reach->uav_m3, 0.5 * reach->free_m3);
  }
}

TEST(WorldConnectivity, MineLevelsAreJoinedByRamps) {
  const Analysed a = analyse(make_mine(MineOptions{}, 3));
  const auto floors = a.world.landmarks_of("floor");
  ASSERT_GE(floors.size(), 2u);
  const core::Vec3 start = a.world.ugv_starts.at(0).position;
  for (const Landmark& f : floors) {
    EXPECT_TRUE(a.surface.connected(start, f.position)) << "level " << f.level;
  }
  // Junctions are marked mid-air in the tunnel; the UGV reaches the floor below.
  const auto junctions = a.world.landmarks_of("junction");
  ASSERT_GE(junctions.size(), 4u);
  for (const Landmark& j : junctions) {
    const auto ground = a.surface.ground_below(j.position, 5.0);
    ASSERT_TRUE(ground.has_value()) << j.position.transpose();
    EXPECT_TRUE(a.surface.connected(start, *ground)) << j.position.transpose();
  }
}

// Heights of the traversable surface reachable from `start`, binned to 0.5 m.
std::map<int, std::size_t> reachable_heights(const WalkableSurface& s, const core::Vec3& start) {
  std::map<int, std::size_t> out;
  for (const std::size_t c : s.reachable_cells(start)) {
    ++out[static_cast<int>(std::lround(s.cells()[c].point.z() * 2.0))];
  }
  return out;
}

// The traversable cell of the largest component with the lowest surface.
core::Vec3 lowest_cell_of_largest_component(const WalkableSurface& s) {
  std::map<std::int32_t, std::size_t> sizes;
  for (const SurfaceCell& c : s.cells()) {
    if (c.component >= 0) ++sizes[c.component];
  }
  const auto largest = std::max_element(sizes.begin(), sizes.end(), [](auto& x, auto& y) {
                         return x.second < y.second;
                       })->first;
  core::Vec3 best(0, 0, 1e9);
  for (const SurfaceCell& c : s.cells()) {
    if (c.component == largest && c.point.z() < best.z()) best = c.point;
  }
  return best;
}

TEST(WorldConnectivity, GarageDecksAreJoinedByTheRampAndTheRoofByAir) {
  auto w = load_world_mesh(SIGHTLINE_WORLDS_DIR "/parking_garage.dae", MeshLoadOptions{});
  ASSERT_TRUE(w.ok()) << w.error().message;
  Analysed a = analyse(std::move(*w), 0.2);  // 0.2 m columns: 60 x 41 m, 8 decks
  ASSERT_TRUE(a.world.ugv_starts.empty());   // a loaded mesh has none
  ASSERT_TRUE(place_default_starts(a.world, a.surface, a.caster, 5, 2).ok());
  ASSERT_EQ(a.world.ugv_starts.size(), 5u);
  ASSERT_EQ(a.world.uav_starts.size(), 2u);
  const core::Vec3 start = a.world.ugv_starts[0].position;
  EXPECT_LT(start.z(), 0.5);  // the ground deck
  for (const Pose& p : a.world.ugv_starts) EXPECT_TRUE(a.surface.connected(start, p.position));
  const auto heights = reachable_heights(a.surface, start);
  auto reachable_m2 = [&](double deck) {
    std::size_t cells = 0;
    for (const auto& [h2, n] : heights) {
      if (std::abs(h2 / 2.0 - deck) <= 0.6) cells += n;
    }
    return static_cast<double>(cells) * 0.04;
  };
  // The ramp joins the ground deck and the six decks above it (about 5.5 to
  // 33.5 m): a UGV drives onto each with plenty of floor.
  for (const double deck : {0.0, 5.75, 11.25, 16.75, 22.5, 28.0, 33.5}) {
    EXPECT_GT(reachable_m2(deck), 1500.0) << "deck at " << deck << " m";
  }
  // The roof deck (39 m) is fenced off from the ramp's top by a 1.2 m wall
  // and the model's stair tower has 0.4-0.7 m risers: no UGV gets there, the
  // UAV does.
  // The roof: the largest traversable component at about 39 m.
  std::map<std::int32_t, std::vector<core::Vec3>> at_roof;
  for (const SurfaceCell& c : a.surface.cells()) {
    if (c.component >= 0 && std::abs(c.point.z() - 39.14) < 0.3)
      at_roof[c.component].push_back(c.point);
  }
  ASSERT_FALSE(at_roof.empty());
  const auto& roof_cells = std::max_element(at_roof.begin(), at_roof.end(), [](auto& x, auto& y) {
                             return x.second.size() < y.second.size();
                           })->second;
  EXPECT_GT(static_cast<double>(roof_cells.size()) * 0.04, 1500.0);  // m^2
  const core::Vec3 roof = roof_cells[roof_cells.size() / 2];
  EXPECT_FALSE(a.surface.connected(start, roof));
  const core::Vec3 above_roof = roof + core::Vec3(0, 0, 1.5);
  // 1 m voxels keep the UAV's fine flood-fill grid (cell / 5) within limits
  // for the garage's 110,000 m^3.
  auto reach = analyse_reachability(a.world, a.caster, a.surface, UavLimits{}, 1.0);
  ASSERT_TRUE(reach.ok()) << reach.error().message;
  EXPECT_TRUE(reach->uav.get(reach->uav.cell_of(above_roof)));
  EXPECT_FALSE(reach->ugv.get(reach->ugv.cell_of(above_roof)));
}

TEST(WorldConnectivity, RealMineIsOneLargeLevel) {
  MeshLoadOptions o;
  o.up_axis = 'z';  // the file says Y_UP; its walls stand in +z
  auto w = load_world_mesh(SIGHTLINE_WORLDS_DIR "/pittsburgh_mine.dae", o);
  ASSERT_TRUE(w.ok()) << w.error().message;
  // 0.25 m columns keep the 252 x 327 m floor quick to analyse.
  auto caster = RayCaster::create(w->mesh);
  ASSERT_TRUE(caster.ok());
  auto s = WalkableSurface::build(*caster, w->bounds, UgvLimits{}, 0.25);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const core::Vec3 start = lowest_cell_of_largest_component(*s);
  const std::size_t reached = s->reachable_cells(start).size();
  EXPECT_GT(reached, s->traversable_count() * 9 / 10)
      << reached << " of " << s->traversable_count() << " traversable cells";
  EXPECT_GT(static_cast<double>(reached) * 0.0625, 10000.0);  // m^2 of drivable floor
}

}  // namespace
}  // namespace sightline::sim
