// Simulated LiDAR: options, determinism, beam geometry, moving sensor, noise.

#include "sightline/sim/lidar.h"

#include <gtest/gtest.h>

#include <numbers>
#include <set>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "sightline/core/frontier_pipeline.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;
using core::Vec3f;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// A closed room, so that every beam of a sensor inside it returns.
RayCaster closed_room() {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(-10, -8, -2), Vec3(10, 8, 4), Facing::kInward);
  append_box(mesh, Vec3(3, 2, -2), Vec3(4, 3, 4));  // a pillar
  return RayCaster::create(mesh).value();
}

LidarOptions noiseless() {
  LidarOptions o;
  o.range_noise_sigma_m = 0.0;
  return o;
}

bool same_points(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].array() == b[i].array()).all()) return false;
  }
  return true;
}

double elevation_deg(const Vec3& d) { return std::asin(d.z() / d.norm()) * kRadToDeg; }

// Distance from `elevation` to the nearest beam's elevation, degrees.
double off_beam_deg(const LidarOptions& o, double elevation) {
  double best = std::numeric_limits<double>::infinity();
  for (int b = 0; b < o.beams; ++b) {
    const double beam =
        o.min_elevation_deg + b * (o.max_elevation_deg - o.min_elevation_deg) / (o.beams - 1);
    best = std::min(best, std::abs(elevation - beam));
  }
  return best;
}

TEST(LidarOptions, DefaultsAreAVlp16AndValid) {
  const LidarOptions o;
  EXPECT_EQ(o.beams, 16);
  EXPECT_EQ(o.azimuth_steps, 1800);
  EXPECT_DOUBLE_EQ(o.min_elevation_deg, -15.0);
  EXPECT_DOUBLE_EQ(o.max_elevation_deg, 15.0);
  EXPECT_DOUBLE_EQ(scan_period_s(o), 0.1);
  EXPECT_TRUE(validate(o).ok());
}

TEST(LidarOptions, ValidateNamesTheBadField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* field;
    void (*mutate)(LidarOptions&);
  };
  const Case cases[] = {
      {"beams", [](LidarOptions& o) { o.beams = 0; }},
      {"min_elevation_deg", [](LidarOptions& o) { o.min_elevation_deg = -91.0; }},
      {"max_elevation_deg", [](LidarOptions& o) { o.max_elevation_deg = -20.0; }},
      {"azimuth_steps", [](LidarOptions& o) { o.azimuth_steps = 0; }},
      {"rate_hz", [](LidarOptions& o) { o.rate_hz = 0.0; }},
      {"max_range_m", [](LidarOptions& o) { o.max_range_m = 0.2; }},
      {"min_range_m", [](LidarOptions& o) { o.min_range_m = -1.0; }},
      {"range_noise_sigma_m", [](LidarOptions& o) { o.range_noise_sigma_m = -0.1; }},
      {"mount_tilt_deg", [](LidarOptions& o) { o.mount_tilt_deg = 100.0; }},
      {"start_azimuth_deg",
       [](LidarOptions& o) { o.start_azimuth_deg = std::numeric_limits<double>::infinity(); }},
  };
  for (const Case& c : cases) {
    LidarOptions o;
    c.mutate(o);
    const core::Status s = validate(o);
    ASSERT_FALSE(s.ok()) << c.field;
    EXPECT_EQ(s.error().code, core::ErrorCode::kInvalidArgument);
    EXPECT_EQ(s.error().message.rfind(c.field, 0), 0u) << s.error().message;
  }
  LidarOptions o;
  o.rate_hz = nan;
  EXPECT_FALSE(validate(o).ok());
  o = LidarOptions{};
  o.beams = 1;
  o.max_elevation_deg = o.min_elevation_deg;  // a single beam needs no band
  EXPECT_TRUE(validate(o).ok());
}

TEST(SimulateScan, RejectsInvalidInput) {
  const RayCaster world = closed_room();
  LidarOptions bad;
  bad.beams = 0;
  EXPECT_THROW(simulate_scan(world, bad, Pose{}, Pose{}, 1), std::invalid_argument);
  Pose nan_pose;
  nan_pose.yaw_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(simulate_scan(world, LidarOptions{}, nan_pose, Pose{}, 1), std::invalid_argument);
}

TEST(SimulateScan, IsDeterministicForASeed) {
  const RayCaster world = closed_room();
  const LidarOptions o;
  const Pose start{Vec3(0, 0, 0.5), 0.2};
  const Pose end{Vec3(0.3, 0.1, 0.5), 0.25};
  const Scan a = simulate_scan(world, o, start, end, 42);
  const Scan b = simulate_scan(world, o, start, end, 42);
  const Scan c = simulate_scan(world, o, start, end, 43);
  ASSERT_FALSE(a.points.empty());
  EXPECT_TRUE(same_points(a.points, b.points));
  EXPECT_TRUE(same_points(a.origins, b.origins));
  EXPECT_FALSE(same_points(a.points, c.points));
  EXPECT_TRUE(same_points(a.origins, c.origins));  // noise moves points, not the sensor
}

TEST(SimulateScan, EveryBeamReturnsInAClosedRoom) {
  const RayCaster world = closed_room();
  const LidarOptions o = noiseless();
  const Scan s = simulate_scan(world, o, Pose{Vec3(0, 0, 0.5), 0.0}, Pose{Vec3(0, 0, 0.5), 0.0}, 1);
  EXPECT_EQ(s.points.size(), static_cast<std::size_t>(o.beams * o.azimuth_steps));
  EXPECT_EQ(s.origins.size(), s.points.size());
}

TEST(SimulateScan, RangesLieWithinTheLimits) {
  const OfficeFloor floor = make_office_floor({}, 9);
  const RayCaster world = RayCaster::create(floor.mesh).value();
  LidarOptions o;
  o.min_range_m = 1.0;
  o.max_range_m = 6.0;  // shorter than the corridor: some beams must find nothing
  o.range_noise_sigma_m = 0.05;
  const Pose pose{floor.corridor_path[10], 0.0};
  const Scan s = simulate_scan(world, o, pose, pose, 3);
  ASSERT_GT(s.points.size(), 1000u);
  EXPECT_LT(s.points.size(), static_cast<std::size_t>(o.beams * o.azimuth_steps));
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const double r = (s.points[i] - s.origins[i]).cast<double>().norm();
    ASSERT_GE(r, o.min_range_m - 1e-5) << i;
    ASSERT_LE(r, o.max_range_m + 1e-5) << i;
  }
}

TEST(SimulateScan, BeamsStayInTheElevationBand) {
  const RayCaster world = closed_room();
  const LidarOptions o = noiseless();
  const Pose pose{Vec3(-1, 0.5, 0.7), 1.0};
  const Scan s = simulate_scan(world, o, pose, pose, 1);
  ASSERT_FALSE(s.points.empty());
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Vec3 d = (s.points[i] - s.origins[i]).cast<double>();
    const double el = elevation_deg(d);
    ASSERT_GE(el, o.min_elevation_deg - 0.01) << i;
    ASSERT_LE(el, o.max_elevation_deg + 0.01) << i;
    ASSERT_LT(off_beam_deg(o, el), 0.01) << "point " << i << " at " << el << " deg";
  }
  // Firing order: column 0 points along the heading, lowest beam first.
  const Vec3 first = (s.points[0] - s.origins[0]).cast<double>();
  EXPECT_NEAR(std::atan2(first.y(), first.x()), pose.yaw_rad, 1e-4);
  EXPECT_NEAR(elevation_deg(first), o.min_elevation_deg, 0.01);
}

TEST(SimulateScan, MountTiltRotatesTheFan) {
  const RayCaster world = closed_room();
  LidarOptions o = noiseless();
  o.mount_tilt_deg = 30.0;
  const Pose pose{Vec3(0, 0, 0.5), 0.0};
  const Scan s = simulate_scan(world, o, pose, pose, 1);
  ASSERT_EQ(s.points.size(), static_cast<std::size_t>(o.beams * o.azimuth_steps));
  const Eigen::AngleAxisd untilt(-o.mount_tilt_deg / kRadToDeg, Vec3::UnitX());
  double max_world_elevation = -90.0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Vec3 d = (s.points[i] - s.origins[i]).cast<double>();
    max_world_elevation = std::max(max_world_elevation, elevation_deg(d));
    ASSERT_LT(off_beam_deg(o, elevation_deg(untilt * d)), 0.01) << i;
  }
  EXPECT_GT(max_world_elevation, 40.0);  // the tilt lifts the fan out of the +-15 degree band
  const Vec3 d0 = beam_direction(o, 0, 0.0);
  EXPECT_NEAR(d0.norm(), 1.0, 1e-12);
  EXPECT_THROW((void)beam_direction(o, o.beams, 0.0), std::out_of_range);
}

// Fraction of 10 x 10 degree direction bins with elevation in [20, 50) that
// two seconds of scans (20 turns) hit.
double upper_band_coverage(const LidarOptions& o) {
  const RayCaster world = closed_room();
  std::set<std::pair<int, int>> hit;
  const Pose p{Vec3(0, 0, 1), 0.0};
  for (int k = 0; k < 20; ++k) {
    const Scan s = simulate_scan(world, o, p, p, 5, 0.1 * k);
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Vec3 d = (s.points[i] - s.origins[i]).cast<double>().normalized();
      const double el = std::asin(d.z()) * 180.0 / std::numbers::pi;
      const double az = std::atan2(d.y(), d.x()) * 180.0 / std::numbers::pi + 180.0;
      if (el >= 20.0 && el < 50.0)
        hit.insert({static_cast<int>(el) / 10, static_cast<int>(az) / 10});
    }
  }
  return static_cast<double>(hit.size()) / (3.0 * 36.0);
}

TEST(SimulateScan, SpinningTiltedMountSweepsTheSphere) {
  LidarOptions o;
  o.range_noise_sigma_m = 0.0;
  o.azimuth_steps = 360;
  o.mount_tilt_deg = 45.0;
  const double fixed = upper_band_coverage(o);
  o.mount_spin_rate_hz = 0.5;
  const double spinning = upper_band_coverage(o);
  EXPECT_LT(fixed, 0.6);      // a fixed tilted head sees a slanted band only
  EXPECT_GT(spinning, 0.95);  // the spinning mount fills in every azimuth
  // A level fixed VLP-16 never looks 20 degrees up.
  EXPECT_EQ(upper_band_coverage(LidarOptions{}), 0.0);
  o.mount_spin_rate_hz = 1000.0;
  EXPECT_FALSE(validate(o).ok());
}

TEST(SimulateScan, MovingSensorOriginsInterpolate) {
  const OfficeFloor floor = make_office_floor({}, 4);
  const RayCaster world = RayCaster::create(floor.mesh).value();
  const LidarOptions o = noiseless();
  const Pose start{floor.corridor_path[3], 0.0};
  const Pose end{floor.corridor_path[4], 0.6};  // 1 m and a third of a radian per turn
  const Scan s = simulate_scan(world, o, start, end, 8);
  ASSERT_GT(s.points.size(), 20000u);
  const Vec3 travel = end.position - start.position;
  double previous = -1.0;
  for (std::size_t i = 0; i < s.origins.size(); ++i) {
    const Vec3 rel = s.origins[i].cast<double>() - start.position;
    const double fraction = rel.dot(travel) / travel.squaredNorm();
    ASSERT_GE(fraction, previous - 1e-5) << i;  // firing order follows time
    ASSERT_GE(fraction, -1e-5);
    ASSERT_LT(fraction, 1.0);
    ASSERT_LT((rel - fraction * travel).norm(), 1e-5) << i;  // on the segment
    previous = fraction;
  }
  EXPECT_LT((s.origins.front().cast<double>() - start.position).norm(), 1e-5);
  EXPECT_GT(previous, 0.99);

  // Each point is where its beam, cast from its own origin, meets the world.
  for (std::size_t i = 0; i < s.points.size(); i += 7) {
    const Vec3 origin = s.origins[i].cast<double>();
    const Vec3 d = s.points[i].cast<double>() - origin;
    const std::optional<double> r = world.cast(origin, d.normalized(), o.max_range_m);
    ASSERT_TRUE(r.has_value()) << i;
    ASSERT_NEAR(*r, d.norm(), 1e-3) << i;
  }
}

TEST(SimulateScan, RangeNoiseIsGaussianWithTheGivenSigma) {
  const RayCaster world = closed_room();
  LidarOptions o;
  o.range_noise_sigma_m = 0.05;
  const Pose pose{Vec3(0, 0, 0.5), 0.0};
  const Scan clean = simulate_scan(world, noiseless(), pose, pose, 1);
  const Scan noisy = simulate_scan(world, o, pose, pose, 1);
  ASSERT_EQ(clean.points.size(), noisy.points.size());  // no range near a limit here
  double sum = 0.0;
  double sum_sq = 0.0;
  const auto n = static_cast<double>(clean.points.size());
  for (std::size_t i = 0; i < clean.points.size(); ++i) {
    const double e = (noisy.points[i] - noisy.origins[i]).cast<double>().norm() -
                     (clean.points[i] - clean.origins[i]).cast<double>().norm();
    sum += e;
    sum_sq += e * e;
  }
  const double mean = sum / n;
  const double sigma = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * o.range_noise_sigma_m / std::sqrt(n));
  EXPECT_NEAR(sigma, o.range_noise_sigma_m, 0.03 * o.range_noise_sigma_m);
}

// The lowest and highest elevation any beam fires at, by brute force over
// every beam and a fine turn of the head.
ElevationBand brute_force_band(const LidarOptions& o) {
  ElevationBand band{90.0, -90.0};
  for (int b = 0; b < o.beams; ++b) {
    for (int k = 0; k < 36000; ++k) {
      const double el = elevation_deg(beam_direction(o, b, k * std::numbers::pi / 18000.0));
      band.min_deg = std::min(band.min_deg, el);
      band.max_deg = std::max(band.max_deg, el);
    }
  }
  return band;
}

TEST(SweptElevationBand, MatchesEveryBeamAtEveryAzimuth) {
  struct Case {
    int beams;
    double min_el, max_el, tilt;
  };
  for (const Case c :
       {Case{16, -15, 15, 0}, Case{16, -15, 15, 45}, Case{16, -15, 15, -30}, Case{16, -15, 15, 80},
        Case{32, -30, 10, 90}, Case{1, 5, 5, 20}, Case{16, 0, 30, 70}}) {
    LidarOptions o;
    o.beams = c.beams;
    o.min_elevation_deg = c.min_el;
    o.max_elevation_deg = c.max_el;
    o.mount_tilt_deg = c.tilt;
    ASSERT_TRUE(validate(o).ok());
    const ElevationBand got = swept_elevation_band(o);
    const ElevationBand want = brute_force_band(o);
    EXPECT_NEAR(got.min_deg, want.min_deg, 0.01) << c.tilt;
    EXPECT_NEAR(got.max_deg, want.max_deg, 0.01) << c.tilt;
  }
  LidarOptions rotating;
  rotating.mount_tilt_deg = 45.0;
  EXPECT_NEAR(swept_elevation_band(rotating).min_deg, -60.0, 1e-9);
  EXPECT_NEAR(swept_elevation_band(rotating).max_deg, 60.0, 1e-9);
  EXPECT_NEAR(swept_elevation_band(LidarOptions{}).max_deg, 15.0, 1e-9);
}

// Frontiers of one mount turn in a closed room whose floor and ceiling lie
// within d_max, seen through the range sphere over the whole sphere and over
// the swept band only: how many frontiers lie behind a wall of the room.
int frontiers_behind_walls(bool sphere_in_band, std::size_t* frontier_count) {
  const RayCaster world = closed_room();
  LidarOptions lidar;
  lidar.mount_tilt_deg = 45.0;
  lidar.mount_spin_rate_hz = 0.5;
  const Pose pose{Vec3(-4, 0, 0.5), 0.0};
  core::FrontierPipelineOptions o;
  if (sphere_in_band) {
    const ElevationBand band = swept_elevation_band(lidar);
    o.range_sphere.min_elevation_deg = band.min_deg;
    o.range_sphere.max_elevation_deg = band.max_deg;
  }
  core::VoxelCache cache(o.voxel_cache);
  for (int k = 0; k < 20; ++k) {
    const Scan s = simulate_scan(world, lidar, pose, pose, 11 + k, 0.1 * k);
    cache.insert(s.points, pose.position.cast<float>());
  }
  auto result = core::compute_viewpoint_frontiers(cache, pose.position, o);
  EXPECT_TRUE(result.ok());
  if (!result) return -1;
  *frontier_count = result->frontiers.size();
  int behind = 0;
  for (const core::Frontier& f : result->frontiers) {
    behind += world.occluded(pose.position, f.gaussian.mean, 0.05) ? 1 : 0;
  }
  return behind;
}

TEST(SweptElevationBand, ARangeSphereInTheBandFindsNoFrontierBehindAWall) {
  // The floor (2.5 m below) and ceiling (3.5 m above) are within d_max = 9 m,
  // so only the blind cones above and below are unseen: with the sphere
  // covering them, their sphere points show as frontiers beyond the ceiling
  // and the floor.
  std::size_t all_round = 0;
  std::size_t in_band = 0;
  EXPECT_GT(frontiers_behind_walls(false, &all_round), 0);
  EXPECT_EQ(frontiers_behind_walls(true, &in_band), 0);
  EXPECT_GT(in_band, 0u);  // the far walls, beyond d_max horizontally, remain
}

}  // namespace
}  // namespace sightline::sim
