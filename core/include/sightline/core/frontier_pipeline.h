#pragma once

// Single-viewpoint frontier generation (paper III-A, the memoryless part of
// Algorithm 2): voxels within d_max -> point set P (eq. 1-2) -> visibility
// and mesh (eq. 3-5) -> frontier points (eq. 6) -> discontinuity splitting
// (eq. 7-8) -> segmentation (Algorithm 1).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "sightline/core/frontier_mesh.h"
#include "sightline/core/point_set.h"
#include "sightline/core/range_sphere.h"
#include "sightline/core/result.h"
#include "sightline/core/segmentation.h"
#include "sightline/core/visibility.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::core {

/// An axis-aligned box, world coordinates: min and max corners.
using Box3 = std::pair<Vec3, Vec3>;

/// Every parameter of the single-viewpoint pipeline, the paper's values as
/// defaults. Loadable from JSON (options_json.h), except frontier_region,
/// which belongs to the mission (an agent sets it from its mission area).
struct FrontierPipelineOptions {
  VoxelCacheOptions voxel_cache;
  PointSetOptions point_set;
  RangeSphereOptions range_sphere;
  VisibilityOptions visibility;
  DiscontinuityOptions discontinuity;
  SegmentationOptions segmentation;
  /// Beyond the paper: the region worth exploring (an agent's mission area).
  /// Frontier points outside it (sphere samples and split midpoints, eq. 6-7)
  /// are not frontier points, so frontiers grow only from frontier points
  /// inside it: the sky over an open-topped mine, whose cap joined the one
  /// down each drift, or the street beyond a building's outer wall, is none.
  /// (A triangle with one frontier point inside still counts whole, so a
  /// frontier at the fence reaches a little beyond it.) Unset: everywhere.
  /// Corners finite, min < max on every axis.
  std::optional<Box3> frontier_region;
};

/// Validates every component; the message names the component and field,
/// e.g. "visibility.gamma must be in [-1, 0), got 0.5".
Status validate(const FrontierPipelineOptions& options);

enum class PipelineStage {
  kGather,         ///< voxels within d_max from the cache
  kPointSet,       ///< normals, back-face exclusion, subsampling, range sphere
  kVisibility,     ///< kernel and convex hull
  kDiscontinuity,  ///< frontier points and long-edge splitting
  kSegmentation,   ///< Algorithm 1
};
inline constexpr int kPipelineStageCount = 5;
const char* to_string(PipelineStage stage);

/// Called after each stage. Core keeps no clocks: a caller that wants stage
/// timings implements this with its own clock.
class StageObserver {
 public:
  virtual ~StageObserver() = default;
  virtual void stage_done(PipelineStage stage) = 0;
};

/// Everything one viewpoint produced.
struct ViewpointFrontiers {
  Vec3 viewpoint = Vec3::Zero();
  PointSet point_set;  ///< P
  PointSetCounts point_set_counts;
  FrontierMesh mesh;               ///< V, T, F after splitting
  std::size_t visible_points = 0;  ///< |V| before splitting
  DiscontinuityCounts discontinuity_counts;
  SegmentationCounts segmentation_counts;
  std::vector<Frontier> frontiers;
  std::string qhull_options_used;
};

/// Runs the pipeline on the cache around `viewpoint`. `heading_rad` orients
/// the range sphere's azimuth band. Errors are those of compute_visibility()
/// and of invalid options.
Result<ViewpointFrontiers> compute_viewpoint_frontiers(
    const VoxelCache& cache, const Vec3& viewpoint, const FrontierPipelineOptions& options,
    double heading_rad = 0.0, std::uint64_t first_uid = 1, StageObserver* observer = nullptr);

/// The same from an explicit voxel list (for tests and replay).
Result<ViewpointFrontiers> compute_viewpoint_frontiers(std::span<const VoxelStats> voxels,
                                                       const Vec3& viewpoint,
                                                       const FrontierPipelineOptions& options,
                                                       double heading_rad = 0.0,
                                                       std::uint64_t first_uid = 1,
                                                       StageObserver* observer = nullptr);

}  // namespace sightline::core
