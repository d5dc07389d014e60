// Vehicle motion: a UGV over stairs and a ramp, blocked by walls, gaps, steps
// and edges, always on the surface; a UAV in 3-D, blocked by walls, grounded
// when out of flight time; distances and times against the path's length.

#include "sightline/sim/vehicle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "sightline/sim/worlds.h"
#include "terrain_scenes.h"

namespace sightline::sim {
namespace {

using core::Vec3;
using test::Scene;

double polyline_length(const std::vector<Vec3>& points) {
  double l = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) l += (points[i] - points[i - 1]).norm();
  return l;
}

// Steps until the vehicle stops moving (or `max_steps`); checks after every
// step that a UGV stands on traversable ground of the surface.
MotionStatus run(Vehicle& v, const WalkableSurface* surface, double dt = 0.1,
                 int max_steps = 5000) {
  MotionStatus s = v.status();
  for (int i = 0; i < max_steps && s == MotionStatus::kMoving; ++i) {
    s = v.step(dt);
    if (surface != nullptr) {
      const std::optional<Vec3> g = surface->ground_below(v.pose().position, 0.1);
      EXPECT_TRUE(g.has_value()) << "off the surface at step " << i;
      if (g) {
        EXPECT_NEAR(g->z(), v.pose().position.z(), 1e-9);
      }
    }
  }
  return s;
}

struct UgvRig {
  explicit UgvRig(Scene scene)
      : s(std::move(scene)),
        caster(s.caster()),
        surface(WalkableSurface::build(caster, s.bounds, UgvLimits{}).value()) {}
  Vehicle ugv(const Vec3& at) const {
    core::Result<Vehicle> v = Vehicle::create_ugv(UgvLimits{}, Pose{at, 0.0}, caster, surface);
    EXPECT_TRUE(v.ok()) << (v.ok() ? "" : v.error().message);
    return std::move(v).value();
  }
  Scene s;
  RayCaster caster;
  WalkableSurface surface;
};

TEST(UgvMotion, ClimbsStairsAndRampAndArrives) {
  for (const Scene& scene :
       {test::stairs_scene(10, 0.18, 0.28), test::ramp_scene(30.0), test::two_storey_scene()}) {
    const UgvRig rig(scene);
    Vehicle v = rig.ugv(rig.s.start);
    const std::optional<std::vector<Vec3>> path = rig.surface.path(rig.s.start, rig.s.goal);
    ASSERT_TRUE(path.has_value());
    ASSERT_TRUE(v.set_path(*path).ok());
    EXPECT_EQ(v.status(), MotionStatus::kMoving);
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kArrived) << v.blocked_reason();
    EXPECT_DOUBLE_EQ(v.pose().position.x(), rig.s.goal.x());
    EXPECT_DOUBLE_EQ(v.pose().position.y(), rig.s.goal.y());
    EXPECT_NEAR(v.pose().position.z(), rig.s.goal.z(), 1e-5);
    // Along the ground: at least the horizontal length, at most that plus
    // twice the rise (vertical jumps at risers included).
    double horizontal = 0.0;
    for (std::size_t i = 1; i < path->size(); ++i) {
      horizontal += ((*path)[i] - (*path)[i - 1]).head<2>().norm();
    }
    EXPECT_GE(v.distance_travelled_m(), horizontal);
    EXPECT_LE(v.distance_travelled_m(), horizontal + 2.0 * rig.s.goal.z());
    EXPECT_GE(v.distance_travelled_m(), polyline_length(*path) - 1e-6);
    EXPECT_NEAR(v.time_moving_s(), v.distance_travelled_m() / UgvLimits{}.speed_mps, 1e-9);
  }
}

TEST(UgvMotion, DistanceAndTimeEqualThePathOnFlatGround) {
  const UgvRig rig(test::door_scene(1.2));
  Vehicle v = rig.ugv(Vec3(1.0, 1.5, 0.3));
  EXPECT_NEAR(v.pose().position.z(), 0.0, 1e-6);  // put on the ground
  const std::vector<Vec3> path{{3.0, 1.5, 0.0}, {3.0, 2.5, 0.0}, {1.5, 2.5, 5.0}};
  ASSERT_TRUE(v.set_path(path).ok());
  EXPECT_EQ(run(v, &rig.surface, 0.07), MotionStatus::kArrived);
  EXPECT_NEAR(v.distance_travelled_m(), 2.0 + 1.0 + 1.5, 1e-9);
  EXPECT_NEAR(v.time_moving_s(), 4.5, 1e-9);
  EXPECT_NEAR(v.pose().yaw_rad, std::numbers::pi, 1e-12);  // last leg towards -x
  EXPECT_NEAR(v.pose().position.z(), 0.0, 1e-6);           // a waypoint's z is ignored
  EXPECT_TRUE(v.remaining_waypoints().empty());
  // Arrived is kept; more steps move nothing.
  EXPECT_EQ(v.step(1.0), MotionStatus::kArrived);
  EXPECT_NEAR(v.distance_travelled_m(), 4.5, 1e-9);
}

TEST(UgvMotion, BlockedByWallBeforeTouchingIt) {
  const UgvRig rig(test::door_scene(0.0));
  Vehicle v = rig.ugv(rig.s.start);
  ASSERT_TRUE(v.set_path({rig.s.goal}).ok());
  EXPECT_EQ(run(v, &rig.surface), MotionStatus::kBlocked);
  EXPECT_NE(v.blocked_reason().find("obstructed"), std::string::npos) << v.blocked_reason();
  const double face = 4.0 - 0.075;
  EXPECT_LE(v.pose().position.x(), face - 0.3 + 0.1);  // footprint radius, within a cell
  EXPECT_GT(v.pose().position.x(), face - 0.3 - 0.2);
  // Where it tried to go: just ahead, towards the goal (what a bumper says).
  ASSERT_TRUE(v.blocked_at().has_value());
  EXPECT_GT(v.blocked_at()->x(), v.pose().position.x());
  EXPECT_LT(v.blocked_at()->x(), v.pose().position.x() + 0.3);
  EXPECT_TRUE(v.remaining_waypoints().empty());
  EXPECT_EQ(v.step(0.1), MotionStatus::kBlocked);  // until a new path
  ASSERT_TRUE(v.set_path({rig.s.start}).ok());
  EXPECT_EQ(run(v, &rig.surface), MotionStatus::kArrived);
  EXPECT_TRUE(v.blocked_reason().empty());
  EXPECT_FALSE(v.blocked_at().has_value());
}

TEST(UgvMotion, GapNarrowerThanItsWidthBlocksDoorDoesNot) {
  {
    const UgvRig rig(test::gap_scene(0.5));
    Vehicle v = rig.ugv(rig.s.start);
    ASSERT_TRUE(v.set_path({rig.s.goal}).ok());
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kBlocked);
    EXPECT_LT(v.pose().position.x(), 3.8);
  }
  for (const Scene& scene : {test::gap_scene(0.8), test::door_scene(0.8)}) {
    const UgvRig rig(scene);
    Vehicle v = rig.ugv(rig.s.start);
    ASSERT_TRUE(v.set_path({rig.s.goal}).ok());
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kArrived) << v.blocked_reason();
  }
}

TEST(UgvMotion, BlockedByHighStepAndAtAnEdge) {
  {
    const UgvRig rig(test::step_scene(0.4));
    Vehicle v = rig.ugv(rig.s.start);
    ASSERT_TRUE(v.set_path({rig.s.goal}).ok());
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kBlocked);
    EXPECT_LT(v.pose().position.x(), 4.0);
    EXPECT_NEAR(v.pose().position.z(), 0.0, 1e-6);
  }
  {
    const UgvRig rig(test::step_scene(0.1));
    Vehicle v = rig.ugv(rig.s.start);
    ASSERT_TRUE(v.set_path({Vec3(2.0, -1.0, 0.0)}).ok());  // off the floor's side
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kBlocked);
    EXPECT_NE(v.blocked_reason().find("ground"), std::string::npos) << v.blocked_reason();
    EXPECT_GT(v.pose().position.y(), 0.05);
  }
  {
    // The shaft's floor: walled in on every side.
    const UgvRig rig(test::shaft_scene());
    Vehicle v = rig.ugv(rig.s.start);
    ASSERT_TRUE(v.set_path({Vec3(1.5, 2.0, 0.0)}).ok());
    EXPECT_EQ(run(v, &rig.surface), MotionStatus::kBlocked);
    EXPECT_GT(v.pose().position.x(), 3.0);
  }
}

TEST(UgvMotion, CreationAndPathErrors) {
  const UgvRig rig(test::step_scene(0.1));
  EXPECT_FALSE(
      Vehicle::create_ugv(UgvLimits{}, Pose{Vec3(2, 1.5, 2.0), 0}, rig.caster, rig.surface).ok());
  EXPECT_EQ(Vehicle::create_ugv(UgvLimits{}, Pose{Vec3(NAN, 1.5, 0), 0}, rig.caster, rig.surface)
                .error()
                .code,
            core::ErrorCode::kNonFinite);
  UgvLimits other;
  other.width_m = 0.5;
  EXPECT_FALSE(Vehicle::create_ugv(other, Pose{rig.s.start, 0}, rig.caster, rig.surface).ok());
  UgvLimits bad;
  bad.speed_mps = 0.0;
  core::Result<Vehicle> e = Vehicle::create_ugv(bad, Pose{rig.s.start, 0}, rig.caster, rig.surface);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("speed_mps"), std::string::npos);

  Vehicle v = rig.ugv(rig.s.start);
  ASSERT_TRUE(v.set_path({Vec3(3, 1.5, 0)}).ok());
  EXPECT_FALSE(v.set_path({Vec3(1, 1, 0), Vec3(INFINITY, 0, 0)}).ok());
  EXPECT_EQ(v.remaining_waypoints().size(), 1u);  // unchanged
  EXPECT_EQ(v.step(0.0), MotionStatus::kMoving);
  EXPECT_EQ(v.step(-1.0), MotionStatus::kMoving);
  EXPECT_EQ(v.step(NAN), MotionStatus::kMoving);
  EXPECT_DOUBLE_EQ(v.distance_travelled_m(), 0.0);
  v.stop();
  EXPECT_EQ(v.status(), MotionStatus::kIdle);
  EXPECT_EQ(v.step(1.0), MotionStatus::kIdle);
  EXPECT_DOUBLE_EQ(v.distance_travelled_m(), 0.0);
  EXPECT_TRUE(std::isinf(v.flight_time_left_s()));
}

// A closed 6 x 6 x 4 m room, optionally parted at x = 3 by a wall.
struct UavRig {
  enum class Wall { kNone, kThick, kThin };
  explicit UavRig(Wall wall) : caster(make(wall)) {}
  static RayCaster make(Wall wall) {
    core::TriangleMesh m;
    append_box(m, {0, 0, 0}, {6, 6, 4}, Facing::kInward);
    const WallSpec spec{WallAxis::kY, 3.0, 0.0, 6.0, 0.0, 4.0, {}};
    if (wall == Wall::kThick) append_thick_wall(m, spec, 0.1);
    if (wall == Wall::kThin) append_wall_rectangle(m, spec, WallSide::kNegative);
    return RayCaster::create(m).value();
  }
  Vehicle uav(const Vec3& at, const UavLimits& limits = {}) const {
    core::Result<Vehicle> v = Vehicle::create_uav(limits, Pose{at, 0.0}, caster);
    EXPECT_TRUE(v.ok()) << (v.ok() ? "" : v.error().message);
    return std::move(v).value();
  }
  RayCaster caster;
};

TEST(UavMotion, Flies3DPathAndArrives) {
  const UavRig rig(UavRig::Wall::kNone);
  Vehicle v = rig.uav(Vec3(1, 1, 1));
  const std::vector<Vec3> path{{1, 1, 3}, {5, 1, 3}, {5, 5, 1.5}};
  ASSERT_TRUE(v.set_path(path).ok());
  EXPECT_EQ(run(v, nullptr, 0.1), MotionStatus::kArrived) << v.blocked_reason();
  const double length = polyline_length({Vec3(1, 1, 1), path[0], path[1], path[2]});
  EXPECT_NEAR(v.distance_travelled_m(), length, 1e-9);
  EXPECT_NEAR(v.time_moving_s(), length / UavLimits{}.speed_mps, 1e-9);
  EXPECT_EQ(v.pose().position, path.back());
  EXPECT_NEAR(v.pose().yaw_rad, std::numbers::pi / 2, 1e-12);
  EXPECT_EQ(v.kind(), VehicleKind::kUav);
}

TEST(UavMotion, BlockedByWallsKeepingItsRadius) {
  const double r = UavLimits{}.radius_m;
  for (const UavRig::Wall wall : {UavRig::Wall::kThick, UavRig::Wall::kThin}) {
    const UavRig rig(wall);
    const double face = wall == UavRig::Wall::kThick ? 2.95 : 3.0;
    // Head-on and at 30 and 60 degrees to the wall's normal.
    for (const double angle_deg : {0.0, 30.0, 60.0}) {
      const double a = angle_deg * std::numbers::pi / 180.0;
      const Vec3 start(1.0, 3.0 - 1.5 * std::tan(a), 2.0);
      Vehicle v = rig.uav(start);
      ASSERT_TRUE(v.set_path({start + 4.0 * Vec3(std::cos(a), std::sin(a), 0.0)}).ok());
      EXPECT_EQ(run(v, nullptr, 0.1), MotionStatus::kBlocked) << angle_deg;
      EXPECT_NE(v.blocked_reason().find("radius_m"), std::string::npos);
      const double gap = face - v.pose().position.x();
      EXPECT_GE(gap, 0.9 * r) << angle_deg;
      EXPECT_LE(gap, r + 0.25 * r + 1e-9) << angle_deg;
    }
  }
}

TEST(UavMotion, GroundedWhenOutOfFlightTime) {
  const UavRig rig(UavRig::Wall::kNone);
  UavLimits limits;
  limits.max_flight_time_s = 3.0;
  Vehicle v = rig.uav(Vec3(1, 1, 2), limits);
  ASSERT_TRUE(v.set_path({Vec3(5, 5, 2), Vec3(1, 5, 2)}).ok());
  int steps = 0;
  while (v.step(0.25) == MotionStatus::kMoving) ++steps;
  EXPECT_EQ(steps, 11);  // the 12th step of 0.25 s uses the last of the 3 s
  EXPECT_EQ(v.status(), MotionStatus::kGrounded);
  EXPECT_NEAR(v.distance_travelled_m(), 1.5 * 3.0, 1e-9);
  EXPECT_NEAR(v.time_moving_s(), 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(v.flight_time_left_s(), 0.0);
  EXPECT_NEAR(v.pose().position.z(), limits.radius_m, 1e-5);  // landed on the floor
  ASSERT_TRUE(v.set_path({Vec3(1, 1, 2)}).ok());              // ignored
  EXPECT_EQ(v.step(1.0), MotionStatus::kGrounded);
  EXPECT_NEAR(v.distance_travelled_m(), 4.5, 1e-9);
  // Hovering uses flight time too.
  Vehicle idle = rig.uav(Vec3(3, 3, 3), limits);
  EXPECT_EQ(idle.step(2.0), MotionStatus::kIdle);
  EXPECT_NEAR(idle.flight_time_left_s(), 1.0, 1e-12);
  EXPECT_EQ(idle.step(2.0), MotionStatus::kGrounded);
  EXPECT_DOUBLE_EQ(idle.distance_travelled_m(), 0.0);
}

TEST(UavMotion, CreationErrors) {
  const UavRig rig(UavRig::Wall::kThick);
  EXPECT_FALSE(Vehicle::create_uav(UavLimits{}, Pose{Vec3(3.2, 3, 2), 0}, rig.caster).ok());
  EXPECT_FALSE(Vehicle::create_uav(UavLimits{}, Pose{Vec3(1, 1, 0.2), 0}, rig.caster).ok());
  UavLimits bad;
  bad.max_flight_time_s = 0.0;
  core::Result<Vehicle> e = Vehicle::create_uav(bad, Pose{Vec3(1, 1, 2), 0}, rig.caster);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("max_flight_time_s"), std::string::npos);
  EXPECT_STREQ(to_string(MotionStatus::kGrounded), "grounded");
}

}  // namespace
}  // namespace sightline::sim
