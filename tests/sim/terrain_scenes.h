#pragma once

// Hand-made test scenes for the terrain, reachability and vehicle tests: a
// floor slab with its top at z = 0 and one feature (stairs, a ramp, a step, a
// door or a gap, a second storey, a shaft). Lengths in metres; the default
// UGV (0.6 m wide, 0.22 m step, 38 degree slope) is what they are sized for.

#include <cmath>
#include <numbers>

#include "sightline/core/geometry.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/world.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim::test {

struct Scene {
  core::TriangleMesh mesh;
  Bounds bounds;
  /// A point on the floor at the scene's start and one beyond its feature.
  core::Vec3 start = core::Vec3::Zero();
  core::Vec3 goal = core::Vec3::Zero();

  RayCaster caster() const { return RayCaster::create(mesh).value(); }
};

inline void slab(core::TriangleMesh& m, double x0, double y0, double x1, double y1, double top,
                 double thickness = 0.2) {
  append_box(m, {x0, y0, top - thickness}, {x1, y1, top});
}

/// Floor, a flight of `steps` steps (riser, tread) rising along +x from x = 3,
/// 2 m wide, and a 3 m landing at its top; goal on the landing.
inline Scene stairs_scene(int steps, double riser, double tread) {
  Scene s;
  const double run = steps * tread;
  const double top = steps * riser;
  const double x_end = 3.0 + run;
  const double length = x_end + 3.0;
  slab(s.mesh, 0.0, 0.0, length, 2.0, 0.0);
  append_stairs(s.mesh, {3.0, 0.0, 0.0}, {x_end, 2.0, top}, steps, Uphill::kPlusX);
  append_box(s.mesh, {x_end, 0.0, 0.0}, {length, 2.0, top});
  s.bounds = {{0.0, 0.0, -0.2}, {length, 2.0, top + 3.0}};
  s.start = {1.5, 1.0, 0.0};
  s.goal = {length - 1.5, 1.0, top};
  return s;
}

/// Floor, a ramp rising 1 m at `slope_deg` along +x from x = 3, 2 m wide,
/// and a 3 m landing; goal on the landing.
inline Scene ramp_scene(double slope_deg) {
  Scene s;
  const double run = 1.0 / std::tan(slope_deg * std::numbers::pi / 180.0);
  const double x_end = 3.0 + run;
  const double length = x_end + 3.0;
  slab(s.mesh, 0.0, 0.0, length, 2.0, 0.0);
  append_ramp(s.mesh, {3.0, 0.0, 0.0}, {x_end, 2.0, 1.0}, Uphill::kPlusX);
  append_box(s.mesh, {x_end, 0.0, 0.0}, {length, 2.0, 1.0});
  s.bounds = {{0.0, 0.0, -0.2}, {length, 2.0, 4.0}};
  s.start = {1.5, 1.0, 0.0};
  s.goal = {length - 1.5, 1.0, 1.0};
  return s;
}

/// An 8 x 3 m floor whose half x > 4 is a block `height` tall.
inline Scene step_scene(double height) {
  Scene s;
  slab(s.mesh, 0.0, 0.0, 8.0, 3.0, 0.0);
  append_box(s.mesh, {4.0, 0.0, 0.0}, {8.0, 3.0, height});
  s.bounds = {{0.0, 0.0, -0.2}, {8.0, 3.0, 3.0}};
  s.start = {2.0, 1.5, 0.0};
  s.goal = {6.0, 1.5, height};
  return s;
}

/// An 8 x 4 m floor crossed at x = 4 by a 0.15 m wall across its whole width
/// with a door of `door_width` (2 m high) starting at y = door_y0; a width of 0
/// gives a wall without a door.
inline Scene door_scene(double door_width, double door_y0 = 1.6) {
  Scene s;
  slab(s.mesh, 0.0, 0.0, 8.0, 4.0, 0.0);
  WallSpec wall{WallAxis::kY, 4.0, 0.0, 4.0, 0.0, 2.5, {}};
  if (door_width > 0.0) wall.openings.push_back({door_y0, door_y0 + door_width, 0.0, 2.0});
  append_thick_wall(s.mesh, wall, 0.15);
  s.bounds = {{0.0, 0.0, -0.2}, {8.0, 4.0, 2.5}};
  s.start = {1.5, door_y0 + 0.5 * door_width, 0.0};
  s.goal = {6.5, door_y0 + 0.5 * door_width, 0.0};
  return s;
}

/// The same floor crossed by two 1.5 m tall boxes with a gap of `gap` between
/// them, centred at y = 2.
inline Scene gap_scene(double gap) {
  Scene s;
  slab(s.mesh, 0.0, 0.0, 8.0, 4.0, 0.0);
  append_box(s.mesh, {3.8, 0.0, 0.0}, {4.2, 2.0 - 0.5 * gap, 1.5});
  append_box(s.mesh, {3.8, 2.0 + 0.5 * gap, 0.0}, {4.2, 4.0, 1.5});
  s.bounds = {{0.0, 0.0, -0.2}, {8.0, 4.0, 2.5}};
  s.start = {1.5, 2.0, 0.0};
  s.goal = {6.5, 2.0, 0.0};
  return s;
}

/// Two storeys over a 12 x 4 m footprint: the lower floor at z = 0, an upper
/// floor (top z = 3, slab 0.2) over x > x_top, and between them a flight of
/// 17 steps (riser 3/17, tread 0.28) along +x over y in [0, 2] from x = 1 to
/// x_top = 5.76, ending flush with the upper floor. start: on the lower floor
/// under the upper one; goal: straight above it on the upper floor.
inline Scene two_storey_scene() {
  Scene s;
  const double x_top = 1.0 + 17 * 0.28;
  slab(s.mesh, 0.0, 0.0, 12.0, 4.0, 0.0);
  append_stairs(s.mesh, {1.0, 0.0, 0.0}, {x_top, 2.0, 3.0}, 17, Uphill::kPlusX);
  slab(s.mesh, x_top, 0.0, 12.0, 4.0, 3.0);
  s.bounds = {{0.0, 0.0, -0.2}, {12.0, 4.0, 6.0}};
  s.start = {9.0, 3.0, 0.0};
  s.goal = {9.0, 3.0, 3.0};
  return s;
}

/// An 8 x 4 m lower floor and an upper floor at z = 3 with a 2 x 2 m hole over
/// [3, 5] x [1, 3]; a shaft of 0.1 m walls around the hole's rim rises from
/// the lower floor to z = 6. start: inside the shaft on the lower floor; goal:
/// on the upper floor.
inline Scene shaft_scene() {
  Scene s;
  slab(s.mesh, 0.0, 0.0, 8.0, 4.0, 0.0);
  slab(s.mesh, 0.0, 0.0, 3.0, 4.0, 3.0);
  slab(s.mesh, 5.0, 0.0, 8.0, 4.0, 3.0);
  slab(s.mesh, 3.0, 0.0, 5.0, 1.0, 3.0);
  slab(s.mesh, 3.0, 3.0, 5.0, 4.0, 3.0);
  append_box(s.mesh, {2.9, 0.9, 0.0}, {3.0, 3.1, 6.0});
  append_box(s.mesh, {5.0, 0.9, 0.0}, {5.1, 3.1, 6.0});
  append_box(s.mesh, {3.0, 0.9, 0.0}, {5.0, 1.0, 6.0});
  append_box(s.mesh, {3.0, 3.0, 0.0}, {5.0, 3.1, 6.0});
  s.bounds = {{0.0, 0.0, -0.2}, {8.0, 4.0, 6.0}};
  s.start = {4.0, 2.0, 0.0};
  s.goal = {1.5, 2.0, 3.0};
  return s;
}

}  // namespace sightline::sim::test
