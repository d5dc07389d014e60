// Reachable free space per vehicle kind on scenes with known answers: a closed
// room, two rooms with and without a door, a shaft between storeys, and the
// generated office floor (whose volumes are printed).

#include "sightline/sim/reachability.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;

World world_of(core::TriangleMesh mesh, const Bounds& b, const Vec3& ugv, const Vec3& uav) {
  World w;
  w.name = "test";
  w.mesh = std::move(mesh);
  w.bounds = b;
  w.ugv_starts.push_back(Pose{ugv, 0.0});
  w.uav_starts.push_back(Pose{uav, 0.0});
  return w;
}

Reachability analyse(const World& w) {
  const RayCaster c = RayCaster::create(w.mesh).value();
  core::Result<Reachability> r = analyse_reachability(w, c, UgvLimits{}, UavLimits{});
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

// Cells of `m` whose centre satisfies `where`.
std::size_t count_where(const VoxelMask& m, const std::function<bool(const Vec3&)>& where) {
  std::size_t n = 0;
  for (int z = 0; z < m.dims().z(); ++z) {
    for (int y = 0; y < m.dims().y(); ++y) {
      for (int x = 0; x < m.dims().x(); ++x) {
        const Cell c(x, y, z);
        if (m.get(c) && where(m.center_of(c))) ++n;
      }
    }
  }
  return n;
}

TEST(Reachability, ClosedRoomAlignedWithTheVoxels) {
  core::TriangleMesh m;
  append_box(m, {0, 0, 0}, {4, 4, 3}, Facing::kInward);
  const World w = world_of(m, {{0, 0, 0}, {4, 4, 3}}, {2, 2, 0}, {2, 2, 1.5});
  const Reachability r = analyse(w);
  EXPECT_DOUBLE_EQ(r.free_m3, 48.0);  // faces on voxel boundaries intersect no voxel
  EXPECT_DOUBLE_EQ(r.ugv_m3, 48.0);
  EXPECT_DOUBLE_EQ(r.uav_m3, 48.0);
  EXPECT_DOUBLE_EQ(r.team_m3, 48.0);
}

TEST(Reachability, ClosedRoomOffTheGridWithinOneCellLayer) {
  core::TriangleMesh m;
  const Vec3 lo(0.2, 0.1, 0.05);
  const Vec3 hi(4.2, 4.1, 3.05);
  append_box(m, lo, hi, Facing::kInward);
  const World w = world_of(m, {{0, 0, 0}, {5, 5, 3.5}}, {2, 2, 0.05}, {2, 2, 1.5});
  const Reachability r = analyse(w);
  const double room = 4.0 * 4.0 * 3.0;
  const double shrunk = 3.0 * 3.0 * 2.0;  // one 0.5 m layer off every side
  for (const double v : {r.ugv_m3, r.uav_m3}) {
    EXPECT_LE(v, room);
    EXPECT_GE(v, shrunk);
  }
  // Here exactly the voxels wholly inside the room: 7 x 7 x 5.
  EXPECT_DOUBLE_EQ(r.uav_m3, 245 * 0.125);
  EXPECT_DOUBLE_EQ(r.ugv_m3, 245 * 0.125);
  EXPECT_DOUBLE_EQ(r.team_m3, 245 * 0.125);
  // Free space outside the room counts as free but is reached by no one.
  EXPECT_GT(r.free_m3, r.team_m3 + 10.0);
}

// Two 4 x 4 x 3 m rooms side by side, x in [0, 4] and [4.1, 8.1], parted by a
// 0.1 m wall with (or without) a 1.5 x 2 m door; starts in the first room.
World room_pair(bool door) {
  core::TriangleMesh m;
  append_box(m, {0, 0, 0}, {8.1, 4, 3}, Facing::kInward);
  WallSpec wall{WallAxis::kY, 4.05, 0.0, 4.0, 0.0, 3.0, {}};
  if (door) wall.openings.push_back({1.0, 2.5, 0.0, 2.0});
  append_thick_wall(m, wall, 0.1);
  return world_of(m, {{0, 0, 0}, {8.1, 4, 3}}, {2, 2, 0}, {2, 2, 1.5});
}

TEST(Reachability, DoorJoinsRoomsSealedRoomIsNotReached) {
  auto in_second = [](const Vec3& p) { return p.x() > 4.1; };
  auto in_first = [](const Vec3& p) { return p.x() < 4.0; };
  const Reachability open = analyse(room_pair(true));
  const Reachability sealed = analyse(room_pair(false));
  // Room B's free voxels: x centres 4.75 .. 7.75 (the cells at 4.25 and 8.25
  // hold its walls' faces).
  const std::size_t free_b = count_where(sealed.free, in_second);
  EXPECT_EQ(free_b, 7u * 8u * 6u);
  // With the door, also the 3 x 4 cells in the doorway (its jambs and top lie
  // on cell boundaries).
  EXPECT_EQ(count_where(open.free, in_second), free_b + 12u);
  EXPECT_EQ(count_where(open.uav, in_second), free_b + 12u);
  EXPECT_EQ(count_where(open.ugv, in_second), free_b + 12u);
  EXPECT_EQ(count_where(sealed.uav, in_second), 0u);
  EXPECT_EQ(count_where(sealed.ugv, in_second), 0u);
  EXPECT_EQ(count_where(sealed.uav, in_first), 8u * 8u * 6u);
  EXPECT_EQ(count_where(sealed.ugv, in_first), 8u * 8u * 6u);
  EXPECT_GT(open.team_m3, sealed.team_m3 + 40.0);
}

TEST(Reachability, ShaftIsForTheUavOnly) {
  // Two 6 x 4 x 3 m storeys; the 0.3 m slab between them has a 2 x 2 m hole.
  core::TriangleMesh m;
  append_box(m, {0, 0, 0}, {6, 4, 6.3}, Facing::kInward);
  append_box(m, {0, 0, 3.0}, {2, 4, 3.3});
  append_box(m, {4, 0, 3.0}, {6, 4, 3.3});
  append_box(m, {2, 0, 3.0}, {4, 1, 3.3});
  append_box(m, {2, 3, 3.0}, {4, 4, 3.3});
  const World w = world_of(m, {{0, 0, 0}, {6, 4, 6.3}}, {1, 2, 0}, {1, 2, 1.5});
  const Reachability r = analyse(w);
  auto upper = [](const Vec3& p) { return p.z() > 3.3; };
  auto upper_off_hole = [](const Vec3& p) {
    return p.z() > 3.3 && !(p.x() > 2 && p.x() < 4 && p.y() > 1 && p.y() < 3);
  };
  const std::size_t free_upper = count_where(r.free, upper);
  EXPECT_EQ(count_where(r.uav, upper), free_upper);
  EXPECT_EQ(count_where(r.ugv, upper_off_hole), 0u);
  // The UGV sees up the shaft from below: the columns over the hole count
  // from its floor to the upper ceiling (5 free layers above the slab).
  EXPECT_EQ(free_upper, 12u * 8u * 5u);
  EXPECT_EQ(count_where(r.ugv, upper), 4u * 4u * 5u);
  EXPECT_GT(r.uav_m3, r.ugv_m3 + 40.0);
  EXPECT_DOUBLE_EQ(r.team_m3, r.uav_m3);
}

TEST(Reachability, BadInputGivesErrors) {
  World w = room_pair(true);
  const RayCaster c = RayCaster::create(w.mesh).value();
  EXPECT_FALSE(analyse_reachability(w, c, UgvLimits{}, UavLimits{}, 0.0).ok());
  UavLimits uav;
  uav.radius_m = -1.0;
  core::Result<Reachability> bad = analyse_reachability(w, c, UgvLimits{}, uav);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("radius_m"), std::string::npos);
  World floating = w;
  floating.ugv_starts[0].position.z() = 2.0;  // no ground within reach below
  bad = analyse_reachability(floating, c, UgvLimits{}, UavLimits{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("UGV start 0"), std::string::npos);
  World in_wall = w;
  in_wall.uav_starts[0].position = Vec3(4.05, 0.5, 1.0);
  bad = analyse_reachability(in_wall, c, UgvLimits{}, UavLimits{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("UAV start 0"), std::string::npos);
  World broken = w;
  broken.mesh.triangles.push_back({0, 1, 1000000});
  EXPECT_FALSE(analyse_reachability(broken, c, UgvLimits{}, UavLimits{}).ok());
  const WalkableSurface other =
      WalkableSurface::build(c, Bounds{{0, 0, 0}, {4, 4, 3}}, UgvLimits{}).value();
  EXPECT_FALSE(analyse_reachability(w, c, other, UavLimits{}).ok());
  World huge = w;
  huge.bounds.max = Vec3(1e4, 1e4, 10);
  bad = analyse_reachability(huge, c, UgvLimits{}, UavLimits{}, 0.05);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, core::ErrorCode::kLimitExceeded);
}

TEST(Reachability, OfficeFloorVolumes) {
  const OfficeFloor f = make_office_floor(OfficeFloorOptions{}, 7);
  const Vec3 start = f.corridor_path.front();
  const World w = world_of(f.mesh, {f.bounds_min, f.bounds_max}, {start.x(), start.y(), 0.0},
                           {start.x(), start.y(), 1.5});
  const Reachability r = analyse(w);
  double interior = (f.corridor_max - f.corridor_min).prod();
  for (const OfficeRoom& room : f.rooms) interior += (room.max_corner - room.min_corner).prod();
  std::printf(
      "[ measure  ] office floor (seed 7): interior %.1f m3, free %.1f m3, UGV %.1f m3, "
      "UAV %.1f m3, team %.1f m3\n",
      interior, r.free_m3, r.ugv_m3, r.uav_m3, r.team_m3);
  RecordProperty("ugv_m3", static_cast<int>(r.ugv_m3));
  RecordProperty("uav_m3", static_cast<int>(r.uav_m3));
  EXPECT_LE(r.ugv_m3, r.team_m3);
  EXPECT_LE(r.uav_m3, r.team_m3);
  EXPECT_LE(r.team_m3, r.free_m3);
  EXPECT_LE(r.team_m3, interior);
  // Voxels cut by walls (a 0.5 to 1 m layer each) and clutter take the rest.
  EXPECT_GT(r.ugv_m3, 0.9 * r.free_m3);
  EXPECT_GT(r.team_m3, 0.95 * r.free_m3);
  // The UGV gets into every room; the 0.8 m wide UAV into every room whose
  // door leaves it a fine cell (0.1 m) each side.
  for (std::size_t i = 0; i < f.rooms.size(); ++i) {
    const OfficeRoom& room = f.rooms[i];
    auto inside = [&](const Vec3& p) {
      return (p.array() > room.min_corner.array()).all() &&
             (p.array() < room.max_corner.array()).all();
    };
    const std::size_t free_cells = count_where(r.free, inside);
    EXPECT_GT(count_where(r.ugv, inside), 0.85 * free_cells) << "room " << i;
    if (f.doors[i].width_m >= 1.0) {
      EXPECT_GT(count_where(r.uav, inside), 0.95 * free_cells) << "room " << i;
    }
  }
}

}  // namespace
}  // namespace sightline::sim
