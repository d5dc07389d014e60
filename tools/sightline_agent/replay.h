#pragma once

// The replay input of sightline-agent: a directory of scans as
// `sightline-sim trajectory` writes them (scan_NNNNNN.pcd through
// io::save_scan_pcd, and trajectory.csv with each scan's time and start
// pose). Without trajectory.csv the scans are taken in name order, 0.1 s
// apart, with the pose of their PCD VIEWPOINT header.

#include <filesystem>
#include <optional>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/io/point_cloud_io.h"

namespace sightline::tools {

struct ReplayScan {
  std::filesystem::path file;
  double time_s = 0.0;  ///< mission clock
  /// Sensor position and heading at the start of the turn; from the CSV, or
  /// filled from the file's VIEWPOINT when it is loaded.
  core::Vec3 start_position = core::Vec3::Zero();
  double start_yaw_rad = 0.0;
  bool pose_known = false;
};

/// The scans of `dir` in replay order. Errors: no scans, an unreadable or
/// malformed trajectory.csv (the message names the line), a listed file
/// that does not exist.
core::Result<std::vector<ReplayScan>> load_replay(const std::filesystem::path& dir);

/// A loop closure in the recording (`corrections.csv`, header
/// `after_scan,scan,x,y,z,yaw_rad`): once scan `after_scan` (0-based, in
/// replay order) is processed, the pose of scan `scan` (at most
/// `after_scan`) becomes sensor position (x, y, z) and heading yaw_rad.
/// Rows with the same after_scan are one closure, applied together.
struct ReplayCorrection {
  std::size_t after_scan = 0;
  std::size_t scan = 0;
  core::Vec3 position = core::Vec3::Zero();
  double yaw_rad = 0.0;
};

/// Rows corrections.csv may hold.
inline constexpr std::size_t kMaxReplayCorrections = 1'000'000;

/// `dir`/corrections.csv in row order, or none when it does not exist.
/// Errors (file and line named): unreadable, a malformed row or a number
/// that is not finite, `scan` after `after_scan`, `after_scan` beyond the
/// last of `scan_count` scans, more than kMaxReplayCorrections rows.
core::Result<std::vector<ReplayCorrection>> load_corrections(const std::filesystem::path& dir,
                                                             std::size_t scan_count);

/// Elevation band of the recording's LiDAR, degrees above the horizontal:
/// where its beams reached (sim::swept_elevation_band), for the range sphere.
struct SensorBand {
  double min_deg = -90.0;
  double max_deg = 90.0;
};

/// The band in `dir`/sensor.json ({"min_elevation_deg": .., "max_elevation_deg":
/// ..}, as `sightline-sim trajectory` writes it), or nullopt when the file
/// does not exist. Errors: unreadable, larger than 64 KiB, not JSON, a field
/// missing or not a number, or a band outside [-90, 90] or empty.
core::Result<std::optional<SensorBand>> load_sensor_band(const std::filesystem::path& dir);

/// The finite points of `cloud` and their sensor origins (the cloud's own,
/// or `fallback_origin` for a file without them).
void finite_points(const io::LoadedCloud& cloud, const core::Vec3& fallback_origin,
                   std::vector<core::Vec3f>& points, std::vector<core::Vec3f>& origins);

}  // namespace sightline::tools
