#pragma once

// A spinning multi-beam LiDAR (Velodyne VLP-16 by default, the sensor of the
// paper's UGVs, section V), simulated by ray casting against a world mesh.
//
// Sensor frame: x forward, y left, z up, at Pose::position with heading
// Pose::yaw_rad. The beams form a fan of fixed elevations in the sensor's x-z
// plane; the head turns the fan once per scan counter-clockwise about the
// sensor's z axis, firing azimuth_steps columns. A mount tilt rotates the whole
// head (spin axis included) about the sensor x axis.

#include <cstdint>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/pose.h"
#include "sightline/sim/ray_caster.h"

namespace sightline::sim {

/// Parameters of the simulated LiDAR. Defaults: Velodyne VLP-16.
struct LidarOptions {
  /// Number of beams (rows of the fan), evenly spaced in elevation. Range [1, 1024].
  int beams = 16;
  /// Elevation of the lowest beam, degrees above the sensor's x-y plane. Range [-90, 90].
  double min_elevation_deg = -15.0;
  /// Elevation of the highest beam, degrees. Range [min_elevation_deg, 90];
  /// must exceed min_elevation_deg when beams > 1.
  double max_elevation_deg = 15.0;
  /// Columns fired per 360-degree turn (0.2 degree resolution). Range [1, 1e6].
  int azimuth_steps = 1800;
  /// Turns per second, Hz; one scan is one turn, lasting 1 / rate_hz seconds.
  /// Range (0, 1000].
  double rate_hz = 10.0;
  /// Longest range reported, metres. Range (min_range_m, 1e4].
  double max_range_m = 100.0;
  /// Shortest range reported, metres; a surface nearer than this blocks the beam
  /// and gives no return. Range [0, max_range_m).
  double min_range_m = 0.3;
  /// Standard deviation of the Gaussian noise added to each range, metres.
  /// Range [0, 10].
  double range_noise_sigma_m = 0.01;
  /// Tilt of the head about the sensor x axis, degrees; positive turns the
  /// head's top towards -y (right hand about +x). Range [-90, 90].
  double mount_tilt_deg = 0.0;
  /// Azimuth of the first column, degrees counter-clockwise from the sensor's
  /// x axis. A caller can advance it scan by scan to model a mount that spins
  /// about the vertical (as on the paper's UAV). Finite.
  double start_azimuth_deg = 0.0;
  /// Rotation rate of the whole mount about the platform's vertical axis, Hz
  /// (turns per second; positive counter-clockwise). With a tilted head this
  /// sweeps the beam fan over nearly the whole sphere, like the rotating
  /// Velodyne mounts of the paper's platforms: e.g. mount_tilt_deg 45 and
  /// 0.5 Hz cover it in one mount turn (2 s). 0 = a fixed mount. Range [-100, 100].
  double mount_spin_rate_hz = 0.0;
};

/// Checks every field against its documented range; the message names the field.
core::Status validate(const LidarOptions& options);

/// Elevation band, degrees above the platform's horizontal plane, that the
/// beams reach as the head turns: the lowest and highest elevation any beam
/// fires at. A beam at elevation e in the head frame, with the head tilted by
/// t, sweeps elevations from -(90 - |90 + e - |t||) to 90 - |90 - e - |t||; the
/// fan's beams are at most a few degrees apart, so the union over beams is one
/// interval. A level VLP-16 gives [-15, 15], the 45-degree rotating mount
/// [-60, 60]: it never looks within 30 degrees of straight up or down.
/// With a spinning mount (or no tilt) the band is covered at every azimuth;
/// a tilted head on a fixed mount sweeps a slanted band, of which this is the
/// envelope. The frontier pipeline samples its range sphere only in this band
/// (paper III-A.1: frontier points are maximum-range points in the directions
/// the sensor sees); a sphere that also covers the blind cones finds
/// "frontiers" there that no scan can ever remove.
struct ElevationBand {
  double min_deg = -90.0;
  double max_deg = 90.0;
};
ElevationBand swept_elevation_band(const LidarOptions& options);

/// Duration of one scan (one turn), seconds.
inline double scan_period_s(const LidarOptions& options) { return 1.0 / options.rate_hz; }

/// One scan: world-frame points, each with the world-frame sensor position at
/// the time its beam fired (points.size() == origins.size()). Points come in
/// firing order: column by column, lowest beam first within a column.
struct Scan {
  std::vector<core::Vec3f> points;
  std::vector<core::Vec3f> origins;
};

/// Simulates one full turn of the head while the sensor moves from `start` to
/// `end` (a moving platform: column k of N fires at interpolate(start, end,
/// k / N)). Each beam returns the first surface of `world` along it, moved
/// along the beam by Gaussian noise of range_noise_sigma_m; beams with no
/// surface within max_range_m, or whose noisy range falls outside
/// [min_range_m, max_range_m], give no point. The noise comes from a
/// std::mt19937_64 seeded with `seed`: the same inputs give the same scan, bit
/// for bit. Single-threaded.
/// Throws std::invalid_argument if `options` fail validate() or a pose is not
/// finite (callers that take options from outside validate them first).
/// `start_time_s` is the time the turn starts, for the mount spin angle.
Scan simulate_scan(const RayCaster& world, const LidarOptions& options, const Pose& start,
                   const Pose& end, std::uint64_t seed, double start_time_s = 0.0);

/// The same, writing into `out` (cleared first) so that a loop over scans
/// reuses its memory (much faster than faulting in a fresh Scan every turn).
void simulate_scan(const RayCaster& world, const LidarOptions& options, const Pose& start,
                   const Pose& end, std::uint64_t seed, Scan& out, double start_time_s = 0.0);

/// Unit direction in the sensor frame of beam `beam` (0 = lowest) in the column
/// fired at azimuth `azimuth_rad` (measured like start_azimuth_deg), mount
/// tilt included. Throws std::out_of_range for a beam outside [0, beams).
core::Vec3 beam_direction(const LidarOptions& options, int beam, double azimuth_rad);

}  // namespace sightline::sim
