#include "sightline/sim/lidar.h"
#include "generator_common.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
#include <string>

#include "sightline/sim/random.h"

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

core::Error out_of_range(const std::string& field, const std::string& range, double value) {
  return core::make_error(core::ErrorCode::kInvalidArgument,
                          field + " must be in " + range + ", got " + std::to_string(value));
}

double beam_elevation_rad(const LidarOptions& o, int beam) {
  if (o.beams == 1) return o.min_elevation_deg * kDegToRad;
  const double step = (o.max_elevation_deg - o.min_elevation_deg) / (o.beams - 1);
  return (o.min_elevation_deg + step * beam) * kDegToRad;
}

core::Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, core::Vec3::UnitZ()).toRotationMatrix(); }

}  // namespace

core::Status validate(const LidarOptions& o) {
  if (o.beams < 1 || o.beams > 1024) return out_of_range("beams", "[1, 1024]", o.beams);
  if (!in_closed(o.min_elevation_deg, -90.0, 90.0)) {
    return out_of_range("min_elevation_deg", "[-90, 90]", o.min_elevation_deg);
  }
  if (!in_closed(o.max_elevation_deg, o.min_elevation_deg, 90.0)) {
    return out_of_range("max_elevation_deg", "[min_elevation_deg, 90]", o.max_elevation_deg);
  }
  if (o.beams > 1 && !(o.max_elevation_deg > o.min_elevation_deg)) {
    return out_of_range("max_elevation_deg", "(min_elevation_deg, 90] when beams > 1",
                        o.max_elevation_deg);
  }
  if (o.azimuth_steps < 1 || o.azimuth_steps > 1'000'000) {
    return out_of_range("azimuth_steps", "[1, 1e6]", o.azimuth_steps);
  }
  if (!(o.rate_hz > 0.0 && o.rate_hz <= 1000.0)) {
    return out_of_range("rate_hz", "(0, 1000]", o.rate_hz);
  }
  if (!in_closed(o.min_range_m, 0.0, 1e4)) {
    return out_of_range("min_range_m", "[0, max_range_m)", o.min_range_m);
  }
  if (!(o.max_range_m > o.min_range_m && o.max_range_m <= 1e4)) {
    return out_of_range("max_range_m", "(min_range_m, 1e4]", o.max_range_m);
  }
  if (!in_closed(o.range_noise_sigma_m, 0.0, 10.0)) {
    return out_of_range("range_noise_sigma_m", "[0, 10]", o.range_noise_sigma_m);
  }
  if (!in_closed(o.mount_tilt_deg, -90.0, 90.0)) {
    return out_of_range("mount_tilt_deg", "[-90, 90]", o.mount_tilt_deg);
  }
  if (!in_closed(o.mount_spin_rate_hz, -100.0, 100.0)) {
    return out_of_range("mount_spin_rate_hz", "[-100, 100]", o.mount_spin_rate_hz);
  }
  if (!std::isfinite(o.start_azimuth_deg)) {
    return out_of_range("start_azimuth_deg", "the finite numbers", o.start_azimuth_deg);
  }
  return core::Ok{};
}

ElevationBand swept_elevation_band(const LidarOptions& o) {
  const double t = std::abs(o.mount_tilt_deg);
  ElevationBand band{90.0, -90.0};
  for (int b = 0; b < o.beams; ++b) {
    const double e = beam_elevation_rad(o, b) / kDegToRad;
    band.min_deg = std::min(band.min_deg, -(90.0 - std::abs(90.0 + e - t)));
    band.max_deg = std::max(band.max_deg, 90.0 - std::abs(90.0 - e - t));
  }
  band.min_deg = std::clamp(band.min_deg, -90.0, 90.0);
  band.max_deg = std::clamp(band.max_deg, band.min_deg, 90.0);
  return band;
}

core::Vec3 beam_direction(const LidarOptions& o, int beam, double azimuth_rad) {
  if (beam < 0 || beam >= o.beams) {
    throw std::out_of_range("beam_direction: beam " + std::to_string(beam) + " outside [0, " +
                            std::to_string(o.beams) + ")");
  }
  const double el = beam_elevation_rad(o, beam);
  const core::Vec3 in_head(std::cos(el) * std::cos(azimuth_rad),
                           std::cos(el) * std::sin(azimuth_rad), std::sin(el));
  return Eigen::AngleAxisd(o.mount_tilt_deg * kDegToRad, core::Vec3::UnitX()) * in_head;
}

Scan simulate_scan(const RayCaster& world, const LidarOptions& options, const Pose& start,
                   const Pose& end, std::uint64_t seed, double start_time_s) {
  Scan scan;
  simulate_scan(world, options, start, end, seed, scan, start_time_s);
  return scan;
}

void simulate_scan(const RayCaster& world, const LidarOptions& o, const Pose& start,
                   const Pose& end, std::uint64_t seed, Scan& scan, double start_time_s) {
  if (const core::Status s = validate(o); !s.ok()) {
    throw std::invalid_argument("simulate_scan: " + s.error().message);
  }
  if (!start.position.allFinite() || !end.position.allFinite() || !std::isfinite(start.yaw_rad) ||
      !std::isfinite(end.yaw_rad)) {
    throw std::invalid_argument("simulate_scan: poses must be finite");
  }
  if (!std::isfinite(start_time_s)) {
    throw std::invalid_argument("simulate_scan: start time must be finite");
  }

  const auto beams = static_cast<std::size_t>(o.beams);
  const auto columns = static_cast<std::size_t>(o.azimuth_steps);
  const std::size_t rays = beams * columns;

  // Beam fan in the head frame (azimuth 0), and the fixed mount rotation.
  std::vector<core::Vec3> fan(beams);
  for (std::size_t b = 0; b < beams; ++b) {
    const double el = beam_elevation_rad(o, static_cast<int>(b));
    fan[b] = core::Vec3(std::cos(el), 0.0, std::sin(el));
  }
  const core::Mat3 tilt =
      Eigen::AngleAxisd(o.mount_tilt_deg * kDegToRad, core::Vec3::UnitX()).toRotationMatrix();

  scan.points.clear();
  scan.origins.clear();
  // Every beam may return; beyond a few million the vectors grow as needed.
  const std::size_t expected = std::min<std::size_t>(rays, std::size_t{1} << 22);
  scan.points.reserve(expected);
  scan.origins.reserve(expected);
  std::mt19937_64 rng(seed);
  NormalSampler normal;

  // Columns go to the caster a block at a time: the buffers stay small and
  // warm in cache instead of holding a whole scan's rays.
  constexpr std::size_t kBlockRays = 1024;
  const std::size_t block_columns = std::max<std::size_t>(1, kBlockRays / beams);
  std::vector<core::Vec3f> ray_origins(block_columns * beams);
  std::vector<core::Vec3f> ray_dirs(block_columns * beams);
  std::vector<float> range(block_columns * beams);
  std::vector<core::Vec3> column_origin(block_columns);
  const double start_az = o.start_azimuth_deg * kDegToRad;
  const auto max_range = static_cast<float>(o.max_range_m);
  for (std::size_t first = 0; first < columns; first += block_columns) {
    const std::size_t count = std::min(block_columns, columns - first);
    for (std::size_t c = 0; c < count; ++c) {
      const double fraction = static_cast<double>(first + c) / static_cast<double>(columns);
      const Pose pose = interpolate(start, end, fraction);
      const double azimuth = start_az + 2.0 * std::numbers::pi * fraction;
      const double mount = 2.0 * std::numbers::pi * o.mount_spin_rate_hz *
                           (start_time_s + fraction * scan_period_s(o));
      const core::Mat3 to_world = rot_z(pose.yaw_rad + mount) * tilt * rot_z(azimuth);
      column_origin[c] = pose.position;
      const core::Vec3f origin = pose.position.cast<float>();
      for (std::size_t b = 0; b < beams; ++b) {
        ray_origins[c * beams + b] = origin;
        ray_dirs[c * beams + b] = (to_world * fan[b]).cast<float>();  // unit: fan is unit
      }
    }
    const std::size_t n = count * beams;
    world.cast_batch(std::span(ray_origins).first(n), std::span(ray_dirs).first(n), max_range,
                     std::span(range).first(n));
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(range[i])) continue;
      double r = range[i];
      if (o.range_noise_sigma_m > 0.0) r += o.range_noise_sigma_m * normal(rng);
      if (r < o.min_range_m || r > o.max_range_m) continue;
      const core::Vec3& origin = column_origin[i / beams];
      scan.points.push_back((origin + r * ray_dirs[i].cast<double>()).cast<float>());
      scan.origins.push_back(ray_origins[i]);
    }
  }
}

}  // namespace sightline::sim
