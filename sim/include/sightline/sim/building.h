#pragma once

// A seeded procedural multi-storey building like the Urban Circuit's power
// plant (paper, section V): rooms of varied size off a corridor on every floor,
// doors as narrow as a UGV can pass, dog-leg stairwells a UGV can climb, and a
// vertical shaft that only a UAV can use, inside a closed shell.
//
// Plan (x along the building's length, y across it, z up, metres):
//
//   y = width_m  +--------------------------------------------+----------+
//                | north rooms (varied widths)                | shaft    |
//                |                                            | room [S] |
//                +---door-------door-------door----------door-+---door---+
//                |                 corridor                              |
//                +--door----door----door----door--------------+---door---+
//                | stairwell | south rooms ...                | stairwell|
//   y = 0        +-----------+--------------------------------+----------+
//              x = 0                                                 x = length_m
//
// Floor k's walking surface is at z = k * floor_height_m; its slab lies below
// that, the roof slab above the top floor. Each stairwell holds two flights per
// storey in two lanes beside a spine wall: from the floor landing (by the
// corridor door) up to a half landing, and back up to the next floor landing,
// so every floor enters its stairwells at the same place. The shaft [S] sits in
// a corner of the east room of the north row, open through every slab; a
// window whose sill is far above a UGV's step opens onto it on each floor, and
// above the ground floor the shaft has no floor at all.

#include <cstdint>

#include "sightline/core/result.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Parameters of make_building(). Lengths in metres. The defaults give a
/// 40 m x 13 m, three-storey building built to UgvLimits{} and UavLimits{}.
struct BuildingOptions {
  /// Number of floors, ground floor included. Range [3, 12].
  int floor_count = 3;
  /// Floor surface to floor surface. Range [2.8, 6].
  double floor_height_m = 3.5;
  /// Thickness of every floor slab and of the roof. Range [0.1, 0.6].
  double slab_thickness_m = 0.3;
  /// Outer extent along x. Range [20, 200].
  double length_m = 40.0;
  /// Outer extent along y. Range [10, 60].
  double width_m = 13.0;
  /// Thickness of the four outer walls. Range [0.1, 1].
  double outer_wall_thickness_m = 0.3;
  /// Thickness of corridor walls, partitions and shaft walls. Range [0.05, 0.5].
  double inner_wall_thickness_m = 0.15;
  /// Clear width of the corridor. Range [1.2, 6].
  double corridor_width_m = 2.0;
  /// Room widths along the corridor (partition centre to partition centre) are
  /// drawn from this range. Range [2, 30].
  double min_room_width_m = 3.0;
  double max_room_width_m = 7.0;
  /// Room door widths: a share narrow_door_fraction of them (and at least one
  /// per floor) is exactly min_door_width_m, the rest uniform in
  /// [min_door_width_m, max_door_width_m]. min_door_width_m must be at least
  /// UgvLimits{}.width_m + 0.2. Range [0.5, 3].
  double min_door_width_m = 0.8;
  double max_door_width_m = 1.6;
  /// Range [0, 1].
  double narrow_door_fraction = 0.3;
  /// Height of every door above its floor. Range [1.8, floor clearance - 0.2].
  double door_height_m = 2.1;
  /// Number of stairwells: 1 (east end of the south row) or 2 (both ends).
  int stairwell_count = 2;
  /// Width of each of a stairwell's two flights (lanes). Range [1, 3].
  double stair_width_m = 1.4;
  /// Tallest riser allowed; a storey gets the smallest even number of equal
  /// risers not taller than this. Range [0.1, UgvLimits{}.max_step_m].
  double max_riser_m = 0.175;
  /// Tread depth; atan(max_riser_m / tread_m) must stay below
  /// UgvLimits{}.max_slope_deg. Range [0.2, 0.5].
  double tread_m = 0.28;
  /// Depth of the floor landing and of the half landing along the flights.
  /// Range [stair_door_width_m + 0.4, 5], and at least 1.2.
  double landing_length_m = 1.8;
  /// Width of the door from the corridor onto each floor landing. Range [1, 3].
  double stair_door_width_m = 1.2;
  /// Clear interior of the vertical shaft along x and y. Range [1.5, 6].
  double shaft_size_x_m = 2.5;
  double shaft_size_y_m = 2.5;
  /// Width along x of the north row's east room, which holds the shaft in its
  /// north-east corner. Range [shaft_size_x_m + 2, 20].
  double shaft_room_width_m = 6.0;
  /// The window from the shaft room into the shaft: sill height above the
  /// floor (above UgvLimits{}.max_step_m, so no UGV enters), width and height.
  /// Sill range [0.5, 2]; width range [1, shaft_size_x_m - 0.2]; height range
  /// [1, floor clearance - sill - 0.2]. A UAV (UavLimits{}.radius_m 0.4) fits
  /// through the default 1.4 m x 1.4 m window.
  double shaft_window_sill_m = 1.0;
  double shaft_window_width_m = 1.4;
  double shaft_window_height_m = 1.4;
  /// Each ordinary room gets a uniform number in [0, max_clutter_per_room] of
  /// boxes (cabinets, desks) standing against its back wall, keeping 0.8 m or
  /// more between each other and from the side walls unless flush. Range [0, 20].
  int max_clutter_per_room = 3;
};

/// Checks every field's range, the limits of UgvLimits{} (door width, riser,
/// slope, headroom over the stairs) and that stairwells, shaft, rooms and doors
/// fit in the plan; the message names the offending field.
core::Status validate(const BuildingOptions& options);

/// Generates the building. World::name is "building"; bounds are the outer
/// shell (slabs and roof included). ugv_starts: 6 poses in the ground-floor
/// corridor, 1.5 m apart, on the floor surface, facing +x. uav_starts: 2 poses
/// further along the corridor, 1 m above the floor. Landmarks (level = floor):
/// "floor" (corridor centreline, on the walking surface), "stair_bottom" and
/// "stair_top" for every flight (on the walking surface 0.3 m before the first
/// riser and 0.3 m after the last; level = the lower floor of the storey, index
/// = 2 * stairwell + flight), "shaft_bottom" / "shaft_top" (shaft axis, 1.5 m
/// above the lowest and the highest floor), "door" (every door's centre at
/// floor + 1 m: rooms, stairwells, shaft room), "room" (centre of each room's
/// free rectangle at floor + 1 m). The same options and seed give the same mesh
/// bit for bit. Throws std::invalid_argument if `options` fail validate().
World make_building(const BuildingOptions& options, std::uint64_t seed);

}  // namespace sightline::sim
