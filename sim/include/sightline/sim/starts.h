#pragma once

// Start poses for worlds that come without them (loaded meshes): UGVs on the
// lowest part of the largest connected walkable area, UAVs above them.

#include "sightline/core/result.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Fills world.ugv_starts (if empty) with `ugvs` poses on traversable ground
/// of the largest component of `surface`, on its lowest level, at least
/// `spacing_m` apart and facing the bounds' centre; and world.uav_starts (if
/// empty) with `uavs` poses `uav_height_m` above the first UGV starts, each
/// with at least `uav.radius_m` clearance. Error when the surface has no
/// traversable cell or too few well-spaced places.
core::Status place_default_starts(World& world, const WalkableSurface& surface,
                                  const RayCaster& caster, int ugvs, int uavs,
                                  const UavLimits& uav = {}, double spacing_m = 1.5,
                                  double uav_height_m = 1.0);

}  // namespace sightline::sim
