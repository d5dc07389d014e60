// Range sphere S(a, d_max): band limits and sampling density.
#include "sightline/core/range_sphere.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace sightline::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(RangeSphere, FullSphereIsUniformAtTheRequestedSpacing) {
  RangeSphereOptions o;
  o.angular_spacing_deg = 4.0;
  const Vec3 c(1, -2, 3);
  const auto pts = sample_range_sphere(c, 9.0, o);
  // About 4 pi / spacing^2 samples.
  const double expected = 4.0 * std::numbers::pi / std::pow(4.0 * kDeg, 2);
  EXPECT_NEAR(static_cast<double>(pts.size()), expected, 0.1 * expected);
  for (const Vec3& p : pts) EXPECT_NEAR((p - c).norm(), 9.0, 1e-9);
  // Nearest-neighbour angle never far above the spacing: no holes.
  double worst = 0.0;
  for (std::size_t i = 0; i < pts.size(); i += 7) {
    double best = 1e9;
    for (std::size_t j = 0; j < pts.size(); ++j) {
      if (i == j) continue;
      best =
          std::min(best, std::acos(std::clamp(
                             (pts[i] - c).normalized().dot((pts[j] - c).normalized()), -1.0, 1.0)));
    }
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, 4.0 * kDeg * 1.01);
}

TEST(RangeSphere, ElevationAndAzimuthBandsAreRespectedAndEdgesSampled) {
  RangeSphereOptions o;
  o.min_elevation_deg = -15;
  o.max_elevation_deg = 15;
  o.min_azimuth_deg = -90;
  o.max_azimuth_deg = 90;
  const auto pts = sample_range_sphere(Vec3::Zero(), 9.0, o);
  ASSERT_FALSE(pts.empty());
  double min_el = 1e9, max_el = -1e9, min_az = 1e9, max_az = -1e9;
  for (const Vec3& p : pts) {
    const double el = std::asin(p.z() / 9.0) / kDeg;
    const double az = std::atan2(p.y(), p.x()) / kDeg;
    min_el = std::min(min_el, el);
    max_el = std::max(max_el, el);
    min_az = std::min(min_az, az);
    max_az = std::max(max_az, az);
    EXPECT_TRUE(in_sensor_band(p, o));
  }
  EXPECT_NEAR(min_el, -15, 1e-9);
  EXPECT_NEAR(max_el, 15, 1e-9);
  EXPECT_NEAR(min_az, -90, 1e-9);
  EXPECT_NEAR(max_az, 90, 1e-9);
  EXPECT_FALSE(in_sensor_band(Vec3(-1, 0, 0), o));
  EXPECT_FALSE(in_sensor_band(Vec3(1, 0, 1), o));
}

TEST(RangeSphere, HeadingRotatesTheAzimuthBand) {
  RangeSphereOptions o;
  o.min_azimuth_deg = -30;
  o.max_azimuth_deg = 30;
  o.min_elevation_deg = -60;  // the poles have no azimuth
  o.max_elevation_deg = 60;
  const auto pts = sample_range_sphere(Vec3::Zero(), 1.0, o, std::numbers::pi / 2);
  for (const Vec3& p : pts) EXPECT_GT(p.y(), 0.0);  // now centred on +y
}

TEST(RangeSphere, InvalidOptionsAreRejected) {
  RangeSphereOptions o;
  o.min_elevation_deg = 20;
  o.max_elevation_deg = 10;
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW((void)sample_range_sphere(Vec3::Zero(), 9, o), std::invalid_argument);
  o = {};
  o.angular_spacing_deg = 0.0;
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW((void)sample_range_sphere(Vec3::Zero(), -1, RangeSphereOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace sightline::core
