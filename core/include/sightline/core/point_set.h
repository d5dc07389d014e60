#pragma once

// The point set P of one viewpoint (paper eq. 1-2): voxel means within d_max
// of the agent, nine tangent-plane samples per voxel within eta_subsample
// (eq. 1), voxels whose surface faces away from the agent excluded, plus the
// range sphere S(a, d_max).
//
// Eigen order. The paper writes lambda_{i,j} for the j-th *largest* eigenvalue
// but also calls xi_{i,1} the surface normal, which is the eigenvector of the
// *smallest* eigenvalue. We read the indices as ascending: xi_1 is the normal
// (smallest eigenvalue) and xi_2, xi_3 span the tangent plane, so eq. 1 spreads
// the nine samples over the surface, which is what the subsampling is for.

#include <cstdint>
#include <span>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::core {

/// Where a point of P (or a vertex of the frontier mesh) came from.
enum class PointKind : std::uint8_t {
  kVoxelMean = 0,  ///< mu_i of a voxel beyond eta_subsample
  kSubsample = 1,  ///< mu_{i,k,l} of eq. 1, a voxel within eta_subsample
  kSphere = 2,     ///< a sample of the range sphere S(a, d_max)
  kSplit = 3,      ///< a discontinuity midpoint (eq. 7), created after visibility
};

/// Surface frame of one voxel from its covariance.
struct SurfaceFrame {
  bool has_normal = false;            ///< false when the voxel has too few points
  Vec3 normal = Vec3::Zero();         ///< xi_1, sign chosen so normal . last_ray <= 0
  Vec3 tangent_minor = Vec3::Zero();  ///< xi_2
  Vec3 tangent_major = Vec3::Zero();  ///< xi_3
  Vec3 eigenvalues = Vec3::Zero();    ///< ascending: lambda_1 <= lambda_2 <= lambda_3
};

/// Eigen decomposition of a voxel's covariance with the normal's sign fixed
/// toward the sensor that saw its latest point (paper after eq. 1).
SurfaceFrame surface_frame(const VoxelStats& voxel, std::uint32_t min_points_for_normal);

struct PointSetOptions {
  /// Range limit around the agent, metres (paper d_max). Also the sphere radius.
  double max_range_m = 9.0;
  /// Near-field radius for the nine-point subsampling, metres (eta_subsample).
  double subsample_range_m = 1.5;
  /// Voxel means closer than this to the agent are dropped: a surface at the
  /// sensor cannot be observed and breaks the inversion kernel. Metres.
  double min_range_m = 0.05;
  /// Voxels with fewer points have no normal: kept, never back-face culled,
  /// never subsampled.
  std::uint32_t min_points_for_normal = 3;
  /// Apply the back-face exclusion of eq. 2.
  bool exclude_back_facing = true;
};

Status validate(const PointSetOptions& options);

/// P with per-point provenance.
struct PointSet {
  std::vector<Vec3> points;
  std::vector<PointKind> kinds;
  /// Surface normal per point (xi_1 of its voxel); zero for sphere points and
  /// voxels without a normal.
  std::vector<Vec3f> normals;
  /// Voxel each point came from; VoxelCache::kNoVoxel for sphere points.
  std::vector<VoxelKey> voxels;

  std::size_t size() const { return points.size(); }
  void clear();
  void push(const Vec3& p, PointKind kind, const Vec3f& normal, VoxelKey voxel);
};

/// Counts from building P, for diagnostics.
struct PointSetCounts {
  std::size_t voxels_in_range = 0;
  std::size_t back_facing_excluded = 0;
  std::size_t too_close_excluded = 0;
  std::size_t subsampled_voxels = 0;
  std::size_t sphere_points = 0;
};

/// Builds P (eq. 2) from voxels (usually VoxelCache::collect_in_range(a, d_max))
/// and the range sphere samples. Voxels beyond max_range_m are skipped.
PointSetCounts build_point_set(std::span<const VoxelStats> voxels, const Vec3& agent,
                               std::span<const Vec3> sphere, const PointSetOptions& options,
                               PointSet& out);

}  // namespace sightline::core
