#pragma once

// Simulated worlds as triangle meshes: building blocks (axis-aligned boxes,
// walls with door openings, slabs with holes; stair flights) and a seeded
// procedural office floor like the corridors-and-rooms levels of the paper's
// Urban Circuit (section V). building.h and mine.h build on them.
//
// World frame: metres, z up, floor surface at z = 0. Every solid is closed and
// its faces point into free space, so a ray cast from free space always meets
// a front face first. Solids may overlap (a wall runs into the one it meets),
// which a ray caster does not mind and which leaves no cracks at junctions.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::sim {

// ---------------------------------------------------------------------------
// Building blocks. They throw std::invalid_argument on a non-finite or empty
// extent: their inputs come from code, not from outside.
// ---------------------------------------------------------------------------

/// Which way the faces of a box point.
enum class Facing {
  kOutward,  ///< A solid block (a cabinet, a pillar).
  kInward,   ///< A room seen from inside.
};

/// Appends the box [min_corner, max_corner] as 8 vertices and 12 triangles
/// whose normals (counter-clockwise winding) point out of or into the box.
void append_box(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                const core::Vec3& max_corner, Facing facing = Facing::kOutward);

/// Horizontal axis along which a vertical wall runs.
enum class WallAxis {
  kX,  ///< The wall runs along x; its plane is y = offset_m.
  kY,  ///< The wall runs along y; its plane is x = offset_m.
};

/// A rectangular hole through a wall (a door or a window), in wall coordinates:
/// u along the wall's axis, z height. It may touch the wall's border (a door
/// reaches the floor) and may overlap other openings.
struct WallOpening {
  double u_min_m = 0.0;
  double u_max_m = 0.0;
  double z_min_m = 0.0;
  double z_max_m = 0.0;
};

/// An axis-aligned vertical wall: the rectangle [u_min_m, u_max_m] x
/// [z_min_m, z_max_m] in the plane given by `axis` and `offset_m`, with
/// openings cut out. Openings must lie inside the rectangle.
struct WallSpec {
  WallAxis axis = WallAxis::kX;
  /// The wall plane's constant coordinate (y for kX, x for kY), metres; the
  /// centre plane of a thick wall.
  double offset_m = 0.0;
  double u_min_m = 0.0;
  double u_max_m = 1.0;
  double z_min_m = 0.0;
  double z_max_m = 1.0;
  std::vector<WallOpening> openings;
};

/// Which side of its plane a single wall face looks at.
enum class WallSide {
  kNegative,  ///< Normal along -y (kX wall) or -x (kY wall).
  kPositive,  ///< Normal along +y (kX wall) or +x (kY wall).
};

/// Appends the wall rectangle as one face with its openings cut out,
/// triangulated on the grid of the opening edges (no T-junctions).
void append_wall_rectangle(core::TriangleMesh& mesh, const WallSpec& wall, WallSide side);

/// Appends a closed slab of `thickness_m` centred on the wall plane: both faces,
/// the reveals of every opening (jambs, lintel underside, sill top) and the end,
/// top and bottom caps, all facing out of the slab.
void append_thick_wall(core::TriangleMesh& mesh, const WallSpec& wall, double thickness_m);

/// Horizontal direction in which a ramp or a stair flight rises.
enum class Uphill { kPlusX, kMinusX, kPlusY, kMinusY };

/// Appends a closed solid wedge filling the box [min_corner, max_corner]: its
/// top is the plane rising from min_corner.z at the box's low side to
/// max_corner.z at its high side (the side `uphill` points to), where a
/// vertical back face closes it. The slope is atan(rise / run) with run the
/// box's extent along `uphill`.
void append_ramp(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                 const core::Vec3& max_corner, Uphill uphill);

/// Appends a straight stair flight filling the box [min_corner, max_corner]:
/// `steps` solid blocks of equal riser ((max.z - min.z) / steps) and equal
/// tread (run / steps), each standing on min_corner.z. The first riser is at
/// the box's low side, and the last tread is flush with max_corner.z at the
/// high side, so a landing at that height continues it. Throws
/// std::invalid_argument also for steps < 1.
void append_stairs(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                   const core::Vec3& max_corner, int steps, Uphill uphill);

/// A rectangular hole through a horizontal slab (a stairwell or shaft opening),
/// in world x-y. It may touch the slab's border and may overlap other holes.
struct SlabOpening {
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double y_min_m = 0.0;
  double y_max_m = 0.0;
};

/// A horizontal slab (a floor, a ceiling, a roof): the box [x_min_m, x_max_m] x
/// [y_min_m, y_max_m] x [z_min_m, z_max_m] with rectangular holes through its
/// full thickness. Openings must lie inside the slab's x-y rectangle.
struct SlabSpec {
  double x_min_m = 0.0;
  double x_max_m = 1.0;
  double y_min_m = 0.0;
  double y_max_m = 1.0;
  double z_min_m = 0.0;
  double z_max_m = 0.3;
  std::vector<SlabOpening> openings;
};

/// Appends the slab as a closed solid facing outward: top and bottom faces, the
/// four edges and the sides of every hole, on the grid of the opening edges (no
/// T-junctions). Throws std::invalid_argument for an empty or non-finite slab or
/// an opening outside it.
void append_slab(core::TriangleMesh& mesh, const SlabSpec& slab);

/// A straight flight of steps between two walking surfaces riser_count * riser_m
/// apart: riser_count risers and riser_count - 1 treads. The last riser leads
/// onto the upper landing, which is not part of the flight. Slope of the pitch
/// line: atan(riser_m / tread_m).
struct StairFlightSpec {
  /// Foot of the flight: the midpoint of the first riser's bottom edge, on the
  /// lower walking surface, metres.
  core::Vec3 foot_m = core::Vec3::Zero();
  /// Horizontal direction of ascent; normalised here. Its z must be 0.
  core::Vec3 direction = core::Vec3::UnitX();
  /// Width across the direction of ascent, metres. Range (0, 100].
  double width_m = 1.0;
  /// Risers from the lower surface to the upper one. Range [2, 1000].
  int riser_count = 10;
  /// Height of each riser, metres. Range (0, 2].
  double riser_m = 0.175;
  /// Depth of each tread along the direction of ascent, metres. Range (0, 5].
  double tread_m = 0.28;
  /// Vertical thickness of each step under the back of its tread, metres; the
  /// underside (soffit) is one plane parallel to the pitch line, so each step
  /// is riser_m thicker under its front edge. Range (0, 10].
  double soffit_thickness_m = 0.15;
};

/// Appends the flight: one closed convex solid per step (riser_count - 1 of
/// them, 8 vertices and 12 triangles each), faces outward. Step i (1-based) has
/// its tread at foot.z + i * riser_m over [(i - 1), i] * tread_m along the
/// direction. Throws std::invalid_argument for fields outside their ranges.
void append_stair_flight(core::TriangleMesh& mesh, const StairFlightSpec& flight);

// ---------------------------------------------------------------------------
// Procedural office floor.
// ---------------------------------------------------------------------------

/// Parameters of make_office_floor(). Lengths in metres.
struct OfficeFloorOptions {
  /// Outer extent along x (the corridor's direction). Range [10, 1000].
  double length_m = 40.0;
  /// Outer extent along y. Range [8, 1000].
  double width_m = 15.0;
  /// Floor surface to ceiling surface. Range [door_height_m + 0.1, 20].
  double ceiling_height_m = 3.0;
  /// Thickness of the floor slab below z = 0 and the ceiling slab above. Range (0, 5].
  double slab_thickness_m = 0.3;
  /// Thickness of the four outer walls. Range [0.05, 1].
  double outer_wall_thickness_m = 0.2;
  /// Inner walls (corridor walls, partitions) each get a thickness drawn
  /// uniformly from [min_wall_thickness_m, max_wall_thickness_m]. Range [0.05, 1].
  double min_wall_thickness_m = 0.1;
  double max_wall_thickness_m = 0.2;
  /// Clear width of the corridor between its wall faces. Range [0.8, 20].
  double corridor_width_m = 2.0;
  /// The corridor's centreline is shifted from the middle of the floor by up to
  /// this much (uniformly), so the two rows of rooms differ in depth. Range [0, 100].
  double max_corridor_offset_m = 1.5;
  /// Room widths along the corridor, partition centre to partition centre
  /// (or to the outer wall's face), are drawn from this range. Range [1, 100].
  double min_room_width_m = 3.0;
  double max_room_width_m = 8.0;
  /// Door widths are drawn uniformly from this range. Range [0.3, 10].
  double min_door_width_m = 0.8;
  double max_door_width_m = 1.6;
  /// Door height above the floor. Range [0.5, ceiling_height_m - 0.1].
  double door_height_m = 2.0;
  /// Each room gets a uniform number in [0, max_clutter_per_room] of boxes
  /// (desks, cabinets) that keep clear of its door. Range [0, 100].
  int max_clutter_per_room = 3;
  /// Height of corridor_path above the floor. Range (0, ceiling_height_m).
  double path_height_m = 0.6;
  /// Spacing of corridor_path's points. Range [0.05, 100].
  double path_spacing_m = 1.0;
};

/// Checks every field's range and that the rooms, doors and corridor fit in the
/// floor; the message names the offending field.
core::Status validate(const OfficeFloorOptions& options);

/// A room's free interior: wall face to wall face, floor to ceiling.
struct OfficeRoom {
  core::Vec3 min_corner = core::Vec3::Zero();
  core::Vec3 max_corner = core::Vec3::Zero();
};

/// A door between the corridor and a room.
struct OfficeDoor {
  /// Centre of the opening: on the wall's centre plane, at half the door height.
  core::Vec3 center = core::Vec3::Zero();
  /// Unit horizontal vector through the door from the corridor into the room.
  core::Vec3 into_room = core::Vec3::UnitY();
  double width_m = 0.0;
  double height_m = 0.0;
  /// Thickness of the wall the door is cut into.
  double wall_thickness_m = 0.0;
  /// Index into OfficeFloor::rooms.
  std::size_t room = 0;
};

/// A generated office floor with what a caller needs to script a run in it.
struct OfficeFloor {
  core::TriangleMesh mesh;
  /// Points along the corridor's centreline at path_height_m, from its west end
  /// to its east end, path_spacing_m apart: all in free space.
  std::vector<core::Vec3> corridor_path;
  /// Axis-aligned bounds of the mesh (slabs included).
  core::Vec3 bounds_min = core::Vec3::Zero();
  core::Vec3 bounds_max = core::Vec3::Zero();
  /// Rooms south of the corridor first (west to east), then north.
  std::vector<OfficeRoom> rooms;
  /// One door per room, in the order of rooms.
  std::vector<OfficeDoor> doors;
  /// The corridor's free space: wall face to wall face, floor to ceiling.
  core::Vec3 corridor_min = core::Vec3::Zero();
  core::Vec3 corridor_max = core::Vec3::Zero();
};

/// Generates a single office floor: floor and ceiling slabs, outer walls, a
/// corridor along x with rooms of varied width on both sides, each room joined
/// to the corridor by one door, and box clutter in the rooms. The same options
/// and seed give the same floor, bit for bit.
/// Throws std::invalid_argument if `options` fail validate().
OfficeFloor make_office_floor(const OfficeFloorOptions& options, std::uint64_t seed);

}  // namespace sightline::sim
