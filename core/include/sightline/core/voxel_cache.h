#pragma once

// Voxel cache of the point cloud (paper III-A.1): per voxel a running count,
// mean and covariance of the points that fell into it, updated recursively
// point by point, plus the ray (point minus sensor origin) of the latest point,
// which fixes the sign of the surface normal.
//
// Points arrive scan after scan from a moving, rotating LiDAR, each with the
// sensor origin at the time it was measured. The cache grows with the area
// observed; call evict_outside() to bound it to the neighbourhood of the agent.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

/// Parameters of the voxel cache.
struct VoxelCacheOptions {
  /// Voxel edge length, metres (paper d_vox). Range (0.01, 10].
  double voxel_size_m = 0.3;
  /// Hard limit on the number of voxels held; points that would create a voxel
  /// beyond it are dropped and counted. Range [1, 1e8].
  std::size_t max_voxels = 4'000'000;
};

Status validate(const VoxelCacheOptions& options);

/// Key of a voxel: its integer grid coordinates packed into 64 bits.
using VoxelKey = std::uint64_t;

/// Statistics of one voxel, as returned by queries.
struct VoxelStats {
  VoxelKey key = 0;
  std::uint32_t count = 0;
  Vec3 mean = Vec3::Zero();
  /// Population covariance (sum of squared deviations over count), m^2.
  Mat3 covariance = Mat3::Zero();
  /// Latest point minus the sensor origin it was measured from, metres.
  Vec3 last_ray = Vec3::Zero();
  /// Some point of the voxel was measured from an origin above it (ray
  /// pointing down): the voxel holds the top of a surface, which can be
  /// ground. A slab's or a stair's underside is only ever seen from below.
  bool seen_from_above = false;
};

/// Per-voxel surface hints for the traversability map, as bits
/// (VoxelCache::collect_means_in_range).
namespace voxel_flags {
/// VoxelStats::seen_from_above.
inline constexpr std::uint8_t kSeenFromAbove = 1;
/// is_vertical_surface(): the points lie on a wall, not on ground.
inline constexpr std::uint8_t kVertical = 2;
/// Fewer than kMinShapePoints points: too few for a shape.
inline constexpr std::uint8_t kSparse = 4;
/// is_thin(): no extent across some horizontal direction (a scan line, or a
/// strip of a wall too short to tell its slope).
inline constexpr std::uint8_t kThin = 8;
}  // namespace voxel_flags

/// Points a voxel needs before its covariance says anything about its shape.
inline constexpr std::uint32_t kMinShapePoints = 3;

/// Whether the points of a voxel of edge `voxel_m` (their count and
/// population covariance) lie on a surface steeper than about 66 degrees.
/// Along the horizontal direction u of their greatest spread, a plane's
/// height varies independently of u (a wall) or with it (a line rising
/// along u, e.g. one scan line across a ramp); the height's variance left
/// once u explains what it can must be at least (voxel_m / 10)^2, and the
/// variance across u at most a fifth of it. A plane of slope theta has the
/// ratio cot^2(theta). On the building's walls, with 1 cm of range noise and
/// 0.15 m voxels, it was 0.003-0.07; on its floors 39-300.
bool is_vertical_surface(std::uint32_t count, const Mat3& covariance, double voxel_m);
/// Whether the points spread less than voxel_m / 10 (standard deviation)
/// across some horizontal direction (1.5 cm for 0.15 m voxels; a floor's
/// voxels spread about 4 cm).
bool is_thin(std::uint32_t count, const Mat3& covariance, double voxel_m);

/// What an insertion did with its points.
struct InsertCounts {
  std::size_t inserted = 0;
  std::size_t rejected_non_finite = 0;   ///< NaN or infinite point or origin.
  std::size_t rejected_at_origin = 0;    ///< Point coincides with its sensor origin.
  std::size_t rejected_out_of_grid = 0;  ///< Beyond the representable grid (~300 km).
  std::size_t rejected_voxel_limit = 0;  ///< Would exceed VoxelCacheOptions::max_voxels.
  InsertCounts& operator+=(const InsertCounts& other);
};

class VoxelCache {
 public:
  /// Throws std::invalid_argument if `options` fail validate(); callers that
  /// take options from outside validate them first.
  explicit VoxelCache(const VoxelCacheOptions& options = {});
  ~VoxelCache();
  VoxelCache(VoxelCache&&) noexcept;
  VoxelCache& operator=(VoxelCache&&) noexcept;
  VoxelCache(const VoxelCache&) = delete;
  VoxelCache& operator=(const VoxelCache&) = delete;

  const VoxelCacheOptions& options() const;

  /// Inserts one scan whose points all share the sensor origin `origin`.
  InsertCounts insert(std::span<const Vec3f> points, const Vec3f& origin);
  /// Inserts points each with its own sensor origin (a moving LiDAR);
  /// `origins.size()` must equal `points.size()` (else std::invalid_argument).
  InsertCounts insert(std::span<const Vec3f> points, std::span<const Vec3f> origins);
  /// Inserts a single point measured from `origin`.
  InsertCounts insert(const Vec3& point, const Vec3& origin);

  /// Appends to `out` every voxel whose mean lies within `radius_m` of `center`.
  /// Order is deterministic for a given insertion history.
  void collect_in_range(const Vec3& center, double radius_m, std::vector<VoxelStats>& out) const;

  /// Appends the mean of every voxel within `radius_m` of `center` (cheaper
  /// than collect_in_range when the statistics are not needed).
  void collect_means_in_range(const Vec3& center, double radius_m, std::vector<Vec3>& out) const;
  /// The same, with the voxel_flags of each voxel appended to `flags`
  /// (parallel to `out`).
  void collect_means_in_range(const Vec3& center, double radius_m, std::vector<Vec3>& out,
                              std::vector<std::uint8_t>& flags) const;
  /// The same, for the voxels also within `horizontal_m` of the vertical
  /// line through `center` (a cylinder cut from the sphere: the columns near
  /// `center` with what a query of the whole sphere gives them).
  /// The flags' shape bits are kept in each voxel until its next point: a
  /// query writes them, so concurrent queries are safe with each other
  /// (atomically) but not with insert(), evict_outside() or clear().
  void collect_means_near(const Vec3& center, double radius_m, double horizontal_m,
                          std::vector<Vec3>& out, std::vector<std::uint8_t>& flags) const;

  /// Key of the voxel containing `point`, or nullopt-like kNoVoxel when the
  /// point is not finite or outside the grid.
  VoxelKey key_of(const Vec3& point) const;
  static constexpr VoxelKey kNoVoxel = ~VoxelKey{0};

  /// Statistics of the voxel with `key`, or count == 0 when absent.
  VoxelStats find(VoxelKey key) const;

  /// Drops every storage block lying entirely farther than `radius_m` from
  /// `center`; returns the number of voxels removed.
  std::size_t evict_outside(const Vec3& center, double radius_m);

  std::size_t voxel_count() const;
  void clear();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::core
