// World building blocks (checked by area, volume and edge pairing) and the
// procedural office floor (checked by ray casting through it).

#include "sightline/sim/worlds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "sightline/sim/ray_caster.h"

namespace sightline::sim {
namespace {

using core::Vec3;

Vec3 normal_of(const core::TriangleMesh& m, const core::Triangle& t) {
  const Vec3& a = m.vertices[t[0]];
  return (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a);
}

double total_area(const core::TriangleMesh& m) {
  double area = 0.0;
  for (const core::Triangle& t : m.triangles) area += 0.5 * normal_of(m, t).norm();
  return area;
}

// Enclosed volume by the divergence theorem: positive for an outward-facing
// closed surface, negative for an inward-facing one.
double signed_volume(const core::TriangleMesh& m) {
  double v = 0.0;
  for (const core::Triangle& t : m.triangles) {
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  return v;
}

// True when every directed edge is matched by exactly one reversed edge: the
// surface is closed, free of T-junctions and consistently oriented.
bool closed_and_oriented(const core::TriangleMesh& m) {
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const core::Triangle& t : m.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [edge, count] : edges) {
    if (count != 1) return false;
    const auto reverse = edges.find({edge.second, edge.first});
    if (reverse == edges.end() || reverse->second != 1) return false;
  }
  return true;
}

bool same_mesh(const core::TriangleMesh& a, const core::TriangleMesh& b) {
  if (a.vertices.size() != b.vertices.size() || a.triangles != b.triangles) return false;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    if (!(a.vertices[i].array() == b.vertices[i].array()).all()) return false;
  }
  return true;
}

TEST(AppendBox, OutwardAndInward) {
  const Vec3 lo(1, 2, 3);
  const Vec3 hi(2, 4, 7);
  const Vec3 centre = 0.5 * (lo + hi);
  for (const Facing facing : {Facing::kOutward, Facing::kInward}) {
    core::TriangleMesh m;
    append_box(m, lo, hi, facing);
    EXPECT_EQ(m.vertices.size(), 8u);
    ASSERT_EQ(m.triangles.size(), 12u);
    const double sign = facing == Facing::kOutward ? 1.0 : -1.0;
    for (const core::Triangle& t : m.triangles) {
      const Vec3 c = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
      EXPECT_GT(sign * normal_of(m, t).dot(c - centre), 0.0);
    }
    EXPECT_NEAR(signed_volume(m), sign * 8.0, 1e-12);
    EXPECT_NEAR(total_area(m), 2.0 * (2.0 + 4.0 + 8.0), 1e-12);
    EXPECT_TRUE(closed_and_oriented(m));
  }
  core::TriangleMesh m;
  EXPECT_THROW(append_box(m, hi, lo), std::invalid_argument);
  EXPECT_THROW(append_box(m, lo, Vec3(2, 2, 7)), std::invalid_argument);  // flat
}

WallSpec wall_with_openings() {
  WallSpec w;
  w.axis = WallAxis::kY;
  w.offset_m = 3.0;
  w.u_min_m = 0.0;
  w.u_max_m = 10.0;
  w.z_min_m = 0.0;
  w.z_max_m = 3.0;
  w.openings = {{1.0, 2.0, 0.0, 2.0},    // door at floor level
                {4.0, 5.5, 1.0, 2.2},    // window
                {5.0, 6.0, 1.5, 2.5},    // overlapping the window
                {9.2, 10.0, 0.0, 3.0}};  // full height at the end
  return w;
}

// Area of the openings' union above: 2 + (1.8 + 1 - 0.5 * 0.7) + 2.4.
constexpr double kOpeningArea = 2.0 + 1.8 + 1.0 - 0.35 + 2.4;

TEST(AppendWall, RectangleWithOpenings) {
  for (const WallSide side : {WallSide::kNegative, WallSide::kPositive}) {
    core::TriangleMesh m;
    append_wall_rectangle(m, wall_with_openings(), side);
    EXPECT_NEAR(total_area(m), 30.0 - kOpeningArea, 1e-9);
    const double sign = side == WallSide::kPositive ? 1.0 : -1.0;
    for (const core::Triangle& t : m.triangles) {
      const Vec3 n = normal_of(m, t).normalized();
      EXPECT_NEAR(n.x(), sign, 1e-12);  // a kY wall's plane is x = offset
      EXPECT_DOUBLE_EQ(m.vertices[t[0]].x(), 3.0);
    }
  }
}

TEST(AppendWall, ThickWallIsAClosedSolid) {
  core::TriangleMesh m;
  append_thick_wall(m, wall_with_openings(), 0.15);
  EXPECT_TRUE(closed_and_oriented(m));
  EXPECT_NEAR(signed_volume(m), 0.15 * (30.0 - kOpeningArea), 1e-9);
  // A ray through the door passes; one beside it hits the face.
  const RayCaster caster = RayCaster::create(m).value();
  EXPECT_FALSE(caster.cast(Vec3(0, 1.5, 1.0), Vec3::UnitX(), 10.0).has_value());
  EXPECT_NEAR(caster.cast(Vec3(0, 3.0, 1.0), Vec3::UnitX(), 10.0).value(), 2.925, 1e-5);
  // Inside the door, the jambs are 0.5 m either side.
  EXPECT_NEAR(caster.cast(Vec3(3, 1.5, 1.0), Vec3::UnitY(), 10.0).value(), 0.5, 1e-5);
  EXPECT_NEAR(caster.cast(Vec3(3, 1.5, 1.0), -Vec3::UnitY(), 10.0).value(), 0.5, 1e-5);
  EXPECT_NEAR(caster.cast(Vec3(3, 1.5, 1.0), Vec3::UnitZ(), 10.0).value(), 1.0, 1e-5);
}

TEST(AppendWall, RejectsOpeningsOutsideTheWall) {
  core::TriangleMesh m;
  WallSpec w = wall_with_openings();
  w.openings.push_back({9.0, 10.5, 0.0, 1.0});
  EXPECT_THROW(append_thick_wall(m, w, 0.1), std::invalid_argument);
  w = wall_with_openings();
  EXPECT_THROW(append_thick_wall(m, w, 0.0), std::invalid_argument);
  w.u_max_m = w.u_min_m;
  w.openings.clear();
  EXPECT_THROW(append_wall_rectangle(m, w, WallSide::kPositive), std::invalid_argument);
}

TEST(OfficeFloor, OptionsValidate) {
  EXPECT_TRUE(validate(OfficeFloorOptions{}).ok());
  OfficeFloorOptions o;
  o.min_door_width_m = 2.0;  // above max_door_width_m
  core::Status s = validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("max_door_width_m"), std::string::npos);
  o = OfficeFloorOptions{};
  o.corridor_width_m = std::numeric_limits<double>::quiet_NaN();
  s = validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message.rfind("corridor_width_m", 0), 0u);
  o = OfficeFloorOptions{};
  o.width_m = 8.0;  // no room for rooms beside the corridor
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW(make_office_floor(o, 1), std::invalid_argument);
}

TEST(OfficeFloor, IsDeterministicForASeed) {
  const OfficeFloor a = make_office_floor({}, 17);
  const OfficeFloor b = make_office_floor({}, 17);
  const OfficeFloor c = make_office_floor({}, 18);
  EXPECT_TRUE(same_mesh(a.mesh, b.mesh));
  EXPECT_EQ(a.corridor_path, b.corridor_path);
  EXPECT_FALSE(same_mesh(a.mesh, c.mesh));
}

class OfficeFloorSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(OfficeFloorSeeds, LayoutIsSound) {
  const OfficeFloorOptions o;
  const OfficeFloor f = make_office_floor(o, GetParam());
  EXPECT_TRUE(closed_and_oriented(f.mesh));  // every solid closed, faces outward
  for (const core::Triangle& t : f.mesh.triangles) ASSERT_GT(normal_of(f.mesh, t).norm(), 1e-9);
  for (const Vec3& v : f.mesh.vertices) {
    ASSERT_TRUE((v.array() >= f.bounds_min.array()).all() &&
                (v.array() <= f.bounds_max.array()).all());
  }
  EXPECT_NEAR(f.bounds_max.x() - f.bounds_min.x(), 40.0, 1e-12);
  EXPECT_NEAR(f.bounds_max.y() - f.bounds_min.y(), 15.0, 1e-12);
  ASSERT_EQ(f.doors.size(), f.rooms.size());
  EXPECT_GE(f.rooms.size(), 8u);
  for (const OfficeRoom& r : f.rooms) {
    const Vec3 size = r.max_corner - r.min_corner;
    EXPECT_GE(size.x(), o.min_room_width_m - o.max_wall_thickness_m - 1e-9);
    EXPECT_LE(size.x(), o.max_room_width_m + 1e-9);
    EXPECT_GE(size.y(), 3.0);
    EXPECT_LE(size.y(), 8.0);
  }
}

TEST_P(OfficeFloorSeeds, DoorsAreOpenAndWideEnough) {
  const OfficeFloorOptions o;
  const OfficeFloor f = make_office_floor(o, GetParam());
  const RayCaster caster = RayCaster::create(f.mesh).value();
  for (std::size_t i = 0; i < f.doors.size(); ++i) {
    const OfficeDoor& d = f.doors[i];
    EXPECT_GE(d.width_m, 0.8);
    EXPECT_LE(d.width_m, 1.6);
    const Vec3 along = Vec3::UnitZ().cross(d.into_room);
    // Measured, not trusted: cast from the door's centre to both jambs at the
    // foot, the middle and the top of the opening.
    for (const double dz : {-0.45 * d.height_m, 0.0, 0.45 * d.height_m}) {
      const Vec3 c = d.center + Vec3(0, 0, dz);
      const double left = caster.cast(c, along, 10.0).value();
      const double right = caster.cast(c, -along, 10.0).value();
      EXPECT_GE(left + right, 0.8) << "door " << i;
      EXPECT_NEAR(left + right, d.width_m, 1e-4) << "door " << i;
    }
    EXPECT_NEAR(caster.cast(d.center, Vec3::UnitZ(), 10.0).value(), 0.5 * d.height_m, 1e-4);
    EXPECT_NEAR(caster.cast(d.center, -Vec3::UnitZ(), 10.0).value(), 0.5 * d.height_m, 1e-4);
    // Walking through: from the corridor's middle, nothing for the rest of the
    // corridor, the wall and the clear space behind the door.
    const Vec3 corridor_mid(d.center.x(), 0.5 * (f.corridor_min.y() + f.corridor_max.y()),
                            d.center.z());
    const double to_room = (d.center - corridor_mid).norm() + 0.5 * d.wall_thickness_m;
    const double free_run = caster.cast(corridor_mid, d.into_room, 50.0).value();
    EXPECT_GT(free_run, to_room + 1.0) << "door " << i;
    // The room behind is the door's room.
    const OfficeRoom& room = f.rooms[d.room];
    const Vec3 inside = d.center + d.into_room * (0.5 * d.wall_thickness_m + 0.5);
    EXPECT_TRUE((inside.array() > room.min_corner.array()).all() &&
                (inside.array() < room.max_corner.array()).all())
        << "door " << i;
  }
}

TEST_P(OfficeFloorSeeds, CorridorPathIsFreeSpace) {
  const OfficeFloorOptions o;
  const OfficeFloor f = make_office_floor(o, GetParam());
  const RayCaster caster = RayCaster::create(f.mesh).value();
  ASSERT_GE(f.corridor_path.size(), 30u);
  for (std::size_t i = 0; i < f.corridor_path.size(); ++i) {
    const Vec3& p = f.corridor_path[i];
    const double down = caster.cast(p, -Vec3::UnitZ(), 10.0).value();
    EXPECT_LE(down, 1.5);
    EXPECT_NEAR(down, o.path_height_m, 1e-4) << "point " << i;
    EXPECT_NEAR(caster.cast(p, Vec3::UnitZ(), 10.0).value(), o.ceiling_height_m - p.z(), 1e-4);
    for (const double side : {-1.0, 1.0}) {
      const double d = caster.cast(p, side * Vec3::UnitY(), 20.0).value();
      EXPECT_GE(d, 0.5 * o.corridor_width_m - 1e-4) << "point " << i;
    }
    if (i > 0) {
      const Vec3& q = f.corridor_path[i - 1];
      EXPECT_FALSE(caster.occluded(q, p)) << "segment " << i;
      EXPECT_LE((p - q).norm(), o.path_spacing_m + 1e-9);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, OfficeFloorSeeds, ::testing::Values(0u, 1u, 2u, 3u, 41u, 1234u));

}  // namespace
}  // namespace sightline::sim
