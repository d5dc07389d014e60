// Point set P (eq. 1-2) on hand-built voxels: subsampling, normal sign,
// back-face exclusion, range limits.
#include "sightline/core/point_set.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "sightline/core/range_sphere.h"

namespace sightline::core {
namespace {

// A voxel at `mean` whose covariance has eigenvalues `lambda` (ascending) along
// the columns of `axes` (normal first), last seen along `ray`.
VoxelStats make_voxel(const Vec3& mean, const Vec3& lambda, const Mat3& axes, const Vec3& ray,
                      std::uint32_t count = 20) {
  VoxelStats v;
  v.key = 42;
  v.count = count;
  v.mean = mean;
  v.covariance = axes * lambda.asDiagonal() * axes.transpose();
  v.last_ray = ray;
  return v;
}

Mat3 rotation() { return Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix(); }

TEST(SurfaceFrame, NormalIsSmallestEigenvectorFacingTheSensor) {
  const Mat3 axes = rotation();
  const Vec3 n = axes.col(0);
  // Seen from the +n side: the ray p - a runs against n, normal stays +n.
  VoxelStats v = make_voxel(Vec3(1, 1, 1), Vec3(1e-4, 4e-3, 9e-3), axes, -2.0 * n);
  SurfaceFrame f = surface_frame(v, 3);
  ASSERT_TRUE(f.has_normal);
  EXPECT_GT(f.normal.dot(n), 0.999999);
  EXPECT_LE(f.normal.dot(v.last_ray), 0.0);
  // Seen from the other side: the sign flips.
  v.last_ray = 2.0 * n;
  f = surface_frame(v, 3);
  EXPECT_LT(f.normal.dot(n), -0.999999);
  EXPECT_NEAR(f.eigenvalues[0], 1e-4, 1e-12);
  EXPECT_NEAR(f.eigenvalues[1], 4e-3, 1e-12);
  EXPECT_NEAR(f.eigenvalues[2], 9e-3, 1e-12);
  EXPECT_GT(std::abs(f.tangent_minor.dot(axes.col(1))), 0.999999);
  EXPECT_GT(std::abs(f.tangent_major.dot(axes.col(2))), 0.999999);
}

TEST(SurfaceFrame, TooFewPointsHaveNoNormal) {
  const VoxelStats v =
      make_voxel(Vec3(1, 1, 1), Vec3(0, 1e-3, 2e-3), Mat3::Identity(), Vec3(1, 0, 0), 2);
  EXPECT_FALSE(surface_frame(v, 3).has_normal);
}

TEST(PointSet, NearVoxelsAreSubsampledIntoNinePointsOfEquationOne) {
  const Mat3 axes = rotation();
  const Vec3 lambda(1e-4, 4e-3, 9e-3);
  const Vec3 a(0, 0, 0);
  const Vec3 mean = a + 1.0 * axes.col(0);                        // 1 m away along the normal
  const VoxelStats v = make_voxel(mean, lambda, axes, mean - a);  // seen from a
  PointSet p;
  PointSetOptions o;  // eta_subsample 1.5 m
  // Normal faces a (sign flipped toward the sensor): not back-facing.
  const PointSetCounts c = build_point_set({&v, 1}, a, {}, o, p);
  EXPECT_EQ(c.subsampled_voxels, 1u);
  ASSERT_EQ(p.size(), 9u);
  // mu + k/2 sqrt(lambda_2) xi_2 + l/2 sqrt(lambda_3) xi_3, k, l in {-1, 0, 1}.
  int matched = 0;
  for (int k = -1; k <= 1; ++k) {
    for (int l = -1; l <= 1; ++l) {
      const Vec3 expect = mean + 0.5 * k * std::sqrt(lambda[1]) * axes.col(1) +
                          0.5 * l * std::sqrt(lambda[2]) * axes.col(2);
      for (std::size_t i = 0; i < p.size(); ++i) {
        if ((p.points[i] - expect).norm() < 1e-12) ++matched;
      }
    }
  }
  EXPECT_EQ(matched, 9);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.kinds[i], PointKind::kSubsample);
    EXPECT_EQ(p.voxels[i], 42u);
  }
}

TEST(PointSet, FarVoxelsContributeTheirMean) {
  const Vec3 a(0, 0, 0);
  const Vec3 mean(5, 0, 0);
  const VoxelStats v = make_voxel(mean, Vec3(1e-4, 4e-3, 9e-3),
                                  (Mat3() << 1, 0, 0, 0, 1, 0, 0, 0, 1).finished(), mean - a);
  PointSet p;
  const PointSetCounts c = build_point_set({&v, 1}, a, {}, PointSetOptions{}, p);
  EXPECT_EQ(c.subsampled_voxels, 0u);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p.points[0], mean);
  EXPECT_EQ(p.kinds[0], PointKind::kVoxelMean);
  EXPECT_NEAR(p.normals[0].x(), -1.0f, 1e-6f);  // faces the sensor at the origin
}

TEST(PointSet, BackFacingVoxelsAreExcluded) {
  // A wall at x = 5 seen from the origin: normal -x. From a query position
  // behind the wall (x = 8) its surface faces away: excluded (eq. 2).
  const Mat3 axes = Mat3::Identity();
  const VoxelStats v = make_voxel(Vec3(5, 0, 0), Vec3(1e-4, 4e-3, 9e-3), axes, Vec3(5, 0, 0));
  PointSet front;
  PointSet back;
  EXPECT_EQ(
      build_point_set({&v, 1}, Vec3(0, 0, 0), {}, PointSetOptions{}, front).back_facing_excluded,
      0u);
  EXPECT_EQ(front.size(), 1u);
  EXPECT_EQ(
      build_point_set({&v, 1}, Vec3(8, 0, 0), {}, PointSetOptions{}, back).back_facing_excluded,
      1u);
  EXPECT_EQ(back.size(), 0u);
  // With exclusion off the voxel is kept from behind too.
  PointSetOptions keep;
  keep.exclude_back_facing = false;
  PointSet kept;
  (void)build_point_set({&v, 1}, Vec3(8, 0, 0), {}, keep, kept);
  EXPECT_EQ(kept.size(), 1u);
}

TEST(PointSet, RangeLimitsAndSphereAreApplied) {
  const Mat3 axes = Mat3::Identity();
  std::vector<VoxelStats> voxels = {
      make_voxel(Vec3(8.9, 0, 0), Vec3(1e-4, 4e-3, 9e-3), axes, Vec3(1, 0, 0)),
      make_voxel(Vec3(9.1, 0, 0), Vec3(1e-4, 4e-3, 9e-3), axes, Vec3(1, 0, 0)),
      make_voxel(Vec3(0.01, 0, 0), Vec3(1e-4, 4e-3, 9e-3), axes, Vec3(1, 0, 0))};
  const std::vector<Vec3> sphere = sample_range_sphere(Vec3::Zero(), 9.0, RangeSphereOptions{});
  PointSet p;
  const PointSetCounts c = build_point_set(voxels, Vec3::Zero(), sphere, PointSetOptions{}, p);
  EXPECT_EQ(c.voxels_in_range, 2u);     // 9.1 m is beyond d_max
  EXPECT_EQ(c.too_close_excluded, 1u);  // 1 cm from the agent
  EXPECT_EQ(c.sphere_points, sphere.size());
  EXPECT_EQ(p.size(), 1 + sphere.size());
  EXPECT_EQ(p.kinds.back(), PointKind::kSphere);
  EXPECT_EQ(p.voxels.back(), VoxelCache::kNoVoxel);
}

}  // namespace
}  // namespace sightline::core
