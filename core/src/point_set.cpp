#include "sightline/core/point_set.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

namespace sightline::core {

SurfaceFrame surface_frame(const VoxelStats& voxel, std::uint32_t min_points_for_normal) {
  SurfaceFrame f;
  if (voxel.count < std::max<std::uint32_t>(min_points_for_normal, 1) ||
      !voxel.covariance.allFinite()) {
    return f;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(voxel.covariance);
  if (es.info() != Eigen::Success) return f;
  f.eigenvalues = es.eigenvalues().cwiseMax(0.0);  // ascending
  f.normal = es.eigenvectors().col(0);
  f.tangent_minor = es.eigenvectors().col(1);
  f.tangent_major = es.eigenvectors().col(2);
  if (!f.normal.allFinite() || f.normal.squaredNorm() < 0.5) return SurfaceFrame{};
  // xi_1^T (p - a) <= 0: the normal faces the sensor of the latest point.
  if (f.normal.dot(voxel.last_ray) > 0.0) f.normal = -f.normal;
  f.has_normal = true;
  return f;
}

Status validate(const PointSetOptions& o) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::kInvalidArgument, m); };
  if (!(o.max_range_m > 0.0 && o.max_range_m <= 1000.0)) {
    return bad("max_range_m must be in (0, 1000], got " + std::to_string(o.max_range_m));
  }
  if (!(o.subsample_range_m >= 0.0 && o.subsample_range_m <= o.max_range_m)) {
    return bad("subsample_range_m must be in [0, max_range_m], got " +
               std::to_string(o.subsample_range_m));
  }
  if (!(o.min_range_m >= 0.0 && o.min_range_m < o.max_range_m)) {
    return bad("min_range_m must be in [0, max_range_m), got " + std::to_string(o.min_range_m));
  }
  if (o.min_points_for_normal < 3 || o.min_points_for_normal > 1000) {
    return bad("min_points_for_normal must be in [3, 1000], got " +
               std::to_string(o.min_points_for_normal));
  }
  return Ok{};
}

void PointSet::clear() {
  points.clear();
  kinds.clear();
  normals.clear();
  voxels.clear();
}

void PointSet::push(const Vec3& p, PointKind kind, const Vec3f& normal, VoxelKey voxel) {
  points.push_back(p);
  kinds.push_back(kind);
  normals.push_back(normal);
  voxels.push_back(voxel);
}

PointSetCounts build_point_set(std::span<const VoxelStats> voxels, const Vec3& agent,
                               std::span<const Vec3> sphere, const PointSetOptions& o,
                               PointSet& out) {
  PointSetCounts counts;
  const double r2_max = o.max_range_m * o.max_range_m;
  const double r2_sub = o.subsample_range_m * o.subsample_range_m;
  const double r2_min = o.min_range_m * o.min_range_m;
  out.points.reserve(out.points.size() + voxels.size() + sphere.size());
  for (const VoxelStats& v : voxels) {
    const Vec3 rel = v.mean - agent;
    const double r2 = rel.squaredNorm();
    if (!(r2 <= r2_max)) continue;
    ++counts.voxels_in_range;
    if (r2 < r2_min) {
      ++counts.too_close_excluded;
      continue;
    }
    const SurfaceFrame f = surface_frame(v, o.min_points_for_normal);
    if (f.has_normal && o.exclude_back_facing && f.normal.dot(rel) > 0.0) {
      ++counts.back_facing_excluded;  // eq. 2: surface faces away from the agent
      continue;
    }
    const Vec3f n = f.has_normal ? Vec3f(f.normal.cast<float>()) : Vec3f(Vec3f::Zero());
    if (f.has_normal && r2 <= r2_sub && f.eigenvalues[1] > 1e-12) {
      // Eq. 1: nine samples spread over the tangent plane.
      ++counts.subsampled_voxels;
      const Vec3 u = 0.5 * std::sqrt(f.eigenvalues[1]) * f.tangent_minor;
      const Vec3 w = 0.5 * std::sqrt(f.eigenvalues[2]) * f.tangent_major;
      for (int k = -1; k <= 1; ++k) {
        for (int l = -1; l <= 1; ++l) {
          const Vec3 p = v.mean + k * u + l * w;
          if ((p - agent).squaredNorm() < r2_min) continue;
          out.push(p, PointKind::kSubsample, n, v.key);
        }
      }
    } else {
      out.push(v.mean, PointKind::kVoxelMean, n, v.key);
    }
  }
  for (const Vec3& s : sphere) {
    out.push(s, PointKind::kSphere, Vec3f::Zero(), VoxelCache::kNoVoxel);
    ++counts.sphere_points;
  }
  return counts;
}

}  // namespace sightline::core
