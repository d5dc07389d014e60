#pragma once

// The reachable free space of a world for each vehicle kind: the denominator
// of the simulator's ground truth ("explored volume of the reachable free
// space", issue 3), on 0.5 m voxels by default (the cell of the CMU
// exploration benchmark metric).
//
//  - free: the voxels of World::bounds that no triangle of World::mesh
//    intersects, by an exact triangle/box overlap test (separating axes,
//    Akenine-Moeller 2001) against the voxel shrunk by 1 micrometre on every
//    side, so a face lying exactly on a voxel boundary intersects neither
//    voxel. The hollow inside a solid thicker than a voxel is "free" too; no
//    vehicle reaches it.
//  - uav: where the UAV's centre can go: a flood fill (6-connected) from
//    World::uav_starts over the centres of a finer grid (cell_m / 5, or
//    cell_m / 4 ... / 1 for worlds too large for 2^26 fine cells, and always
//    below 1.9 * radius_m) that lie at least UavLimits::radius_m from every
//    triangle (exact point/triangle distance). Two neighbouring such centres
//    see each other (a surface between them would lie nearer than radius_m
//    to one), so the fill never crosses a wall, and a door passes when it is
//    wider than 2 * radius_m by about one fine cell. Then the voxels the
//    vehicle's sphere touches from there: every free voxel whose box lies
//    within radius_m of a reached centre (so the space between the vehicle
//    and the walls it flies along counts; that space is inside the clear
//    sphere, so it is seen, and no surface lies between). A start whose fine
//    cell is not clear seeds from the clear neighbours it sees.
//  - ugv: a WalkableSurface (0.1 m columns) of World::bounds for UgvLimits;
//    the traversable cells connected to the World::ugv_starts; and above each
//    of them the free voxels of its column whose centre lies between the
//    ground and the ceiling (the next surface above, or the bounds' top). So a
//    room the UGV can drive into counts floor to ceiling, a shaft above it
//    counts only up to its first ceiling, and a floor it cannot reach does
//    not count at all.
//  - team: the union of ugv and uav.

#include "sightline/core/result.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/voxel_mask.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Voxel masks over World::bounds (all with the same cell) and their volumes.
struct Reachability {
  VoxelMask free;
  VoxelMask ugv;
  VoxelMask uav;
  double free_m3 = 0.0;
  double ugv_m3 = 0.0;
  double uav_m3 = 0.0;
  /// Volume of ugv OR uav.
  double team_m3 = 0.0;
};

/// Analyses `world` (its mesh, which `caster` must have been built from) on
/// voxels of cell_m. Errors: kInvalidArgument for limits that fail validate(),
/// bounds that are not finite or empty, a cell_m outside [0.05, 5], a mesh
/// with a bad vertex index, a UGV start with no traversable ground under it,
/// or a UAV start within radius_m of geometry; kLimitExceeded for more than
/// 2^27 voxels or 2^26 cells of the UAV's finer grid.
core::Result<Reachability> analyse_reachability(const World& world, const RayCaster& caster,
                                                const UgvLimits& ugv, const UavLimits& uav,
                                                double cell_m = 0.5);

/// The same with a walkable surface already built for the world's bounds
/// (its limits are the UGV's; other bounds are a kInvalidArgument error).
core::Result<Reachability> analyse_reachability(const World& world, const RayCaster& caster,
                                                const WalkableSurface& surface,
                                                const UavLimits& uav, double cell_m = 0.5);

}  // namespace sightline::sim
