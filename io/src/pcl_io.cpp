// PCD and PLY point clouds through PCL; the only translation unit of io that
// includes PCL headers (they are slow to compile).
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <exception>
#include <mutex>
#include <string>

#include "sightline/io/point_cloud_io.h"

namespace sightline::io {

using core::ErrorCode;
using core::make_error;

namespace {

// PCL prints its own complaints to stderr; ours name the file and the problem.
void quiet_pcl() {
  static std::once_flag once;
  std::call_once(once, [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); });
}

bool has_field(const pcl::PCLPointCloud2& blob, const char* name) {
  for (const auto& f : blob.fields) {
    if (f.name == name) return true;
  }
  return false;
}

core::Result<std::vector<core::Vec3f>> xyz_from_blob(const pcl::PCLPointCloud2& blob,
                                                     const std::string& name) {
  if (!has_field(blob, "x") || !has_field(blob, "y") || !has_field(blob, "z")) {
    return make_error(ErrorCode::kParse, name + ": no x, y and z fields");
  }
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  std::vector<core::Vec3f> points;
  points.reserve(cloud.size());
  for (const auto& p : cloud.points) points.emplace_back(p.x, p.y, p.z);
  return points;
}

core::Result<LoadedCloud> load_pcd(const std::filesystem::path& path, const LoadLimits& limits) {
  const std::string name = path.string();
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, name + ": " + ec.message());
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  int data_type = 0;
  unsigned int data_idx = 0;
  if (reader.readHeader(name, header, origin, orientation, version, data_type, data_idx) < 0) {
    return make_error(ErrorCode::kParse, name + ": not a valid PCD file (bad header)");
  }
  const std::uint64_t count = std::uint64_t{header.width} * header.height;
  if (count > limits.max_points) {
    return make_error(ErrorCode::kLimitExceeded, name + ": " + std::to_string(count) +
                                                     " points exceed the limit of " +
                                                     std::to_string(limits.max_points));
  }
  // Binary bodies must fit in the file; PCL would otherwise allocate what the
  // header claims before noticing.
  if (data_type == 1 && count * header.point_step > file_bytes) {
    return make_error(ErrorCode::kParse, name + ": header declares " + std::to_string(count) +
                                             " points but the file is too short");
  }
  pcl::PCLPointCloud2 blob;
  if (reader.read(name, blob, origin, orientation, version) < 0) {
    return make_error(ErrorCode::kParse, name + ": cannot read PCD data (truncated or malformed)");
  }
  auto points = xyz_from_blob(blob, name);
  if (!points) return points.error();
  LoadedCloud out;
  out.points = std::move(*points);
  if (origin.head<3>().allFinite() && origin.head<3>().squaredNorm() > 0.0f) {
    out.sensor_origin = origin.head<3>().cast<double>();
  }
  return out;
}

core::Result<LoadedCloud> load_ply(const std::filesystem::path& path, const LoadLimits& limits) {
  const std::string name = path.string();
  pcl::PLYReader reader;
  pcl::PCLPointCloud2 blob;
  if (reader.read(name, blob) < 0) {
    return make_error(ErrorCode::kParse, name + ": not a readable PLY point cloud");
  }
  if (std::uint64_t{blob.width} * blob.height > limits.max_points) {
    return make_error(ErrorCode::kLimitExceeded, name + ": too many points");
  }
  auto points = xyz_from_blob(blob, name);
  if (!points) return points.error();
  LoadedCloud out;
  out.points = std::move(*points);
  return out;
}

}  // namespace

core::Result<LoadedCloud> load_point_cloud(const std::filesystem::path& path,
                                           const LoadLimits& limits) {
  quiet_pcl();
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return make_error(ErrorCode::kIo, name + ": no such file");
  }
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, name + ": " + ec.message());
  if (bytes > limits.max_file_bytes) {
    return make_error(ErrorCode::kLimitExceeded, name + ": file too large");
  }
  if (bytes == 0) return make_error(ErrorCode::kParse, name + ": empty file");
  try {
    switch (format_from_path(path)) {
      case CloudFormat::kPcd:
        return load_pcd(path, limits);
      case CloudFormat::kPly:
        return load_ply(path, limits);
      case CloudFormat::kText: {
        auto text = read_file(path, limits.max_text_bytes);
        if (!text) return text.error();
        auto points = parse_xyz_text(*text, name, limits.max_points);
        if (!points) return points.error();
        return LoadedCloud{std::move(*points), std::nullopt};
      }
      case CloudFormat::kTextBz2: {
        auto text = read_bz2_file(path, limits.max_text_bytes);
        if (!text) return text.error();
        auto points = parse_xyz_text(*text, name, limits.max_points);
        if (!points) return points.error();
        return LoadedCloud{std::move(*points), std::nullopt};
      }
    }
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::kLimitExceeded, name + ": out of memory while reading");
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kParse, name + ": " + e.what());
  }
  return make_error(ErrorCode::kParse, name + ": unknown format");
}

core::Status save_pcd(const std::filesystem::path& path, const std::vector<core::Vec3f>& points,
                      const core::Vec3& sensor_origin) {
  quiet_pcl();
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) cloud.emplace_back(p.x(), p.y(), p.z());
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  cloud.is_dense = false;
  cloud.sensor_origin_ =
      Eigen::Vector4f(static_cast<float>(sensor_origin.x()), static_cast<float>(sensor_origin.y()),
                      static_cast<float>(sensor_origin.z()), 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf::Identity();
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const std::filesystem::path tmp = dir / ("." + path.filename().string() + ".tmp");
  try {
    pcl::PCDWriter writer;
    if (writer.writeBinary(tmp.string(), cloud) < 0) {
      return make_error(ErrorCode::kIo, path.string() + ": cannot write PCD");
    }
  } catch (const std::exception& e) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return make_error(ErrorCode::kIo, path.string() + ": " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return make_error(ErrorCode::kIo, path.string() + ": " + ec.message());
  return core::Ok{};
}

}  // namespace sightline::io
