#pragma once

// Reading and writing point clouds and meshes: PCD (through PCL), PLY point
// clouds (through PCL), plain text with "x y z" per line (optionally bzip2
// compressed), and PLY meshes for inspection. Every failure is an error value
// that names the file and the problem; no partial output file is ever left.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::io {

enum class CloudFormat { kPcd, kPly, kText, kTextBz2 };

/// Format from the file name: .pcd, .ply, .bz2 (compressed text), anything
/// else (.xyz, .txt, .dat, .asc, ...) is text.
CloudFormat format_from_path(const std::filesystem::path& path);

struct LoadLimits {
  /// Largest accepted file on disk, bytes.
  std::uintmax_t max_file_bytes = std::uintmax_t{4} << 30;
  /// Largest accepted decompressed text, bytes.
  std::uintmax_t max_text_bytes = std::uintmax_t{4} << 30;
  /// Largest accepted number of points.
  std::size_t max_points = 50'000'000;
};

struct LoadedCloud {
  /// Points in file order, NaN/inf points included (organized PCD files use
  /// NaN for "no return"); callers decide what to do with them.
  std::vector<core::Vec3f> points;
  /// Sensor origin from a PCD VIEWPOINT header, when the file has one that is
  /// not the identity default.
  std::optional<core::Vec3> sensor_origin;
  /// Sensor heading (yaw about +z, radians) from the VIEWPOINT orientation,
  /// when a sensor origin is present.
  double sensor_yaw_rad = 0.0;
  /// Per-point sensor origins, from the PCD fields origin_x, origin_y,
  /// origin_z that save_scan_pcd() writes (a moving LiDAR); empty otherwise.
  std::vector<core::Vec3f> origins;
};

/// Loads a point cloud; the format comes from the file name.
core::Result<LoadedCloud> load_point_cloud(const std::filesystem::path& path,
                                           const LoadLimits& limits = {});

/// Parses text with one "x y z" per line; blank lines and lines starting with
/// '#' are skipped, extra columns after z are ignored. `source` names the
/// input in messages.
core::Result<std::vector<core::Vec3f>> parse_xyz_text(std::string_view text,
                                                      std::string_view source,
                                                      std::size_t max_points = 50'000'000);

/// Decompresses a whole bzip2 file (concatenated streams allowed).
core::Result<std::string> read_bz2_file(const std::filesystem::path& path,
                                        std::uintmax_t max_output_bytes);

/// Writes a binary PCD file with the sensor origin in its VIEWPOINT header.
core::Status save_pcd(const std::filesystem::path& path, const std::vector<core::Vec3f>& points,
                      const core::Vec3& sensor_origin);

/// Writes one LiDAR scan as a binary PCD file with fields x y z origin_x
/// origin_y origin_z (each point's sensor position when it was measured) and
/// the scan's start pose (position, yaw) in the VIEWPOINT header. Other PCD
/// tools read it as an ordinary cloud; load_point_cloud() returns the origins.
core::Status save_scan_pcd(const std::filesystem::path& path,
                           const std::vector<core::Vec3f>& points,
                           const std::vector<core::Vec3f>& origins,
                           const core::Vec3& sensor_position, double sensor_yaw_rad);

/// An RGB colour per vertex for mesh export.
struct Rgb {
  std::uint8_t r = 200, g = 200, b = 200;
};

/// Writes a binary little-endian PLY mesh; `colors` may be empty or one per vertex.
core::Status save_ply_mesh(const std::filesystem::path& path,
                           const std::vector<core::Vec3>& vertices,
                           const std::vector<core::Triangle>& triangles,
                           const std::vector<Rgb>& colors = {});

/// Writes `content` to `path` through a temporary file in the same directory
/// renamed into place, so readers never see a partial file.
core::Status write_file_atomically(const std::filesystem::path& path, std::string_view content);

/// Reads a whole file, refusing files larger than `max_bytes`.
core::Result<std::string> read_file(const std::filesystem::path& path, std::uintmax_t max_bytes);

}  // namespace sightline::io
