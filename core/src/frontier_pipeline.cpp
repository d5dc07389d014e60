#include "sightline/core/frontier_pipeline.h"

#include <cmath>
#include <string>

namespace sightline::core {

namespace {

Status prefixed(Status st, const char* component) {
  if (st) return st;
  return make_error(st.error().code, std::string(component) + "." + st.error().message);
}

void notify(StageObserver* observer, PipelineStage stage) {
  if (observer != nullptr) observer->stage_done(stage);
}

Result<ViewpointFrontiers> run(std::span<const VoxelStats> voxels, const Vec3& viewpoint,
                               const FrontierPipelineOptions& o, double heading_rad,
                               std::uint64_t first_uid, StageObserver* observer) {
  if (!std::isfinite(heading_rad)) {
    return make_error(ErrorCode::kNonFinite, "heading is not finite");
  }
  ViewpointFrontiers out;
  out.viewpoint = viewpoint;
  const std::vector<Vec3> sphere =
      sample_range_sphere(viewpoint, o.point_set.max_range_m, o.range_sphere, heading_rad);
  out.point_set_counts = build_point_set(voxels, viewpoint, sphere, o.point_set, out.point_set);
  notify(observer, PipelineStage::kPointSet);

  auto vis = compute_visibility(out.point_set.points, viewpoint, o.visibility);
  if (!vis) return vis.error();
  out.qhull_options_used = vis->qhull_options_used;
  notify(observer, PipelineStage::kVisibility);

  out.mesh = make_frontier_mesh(out.point_set, *vis);
  out.visible_points = out.mesh.vertex_count();
  SurfaceIndex surfaces;
  if (o.discontinuity.surface_check_radius_m > 0.0) {
    // Every observed surface in range, visible or not, back-facing or not.
    std::vector<Vec3> means;
    means.reserve(voxels.size());
    const double r2 = o.point_set.max_range_m * o.point_set.max_range_m;
    for (const VoxelStats& v : voxels) {
      if ((v.mean - viewpoint).squaredNorm() <= r2) means.push_back(v.mean);
    }
    surfaces = SurfaceIndex(means, o.discontinuity.surface_check_radius_m);
  }
  out.discontinuity_counts = split_long_edges(out.mesh, o.discontinuity, &surfaces);
  if (o.frontier_region) {
    const auto& [lo, hi] = *o.frontier_region;
    for (std::size_t v = 0; v < out.mesh.vertices.size(); ++v) {
      const Vec3& x = out.mesh.vertices[v];
      if (out.mesh.is_frontier[v] &&
          ((x.array() < lo.array()).any() || (x.array() > hi.array()).any())) {
        out.mesh.is_frontier[v] = 0;
        ++out.discontinuity_counts.outside_region;
      }
    }
  }
  notify(observer, PipelineStage::kDiscontinuity);

  out.frontiers = segment_frontiers(out.mesh, o.segmentation, first_uid, &out.segmentation_counts);
  notify(observer, PipelineStage::kSegmentation);
  return out;
}

}  // namespace

const char* to_string(PipelineStage stage) {
  switch (stage) {
    case PipelineStage::kGather:
      return "gather";
    case PipelineStage::kPointSet:
      return "point_set";
    case PipelineStage::kVisibility:
      return "visibility";
    case PipelineStage::kDiscontinuity:
      return "discontinuity";
    case PipelineStage::kSegmentation:
      return "segmentation";
  }
  return "unknown";
}

Status validate(const FrontierPipelineOptions& o) {
  if (auto st = prefixed(validate(o.voxel_cache), "voxel_cache"); !st) return st;
  if (auto st = prefixed(validate(o.point_set), "point_set"); !st) return st;
  if (auto st = prefixed(validate(o.range_sphere), "range_sphere"); !st) return st;
  if (auto st = prefixed(validate(o.visibility), "visibility"); !st) return st;
  if (auto st = prefixed(validate(o.discontinuity), "discontinuity"); !st) return st;
  if (auto st = prefixed(validate(o.segmentation), "segmentation"); !st) return st;
  if (o.frontier_region) {
    const auto& [lo, hi] = *o.frontier_region;
    if (!lo.allFinite() || !hi.allFinite()) {
      return make_error(ErrorCode::kInvalidArgument, "frontier_region corners must be finite");
    }
    if (!(hi.array() > lo.array()).all()) {
      return make_error(ErrorCode::kInvalidArgument,
                        "frontier_region must have min < max on every axis");
    }
  }
  return Ok{};
}

Result<ViewpointFrontiers> compute_viewpoint_frontiers(const VoxelCache& cache,
                                                       const Vec3& viewpoint,
                                                       const FrontierPipelineOptions& o,
                                                       double heading_rad, std::uint64_t first_uid,
                                                       StageObserver* observer) {
  if (auto st = validate(o); !st) return st.error();
  if (!viewpoint.allFinite()) {
    return make_error(ErrorCode::kNonFinite, "viewpoint has a non-finite coordinate");
  }
  std::vector<VoxelStats> voxels;
  cache.collect_in_range(viewpoint, o.point_set.max_range_m, voxels);
  notify(observer, PipelineStage::kGather);
  return run(voxels, viewpoint, o, heading_rad, first_uid, observer);
}

Result<ViewpointFrontiers> compute_viewpoint_frontiers(std::span<const VoxelStats> voxels,
                                                       const Vec3& viewpoint,
                                                       const FrontierPipelineOptions& o,
                                                       double heading_rad, std::uint64_t first_uid,
                                                       StageObserver* observer) {
  if (auto st = validate(o); !st) return st.error();
  if (!viewpoint.allFinite()) {
    return make_error(ErrorCode::kNonFinite, "viewpoint has a non-finite coordinate");
  }
  notify(observer, PipelineStage::kGather);
  return run(voxels, viewpoint, o, heading_rad, first_uid, observer);
}

}  // namespace sightline::core
