// One agent's trajectory: poses, lookups, corrections (paper III-B anchoring).
#include "sightline/core/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace sightline::core {
namespace {

Eigen::Isometry3d pose_at(double x, double y, double yaw_rad) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  p.translation() = Vec3(x, y, 0.5);
  return p;
}

void expect_pose_near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol = 1e-12) {
  EXPECT_TRUE(a.matrix().isApprox(b.matrix(), tol)) << a.matrix() << "\nvs\n" << b.matrix();
}

TEST(Trajectory, AddAndLookUp) {
  Trajectory t;
  EXPECT_TRUE(t.empty());
  EXPECT_FALSE(t.latest().has_value());
  ASSERT_TRUE(t.add(10, 1.0, pose_at(0, 0, 0)).ok());
  ASSERT_TRUE(t.add(11, 1.5, pose_at(1, 0, 0.3)).ok());
  ASSERT_TRUE(t.add(20, 3.0, pose_at(2, 1, -1.0)).ok());
  EXPECT_EQ(t.size(), 3u);
  ASSERT_TRUE(t.pose(11).has_value());
  expect_pose_near(*t.pose(11), pose_at(1, 0, 0.3));
  EXPECT_FALSE(t.pose(12).has_value());
  EXPECT_FALSE(t.contains(9));
  EXPECT_TRUE(t.contains(20));
  ASSERT_TRUE(t.latest().has_value());
  EXPECT_EQ(t.latest()->id, 20u);
  EXPECT_DOUBLE_EQ(t.find(10)->time_s, 1.0);
}

TEST(Trajectory, RejectsNonIncreasingIdsAndTimesAndBadPoses) {
  Trajectory t;
  ASSERT_TRUE(t.add(5, 2.0, pose_at(0, 0, 0)).ok());
  EXPECT_FALSE(t.add(5, 3.0, pose_at(0, 0, 0)).ok());  // same id
  EXPECT_FALSE(t.add(4, 3.0, pose_at(0, 0, 0)).ok());  // smaller id
  EXPECT_FALSE(t.add(6, 2.0, pose_at(0, 0, 0)).ok());  // same time
  EXPECT_FALSE(t.add(6, 1.0, pose_at(0, 0, 0)).ok());  // earlier time
  EXPECT_EQ(t.add(6, std::numeric_limits<double>::quiet_NaN(), pose_at(0, 0, 0)).error().code,
            ErrorCode::kNonFinite);
  Eigen::Isometry3d nan = pose_at(0, 0, 0);
  nan.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(t.add(6, 3.0, nan).error().code, ErrorCode::kNonFinite);
  Eigen::Isometry3d scaled = pose_at(0, 0, 0);
  scaled.linear() *= 1.01;  // not a rotation
  EXPECT_EQ(t.add(6, 3.0, scaled).error().code, ErrorCode::kInvalidArgument);
  Eigen::Isometry3d mirrored = pose_at(0, 0, 0);
  mirrored.linear().col(0) *= -1.0;  // determinant -1
  EXPECT_FALSE(t.add(6, 3.0, mirrored).ok());
  Eigen::Isometry3d projective = pose_at(0, 0, 0);
  projective.matrix()(3, 0) = 0.1;
  EXPECT_FALSE(t.add(6, 3.0, projective).ok());
  EXPECT_EQ(t.size(), 1u);  // nothing was added
  EXPECT_TRUE(t.add(6, 3.0, pose_at(0, 0, 0)).ok());
}

TEST(Trajectory, ClosestInTime) {
  Trajectory t;
  EXPECT_FALSE(t.closest_in_time(1.0).has_value());
  ASSERT_TRUE(t.add(1, 0.0, pose_at(0, 0, 0)).ok());
  ASSERT_TRUE(t.add(2, 1.0, pose_at(1, 0, 0)).ok());
  ASSERT_TRUE(t.add(3, 3.0, pose_at(2, 0, 0)).ok());
  EXPECT_EQ(t.closest_in_time(-5.0)->id, 1u);
  EXPECT_EQ(t.closest_in_time(0.4)->id, 1u);
  EXPECT_EQ(t.closest_in_time(0.5)->id, 1u);  // tie: the earlier
  EXPECT_EQ(t.closest_in_time(0.6)->id, 2u);
  EXPECT_EQ(t.closest_in_time(2.2)->id, 3u);
  EXPECT_EQ(t.closest_in_time(100.0)->id, 3u);
  EXPECT_FALSE(t.closest_in_time(std::numeric_limits<double>::quiet_NaN()).has_value());
  // Brute force over many query times.
  for (double q = -1.0; q < 4.0; q += 0.037) {
    PoseId best = 0;
    double best_d = 1e300;
    for (PoseId id = 1; id <= 3; ++id) {
      const double d = std::abs(t.find(id)->time_s - q);
      if (d < best_d) best_d = d, best = id;
    }
    EXPECT_EQ(t.closest_in_time(q)->id, best) << q;
  }
}

TEST(Trajectory, CorrectionsReplaceEstimatesAndBumpTheRevision) {
  Trajectory t;
  for (PoseId id = 1; id <= 5; ++id) {
    ASSERT_TRUE(t.add(id, static_cast<double>(id), pose_at(static_cast<double>(id), 0, 0)).ok());
  }
  const std::uint64_t r0 = t.revision();
  ASSERT_TRUE(t.add(6, 6.0, pose_at(6, 0, 0)).ok());
  EXPECT_EQ(t.revision(), r0);  // adding moves nothing
  ASSERT_TRUE(t.correct(3, pose_at(3, 0.5, 0.1)).ok());
  EXPECT_NE(t.revision(), r0);
  expect_pose_near(*t.pose(3), pose_at(3, 0.5, 0.1));
  expect_pose_near(*t.pose(2), pose_at(2, 0, 0));

  const std::uint64_t r1 = t.revision();
  const std::vector<PoseCorrection> loop = {
      {4, pose_at(4, 1, 0.2)}, {5, pose_at(5, 1, 0.3)}, {4, pose_at(4, 2, 0.2)}};
  ASSERT_TRUE(t.correct_many(loop).ok());
  EXPECT_EQ(t.revision(), r1 + 1);                   // one change for the whole closure
  expect_pose_near(*t.pose(4), pose_at(4, 2, 0.2));  // the later entry wins
  expect_pose_near(*t.pose(5), pose_at(5, 1, 0.3));
}

TEST(Trajectory, BadCorrectionsChangeNothing) {
  Trajectory t;
  ASSERT_TRUE(t.add(1, 0.0, pose_at(0, 0, 0)).ok());
  ASSERT_TRUE(t.add(2, 1.0, pose_at(1, 0, 0)).ok());
  const std::uint64_t r = t.revision();
  EXPECT_FALSE(t.correct(7, pose_at(0, 0, 0)).ok());
  Eigen::Isometry3d bad = pose_at(0, 0, 0);
  bad.linear() *= 2.0;
  EXPECT_FALSE(t.correct(1, bad).ok());
  // All or none: the valid first entry is not applied either.
  const std::vector<PoseCorrection> mixed = {{1, pose_at(9, 9, 0)}, {3, pose_at(0, 0, 0)}};
  EXPECT_FALSE(t.correct_many(mixed).ok());
  EXPECT_EQ(t.revision(), r);
  expect_pose_near(*t.pose(1), pose_at(0, 0, 0));
}

TEST(Trajectory, MemoryPerPoseIsBounded) {
  Trajectory t;
  for (PoseId id = 1; id <= 10000; ++id) {
    ASSERT_TRUE(t.add(id, 0.1 * static_cast<double>(id), pose_at(0.01 * id, 0, 0.001 * id)).ok());
  }
  // 72 bytes a pose, at most doubled by vector growth.
  EXPECT_LE(t.memory_bytes(), 10000u * 72u * 2u);
  EXPECT_GE(t.memory_bytes(), 10000u * 72u);
}

TEST(Trajectory, NearlyOrthonormalRotationsAreAcceptedAndStoredRigid) {
  Trajectory t;
  Eigen::Isometry3d p = pose_at(1, 2, 0.7);
  p.linear()(0, 0) += 5e-7;  // within the 1e-6 tolerance
  ASSERT_TRUE(t.add(1, 0.0, p).ok());
  EXPECT_TRUE(is_rigid(*t.pose(1), 1e-12));
}

}  // namespace
}  // namespace sightline::core
