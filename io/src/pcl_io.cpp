// PCD and PLY point clouds through PCL; the only translation unit of io that
// includes PCL headers (they are slow to compile).
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <mutex>
#include <sstream>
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

// PCL's reader trusts the header (it crashes on some malformed files), so
// the header is checked here first: every required line, sizes that agree
// with each other, and a body that fits in the file.
core::Status check_pcd_header(const std::string& bytes, std::uintmax_t file_size,
                              const std::string& name) {
  auto bad = [&](const std::string& what) {
    return make_error(ErrorCode::kParse, name + ": not a valid PCD file: " + what);
  };
  std::istringstream in(bytes);
  std::string line;
  std::vector<std::string> fields;
  std::vector<long long> sizes, counts;
  std::vector<char> types;
  long long width = -1, height = -1, points = -1;
  std::string data;
  std::size_t header_end = 0;
  int lines = 0;
  while (std::getline(in, line)) {
    header_end += line.size() + 1;
    if (++lines > 64) return bad("header too long or no DATA line");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    auto read_ints = [&](std::vector<long long>& out) {
      long long v;
      while (ls >> v) out.push_back(v);
      return !ls.bad() && (ls.eof() || ls.fail());
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      std::string f;
      while (ls >> f) fields.push_back(f);
    } else if (key == "SIZE") {
      read_ints(sizes);
    } else if (key == "COUNT") {
      read_ints(counts);
    } else if (key == "TYPE") {
      std::string t;
      while (ls >> t) types.push_back(t.size() == 1 ? t[0] : '?');
    } else if (key == "WIDTH") {
      ls >> width;
    } else if (key == "HEIGHT") {
      ls >> height;
    } else if (key == "POINTS") {
      ls >> points;
    } else if (key == "DATA") {
      ls >> data;
      break;
    } else {
      return bad("unknown header line '" + line.substr(0, 40) + "'");
    }
  }
  if (data.empty()) return bad("no DATA line");
  if (data != "ascii" && data != "binary" && data != "binary_compressed") {
    return bad("unknown DATA type '" + data + "'");
  }
  if (fields.empty()) return bad("no FIELDS");
  if (sizes.size() != fields.size() || types.size() != fields.size()) {
    return bad("FIELDS, SIZE and TYPE disagree in length");
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) return bad("COUNT disagrees with FIELDS");
  long long point_step = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8) return bad("bad SIZE");
    if (types[i] != 'F' && types[i] != 'I' && types[i] != 'U') return bad("bad TYPE");
    if (counts[i] < 1 || counts[i] > 1024) return bad("bad COUNT");
    point_step += sizes[i] * counts[i];
  }
  if (width < 0 || height < 1 || width > (1LL << 32) || height > (1LL << 32)) {
    return bad("bad WIDTH or HEIGHT");
  }
  if (points >= 0 && points != width * height) return bad("POINTS is not WIDTH x HEIGHT");
  const long long n = width * height;
  if (header_end > bytes.size()) return bad("header not terminated");
  const long long body = static_cast<long long>(file_size) - static_cast<long long>(header_end);
  if (data == "binary" && n * point_step > body) {
    return bad("header declares " + std::to_string(n) + " points but the file is too short");
  }
  if (data == "binary_compressed") {
    if (body < 8 || header_end + 8 > bytes.size()) return bad("compressed body too short");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, bytes.data() + header_end, 4);
    std::memcpy(&uncompressed, bytes.data() + header_end + 4, 4);
    if (compressed > static_cast<unsigned long long>(body - 8)) {
      return bad("compressed size exceeds the file");
    }
    if (static_cast<long long>(uncompressed) != n * point_step) {
      return bad("uncompressed size does not match the declared points");
    }
  }
  return core::Ok{};
}

// The origin_x/y/z float fields of a scan written by save_scan_pcd().
core::Result<std::vector<core::Vec3f>> origins_from_blob(const pcl::PCLPointCloud2& blob,
                                                         const std::string& name) {
  std::uint32_t offset[3] = {0, 0, 0};
  const char* names[3] = {"origin_x", "origin_y", "origin_z"};
  for (int k = 0; k < 3; ++k) {
    for (const auto& f : blob.fields) {
      if (f.name != names[k]) continue;
      if (f.datatype != pcl::PCLPointField::FLOAT32 || f.count != 1 ||
          f.offset + 4 > blob.point_step) {
        return make_error(ErrorCode::kParse, name + ": field " + names[k] + " is not one float");
      }
      offset[k] = f.offset;
    }
  }
  const std::size_t n = std::size_t{blob.width} * blob.height;
  if (blob.data.size() < n * blob.point_step) {
    return make_error(ErrorCode::kParse, name + ": point data shorter than declared");
  }
  std::vector<core::Vec3f> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = blob.data.data() + i * blob.point_step;
    for (int k = 0; k < 3; ++k) std::memcpy(&out[i][k], p + offset[k], 4);
  }
  return out;
}

core::Result<LoadedCloud> load_pcd(const std::filesystem::path& path, const LoadLimits& limits) {
  const std::string name = path.string();
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) return make_error(ErrorCode::kIo, name + ": " + ec.message());
  {
    std::ifstream in(path, std::ios::binary);
    std::string head(static_cast<std::size_t>(std::min<std::uintmax_t>(file_bytes, 1 << 16)), '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    if (!in) return make_error(ErrorCode::kIo, name + ": cannot read");
    if (auto st = check_pcd_header(head, file_bytes, name); !st) return st.error();
  }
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
  const bool identity = orientation.isApprox(Eigen::Quaternionf::Identity());
  if (origin.head<3>().allFinite() && (origin.head<3>().squaredNorm() > 0.0f || !identity)) {
    out.sensor_origin = origin.head<3>().cast<double>();
    const Eigen::Vector3f fwd = orientation.normalized() * Eigen::Vector3f::UnitX();
    out.sensor_yaw_rad = std::atan2(static_cast<double>(fwd.y()), static_cast<double>(fwd.x()));
  }
  if (has_field(blob, "origin_x") && has_field(blob, "origin_y") && has_field(blob, "origin_z")) {
    auto origins = origins_from_blob(blob, name);
    if (!origins) return origins.error();
    out.origins = std::move(*origins);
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

// Writes through `write(temporary path)` (PCL's writer: < 0 on failure) to a
// temporary file beside `path`, renamed into place: never a partial file.
template <typename Write>
core::Status write_pcd_atomically(const std::filesystem::path& path, Write&& write) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const std::filesystem::path tmp = dir / ("." + path.filename().string() + ".tmp");
  std::error_code ignored;
  try {
    if (write(tmp.string()) < 0) {
      std::filesystem::remove(tmp, ignored);
      return make_error(ErrorCode::kIo, path.string() + ": cannot write PCD");
    }
  } catch (const std::exception& e) {
    std::filesystem::remove(tmp, ignored);
    return make_error(ErrorCode::kIo, path.string() + ": " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ignored);
    return make_error(ErrorCode::kIo, path.string() + ": " + ec.message());
  }
  return core::Ok{};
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
        LoadedCloud out;
        out.points = std::move(*points);
        return out;
      }
      case CloudFormat::kTextBz2: {
        auto text = read_bz2_file(path, limits.max_text_bytes);
        if (!text) return text.error();
        auto points = parse_xyz_text(*text, name, limits.max_points);
        if (!points) return points.error();
        LoadedCloud out;
        out.points = std::move(*points);
        return out;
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
  return write_pcd_atomically(
      path, [&](const std::string& tmp) { return pcl::PCDWriter().writeBinary(tmp, cloud); });
}

core::Status save_scan_pcd(const std::filesystem::path& path,
                           const std::vector<core::Vec3f>& points,
                           const std::vector<core::Vec3f>& origins,
                           const core::Vec3& sensor_position, double sensor_yaw_rad) {
  quiet_pcl();
  if (points.size() != origins.size()) {
    return make_error(ErrorCode::kInvalidArgument, "save_scan_pcd: one origin per point needed");
  }
  if (!sensor_position.allFinite() || !std::isfinite(sensor_yaw_rad)) {
    return make_error(ErrorCode::kNonFinite, "save_scan_pcd: sensor pose is not finite");
  }
  pcl::PCLPointCloud2 blob;
  blob.width = static_cast<std::uint32_t>(points.size());
  blob.height = 1;
  blob.is_dense = false;
  const char* names[6] = {"x", "y", "z", "origin_x", "origin_y", "origin_z"};
  for (std::uint32_t k = 0; k < 6; ++k) {
    pcl::PCLPointField f;
    f.name = names[k];
    f.offset = 4 * k;
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    blob.fields.push_back(f);
  }
  blob.point_step = 24;
  blob.row_step = blob.point_step * blob.width;
  blob.data.resize(std::size_t{blob.row_step});
  for (std::size_t i = 0; i < points.size(); ++i) {
    float v[6] = {points[i].x(),  points[i].y(),  points[i].z(),
                  origins[i].x(), origins[i].y(), origins[i].z()};
    std::memcpy(blob.data.data() + i * 24, v, sizeof(v));
  }
  const Eigen::Vector4f origin(static_cast<float>(sensor_position.x()),
                               static_cast<float>(sensor_position.y()),
                               static_cast<float>(sensor_position.z()), 0.0f);
  const Eigen::Quaternionf orientation(
      Eigen::AngleAxisf(static_cast<float>(sensor_yaw_rad), Eigen::Vector3f::UnitZ()));
  return write_pcd_atomically(path, [&](const std::string& tmp) {
    return pcl::PCDWriter().writeBinary(tmp, blob, origin, orientation);
  });
}

}  // namespace sightline::io
