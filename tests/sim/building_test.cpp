// The procedural building (checked by ray casting through it, not by trusting
// the generator's bookkeeping) and the slab and stair-flight building blocks.

#include "sightline/sim/building.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "sightline/sim/random.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;

const Vec3 kUp = Vec3::UnitZ();
const Vec3 kDown = -Vec3::UnitZ();

std::vector<Vec3> horizontal_axes() {
  return {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
}

double signed_volume(const core::TriangleMesh& m) {
  double v = 0.0;
  for (const core::Triangle& t : m.triangles) {
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  }
  return v;
}

// Every directed edge matched by exactly one reversed edge: closed, no
// T-junctions, consistently oriented.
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

double cast_or_inf(const RayCaster& c, const Vec3& origin, const Vec3& dir, double range = 1e3) {
  const auto d = c.cast(origin, dir, range);
  return d ? *d : std::numeric_limits<double>::infinity();
}

// ---------------------------------------------------------------------------
// Building blocks.
// ---------------------------------------------------------------------------

TEST(AppendSlab, ClosedSolidWithHoles) {
  core::TriangleMesh m;
  SlabSpec s{0.0, 10.0, 0.0, 6.0, -0.3, 0.0, {{1.0, 3.0, 1.0, 2.0}, {6.0, 10.0, 4.0, 6.0}}};
  append_slab(m, s);
  EXPECT_TRUE(closed_and_oriented(m));
  EXPECT_NEAR(signed_volume(m), 0.3 * (60.0 - 2.0 - 8.0), 1e-9);
  const RayCaster caster = RayCaster::create(m).value();
  EXPECT_FALSE(caster.cast(Vec3(2.0, 1.5, 1.0), kDown, 10.0).has_value());  // through a hole
  EXPECT_FALSE(caster.cast(Vec3(8.0, 5.0, 1.0), kDown, 10.0).has_value());  // at the border
  EXPECT_NEAR(caster.cast(Vec3(5.0, 3.0, 1.0), kDown, 10.0).value(), 1.0, 1e-5);
  EXPECT_NEAR(caster.cast(Vec3(5.0, 3.0, -1.0), kUp, 10.0).value(), 0.7, 1e-5);
  // Inside the first hole its sides are 1 m and 1 m away along x.
  EXPECT_NEAR(caster.cast(Vec3(2.0, 1.5, -0.15), Vec3::UnitX(), 10.0).value(), 1.0, 1e-5);
  EXPECT_NEAR(caster.cast(Vec3(2.0, 1.5, -0.15), -Vec3::UnitX(), 10.0).value(), 1.0, 1e-5);
}

TEST(AppendSlab, RejectsBadSlabs) {
  core::TriangleMesh m;
  EXPECT_THROW(append_slab(m, SlabSpec{0, 1, 0, 1, 0.3, 0.3, {}}), std::invalid_argument);
  EXPECT_THROW(append_slab(m, SlabSpec{0, 1, 0, 1, 0, 0.3, {{0.5, 1.5, 0.2, 0.4}}}),
               std::invalid_argument);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(append_slab(m, SlabSpec{0, nan, 0, 1, 0, 0.3, {}}), std::invalid_argument);
  EXPECT_TRUE(m.triangles.empty());
}

TEST(AppendStairFlight, StepsAtTheirHeights) {
  StairFlightSpec f;
  f.foot_m = Vec3(1.0, 2.0, 0.5);
  f.direction = Vec3(0.0, -3.0, 0.0);  // ascends towards -y; normalised by the helper
  f.width_m = 1.2;
  f.riser_count = 6;
  core::TriangleMesh m;
  append_stair_flight(m, f);
  EXPECT_EQ(m.triangles.size(), 12u * 5u);
  EXPECT_TRUE(closed_and_oriented(m));
  // Each step: width x a trapezoid riser + thickness deep at the front and
  // thickness deep at the back, tread_m long.
  EXPECT_NEAR(signed_volume(m),
              5.0 * f.width_m * f.tread_m * (f.soffit_thickness_m + 0.5 * f.riser_m), 1e-9);
  const RayCaster caster = RayCaster::create(m).value();
  for (int i = 1; i < f.riser_count; ++i) {
    const double y = f.foot_m.y() - (i - 0.5) * f.tread_m;
    for (const double x : {0.5, 1.0, 1.5}) {
      const double down = caster.cast(Vec3(x, y, 5.0), kDown, 10.0).value();
      EXPECT_NEAR(5.0 - down, f.foot_m.z() + i * f.riser_m, 1e-5) << "step " << i;
    }
  }
  // Nothing before the first riser or beside the flight.
  EXPECT_FALSE(caster.cast(Vec3(1.0, f.foot_m.y() + 0.05, 5.0), kDown, 10.0).has_value());
  EXPECT_FALSE(caster.cast(Vec3(1.65, 1.5, 5.0), kDown, 10.0).has_value());
  // The underside is one plane: an upward ray under step 3 meets it at the
  // pitch line less riser and thickness.
  const double u = 2.3 * f.tread_m;
  const double soffit_z = f.foot_m.z() + u * f.riser_m / f.tread_m - f.soffit_thickness_m;
  EXPECT_NEAR(caster.cast(Vec3(1.0, f.foot_m.y() - u, -5.0), kUp, 20.0).value(), soffit_z + 5.0,
              1e-5);
}

TEST(AppendStairFlight, RejectsBadFlights) {
  core::TriangleMesh m;
  StairFlightSpec f;
  f.direction = Vec3(1.0, 0.0, 0.1);
  EXPECT_THROW(append_stair_flight(m, f), std::invalid_argument);
  f = StairFlightSpec{};
  f.riser_count = 1;
  EXPECT_THROW(append_stair_flight(m, f), std::invalid_argument);
  f = StairFlightSpec{};
  f.tread_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(append_stair_flight(m, f), std::invalid_argument);
  EXPECT_TRUE(m.triangles.empty());
}

// ---------------------------------------------------------------------------
// The building.
// ---------------------------------------------------------------------------

void expect_rejected(const BuildingOptions& o, const std::string& field) {
  const core::Status s = validate(o);
  ASSERT_FALSE(s.ok()) << field;
  EXPECT_EQ(s.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message.rfind(field, 0), 0u) << s.error().message;
  EXPECT_THROW(make_building(o, 1), std::invalid_argument);
}

TEST(Building, OptionsValidate) {
  EXPECT_TRUE(validate(BuildingOptions{}).ok());
  BuildingOptions o;
  o.floor_count = 2;
  expect_rejected(o, "floor_count");
  o = BuildingOptions{};
  o.min_door_width_m = 0.7;  // a UGV (0.6 m wide) needs 0.2 m of margin
  expect_rejected(o, "min_door_width_m");
  o = BuildingOptions{};
  o.max_riser_m = 0.22;
  o.tread_m = 0.2;  // 47.7 degrees, steeper than a UGV climbs
  expect_rejected(o, "tread_m");
  o = BuildingOptions{};
  o.max_riser_m = 0.3;  // above UgvLimits max_step_m
  expect_rejected(o, "max_riser_m");
  o = BuildingOptions{};
  o.corridor_width_m = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(o, "corridor_width_m");
  o = BuildingOptions{};
  o.shaft_window_sill_m = 0.1;
  expect_rejected(o, "shaft_window_sill_m");
  o = BuildingOptions{};
  o.width_m = 10.0;  // no room for the shaft room's depth
  expect_rejected(o, "width_m");
  o = BuildingOptions{};
  o.stairwell_count = 3;
  expect_rejected(o, "stairwell_count");
  o = BuildingOptions{};
  o.max_door_width_m = 0.75;
  expect_rejected(o, "max_door_width_m");
}

TEST(Building, IsDeterministicForASeed) {
  const World a = make_building({}, 17);
  const World b = make_building({}, 17);
  const World c = make_building({}, 18);
  EXPECT_EQ(a.name, "building");
  EXPECT_TRUE(same_mesh(a.mesh, b.mesh));
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  for (std::size_t i = 0; i < a.landmarks.size(); ++i) {
    EXPECT_EQ(a.landmarks[i].position, b.landmarks[i].position);
  }
  EXPECT_FALSE(same_mesh(a.mesh, c.mesh));
  // Different layouts, not only different clutter: the doors moved.
  EXPECT_NE(a.landmarks_of("door").front().position, c.landmarks_of("door").front().position);
}

class BuildingSeeds : public ::testing::TestWithParam<std::uint64_t> {
 protected:
  void SetUp() override {
    world_ = make_building(options_, GetParam());
    caster_ = std::make_unique<RayCaster>(RayCaster::create(world_.mesh).value());
  }
  double floor_z(int level) const { return level * options_.floor_height_m; }

  const BuildingOptions options_;
  const UgvLimits ugv_;
  World world_;
  std::unique_ptr<RayCaster> caster_;
};

TEST_P(BuildingSeeds, MeshIsClosedAndClean) {
  const core::TriangleMesh& m = world_.mesh;
  ASSERT_FALSE(m.triangles.empty());
  EXPECT_TRUE(closed_and_oriented(m));  // a union of closed solids
  for (const Vec3& v : m.vertices) {
    ASSERT_TRUE(v.allFinite());
    ASSERT_TRUE(world_.bounds.contains(v));
  }
  for (const core::Triangle& t : m.triangles) {
    ASSERT_GT(core::triangle_area(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]), 1e-9);
  }
  EXPECT_NEAR(world_.bounds.size().z(),
              options_.floor_count * options_.floor_height_m + options_.slab_thickness_m, 1e-12);
  // Closed shell: from every room, rays in any direction hit something.
  std::mt19937_64 rng(GetParam());
  for (const Landmark& room : world_.landmarks_of("room")) {
    for (int k = 0; k < 16; ++k) {
      const Vec3 dir(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
      EXPECT_TRUE(caster_->cast(room.position, dir, 1e4).has_value());
    }
  }
}

TEST_P(BuildingSeeds, FloorsAtTheirHeights) {
  const std::vector<Landmark> floors = world_.landmarks_of("floor");
  ASSERT_EQ(floors.size(), static_cast<std::size_t>(options_.floor_count));
  ASSERT_GE(floors.size(), 3u);
  for (const Landmark& f : floors) {
    EXPECT_DOUBLE_EQ(f.position.z(), floor_z(f.level));
    // A walking surface right there, and free space above it.
    EXPECT_NEAR(caster_->cast(f.position + 0.5 * kUp, kDown, 10.0).value(), 0.5, 1e-4);
    EXPECT_GE(cast_or_inf(*caster_, f.position + 0.01 * kUp, kUp), 2.5);
  }
}

TEST_P(BuildingSeeds, DoorsAreWideEnoughAndSomeAreNarrowest) {
  const std::vector<Landmark> doors = world_.landmarks_of("door");
  std::map<int, int> narrowest_per_floor;
  for (const Landmark& d : doors) {
    EXPECT_NEAR(d.position.z(), floor_z(d.level) + 1.0, 1e-12);
    // Measured, not trusted: at the foot, the middle and near the top of the
    // opening, the two jambs along one axis; the other axis passes through.
    double width_at_middle = 0.0;
    for (const double dz : {-0.95, 0.0, 0.95}) {
      const Vec3 c = d.position + dz * kUp;
      const double across_x = cast_or_inf(*caster_, c, Vec3::UnitX(), 50.0) +
                              cast_or_inf(*caster_, c, -Vec3::UnitX(), 50.0);
      const double across_y = cast_or_inf(*caster_, c, Vec3::UnitY(), 50.0) +
                              cast_or_inf(*caster_, c, -Vec3::UnitY(), 50.0);
      const double width = std::min(across_x, across_y);
      EXPECT_GE(std::max(across_x, across_y), 2.0) << "door " << d.level << "/" << d.index;
      EXPECT_GE(width, options_.min_door_width_m - 1e-4) << "door " << d.level << "/" << d.index;
      EXPECT_GE(width, ugv_.width_m + 0.2 - 1e-4);
      EXPECT_LE(width, options_.max_door_width_m + 1e-4);
      if (dz == 0.0) {
        width_at_middle = width;
      } else if (width_at_middle > 0.0) {
        EXPECT_NEAR(width, width_at_middle, 1e-4) << "door " << d.level << "/" << d.index;
      }
    }
    if (std::abs(width_at_middle - options_.min_door_width_m) < 1e-4) {
      ++narrowest_per_floor[d.level];
    }
  }
  for (int k = 0; k < options_.floor_count; ++k) {
    EXPECT_GE(narrowest_per_floor[k], 1) << "floor " << k << " has no 0.8 m door";
  }
}

TEST_P(BuildingSeeds, StairsAreClimbableWithHeadroom) {
  const std::vector<Landmark> bottoms = world_.landmarks_of("stair_bottom");
  const std::vector<Landmark> tops = world_.landmarks_of("stair_top");
  ASSERT_EQ(bottoms.size(), tops.size());
  // Every storey has at least one stairwell (two flights) going up from it.
  std::map<int, int> flights_per_storey;
  for (const Landmark& b : bottoms) ++flights_per_storey[b.level];
  for (int k = 0; k + 1 < options_.floor_count; ++k) EXPECT_GE(flights_per_storey[k], 2);
  double total_rise = 0.0;
  for (std::size_t f = 0; f < bottoms.size(); ++f) {
    const Landmark& b = bottoms[f];
    const Landmark& t = tops[f];
    ASSERT_EQ(b.level, t.level);
    ASSERT_EQ(b.index, t.index);
    Vec3 run = t.position - b.position;
    const double rise = run.z();
    run.z() = 0.0;
    const double length = run.norm();
    const Vec3 along = run / length;
    const Vec3 across = kUp.cross(along);
    EXPECT_GT(rise, 1.0);
    total_rise += rise;
    for (const double lateral : {-0.4, 0.0, 0.4}) {
      // Walk the flight in 1 cm steps: the surface under a line 1 m above the
      // pitch from foot to head. The half-centimetre offset keeps samples off
      // the riser planes, where a vertical ray would graze a riser.
      std::vector<double> s_at, h_at;
      for (double s = 0.005; s < length; s += 0.01) {
        const Vec3 p = b.position + s * along + lateral * options_.stair_width_m * across +
                       (rise * s / length + 1.0) * kUp;
        const double down = caster_->cast(p, kDown, 3.0).value();
        const double h = p.z() - down;
        const double headroom = cast_or_inf(*caster_, Vec3(p.x(), p.y(), h + 0.01), kUp) + 0.01;
        EXPECT_GE(headroom, 2.0) << "flight " << f << " at " << s;
        s_at.push_back(s);
        h_at.push_back(h);
      }
      EXPECT_NEAR(h_at.front(), b.position.z(), 1e-4) << "flight " << f;
      EXPECT_NEAR(h_at.back(), t.position.z(), 1e-4) << "flight " << f;
      std::vector<double> riser_s;
      double climbed = 0.0;
      for (std::size_t i = 1; i < h_at.size(); ++i) {
        const double dh = h_at[i] - h_at[i - 1];
        EXPECT_GE(dh, -1e-4) << "flight " << f << " goes down at " << s_at[i];
        if (dh > 1e-3) {
          EXPECT_LE(dh, ugv_.max_step_m + 1e-4) << "flight " << f << " riser at " << s_at[i];
          riser_s.push_back(s_at[i]);
          climbed += dh;
        }
      }
      EXPECT_NEAR(climbed, rise, 1e-3);
      ASSERT_GE(riser_s.size(), 3u);
      // Each tread and the flight as a whole: slope below the UGV's limit.
      const double riser = rise / static_cast<double>(riser_s.size());
      const double max_tan = std::tan(ugv_.max_slope_deg * std::numbers::pi / 180.0);
      for (std::size_t i = 1; i < riser_s.size(); ++i) {
        const double tread = riser_s[i] - riser_s[i - 1];
        EXPECT_GT(tread, 0.0);
        EXPECT_LT(riser / tread, max_tan) << "flight " << f << " tread " << i;
      }
      const double pitch_run = riser_s.back() - riser_s.front();
      EXPECT_LT(riser * static_cast<double>(riser_s.size() - 1) / pitch_run, max_tan);
    }
  }
  EXPECT_NEAR(total_rise,
              options_.stairwell_count * (options_.floor_count - 1) * options_.floor_height_m,
              1e-9);
}

TEST_P(BuildingSeeds, ShaftIsOpenAndOnlyAUavCanEnter) {
  const std::vector<Landmark> bottom = world_.landmarks_of("shaft_bottom");
  const std::vector<Landmark> top = world_.landmarks_of("shaft_top");
  ASSERT_EQ(bottom.size(), 1u);
  ASSERT_EQ(top.size(), 1u);
  EXPECT_EQ(top[0].level, options_.floor_count - 1);
  const Vec3 axis = bottom[0].position;
  // Open from bottom to top: nothing until the roof.
  EXPECT_GE(caster_->cast(axis, kUp, 100.0).value(), top[0].position.z() - axis.z());
  // Looking down from the top, only the ground slab.
  EXPECT_NEAR(caster_->cast(top[0].position, kDown, 100.0).value(), top[0].position.z(), 1e-4);
  const double half_x = 0.5 * options_.shaft_size_x_m;
  const double half_y = 0.5 * options_.shaft_size_y_m;
  const double half_diagonal = std::hypot(half_x, half_y);
  for (int k = 0; k < options_.floor_count; ++k) {
    // No opening at a height a UGV could step or drive through: closed all
    // round from the floor to above the UGV's step, in 16 directions.
    for (const double dz : {0.02, 0.1, ugv_.max_step_m, ugv_.max_step_m + 0.1}) {
      const Vec3 c(axis.x(), axis.y(), floor_z(k) + dz);
      for (int a = 0; a < 16; ++a) {
        const double angle = a * std::numbers::pi / 8.0;
        const Vec3 dir(std::cos(angle), std::sin(angle), 0.0);
        EXPECT_LE(cast_or_inf(*caster_, c, dir), half_diagonal + 1e-3) << "floor " << k;
      }
    }
    // Above the ground floor the shaft has no floor to stand on.
    if (k > 0) {
      EXPECT_GT(cast_or_inf(*caster_, Vec3(axis.x(), axis.y(), floor_z(k) + 0.02), kDown),
                options_.floor_height_m);
    }
    // The window: wide open at mid-height towards the room.
    const Vec3 window(
        axis.x(), axis.y(),
        floor_z(k) + options_.shaft_window_sill_m + 0.5 * options_.shaft_window_height_m);
    EXPECT_GT(cast_or_inf(*caster_, window, -Vec3::UnitY()), half_y + 2.0) << "floor " << k;
    for (const double dx : {-0.45, 0.45}) {  // as wide as a UAV with margin
      EXPECT_GT(cast_or_inf(*caster_, window + Vec3(dx, 0, 0), -Vec3::UnitY()), half_y + 2.0);
    }
  }
}

TEST_P(BuildingSeeds, StartsAreOnTheGroundFloorWithHeadroom) {
  ASSERT_GE(world_.ugv_starts.size(), 5u);
  for (std::size_t i = 0; i < world_.ugv_starts.size(); ++i) {
    const Pose& s = world_.ugv_starts[i];
    EXPECT_DOUBLE_EQ(s.position.z(), 0.0);
    EXPECT_LE(caster_->cast(s.position + 0.05 * kUp, kDown, 1.0).value(), 0.05 + 1e-4);
    EXPECT_GE(cast_or_inf(*caster_, s.position + 0.01 * kUp, kUp), ugv_.height_m);
    // Facing into the building: a clear run ahead.
    const Vec3 ahead(std::cos(s.yaw_rad), std::sin(s.yaw_rad), 0.0);
    EXPECT_GT(cast_or_inf(*caster_, s.position + 0.5 * kUp, ahead), 10.0);
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((s.position - world_.ugv_starts[j].position).norm(), 1.5 - 1e-9);
    }
  }
  ASSERT_GE(world_.uav_starts.size(), 2u);
  const UavLimits uav;
  for (const Pose& s : world_.uav_starts) {
    EXPECT_NEAR(caster_->cast(s.position, kDown, 5.0).value(), 1.0, 1e-4);
    EXPECT_GT(cast_or_inf(*caster_, s.position, kUp), uav.radius_m);
    for (const Vec3& dir : horizontal_axes()) {
      EXPECT_GT(cast_or_inf(*caster_, s.position, dir), uav.radius_m);
    }
  }
}

TEST_P(BuildingSeeds, RoomsAreFreeSpaceAboveTheirFloor) {
  const std::vector<Landmark> rooms = world_.landmarks_of("room");
  EXPECT_GE(rooms.size(), static_cast<std::size_t>(3 * options_.floor_count));
  for (const Landmark& r : rooms) {
    EXPECT_NEAR(caster_->cast(r.position, kDown, 5.0).value(), 1.0, 1e-4);
    EXPECT_GE(cast_or_inf(*caster_, r.position, kUp), 1.5);
    for (const Vec3& dir : horizontal_axes()) {
      // Clutter stands against the back wall, at most 0.3 of the depth deep.
      EXPECT_GE(cast_or_inf(*caster_, r.position, dir), 0.5)
          << "room " << r.level << "/" << r.index;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, BuildingSeeds, ::testing::Values(0u, 1u, 2u, 3u, 41u, 1234u));

TEST(Building, OneStairwellAndMoreFloors) {
  BuildingOptions o;
  o.stairwell_count = 1;
  o.floor_count = 5;
  const World w = make_building(o, 9);
  EXPECT_TRUE(closed_and_oriented(w.mesh));
  EXPECT_EQ(w.landmarks_of("floor").size(), 5u);
  EXPECT_EQ(w.landmarks_of("stair_bottom").size(), 2u * 4u);
  EXPECT_EQ(w.landmarks_of("shaft_top").front().level, 4);
}

}  // namespace
}  // namespace sightline::sim
