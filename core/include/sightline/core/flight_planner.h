#pragma once

// Paths for a multirotor from what it has sensed: A* on a 3-D lattice whose
// cells near any sensed surface (a voxel mean of the cache, within the
// clearance) are blocked. Unsensed space counts as free: planning is
// optimistic, as exploration planners are; a path into an unseen wall is
// found out (the vehicle is stopped) and planned again with what was seen.

#include <cstddef>
#include <optional>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::core {

struct FlightPlannerOptions {
  /// Lattice cell size, metres. Range [0.1, 5].
  double cell_m = 0.4;
  /// Least distance from the path to a sensed surface, metres (the UAV's
  /// radius plus a margin). Range [0, 10].
  double clearance_m = 0.6;
  /// The search stays within this distance of the box spanned by start and
  /// goal, metres. Range [0, 1000].
  double search_margin_m = 8.0;
  /// Largest number of cells A* expands. Range [1, 1e8].
  std::size_t max_expansions = 300'000;
  /// A goal within the clearance of a sensed surface (a frontier's mean on a
  /// door frame, or just beyond a wall's sampled edge) is replaced by the
  /// free lattice cell nearest it within this distance, metres; 0 keeps the
  /// old rule (no path to such a goal). Range [0, 5].
  double goal_tolerance_m = 1.2;
};

Status validate(const FlightPlannerOptions& options);

/// A collision-free (with respect to `cache`) path from `from` to `to`, both
/// included, simplified to the corners of the lattice path; a goal near a
/// surface is replaced first (goal_tolerance_m), and the path then ends at
/// the replacement. nullopt when the goal is blocked with no free cell within
/// the tolerance, enclosed or beyond the expansion limit. Throws
/// std::invalid_argument on options that fail validate().
std::optional<std::vector<Vec3>> plan_flight(const VoxelCache& cache, const Vec3& from,
                                             const Vec3& to, const FlightPlannerOptions& options);

/// True when the straight segment keeps the clearance from every sensed surface.
bool segment_clear(const VoxelCache& cache, const Vec3& a, const Vec3& b, double clearance_m);

}  // namespace sightline::core
