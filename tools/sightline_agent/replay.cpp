#include "replay.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace sightline::tools {
namespace fs = std::filesystem;

namespace {

core::Error bad(std::string message) {
  return core::Error{core::ErrorCode::kParse, std::move(message)};
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  return out;
}

bool parse_double(const std::string& text, double& out) {
  try {
    std::size_t used = 0;
    out = std::stod(text, &used);
    return used == text.size() && std::isfinite(out);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

core::Result<std::optional<SensorBand>> load_sensor_band(const fs::path& dir) {
  const fs::path file = dir / "sensor.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::optional<SensorBand>{};
  auto text = io::read_file(file, 64u << 10);
  if (!text) return text.error();
  const auto doc = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) return bad(file.string() + ": not a JSON object");
  SensorBand band;
  for (const auto& [key, field] :
       {std::pair{"min_elevation_deg", &band.min_deg}, {"max_elevation_deg", &band.max_deg}}) {
    const auto it = doc.find(key);
    if (it == doc.end() || !it->is_number()) {
      return bad(file.string() + ": " + key + " is missing or not a number");
    }
    *field = it->get<double>();
  }
  if (!(band.min_deg >= -90.0 && band.min_deg < band.max_deg && band.max_deg <= 90.0)) {
    return bad(file.string() + ": the elevation band must satisfy -90 <= min < max <= 90, got [" +
               std::to_string(band.min_deg) + ", " + std::to_string(band.max_deg) + "]");
  }
  return std::optional<SensorBand>{band};
}

core::Result<std::vector<ReplayScan>> load_replay(const fs::path& dir) {
  std::vector<ReplayScan> scans;
  const fs::path csv = dir / "trajectory.csv";
  std::error_code ec;
  if (fs::exists(csv, ec)) {
    std::ifstream in(csv);
    if (!in) return core::Error{core::ErrorCode::kIo, csv.string() + ": cannot open"};
    std::string line;
    std::size_t line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line_no == 1 || line.empty()) continue;  // header
      const auto cells = split_csv(line);
      ReplayScan s;
      double x = 0, y = 0, z = 0;
      if (cells.size() < 7 || !parse_double(cells[1], s.time_s) || !parse_double(cells[3], x) ||
          !parse_double(cells[4], y) || !parse_double(cells[5], z) ||
          !parse_double(cells[6], s.start_yaw_rad) || cells[2].find('/') != std::string::npos) {
        return bad(csv.string() + ":" + std::to_string(line_no) +
                   ": expected index,time_s,file,start_x,start_y,start_z,start_yaw,...");
      }
      s.file = dir / cells[2];
      s.start_position = {x, y, z};
      s.pose_known = true;
      if (!fs::is_regular_file(s.file, ec)) {
        return core::Error{core::ErrorCode::kIo, csv.string() + ":" + std::to_string(line_no) +
                                                     ": no such scan " + s.file.string()};
      }
      scans.push_back(std::move(s));
    }
  } else {
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (e.is_regular_file() && name.rfind("scan_", 0) == 0 && e.path().extension() == ".pcd") {
        scans.push_back(ReplayScan{e.path(), 0.0, core::Vec3::Zero(), 0.0, false});
      }
    }
    if (ec) return core::Error{core::ErrorCode::kIo, dir.string() + ": " + ec.message()};
    std::sort(scans.begin(), scans.end(),
              [](const ReplayScan& a, const ReplayScan& b) { return a.file < b.file; });
    for (std::size_t i = 0; i < scans.size(); ++i) scans[i].time_s = 0.1 * static_cast<double>(i);
  }
  if (scans.empty()) {
    return core::Error{core::ErrorCode::kIo, dir.string() + ": no scan_*.pcd files"};
  }
  return scans;
}

core::Result<std::vector<ReplayCorrection>> load_corrections(const fs::path& dir,
                                                             std::size_t scan_count) {
  std::vector<ReplayCorrection> out;
  const fs::path csv = dir / "corrections.csv";
  std::error_code ec;
  if (!fs::exists(csv, ec)) return out;
  std::ifstream in(csv);
  if (!in) return core::Error{core::ErrorCode::kIo, csv.string() + ": cannot open"};
  std::string line;
  std::size_t line_no = 0;
  auto index = [](const std::string& text, std::size_t& v) {
    if (text.empty() || text.size() > 12 ||
        text.find_first_not_of("0123456789") != std::string::npos)
      return false;
    v = std::stoull(text);
    return true;
  };
  constexpr const char* kHeader = "after_scan,scan,x,y,z,yaw_rad";
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();  // written on Windows
    const std::string where = csv.string() + ":" + std::to_string(line_no) + ": ";
    if (line_no == 1) {
      if (line != kHeader) return bad(where + "expected the header " + kHeader);
      continue;
    }
    if (line.empty()) continue;
    if (out.size() == kMaxReplayCorrections) {
      return core::Error{core::ErrorCode::kLimitExceeded,
                         where + "more than " + std::to_string(kMaxReplayCorrections) + " rows"};
    }
    const auto cells = split_csv(line);
    ReplayCorrection c;
    double x = 0, y = 0, z = 0;
    if (cells.size() != 6 || line.back() == ',' || !index(cells[0], c.after_scan) ||
        !index(cells[1], c.scan) || !parse_double(cells[2], x) || !parse_double(cells[3], y) ||
        !parse_double(cells[4], z) || !parse_double(cells[5], c.yaw_rad)) {
      return bad(where + "expected after_scan,scan,x,y,z,yaw_rad (indices, finite numbers)");
    }
    if (c.scan > c.after_scan) {
      return bad(where + "scan " + std::to_string(c.scan) + " is corrected after scan " +
                 std::to_string(c.after_scan) + ", before it was taken");
    }
    if (c.after_scan >= scan_count) {
      return bad(where + "after_scan " + std::to_string(c.after_scan) + " is beyond the last of " +
                 std::to_string(scan_count) + " scans");
    }
    c.position = {x, y, z};
    out.push_back(c);
  }
  return out;
}

void finite_points(const io::LoadedCloud& cloud, const core::Vec3& fallback_origin,
                   std::vector<core::Vec3f>& points, std::vector<core::Vec3f>& origins) {
  points.clear();
  origins.clear();
  const bool own = cloud.origins.size() == cloud.points.size();
  const core::Vec3f fallback = fallback_origin.cast<float>();
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const core::Vec3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const core::Vec3f& o = own ? cloud.origins[i] : fallback;
    if (!o.allFinite()) continue;
    points.push_back(p);
    origins.push_back(o);
  }
}

}  // namespace sightline::tools
