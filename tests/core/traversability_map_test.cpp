// Ground-robot traversability from sensed voxels: rooms, doors, stairs, steps.
#include "sightline/core/traversability_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <tuple>

#include "scenes.h"

namespace sightline::core {
namespace {

using test::Box;
using test::Rect;
using test::Scene;

// Fills a cache with the points of `scene` a sensor at `eye` sees, and
// builds the map around `eye`.
VoxelCache fine_cache() {
  VoxelCacheOptions o;
  o.voxel_size_m = TraversabilityOptions{}.cell_m;
  return VoxelCache(o);
}

TraversabilityMap map_of(const Scene& scene, const Vec3& eye, double radius = 30.0,
                         const TraversabilityOptions& options = {}) {
  VoxelCache cache = fine_cache();
  const auto pts = scene.visible_from(scene.sample(0.05), eye);
  (void)cache.insert(pts, eye.cast<float>());
  std::vector<Vec3> voxels;
  cache.collect_means_in_range(eye, radius + 5.0, voxels);
  TraversabilityMap map(options);
  map.update(voxels, eye, radius);
  return map;
}

// A 10 x 6 m room, floor at z = 0, walls 2.5 m tall, optionally split at
// x = 5 by a wall with a door of `door_width` (0 = none).
Scene room(double door_width, double split = true) {
  Scene s;
  s.add(Rect{2, 0.0, Vec3(0, 0, 0), Vec3(10, 6, 0), {}});  // floor
  s.add(Rect{0, 0.0, Vec3(0, 0, 0), Vec3(0, 6, 2.5), {}});
  s.add(Rect{0, 10.0, Vec3(0, 0, 0), Vec3(0, 6, 2.5), {}});
  s.add(Rect{1, 0.0, Vec3(0, 0, 0), Vec3(10, 0, 2.5), {}});
  s.add(Rect{1, 6.0, Vec3(0, 0, 0), Vec3(10, 0, 2.5), {}});
  if (split) {
    std::vector<Box> holes;
    if (door_width > 0)
      holes.push_back(
          Box{Vec3(4.9, 3.0 - door_width / 2, -0.1), Vec3(5.1, 3.0 + door_width / 2, 2.0)});
    s.add(Rect{0, 5.0, Vec3(0, 0, 0), Vec3(0, 6, 2.5), holes});
  }
  return s;
}

// A column skipped because its voxels are those of its last rebuild
// (incremental_classify) must be rebuilt when they come back after an
// update that had none for it: the update in between cleared it.
TEST(TraversabilityMap, VoxelsThatComeBackRebuildTheirColumns) {
  std::vector<Vec3> floor;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) floor.emplace_back(0.075 + 0.15 * i, 0.075 + 0.15 * j, 0.0);
  }
  const Vec3 center(2.25, 2.25, 0.0);
  TraversabilityOptions full_options;
  full_options.incremental_classify = false;
  TraversabilityMap incremental;
  TraversabilityMap full(full_options);
  for (TraversabilityMap* m : {&incremental, &full}) m->update(floor, center, 3.0);
  const std::size_t cells = full.cell_count();
  ASSERT_GT(cells, 500u);
  EXPECT_EQ(incremental.cell_count(), cells);
  EXPECT_EQ(incremental.traversable_count(), full.traversable_count());
  for (TraversabilityMap* m : {&incremental, &full}) m->update({}, center, 3.0);
  EXPECT_EQ(full.cell_count(), 0u);
  EXPECT_EQ(incremental.cell_count(), 0u);
  for (TraversabilityMap* m : {&incremental, &full}) m->update(floor, center, 3.0);
  EXPECT_EQ(full.cell_count(), cells);
  EXPECT_EQ(incremental.cell_count(), cells);
  EXPECT_EQ(incremental.traversable_count(), full.traversable_count());
  // The same voxels once more: nothing to rebuild.
  incremental.update(floor, center, 3.0);
  EXPECT_EQ(incremental.rebuilt_last_update(), 0u);
  EXPECT_EQ(incremental.cell_count(), cells);
}

TEST(TraversabilityMap, OpenRoomIsTraversableAwayFromTheWalls) {
  const TraversabilityMap map = map_of(room(0, false), Vec3(5, 3, 2.0));
  EXPECT_GT(map.traversable_count(), 400u);
  const auto p = map.path(Vec3(1, 1, 0), Vec3(9, 5, 0));
  ASSERT_TRUE(p.has_value());
  for (const Vec3& q : *p) {
    EXPECT_NEAR(q.z(), 0.0, 0.05);
    // Never within the footprint radius of a wall (cell centres, so allow half a cell).
    EXPECT_GT(std::min({q.x(), 10 - q.x(), q.y(), 6 - q.y()}), 0.3 - 0.15) << q.transpose();
  }
  EXPECT_NEAR(*map.path_length(Vec3(1, 3, 0), Vec3(9, 3, 0)), 8.1, 0.5);
}

TEST(TraversabilityMap, DoorsConnectAndClosedWallsSeparate) {
  EXPECT_TRUE(map_of(room(1.0), Vec3(5, 3, 2.0)).path(Vec3(2, 1, 0), Vec3(8, 5, 0)).has_value());
  EXPECT_TRUE(map_of(room(0.8), Vec3(5, 3, 2.0)).path(Vec3(2, 1, 0), Vec3(8, 5, 0)).has_value());
  EXPECT_FALSE(map_of(room(0.0), Vec3(5, 3, 2.0)).path(Vec3(2, 1, 0), Vec3(8, 5, 0)).has_value());
  // Too narrow for a 0.6 m robot.
  EXPECT_FALSE(map_of(room(0.4), Vec3(5, 3, 2.0)).path(Vec3(2, 1, 0), Vec3(8, 5, 0)).has_value());
}

TEST(TraversabilityMap, ObstacleIsDrivenAround) {
  Scene s = room(0, false);
  s.add_box(Box{Vec3(4, 1.5, 0), Vec3(6, 4.5, 1.0)});  // a 1 m tall crate
  const TraversabilityMap map = map_of(s, Vec3(5, 3, 2.5));
  const auto p = map.path(Vec3(1, 3, 0), Vec3(9, 3, 0));
  ASSERT_TRUE(p.has_value());
  for (const Vec3& q : *p) {
    const bool inside = q.x() > 3.8 && q.x() < 6.2 && q.y() > 1.3 && q.y() < 4.7;
    EXPECT_FALSE(inside) << q.transpose();
  }
}

// A straight stair of `n` risers of `riser` over treads of `tread`, rising
// along +x from a floor at z = 0 (x < 0) to a landing (x > n * tread).
Scene stairs(int n, double riser, double tread, double x0 = 0.0) {
  Scene s;
  s.add(Rect{2, 0.0, Vec3(-4, 0, 0), Vec3(x0, 2, 0), {}});
  for (int i = 0; i < n; ++i) {
    const double x = x0 + i * tread;
    s.add(Rect{0, x, Vec3(0, 0, i * riser), Vec3(0, 2, (i + 1) * riser), {}});  // riser
    s.add(Rect{2, (i + 1) * riser, Vec3(x, 0, 0), Vec3(x + tread, 2, 0), {}});
  }
  s.add(Rect{2, n * riser, Vec3(x0 + n * tread, 0, 0), Vec3(x0 + n * tread + 4, 2, 0), {}});
  return s;
}

TEST(TraversabilityMap, StairsAreClimbedAndHighStepsAreNot) {
  // Seen from above the middle of the flight, as a rotating LiDAR would.
  const Scene s = stairs(10, 0.175, 0.28);
  const TraversabilityMap map = map_of(s, Vec3(1.4, 1.0, 4.0));
  const auto p = map.path(Vec3(-3, 1, 0), Vec3(5.5, 1, 1.75));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->back().z(), 1.75, 0.1);
  for (std::size_t i = 1; i < p->size(); ++i)
    EXPECT_LE(std::abs((*p)[i].z() - (*p)[i - 1].z()), 0.3);

  const Scene step = stairs(1, 0.45, 0.28);  // a single 0.45 m step
  const TraversabilityMap blocked = map_of(step, Vec3(0, 1, 3.0));
  EXPECT_FALSE(blocked.path(Vec3(-3, 1, 0), Vec3(3, 1, 0.45)).has_value());
}

// The simulator's UGV keeps 0.38 m from obstacles. On a 33-degree ramp (a
// stair's treads seen through 0.15 m voxels rise like one; the building's
// flights are 32 degrees) the ground at the footprint's edge is 0.23 m up,
// more than a step. The body tilts with the ramp, so it stays traversable; a
// box as low as a step and a half still keeps the body off.
TEST(TraversabilityMap, AWideBodyClimbsARampButKeepsOffALowBox) {
  TraversabilityOptions wide;
  wide.footprint_radius_m = 0.38;
  const double rise = std::tan(33.0 * 3.14159265358979 / 180.0);
  std::vector<Vec3f> pts;
  for (double x = -3.0; x <= 6.0; x += 0.05) {
    for (double y = 0.0; y <= 2.0; y += 0.05) {
      pts.emplace_back(x, y, std::clamp(x, 0.0, 3.0) * rise);
    }
  }
  const Vec3 eye(1.5, 1.0, 4.0);
  auto ramp_map = [&](const TraversabilityOptions& o) {
    VoxelCache cache = fine_cache();
    (void)cache.insert(pts, eye.cast<float>());
    std::vector<Vec3> voxels;
    cache.collect_means_in_range(eye, 30.0, voxels);
    TraversabilityMap map(o);
    map.update(voxels, eye, 25.0);
    return map;
  };
  // The ramp's cells along its centre line.
  auto on_ramp = [](const TraversabilityMap& map) {
    int count = 0;
    for (double x = 0.5; x < 2.5; x += 0.15) {
      std::vector<Vec3> cells;
      map.traversable_within(Vec3(x, 1.0, 0.0), 0.08, -0.1, 3.0, cells);
      if (!cells.empty()) ++count;
    }
    return count;
  };
  const TraversabilityMap tilted = ramp_map(wide);
  EXPECT_EQ(on_ramp(tilted), 14);
  const auto p = tilted.path(Vec3(-2, 1, 0), Vec3(5, 1, 3.0 * rise));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->back().z(), 3.0 * rise, 0.1);

  TraversabilityOptions rigid = wide;
  rigid.body_slope_deg = 0.0;
  const TraversabilityMap flat = ramp_map(rigid);
  EXPECT_LT(on_ramp(flat), 14);
  EXPECT_FALSE(flat.path(Vec3(-2, 1, 0), Vec3(5, 1, 3.0 * rise)).has_value());

  // A 0.35 m box (its top is ground, its sides are within a step and a half
  // of the floor): the floor within the footprint of it stays closed.
  Scene low = room(0, false);
  low.add_box(Box{Vec3(4, 2, 0), Vec3(6, 4, 0.35)});
  const TraversabilityMap boxed = map_of(low, Vec3(5, 1, 2.5), 30.0, wide);
  for (double d : {0.1, 0.2, 0.3}) {
    std::vector<Vec3> cells;
    boxed.traversable_within(Vec3(5.0, 2.0 - d, 0.0), 0.01, -0.1, 0.1, cells);
    EXPECT_TRUE(cells.empty()) << "floor " << d << " m from the box";
  }
  std::vector<Vec3> clear;
  boxed.traversable_within(Vec3(5.0, 2.0 - 0.6, 0.0), 0.08, -0.1, 0.1, clear);
  EXPECT_FALSE(clear.empty());
}

// reachable() finds exactly the traversable cells a path of at most the
// bound reaches (checked against path_length() cell by cell), nearest first.
TEST(TraversabilityMap, ReachableCellsAreThoseWithinThePathBound) {
  const TraversabilityMap map = map_of(stairs(10, 0.175, 0.28), Vec3(1.4, 1.0, 4.0));
  const Vec3 from(-3, 1, 0);
  const double bound = 6.0;
  std::vector<Vec3> reached;
  map.reachable(from, 0.5, bound, reached);
  ASSERT_GT(reached.size(), 50u);
  const Vec3 start = reached.front();  // the cell `from` snapped to
  EXPECT_LT((start - from).norm(), 0.5);
  double last = 0.0, highest = -1.0;
  for (std::size_t i = 0; i < reached.size(); i += 7) {  // a sample: each is a query
    const auto len = map.path_length(start, reached[i], 0.01);
    ASSERT_TRUE(len.has_value()) << reached[i].transpose();
    EXPECT_LE(*len, bound + 1e-6);
    EXPECT_GE(*len + 1e-6, last - 0.5);  // roughly nearest first
    last = std::max(last, *len);
  }
  for (const Vec3& q : reached) highest = std::max(highest, q.z());
  EXPECT_GT(highest, 0.3);   // up the first treads (6 m from x = -3 reaches x ~ 2.9)
  EXPECT_LT(highest, 1.75);  // not the landing
  // Every traversable cell within 1 m of the flight's axis that a bounded
  // path reaches is in the set.
  std::vector<Vec3> all;
  map.traversable_within(Vec3(0, 1, 0), 10.0, -1.0, 5.0, all);
  std::size_t within = 0;
  for (const Vec3& q : all) {
    if (std::abs(q.y() - 1.0) > 0.2) continue;
    if (!map.path_length(start, q, 0.01, bound)) continue;
    ++within;
    EXPECT_TRUE(std::any_of(reached.begin(), reached.end(), [&](const Vec3& r) {
      return (r - q).norm() < 1e-6;
    })) << q.transpose();
  }
  EXPECT_GT(within, 10u);
  std::vector<Vec3> none;
  map.reachable(Vec3(50, 50, 0), 0.5, bound, none);
  EXPECT_TRUE(none.empty());
}

TEST(TraversabilityMap, FootprintsMakeUnseenGroundTraversable) {
  TraversabilityMap map;
  EXPECT_FALSE(map.nearest_traversable(Vec3(0, 0, 0), 1.0).has_value());
  map.add_footprint(Vec3(0.1, 0.1, 0.0));
  map.add_footprint(Vec3(0.4, 0.1, 0.0));
  const auto n = map.nearest_traversable(Vec3(0.1, 0.1, 0.5), 1.0);
  ASSERT_TRUE(n.has_value());
  EXPECT_NEAR(n->z(), 0.0, 1e-6);
  EXPECT_TRUE(map.path(Vec3(0.1, 0.1, 0), Vec3(0.4, 0.1, 0)).has_value());
}

TEST(TraversabilityMap, UpdateReplacesWhatWasSensedInTheDisc) {
  VoxelCache with_box = fine_cache();
  Scene s = room(0, false);
  Scene crate = s;
  crate.add_box(Box{Vec3(0.5, 0.5, 0), Vec3(9.5, 5.5, 1.0)});  // covers the floor
  (void)with_box.insert(crate.visible_from(crate.sample(0.05), Vec3(5, 3, 2.5)), Vec3f(5, 3, 2.5));
  std::vector<Vec3> voxels;
  with_box.collect_means_in_range(Vec3(5, 3, 2.5), 40, voxels);
  TraversabilityMap map;
  map.update(voxels, Vec3(5, 3, 2.5), 30.0);
  // The crate's top (z = 1) is ground; the floor around it is boxed in.
  EXPECT_FALSE(map.path(Vec3(0.2, 0.2, 0), Vec3(9.8, 5.8, 0)).has_value());
  // Re-sensed without the crate: the floor connects again.
  VoxelCache without = fine_cache();
  (void)without.insert(s.visible_from(s.sample(0.05), Vec3(5, 3, 2.5)), Vec3f(5, 3, 2.5));
  voxels.clear();
  without.collect_means_in_range(Vec3(5, 3, 2.5), 40, voxels);
  map.update(voxels, Vec3(5, 3, 2.5), 30.0);
  EXPECT_TRUE(map.path(Vec3(1, 1, 0), Vec3(9, 5, 0)).has_value());
}

TEST(TraversabilityMap, AnUpdateOutsideItsLimitsChangesNothing) {
  VoxelCache cache = fine_cache();
  const Scene s = room(0, false);
  (void)cache.insert(s.visible_from(s.sample(0.05), Vec3(5, 3, 2.0)), Vec3f(5, 3, 2.0));
  std::vector<Vec3> voxels;
  cache.collect_means_in_range(Vec3(5, 3, 2.0), 40, voxels);
  TraversabilityMap map;
  map.update(voxels, Vec3(5, 3, 2.0), TraversabilityMap::kMaxQueryRadiusM * 1.01);
  map.update(voxels, Vec3(2e6, 3, 2.0), 10.0);
  map.update(voxels, Vec3(5, 3, std::nan("")), 10.0);
  map.update(voxels, Vec3(5, 3, 2.0), -1.0);
  EXPECT_EQ(map.cell_count(), 0u);
  map.update(voxels, Vec3(5, 3, 2.0), TraversabilityMap::kMaxQueryRadiusM);  // the largest allowed
  EXPECT_GT(map.traversable_count(), 400u);
}

TEST(TraversabilityMap, AComponentAnswersAsPathsDo) {
  // Two halves split by a wall, without and with a door, plus a crate:
  // whether a path exists is what the start's component says, for every
  // pair tried; both outcomes occur.
  int reached = 0;
  int not_reached = 0;
  for (const double door : {0.0, 1.0}) {
    Scene s = room(door);
    s.add_box(Box{Vec3(2.0, 2.0, 0), Vec3(3.0, 3.5, 1.0)});
    TraversabilityMap map = map_of(s, Vec3(2.5, 5.0, 2.0));
    std::mt19937 rng(door > 0 ? 3 : 4);
    std::uniform_real_distribution<double> x(0.0, 10.0);
    std::uniform_real_distribution<double> y(0.0, 6.0);
    for (int q = 0; q < 40; ++q) {
      const Vec3 from(x(rng), y(rng), 0.0);
      const TraversabilityMap::Component c = map.component_of(from, 1.0);
      for (int t = 0; t < 25; ++t) {
        const Vec3 to(x(rng), y(rng), 0.0);
        const bool path = map.path(from, to, 1.0).has_value();
        ASSERT_EQ(map.reaches(c, to, 1.0), path)
            << "door " << door << " from " << from.transpose() << " to " << to.transpose();
        (path ? reached : not_reached) += 1;
      }
    }
    // A component of an earlier revision answers nothing.
    const TraversabilityMap::Component old = map.component_of(Vec3(1, 1, 0), 1.0);
    ASSERT_TRUE(map.reaches(old, Vec3(1.5, 1, 0), 1.0));
    map.add_footprint(Vec3(1, 1, 0));
    EXPECT_FALSE(map.reaches(old, Vec3(1.5, 1, 0), 1.0));
  }
  EXPECT_GT(reached, 300);
  EXPECT_GT(not_reached, 300);
}

TEST(TraversabilityMap, ForbiddenCellsStayUntraversableAcrossUpdates) {
  const Vec3 eye(5, 3, 2.0);
  TraversabilityMap map = map_of(room(0, false), eye);
  ASSERT_TRUE(map.path(Vec3(1, 3, 0), Vec3(9, 3, 0)).has_value());
  // The vehicle was stopped on every cell across the room at x = 5 (say a
  // glass wall the LiDAR does not see): no way through any more.
  const double c = TraversabilityOptions{}.cell_m;
  for (double y = 0.5 * c; y < 6.0; y += c) map.forbid(Vec3(5.0, y, 0.0), Vec3(1, 3, 0));
  EXPECT_FALSE(map.path(Vec3(1, 3, 0), Vec3(9, 3, 0)).has_value());
  // A new scan of the same place does not bring them back.
  VoxelCache cache = fine_cache();
  const Scene scene = room(0, false);
  (void)cache.insert(scene.visible_from(scene.sample(0.05), eye), eye.cast<float>());
  std::vector<Vec3> voxels;
  cache.collect_means_in_range(eye, 35.0, voxels);
  map.update(voxels, eye, 30.0);
  EXPECT_FALSE(map.path(Vec3(1, 3, 0), Vec3(9, 3, 0)).has_value());
  // Nor does driving next to them (footprints), and the cell the vehicle
  // stands on is never forbidden.
  map.add_footprint(Vec3(4.7, 3.0, 0.0));
  EXPECT_FALSE(map.path(Vec3(1, 3, 0), Vec3(9, 3, 0)).has_value());
  const std::size_t n = map.forbidden_count();
  map.forbid(Vec3(2.0, 2.0, 0.0), Vec3(2.01, 2.01, 0.0));
  EXPECT_EQ(map.forbidden_count(), n);
  EXPECT_TRUE(map.nearest_traversable(Vec3(2.0, 2.0, 0.0), 0.05).has_value());
  // Bounded memory.
  for (int i = 0; i < static_cast<int>(TraversabilityMap::kMaxForbidden) + 100; ++i) {
    map.forbid(Vec3(20.0 + c * (i % 100), 20.0 + c * (i / 100), 0.0), Vec3(0, 0, 0));
  }
  EXPECT_EQ(map.forbidden_count(), TraversabilityMap::kMaxForbidden);
  map.forbid(Vec3(std::nan(""), 0, 0), Vec3(0, 0, 0));  // ignored
}

// The incremental classification (TraversabilityOptions::
// incremental_classify) gives exactly what rebuilding every column and
// classifying every level gives. A
// robot drives through two storeys joined by a stair, with a split room and
// boxes below and a room above: each scan adds noisy points (voxel means
// move where it looks, stay where it does not), footprints are laid, and now
// and then a cell is forbidden, enough to make old entries expire. After
// every update both maps hold the same traversable cells at the same clear
// positions.
TEST(TraversabilityMap, IncrementalClassificationEqualsAFullOne) {
  Scene scene = room(1.2);
  scene.add_box(Box{Vec3(2.0, 1.0, 0), Vec3(2.6, 1.5, 0.3)});    // a low box
  scene.add_box(Box{Vec3(7.0, 4.0, 0), Vec3(7.4, 4.6, 1.2)});    // a crate
  scene.add(Rect{2, 3.0, Vec3(0, 0, 0), Vec3(10, 4.0, 0), {}});  // upper floor
  scene.add(Rect{2, 3.2, Vec3(0, 0, 0), Vec3(10, 4.0, 0), {}});  // its underside
  for (int i = 0; i < 10; ++i) {  // a flight up to it along x, beside it
    const double x = 6.0 + 0.3 * i;
    scene.add(Rect{0, x, Vec3(0, 4, 0.3 * i), Vec3(0, 6, 0.3 * (i + 1)), {}});
    scene.add(Rect{2, 0.3 * (i + 1), Vec3(x, 4, 0), Vec3(x + 0.3, 6, 0), {}});
  }
  const std::vector<Vec3f> surface = scene.sample(0.05);
  TraversabilityOptions full_options;
  full_options.incremental_classify = false;
  TraversabilityMap incremental;
  TraversabilityMap full(full_options);
  VoxelCache cache = fine_cache();
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  const std::vector<Vec3> route = {Vec3(1, 1, 0),  Vec3(4, 3, 0),   Vec3(6, 3, 0),
                                   Vec3(9, 2, 0),  Vec3(8, 5, 0.0), Vec3(7.5, 5, 1.5),
                                   Vec3(3, 2, 3.2)};
  std::size_t compared = 0;
  std::size_t tested_incremental = 0, tested_full = 0;
  std::size_t rebuilt_incremental = 0, rebuilt_full = 0;  // columns
  auto same = [&](const Vec3& around, const char* what) {
    std::vector<Vec3> a, b;
    incremental.traversable_within(around, 12.0, -1.0, 10.0, a);
    full.traversable_within(around, 12.0, -1.0, 10.0, b);
    auto order = [](const Vec3& p, const Vec3& q) {
      return std::tie(p.x(), p.y(), p.z()) < std::tie(q.x(), q.y(), q.z());
    };
    std::sort(a.begin(), a.end(), order);
    std::sort(b.begin(), b.end(), order);
    EXPECT_EQ(a, b) << what;
    EXPECT_EQ(incremental.cell_count(), full.cell_count()) << what;
    // The clearances path costs read agree too.
    for (const Vec3& q : a) EXPECT_EQ(incremental.clearance_at(q), full.clearance_at(q)) << what;
    return a.size();
  };
  for (std::size_t leg = 0; leg + 1 < route.size(); ++leg) {
    for (int k = 0; k < 6; ++k) {
      const Vec3 base = route[leg] + (route[leg + 1] - route[leg]) * (k / 6.0);
      const Vec3 eye = base + Vec3(0, 0, 0.6);
      std::vector<Vec3f> seen = scene.visible_from(surface, eye);
      for (Vec3f& q : seen) q += Vec3f(noise(rng), noise(rng), noise(rng));
      (void)cache.insert(seen, eye.cast<float>());
      std::vector<Vec3> voxels;
      std::vector<std::uint8_t> above;
      cache.collect_means_in_range(base, 8.0, voxels, above);
      // On odd steps, as an agent does between updates, only the columns
      // within 2 m of the base, from a cylinder of the sphere.
      std::vector<Vec3> near_voxels;
      std::vector<std::uint8_t> near_above;
      cache.collect_means_near(base, 8.0, 2.5, near_voxels, near_above);
      for (TraversabilityMap* m : {&incremental, &full}) {
        if (k % 2 == 1) {
          m->update(near_voxels, base, 2.0, near_above);
        } else {
          m->update(voxels, base, 6.0, above);
        }
        m->add_footprint(base);
        if (k == 3) m->forbid(base + Vec3(0.6, 0.0, 0.0), base);
      }
      tested_incremental += incremental.tested_last_update();
      tested_full += full.tested_last_update();
      rebuilt_incremental += incremental.rebuilt_last_update();
      rebuilt_full += full.rebuilt_last_update();
      const std::string what = "leg " + std::to_string(leg) + " step " + std::to_string(k);
      compared += same(base, what.c_str());
      ASSERT_FALSE(HasFailure()) << what;
    }
  }
  EXPECT_GT(compared, 10'000u);
  // It skipped levels: what is out of view keeps its result.
  EXPECT_LT(tested_incremental, tested_full * 9 / 10);
  // And columns: those whose voxels did not change were not rebuilt.
  EXPECT_LT(rebuilt_incremental, rebuilt_full * 9 / 10);
  EXPECT_GT(rebuilt_incremental, 0u);
  // A footprint laid outside an update's box, at a height in the band of
  // the floor next to the box: the floor there is tested again.
  {
    std::vector<Vec3> voxels;
    std::vector<std::uint8_t> above;
    const Vec3 c(3, 3, 0);
    cache.collect_means_in_range(c, 8.0, voxels, above);
    for (TraversabilityMap* m : {&incremental, &full}) {
      m->update(voxels, c, 2.0, above);
      m->add_footprint(Vec3(5.45, 3.0, 0.3));
      m->update(voxels, c, 2.0, above);
    }
    (void)same(c, "a footprint beside the box");
  }
  // A forbidden entry that expires is tested again.
  for (int i = 0; i < static_cast<int>(TraversabilityMap::kMaxForbidden) + 10; ++i) {
    const Vec3 far(40.0 + 0.15 * (i % 100), 40.0 + 0.15 * (i / 100), 0.0);
    incremental.forbid(far, Vec3(0, 0, 0));
    full.forbid(far, Vec3(0, 0, 0));
  }
  std::vector<Vec3> voxels;
  std::vector<std::uint8_t> above;
  cache.collect_means_in_range(Vec3(5, 3, 0), 8.0, voxels, above);
  incremental.update(voxels, Vec3(5, 3, 0), 6.0, above);
  full.update(voxels, Vec3(5, 3, 0), 6.0, above);
  EXPECT_EQ(incremental.traversable_count(), full.traversable_count());
}

// A robot that brushed a wall proves the floor beside it, not room for its
// centre there: only the cell its base stood in skips the clearance test.
TEST(TraversabilityMap, AFootprintBesideAWallDoesNotMakeRoomForTheBase) {
  TraversabilityMap map = map_of(room(0, false), Vec3(5, 3, 2.0));
  const double r = TraversabilityOptions{}.footprint_radius_m;
  const Vec3 against_wall(5.0, 0.1, 0.0);
  ASSERT_FALSE(map.nearest_traversable(against_wall, 0.05).has_value());
  map.add_footprint(Vec3(5.0, r + 0.02, 0.0));  // the body reaches y = 0.02
  EXPECT_FALSE(map.nearest_traversable(against_wall, 0.05).has_value());
  EXPECT_TRUE(map.nearest_traversable(Vec3(5.0, r + 0.02, 0.0), 0.12).has_value());
}

// Synthetic voxel means: a floor on 0.15 m columns over 3 x 3 m, at z = 0
// before column `gap` and at `rise` after it, with `width` columns left out.
TraversabilityMap ledge(int gap, int width, double rise) {
  const double c = TraversabilityOptions{}.cell_m;
  std::vector<Vec3> means;
  for (int ix = 0; ix < 20; ++ix) {
    if (ix >= gap && ix < gap + width) continue;
    for (int iy = 0; iy < 20; ++iy) {
      means.emplace_back((ix + 0.5) * c, (iy + 0.5) * c, ix < gap ? 0.0 : rise);
    }
  }
  TraversabilityMap map;
  map.update(means, Vec3(1.5, 1.5, 0.0), 5.0);
  return map;
}

// A tread seen at a grazing angle between two that were leaves a column
// with nothing in it: it is stepped over (with twice the step), a wider gap
// is not.
TEST(TraversabilityMap, AnUnsensedColumnBetweenTwoTreadsIsSteppedOver) {
  const double c = TraversabilityOptions{}.cell_m;
  const Vec3 from(5 * c, 1.5, 0.0), to(15 * c, 1.5, 0.3);
  EXPECT_TRUE(ledge(10, 1, 0.3).path(from, to).has_value());
  EXPECT_FALSE(ledge(10, 2, 0.3).path(from, to).has_value());
  EXPECT_FALSE(ledge(10, 1, 0.5).path(from, to).has_value());  // more than two steps
  // The vehicle found the gap to be a hole all along: not stepped over any
  // more (forbid() on cells with no ground at all).
  TraversabilityMap holed = ledge(10, 1, 0.3);
  for (int iy = 0; iy < 20; ++iy) {
    holed.forbid(Vec3(10.5 * c, (iy + 0.5) * c, 0.0), Vec3(9.5 * c, (iy + 0.5) * c, 0.0));
  }
  EXPECT_FALSE(holed.path(from, to).has_value());
}

// A bound on the length: a path longer than it is not found.
TEST(TraversabilityMap, PathsCanBeBoundedInLength) {
  const TraversabilityMap map = ledge(20, 0, 0.0);  // a flat 3 x 3 m floor
  const Vec3 from(0.3, 0.3, 0.0), to(2.7, 0.3, 0.0);
  const auto free = map.path_length(from, to);
  ASSERT_TRUE(free.has_value());
  EXPECT_TRUE(map.path_length(from, to, 1.0, *free + 0.2).has_value());
  EXPECT_FALSE(map.path_length(from, to, 1.0, *free - 0.2).has_value());
  EXPECT_FALSE(map.path_length(from, to, 1.0, -1.0).has_value());
}

// Heights counted twice pick the raised platform beside a point over the
// floor, which is nearer in plain 3-D distance.
TEST(TraversabilityMap, NearestTraversableCanWeightHeights) {
  const double c = TraversabilityOptions{}.cell_m;
  const TraversabilityMap map = ledge(14, 0, 1.2);  // platform from x = 14 c = 2.1 m
  const Vec3 p(1.2, 1.5, 0.9);
  const auto plain = map.nearest_traversable(p, 3.0);
  const auto weighted = map.nearest_traversable(p, 3.0, 2.0);
  ASSERT_TRUE(plain && weighted);
  EXPECT_NEAR(plain->z(), 0.0, 1e-6);
  EXPECT_NEAR(weighted->z(), 1.2, 1e-6);
  EXPECT_GE(weighted->x(), 14 * c);
  EXPECT_FALSE(map.nearest_traversable(p, 3.0, 0.5).has_value());
  EXPECT_FALSE(map.nearest_traversable(p, 3.0, std::nan("")).has_value());
}

// A wall seen from a sensor 0.7 m up beside it: each of its voxels below the
// sensor is seen from above, and a column that holds the wall and the floor
// at its foot had its ground on the wall, at the sensor's height. The columns
// along the wall and across a door jamb then made a stair of ledges up it
// (building, run seed 2: the first three goals, 45 s, went to a "ledge" 0.6 m
// up in the corridor's corner, reached by ledges along a door jamb). With
// the wall flags the floor is the ground.
TEST(TraversabilityMap, AWallBelowTheSensorIsNoLedge) {
  Scene s = room(0.0, false);
  s.add(Rect{1, 3.4, Vec3(0, 0, 0), Vec3(2.0, 0, 2.5), {}});  // a wall from the corner
  const Vec3 eye(1.0, 4.0, 0.7);
  VoxelCache cache = fine_cache();
  // A first scan sees the wall up to a little above the sensor (a VLP-16's
  // +15 degrees at 1 m), not the wall above the ledge it makes.
  std::vector<Vec3f> pts = s.visible_from(s.sample(0.02), eye);
  std::erase_if(pts, [](const Vec3f& p) { return p.z() > 0.8f; });
  (void)cache.insert(pts, eye.cast<float>());
  std::vector<Vec3> voxels;
  std::vector<std::uint8_t> flags;
  cache.collect_means_in_range(eye, 12.0, voxels, flags);
  std::size_t walls = 0;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const Vec3& v = voxels[i];
    const bool corner = v.x() < 0.2 && std::abs(v.y() - 3.4) < 0.2;
    const bool on_wall =
        v.z() > 0.1 && v.z() < 0.7 && !corner && (v.x() < 0.02 || std::abs(v.y() - 3.4) < 0.02);
    if (on_wall && (flags[i] & voxel_flags::kSparse) == 0) {
      EXPECT_NE(flags[i] & voxel_flags::kVertical, 0) << v.transpose();
      ++walls;
    }
    if (std::abs(v.z()) < 0.01 && v.x() > 0.2 && std::abs(v.y() - 3.4) > 0.2) {
      EXPECT_EQ(flags[i] & voxel_flags::kVertical, 0) << v.transpose();
    }
  }
  EXPECT_GT(walls, 50u);
  std::vector<std::uint8_t> above_only(flags.size());
  for (std::size_t i = 0; i < flags.size(); ++i) {
    above_only[i] = flags[i] & voxel_flags::kSeenFromAbove;
  }
  auto highest_near_wall = [&](std::span<const std::uint8_t> f) {
    TraversabilityMap map;
    map.update(voxels, eye, 10.0, f);
    std::vector<Vec3> cells;
    map.traversable_within(Vec3(0.3, 3.7, 0.0), 0.6, -1.0, 3.0, cells);
    double top = -1.0;
    for (const Vec3& c : cells) top = std::max(top, c.z());
    return top;
  };
  EXPECT_GT(highest_near_wall(above_only), 0.3);  // the ledge on the wall
  const double after = highest_near_wall(flags);
  EXPECT_LT(after, 0.05);
  EXPECT_GE(after, -0.05);  // the floor at the wall's foot stays
}

// The ground of one column from hand-made voxels and flags (the traversable
// cell's height, -99 for none): a voxel with no shape of its own (sparse or
// thin) on top of a wall taller than a step is the wall's top, no ground; on
// top of a riser (a step) it is the tread.
TEST(TraversabilityMap, AShapelessTopCountsOverAStepButNotOverAWall) {
  namespace vf = voxel_flags;
  auto ground_of = [](const std::vector<Vec3>& voxels, const std::vector<std::uint8_t>& flags) {
    TraversabilityMap map;
    map.update(voxels, Vec3(0.07, 0.07, 0.0), 1.0, flags);
    std::vector<Vec3> cells;
    map.traversable_within(Vec3(0.07, 0.07, 0.0), 0.1, -1.0, 3.0, cells);
    return cells.size() == 1 ? cells.front().z() : -99.0;
  };
  const std::uint8_t above = vf::kSeenFromAbove;
  const std::uint8_t wall = vf::kSeenFromAbove | vf::kVertical;
  for (const std::uint8_t shapeless :
       {std::uint8_t(above | vf::kSparse), std::uint8_t(above | vf::kThin)}) {
    // A riser (0.05-0.15 m) under a tread seen at a grazing angle (0.17 m).
    EXPECT_NEAR(ground_of({Vec3(0.07, 0.07, 0.05), Vec3(0.07, 0.07, 0.12), Vec3(0.07, 0.07, 0.17)},
                          {wall, wall, shapeless}),
                0.17, 1e-5);
    // A wall from the floor (0.0) to 0.5 m, its top strip at 0.55: the
    // ground is the floor, and the wall over it leaves no room there.
    EXPECT_EQ(ground_of({Vec3(0.07, 0.07, 0.0), Vec3(0.07, 0.07, 0.15), Vec3(0.07, 0.07, 0.3),
                         Vec3(0.07, 0.07, 0.45), Vec3(0.07, 0.07, 0.55)},
                        {above, wall, wall, wall, shapeless}),
              -99.0);
  }
  // A shaped top over the same wall is ground (a real ledge), and a wall
  // alone is none.
  EXPECT_NEAR(ground_of({Vec3(0.07, 0.07, 0.0), Vec3(0.07, 0.07, 0.15), Vec3(0.07, 0.07, 0.3),
                         Vec3(0.07, 0.07, 0.45), Vec3(0.07, 0.07, 0.55)},
                        {above, wall, wall, wall, above}),
              0.55, 1e-5);
  EXPECT_EQ(ground_of({Vec3(0.07, 0.07, 0.15), Vec3(0.07, 0.07, 0.3)}, {wall, wall}), -99.0);
}

// A mezzanine 2 m over half the room, seen from beneath it: its underside is
// not ground (before the flags it was, at z = 2, a "floor" the planner sent
// the robot onto: the underside of a flight above a landing made a ramp).
TEST(TraversabilityMap, ASurfaceSeenOnlyFromBelowIsNotGround) {
  Scene s = room(0.0, false);
  s.add(Rect{2, 2.0, Vec3(0, 0, 2.0), Vec3(5, 6, 2.0), {}});  // the mezzanine
  const Vec3 eye(3.0, 3.0, 0.7);
  VoxelCache cache = fine_cache();
  (void)cache.insert(s.visible_from(s.sample(0.05), eye), eye.cast<float>());
  std::vector<Vec3> voxels;
  std::vector<std::uint8_t> from_above;
  cache.collect_means_in_range(eye, 35.0, voxels, from_above);
  ASSERT_EQ(voxels.size(), from_above.size());
  std::size_t below = 0;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    if (std::abs(voxels[i].z() - 2.0) < 0.05 && voxels[i].x() < 4.9) {
      EXPECT_EQ(from_above[i] & voxel_flags::kSeenFromAbove, 0) << voxels[i].transpose();
      ++below;
    } else if (std::abs(voxels[i].z()) < 0.05) {
      EXPECT_NE(from_above[i] & voxel_flags::kSeenFromAbove, 0) << voxels[i].transpose();
    }
  }
  EXPECT_GT(below, 100u);

  TraversabilityMap flagged;
  flagged.update(voxels, eye, 30.0, from_above);
  TraversabilityMap unflagged;
  unflagged.update(voxels, eye, 30.0);
  const Vec3 on_mezzanine(2.5, 3.0, 2.0);
  const auto up = unflagged.nearest_traversable(on_mezzanine, 0.5);
  ASSERT_TRUE(up.has_value());  // without the flags the underside is ground
  EXPECT_NEAR(up->z(), 2.0, 0.1);
  EXPECT_FALSE(flagged.nearest_traversable(on_mezzanine, 0.5).has_value());
  // The floor under it stays drivable: 2 m of headroom.
  EXPECT_TRUE(flagged.path(Vec3(1.5, 3.0, 0.0), Vec3(8.5, 3.0, 0.0)).has_value());
  // The mezzanine is the ceiling over the floor under it (the agent's test
  // of whether a frontier lies on the storey above); the rest has none.
  const auto ceiling = flagged.ceiling_over(Vec3(2.5, 3.0, 0.0));
  ASSERT_TRUE(ceiling.has_value());
  EXPECT_NEAR(*ceiling, 2.0, 0.08);
  EXPECT_FALSE(flagged.ceiling_over(Vec3(2.5, 3.0, 0.0), 1.5).has_value());
  EXPECT_FALSE(flagged.ceiling_over(Vec3(8.5, 3.0, 0.0)).has_value());
  EXPECT_FALSE(flagged.ceiling_over(Vec3(std::nan(""), 3.0, 0.0)).has_value());
  // A size mismatch changes nothing.
  TraversabilityMap mismatched;
  from_above.pop_back();
  mismatched.update(voxels, eye, 30.0, from_above);
  EXPECT_FALSE(mismatched.nearest_traversable(Vec3(8.5, 3.0, 0.0), 1.0).has_value());
}

// A cell whose clear position an obstacle seen since crowds stays
// traversable at another position in it: a path through the old position
// (clear_position_at() tells) would take the body into the obstacle.
TEST(TraversabilityMap, AClearPositionMovesOffAnObstacleSeenSince) {
  const TraversabilityOptions o;  // 0.15 m cells, 0.3 m footprint
  const double c = o.cell_m;
  std::vector<Vec3> voxels;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) voxels.emplace_back((i + 0.5) * c, (j + 0.5) * c, 0.0);
  }
  std::vector<std::uint8_t> flags(voxels.size(), voxel_flags::kSeenFromAbove);
  const Vec3 centre(15.5 * c, 15.5 * c, 0.0);
  const Vec3 eye = centre + Vec3(0, 0, 0.7);
  TraversabilityMap map(o);
  map.update(voxels, eye, 3.0, flags);
  ASSERT_TRUE(map.traversable_at(centre));
  auto before = map.clear_position_at(centre);
  ASSERT_TRUE(before.has_value());
  EXPECT_LT((before->head<2>() - centre.head<2>()).norm(), 1e-6);  // the centre, first tried
  EXPECT_TRUE(map.fits_at(centre));
  // A post 0.27 m from the centre: the centre is too near it, positions a
  // third of a cell away from it are not.
  const double post_x = centre.x() + 0.27;
  for (const double z : {0.3, 0.45, 0.6}) {
    voxels.emplace_back(post_x, centre.y(), z);
    flags.push_back(voxel_flags::kSeenFromAbove | voxel_flags::kVertical);
  }
  map.update(voxels, eye, 3.0, flags);
  EXPECT_TRUE(map.traversable_at(centre));
  const auto after = map.clear_position_at(centre);
  ASSERT_TRUE(after.has_value());
  EXPECT_GT((after->head<2>() - centre.head<2>()).norm(), 0.04);
  EXPECT_GE(std::hypot(after->x() - post_x, after->y() - centre.y()), o.footprint_radius_m);
  // The body no longer fits at the old position; it does at the new one,
  // and a position that moved for no obstacle (away from the post) fits.
  EXPECT_FALSE(map.fits_at(centre));
  EXPECT_TRUE(map.fits_at(*after));
  EXPECT_TRUE(map.fits_at(centre - Vec3(0.05, 0, 0)));
  // Its path goes through the new position.
  const auto p = map.path(centre + Vec3(-1.0, 0, 0), centre + Vec3(0.05, 0, 0));
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((p->back().head<2>() - after->head<2>()).norm(), 1e-6);
  EXPECT_FALSE(map.clear_position_at(centre + Vec3(0, 0, 1.0)).has_value());  // no such level
  EXPECT_FALSE(map.clear_position_at(Vec3(-50, 0, 0)).has_value());           // never sensed
  EXPECT_FALSE(map.fits_at(Vec3(-50, 0, 0)));
  // Where the base stood, it fits whatever the sensed obstacles say.
  map.add_footprint(centre);
  EXPECT_TRUE(map.fits_at(centre));
}

// Inflation: a path round a wall's end keeps off its corners where the room
// allows (with none, it shaves them at the footprint radius), and costs no
// length to speak of.
TEST(TraversabilityMap, PathsKeepOffCornersWhereThereIsRoom) {
  Scene s = room(0.0, false);
  const Box stub{Vec3(4.5, 0.0, 0.0), Vec3(5.5, 3.5, 2.5)};  // a wall from the south side
  s.add_box(stub);
  auto clearance_and_length = [&](const TraversabilityOptions& o) {
    const TraversabilityMap map = map_of(s, Vec3(5, 4.8, 2.0), 30.0, o);
    const auto p = map.path(Vec3(2, 1, 0), Vec3(8, 1, 0));
    EXPECT_TRUE(p.has_value());
    if (!p) return std::make_pair(0.0, 0.0);
    double nearest = 1e9, length = 0.0;
    for (std::size_t i = 0; i < p->size(); ++i) {
      const Vec3& q = (*p)[i];
      const double dx = std::max({stub.lo.x() - q.x(), 0.0, q.x() - stub.hi.x()});
      const double dy = std::max({stub.lo.y() - q.y(), 0.0, q.y() - stub.hi.y()});
      nearest = std::min(nearest, std::hypot(dx, dy));
      if (i > 0) length += ((*p)[i] - (*p)[i - 1]).norm();
    }
    return std::make_pair(nearest, length);
  };
  TraversabilityOptions none;
  none.inflation_m = 0.0;
  const TraversabilityOptions inflated;
  const auto [near_none, length_none] = clearance_and_length(none);
  const auto [near_inflated, length_inflated] = clearance_and_length(inflated);
  const double r = inflated.footprint_radius_m;
  EXPECT_GE(near_none, r - 0.03);  // (a corner voxel's mean lies inside the corner)
  EXPECT_LT(near_none, r + 0.06);
  EXPECT_GT(near_inflated, r + 0.1);
  EXPECT_LT(length_inflated, length_none + 0.5);
  TraversabilityOptions bad;
  bad.inflation_m = -0.1;
  EXPECT_NE(validate(bad).error().message.find("inflation_m"), std::string::npos);
  bad = {};
  bad.inflation_cost = 101.0;
  EXPECT_NE(validate(bad).error().message.find("inflation_cost"), std::string::npos);
}

TEST(TraversabilityMap, InvalidOptionsThrow) {
  TraversabilityOptions o;
  o.cell_m = 0;
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW(TraversabilityMap{o}, std::invalid_argument);
  TraversabilityOptions slope;
  slope.body_slope_deg = 81.0;
  EXPECT_FALSE(validate(slope).ok());
  slope.body_slope_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(slope).ok());
}

}  // namespace
}  // namespace sightline::core
