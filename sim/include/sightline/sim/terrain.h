#pragma once

// Where a UGV can drive: a multi-level 2.5-D model of the walkable surfaces
// of a world, with the slope, step, width and headroom limits of UgvLimits.
// The simulator moves UGVs over it and the ground truth uses it for the UGV's
// reachable space (issue 3); agents never see it (they plan from their own
// sensing, paper section III-C).
//
// How it is built (all from ray casts, so any mesh works):
//  - Columns: an x-y grid of cell_m over the bounds. A ray goes down each
//    column's centre and is cast again just below every hit, so every surface
//    over the column is found, floor above floor.
//  - Candidate ground: a hit with at least height_m of free column above it
//    (to the next hit, or to the bounds' top). The caster is two-sided and
//    reports no normals, so the floor of a hollow inside a closed solid taller
//    than height_m (a big cabinet) is a candidate too; it is never connected to
//    the outside, so what a vehicle can reach is what is connected to its start.
//  - The cell's own surface: grown from the cell over the columns within
//    length_m / 2, column to neighbouring column, through candidates at most
//    max_step_m apart. Only ground joined to the cell counts: not a floor
//    beyond a step too high, nor the hollow inside a solid next to it.
//  - Slope: of the least-squares plane through that surface. Stairs are seen
//    as their mean slope (atan(riser / tread), within a few degrees).
//  - Support: that surface must cover at least 75 % of the columns within
//    width_m / 2; a cell nearer than about 0.4 * width_m / 2 to an edge, a
//    drop or the bounds is not traversable, so a vehicle never hangs over one.
//  - Footprint: no geometry within width_m / 2 (horizontally) of the centre
//    between max_step_m and height_m above the fitted plane. Geometry is
//    sampled by the column rays and by horizontal rays along x and y on the
//    cell_m grid (rows of columns at cell_m height spacing), each cast through
//    the whole bounds: walls, jambs, box sides and ceilings are all hit.
//    Features thinner than a cell in both horizontal directions (a pole of
//    less than cell_m across) may slip between the rays.
//  - Graph: a traversable cell connects to the traversable cells of its eight
//    neighbouring columns whose height differs by at most max_step_m.
//
// Build time (one thread, this project's 2-core machine, 0.1 m cells; printed
// by tests/sim/terrain_test.cpp): about 0.2 s for the 40 x 15 m office floor,
// 0.8 s for a three-storey 40 x 15 x 10 m building.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Why a candidate ground cell is or is not traversable.
enum class SurfaceState : std::uint8_t {
  kTraversable,  ///< The footprint fits here.
  kTooSteep,     ///< The plane fitted over length_m is steeper than max_slope_deg.
  kUnsupported,  ///< Too little ground under the footprint: an edge, a drop, a ledge.
  kObstructed,   ///< Geometry in the footprint: a wall, an obstacle, a gap too narrow.
};

/// Short stable name, e.g. "obstructed".
const char* to_string(SurfaceState state);

/// One candidate ground cell: an upward surface over one column.
struct SurfaceCell {
  /// The column's centre (x, y) and the surface's height there (z), metres.
  core::Vec3 point = core::Vec3::Zero();
  /// Free height above the surface, to the next surface or the bounds' top, metres.
  double headroom_m = 0.0;
  /// Gradient of the fitted plane, dz/dx and dz/dy (0 when unsupported).
  double gradient_x = 0.0;
  double gradient_y = 0.0;
  /// Slope of the fitted plane, degrees (0 when unsupported).
  double slope_deg = 0.0;
  SurfaceState state = SurfaceState::kUnsupported;
  /// Connected component of traversable cells, numbered from 0; -1 otherwise.
  std::int32_t component = -1;
};

/// The walkable surface of a world for one UGV's limits. Immutable once built;
/// const methods may be called from several threads.
class WalkableSurface {
 public:
  /// Analyses `bounds` of `world` on columns of `cell_m`.
  /// Errors: kInvalidArgument when `limits` fail validate() (the message names
  /// the field), for bounds that are not finite or empty, or for a cell_m
  /// outside [0.02, 1] or larger than width_m / 2; kLimitExceeded for more
  /// than 2^26 columns or rays.
  static core::Result<WalkableSurface> build(const RayCaster& world, const Bounds& bounds,
                                             const UgvLimits& limits, double cell_m = 0.1);

  const Bounds& bounds() const { return bounds_; }
  const UgvLimits& limits() const { return limits_; }
  double cell_size_m() const { return cell_; }

  /// Every candidate ground cell, grouped by column (x fastest), highest first
  /// within a column.
  const std::vector<SurfaceCell>& cells() const { return cells_; }
  std::size_t traversable_count() const { return traversable_; }
  /// Number of connected components of traversable cells.
  std::size_t component_count() const { return component_sizes_.size(); }

  /// Indices of the candidate cells over the column containing p's (x, y),
  /// highest first; empty outside the bounds.
  std::vector<std::size_t> column_cells(const core::Vec3& p) const;

  /// The highest traversable cell under p: its surface at most max_drop_m
  /// below p, or above p by at most cell_m * tan(max_slope) + 1 cm (a point on
  /// a sloping surface may sit slightly below its column's centre height).
  std::optional<std::size_t> cell_below(const core::Vec3& p, double max_drop_m) const;

  /// The traversable surface point under p (see cell_below): p's x and y, and
  /// the height of the cell's fitted plane at p, anchored at the surface
  /// height of the column's centre (exact there; on stairs within
  /// cell_m * slope of the tread).
  std::optional<core::Vec3> ground_below(const core::Vec3& p, double max_drop_m) const;

  /// Height of cell `cell`'s surface at p's (x, y), as in ground_below.
  double ground_height(std::size_t cell, const core::Vec3& p) const;

  /// How far below a query point connected(), path() and reachable_cells()
  /// look for ground: max(height_m, sensor_height_m) + max_step_m, so both a
  /// point on the ground and the vehicle's sensor position work.
  double snap_drop_m() const;

  /// True when the ground under a and the ground under b (see snap_drop_m) are
  /// traversable and in one connected component.
  bool connected(const core::Vec3& a, const core::Vec3& b) const;

  /// Shortest path over the cell graph (A*, 3-D distances) from the ground
  /// under a to the ground under b: the ground point under a, the surface
  /// points of the cells in between (collinear runs merged), the ground point
  /// under b. nullopt when either has no ground or they are not connected.
  std::optional<std::vector<core::Vec3>> path(const core::Vec3& a, const core::Vec3& b) const;

  /// Indices of every traversable cell connected to the ground under `start`
  /// (ascending); empty when it has none.
  std::vector<std::size_t> reachable_cells(const core::Vec3& start) const;

  /// The traversable cell a vehicle standing on cell `from` reaches when its
  /// centre moves to p's (x, y): `from` itself in the same column, a connected
  /// cell of one of the eight neighbouring columns, or nullopt.
  std::optional<std::size_t> step_to(std::size_t from, const core::Vec3& p) const;

 private:
  WalkableSurface() = default;
  std::optional<std::size_t> column_of(const core::Vec3& p) const;
  std::optional<std::size_t> snap(const core::Vec3& p) const;

  Bounds bounds_;
  UgvLimits limits_;
  double cell_ = 0.1;
  int nx_ = 0;
  int ny_ = 0;
  std::vector<std::uint32_t> column_begin_;  // nx_ * ny_ + 1 offsets into cells_
  std::vector<std::uint32_t> column_index_;  // per cell: its column
  std::vector<SurfaceCell> cells_;
  std::vector<std::size_t> component_sizes_;
  std::size_t traversable_ = 0;
};

}  // namespace sightline::sim
