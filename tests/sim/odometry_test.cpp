// Odometry drift: determinism, zero-drift identity, growth with distance
// (statistically over seeds), and corrections back to the true pose.

#include "sightline/sim/odometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace sightline::sim {
namespace {

using core::Vec3;

// A wiggly 3-D trajectory, 0.1 m per step, turning as it goes.
Pose true_pose(int k) {
  const double t = 0.1 * k;
  Pose p;
  p.position = Vec3(t, std::sin(0.3 * t), 0.05 * t);
  p.yaw_rad = std::atan2(0.3 * std::cos(0.3 * t), 1.0);
  return p;
}

std::vector<Pose> drive(const OdometryOptions& o, int steps) {
  Odometry odo = Odometry::create(o, true_pose(0)).value();
  std::vector<Pose> out;
  for (int k = 1; k <= steps; ++k) out.push_back(odo.update(0.1 * k, true_pose(k))->estimated);
  return out;
}

TEST(Odometry, ZeroDriftGivesTheTruePoseExactly) {
  OdometryOptions o;
  o.translation_sigma_per_sqrt_m = 0.0;
  o.yaw_sigma_per_sqrt_rad = 0.0;
  o.yaw_sigma_per_sqrt_m = 0.0;
  const std::vector<Pose> est = drive(o, 500);
  for (int k = 1; k <= 500; ++k) {
    const Pose t = true_pose(k);
    ASSERT_EQ(est[static_cast<std::size_t>(k - 1)].position, t.position) << k;
    ASSERT_EQ(est[static_cast<std::size_t>(k - 1)].yaw_rad, t.yaw_rad) << k;
  }
}

TEST(Odometry, SameSeedSameDriftOtherSeedOther) {
  OdometryOptions o;
  o.seed = 42;
  const std::vector<Pose> a = drive(o, 300);
  const std::vector<Pose> b = drive(o, 300);
  o.seed = 43;
  const std::vector<Pose> c = drive(o, 300);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].position, b[i].position);
    ASSERT_EQ(a[i].yaw_rad, b[i].yaw_rad);
  }
  EXPECT_NE(a.back().position, c.back().position);
  EXPECT_NE(a.back().position, true_pose(300).position);  // it does drift
}

TEST(Odometry, NoMotionNoDrift) {
  Odometry odo = Odometry::create(OdometryOptions{}, true_pose(5)).value();
  for (int k = 1; k < 50; ++k) {
    const OdometryUpdate u = odo.update(k, true_pose(5)).value();
    ASSERT_EQ(u.estimated.position, true_pose(5).position);
  }
}

TEST(Odometry, DriftGrowsWithDistance) {
  // Translation noise only: the error is a random walk with variance
  // sigma^2 * distance per axis. Over 200 seeds the mean squared error after
  // 10 m and after 90 m must follow it (generous bounds: +-35 %).
  OdometryOptions o;
  o.translation_sigma_per_sqrt_m = 0.05;
  o.yaw_sigma_per_sqrt_rad = 0.0;
  o.yaw_sigma_per_sqrt_m = 0.0;
  double mse_10 = 0.0;
  double mse_90 = 0.0;
  const int seeds = 200;
  for (int s = 0; s < seeds; ++s) {
    o.seed = static_cast<std::uint64_t>(s);
    Odometry odo = Odometry::create(o, Pose{}).value();
    for (int k = 1; k <= 900; ++k) {
      Pose p;
      p.position = Vec3(0.1 * k, 0.0, 0.0);
      ASSERT_TRUE(odo.update(k, p).ok());
      if (k == 100) mse_10 += odo.position_error().squaredNorm() / seeds;
      if (k == 900) mse_90 += odo.position_error().squaredNorm() / seeds;
    }
  }
  const double per_m = 3.0 * 0.05 * 0.05;  // three axes
  EXPECT_NEAR(mse_10, 10.0 * per_m, 0.35 * 10.0 * per_m);
  EXPECT_NEAR(mse_90, 90.0 * per_m, 0.35 * 90.0 * per_m);
  EXPECT_GT(mse_90, 4.0 * mse_10);
}

TEST(Odometry, HeadingErrorBendsTheTrack) {
  // With heading noise only, the position error still grows (dead reckoning).
  OdometryOptions o;
  o.translation_sigma_per_sqrt_m = 0.0;
  o.yaw_sigma_per_sqrt_m = 0.01;
  o.seed = 3;
  Odometry odo = Odometry::create(o, Pose{}).value();
  for (int k = 1; k <= 500; ++k) {
    Pose p;
    p.position = Vec3(0.1 * k, 0.0, 0.0);
    ASSERT_TRUE(odo.update(k, p).ok());
  }
  EXPECT_NE(odo.yaw_error_rad(), 0.0);
  EXPECT_GT(std::abs(odo.position_error().y()), 1e-3);
  EXPECT_EQ(odo.position_error().z(), 0.0);
}

TEST(Odometry, CorrectionsRestoreTheTruePoseEveryPeriod) {
  OdometryOptions o;
  o.translation_sigma_per_sqrt_m = 0.05;
  o.correction_period_s = 2.0;
  o.seed = 9;
  Odometry odo = Odometry::create(o, true_pose(0), 10.0).value();
  std::vector<double> times;
  for (int k = 1; k <= 100; ++k) {
    const double t = 10.0 + 0.1 * k;
    const OdometryUpdate u = odo.update(t, true_pose(k)).value();
    if (u.correction) {
      times.push_back(u.correction->time_s);
      EXPECT_EQ(u.correction->estimated_after.position, true_pose(k).position);
      EXPECT_EQ(u.correction->estimated_after.yaw_rad, true_pose(k).yaw_rad);
      EXPECT_GT((u.correction->estimated_before.position - true_pose(k).position).norm(), 0.0);
      EXPECT_EQ(u.estimated.position, true_pose(k).position);
    } else {
      EXPECT_NE(u.estimated.position, true_pose(k).position) << k;  // drifting between
    }
  }
  ASSERT_EQ(times.size(), 5u);
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_NEAR(times[i], 12.0 + 2.0 * static_cast<double>(i), 1e-9);
  }
  EXPECT_EQ(odo.corrections().size(), 5u);
  // A long gap gives one correction, and the next one a period after it.
  const OdometryUpdate late = odo.update(30.05, true_pose(101)).value();
  ASSERT_TRUE(late.correction.has_value());
  EXPECT_FALSE(odo.update(31.0, true_pose(102))->correction.has_value());
  EXPECT_TRUE(odo.update(32.0, true_pose(103))->correction.has_value());
}

TEST(Odometry, BadInputGivesErrors) {
  OdometryOptions o;
  o.yaw_sigma_per_sqrt_rad = -1.0;
  core::Result<Odometry> bad = Odometry::create(o, Pose{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("yaw_sigma_per_sqrt_rad"), std::string::npos);
  o = OdometryOptions{};
  o.correction_period_s = std::nan("");
  EXPECT_FALSE(Odometry::create(o, Pose{}).ok());
  Pose nan_pose;
  nan_pose.yaw_rad = std::nan("");
  EXPECT_EQ(Odometry::create(OdometryOptions{}, nan_pose).error().code,
            core::ErrorCode::kNonFinite);
  Odometry odo = Odometry::create(OdometryOptions{}, Pose{}, 5.0).value();
  EXPECT_FALSE(odo.update(4.0, Pose{}).ok());  // back in time
  EXPECT_FALSE(odo.update(6.0, nan_pose).ok());
  EXPECT_TRUE(odo.update(5.0, Pose{}).ok());  // same time is fine
}

}  // namespace
}  // namespace sightline::sim
