#include "sim_tool.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "sightline/io/point_cloud_io.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/mesh_io.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/reachability.h"
#include "sightline/sim/starts.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/world_registry.h"

namespace sightline::tools {

namespace {

namespace fs = std::filesystem;

int fail(const std::string& message) {
  std::fprintf(stderr, "sightline-sim: error: %s\n", message.c_str());
  return 1;
}

core::Result<std::vector<double>> parse_numbers(const std::string& text, char sep) {
  std::vector<double> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(sep, pos);
    if (end == std::string::npos) end = text.size();
    std::string_view tok(text.data() + pos, end - pos);
    while (!tok.empty() && tok.front() == ' ') tok.remove_prefix(1);
    while (!tok.empty() && tok.back() == ' ') tok.remove_suffix(1);
    if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
    double v = 0.0;
    auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || ec != std::errc() || ptr != tok.data() + tok.size() || !std::isfinite(v)) {
      return core::make_error(core::ErrorCode::kParse,
                              "malformed number '" + std::string(tok) + "' in '" + text + "'");
    }
    out.push_back(v);
    pos = end + 1;
  }
  return out;
}

bool is_mesh_file(const std::string& s) {
  const std::string ext = fs::path(s).extension().string();
  return ext == ".dae" || ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".DAE" ||
         ext == ".OBJ" || ext == ".PLY" || ext == ".STL" || fs::exists(s);
}

std::string describe(const sim::World& w) {
  std::ostringstream s;
  const core::Vec3 size = w.bounds.size();
  s << w.name << ": " << w.mesh.triangles.size() << " triangles, bounds [" << w.bounds.min.x()
    << ", " << w.bounds.min.y() << ", " << w.bounds.min.z() << "] to [" << w.bounds.max.x() << ", "
    << w.bounds.max.y() << ", " << w.bounds.max.z() << "] (" << size.x() << " x " << size.y()
    << " x " << size.z() << " m), " << w.ugv_starts.size() << " UGV starts, " << w.uav_starts.size()
    << " UAV starts, " << w.landmarks.size() << " landmarks";
  return s.str();
}

}  // namespace

core::Result<sim::Pose> parse_pose(const std::string& text) {
  auto v = parse_numbers(text, ',');
  if (!v) return v.error();
  if (v->size() != 3 && v->size() != 4) {
    return core::make_error(core::ErrorCode::kParse,
                            "expected X,Y,Z or X,Y,Z,YAW_DEG, got '" + text + "'");
  }
  sim::Pose p;
  p.position = core::Vec3((*v)[0], (*v)[1], (*v)[2]);
  if (v->size() == 4) p.yaw_rad = (*v)[3] * std::numbers::pi / 180.0;
  return p;
}

core::Result<std::vector<core::Vec3>> parse_waypoints(const std::string& text) {
  std::vector<core::Vec3> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find(';', pos);
    if (end == std::string::npos) end = text.size();
    auto v = parse_numbers(text.substr(pos, end - pos), ',');
    if (!v) return v.error();
    if (v->size() != 3) {
      return core::make_error(core::ErrorCode::kParse,
                              "waypoint '" + text.substr(pos, end - pos) + "' is not X,Y,Z");
    }
    out.emplace_back((*v)[0], (*v)[1], (*v)[2]);
    pos = end + 1;
  }
  if (out.size() < 2) {
    return core::make_error(core::ErrorCode::kParse, "need at least two waypoints X,Y,Z;X,Y,Z");
  }
  return out;
}

core::Result<sim::Bounds> parse_bounds(const std::string& text) {
  auto v = parse_numbers(text, ',');
  if (!v) return v.error();
  if (v->size() != 6) {
    return core::make_error(core::ErrorCode::kParse,
                            "expected XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX, got '" + text + "'");
  }
  sim::Bounds b{core::Vec3((*v)[0], (*v)[1], (*v)[2]), core::Vec3((*v)[3], (*v)[4], (*v)[5])};
  if (!(b.max.array() > b.min.array()).all()) {
    return core::make_error(core::ErrorCode::kParse, "bounds: every max must exceed its min");
  }
  return b;
}

core::Result<sim::World> resolve_world(const WorldArgs& a) {
  std::optional<sim::Bounds> bounds;
  if (!a.bounds.empty()) {
    auto b = parse_bounds(a.bounds);
    if (!b) return core::make_error(b.error().code, "--bounds: " + b.error().message);
    bounds = *b;
  }
  if (!(a.scale > 0.0) || !std::isfinite(a.scale)) {
    return core::make_error(core::ErrorCode::kInvalidArgument, "--scale must be positive");
  }
  if (!a.up.empty() && a.up != "x" && a.up != "y" && a.up != "z") {
    return core::make_error(core::ErrorCode::kInvalidArgument, "--up must be x, y or z");
  }
  if (is_mesh_file(a.world)) {
    sim::MeshLoadOptions o;
    if (!a.up.empty()) o.up_axis = a.up[0];
    o.scale = a.scale;
    o.bounds = bounds;
    return sim::load_world_mesh(a.world, o);
  }
  auto w = sim::make_named_world(a.world, a.seed);
  if (!w) return w.error();
  if (bounds) w->bounds = *bounds;
  return w;
}

core::Result<sim::LidarOptions> lidar_preset(const std::string& name) {
  sim::LidarOptions o;
  if (name == "vlp16") return o;
  if (name == "vlp16-rotating") {
    o.mount_tilt_deg = 45.0;
    o.mount_spin_rate_hz = 0.5;
    return o;
  }
  return core::make_error(core::ErrorCode::kInvalidArgument,
                          "unknown LiDAR '" + name + "' (expected vlp16 or vlp16-rotating)");
}

int run_world(const WorldArgs& args, const std::string& out, bool reachability, bool landmarks) {
  auto w = resolve_world(args);
  if (!w) return fail(w.error().message);
  if (!out.empty()) {
    if (auto st = sim::save_mesh(w->mesh, out); !st) return fail(st.error().message);
  }
  if (reachability) {
    auto caster = sim::RayCaster::create(w->mesh);
    if (!caster) return fail(caster.error().message);
    auto surface = sim::WalkableSurface::build(*caster, w->bounds, sim::UgvLimits{});
    if (!surface) return fail(surface.error().message);
    if (auto st = sim::place_default_starts(*w, *surface, *caster, 1, 1); !st) {
      return fail(st.error().message);
    }
    // 0.5 m voxels (the ground truth's), coarser only for very large worlds.
    double cell = 0.5;
    while (w->bounds.size().prod() / std::pow(cell, 3) > 6.0e7) cell *= 1.5;
    auto r = sim::analyse_reachability(*w, *caster, *surface, sim::UavLimits{}, cell);
    if (!r) return fail(r.error().message);
    std::printf(
        "reachable (%.2f m voxels): free %.0f m^3, UGV %.0f m^3, UAV %.0f m^3, team %.0f m^3\n",
        cell, r->free_m3, r->ugv_m3, r->uav_m3, r->team_m3);
  }
  std::printf("%s\n", describe(*w).c_str());
  if (landmarks) {
    for (const sim::Landmark& l : w->landmarks) {
      std::printf("landmark %s level %d #%d at %.2f, %.2f, %.2f\n", l.kind.c_str(), l.level,
                  l.index, l.position.x(), l.position.y(), l.position.z());
    }
    for (const sim::Pose& p : w->ugv_starts) {
      std::printf("ugv start at %.2f, %.2f, %.2f\n", p.position.x(), p.position.y(),
                  p.position.z());
    }
  }
  if (!out.empty()) std::printf("wrote %s\n", out.c_str());
  return 0;
}

int run_scan(const WorldArgs& args, const std::string& pose_text, const std::string& lidar,
             std::uint64_t seed, const std::string& out) {
  auto pose = parse_pose(pose_text);
  if (!pose) return fail("--pose: " + pose.error().message);
  auto lo = lidar_preset(lidar);
  if (!lo) return fail(lo.error().message);
  auto w = resolve_world(args);
  if (!w) return fail(w.error().message);
  auto caster = sim::RayCaster::create(w->mesh);
  if (!caster) return fail(caster.error().message);
  const sim::Scan scan = sim::simulate_scan(*caster, *lo, *pose, *pose, seed);
  if (auto st = io::save_scan_pcd(out, scan.points, scan.origins, pose->position, pose->yaw_rad);
      !st) {
    return fail(st.error().message);
  }
  std::printf("%s: %zu points from (%g, %g, %g) -> %s\n", w->name.c_str(), scan.points.size(),
              pose->position.x(), pose->position.y(), pose->position.z(), out.c_str());
  return 0;
}

int run_trajectory(const WorldArgs& args, const std::string& waypoints_text, double speed_mps,
                   const std::string& lidar, std::uint64_t seed, std::size_t max_scans,
                   const std::string& out_dir) {
  auto way = parse_waypoints(waypoints_text);
  if (!way) return fail("--waypoints: " + way.error().message);
  if (!(speed_mps > 0.0 && speed_mps <= 20.0)) return fail("--speed must be in (0, 20] m/s");
  auto lo = lidar_preset(lidar);
  if (!lo) return fail(lo.error().message);
  auto w = resolve_world(args);
  if (!w) return fail(w.error().message);
  auto caster = sim::RayCaster::create(w->mesh);
  if (!caster) return fail(caster.error().message);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fail(out_dir + ": " + ec.message());

  // Poses every LiDAR turn along the polyline at constant speed.
  const double period = sim::scan_period_s(*lo);
  const double step = speed_mps * period;
  std::vector<sim::Pose> poses;
  for (std::size_t i = 0; i + 1 < way->size(); ++i) {
    const core::Vec3 d = (*way)[i + 1] - (*way)[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const double yaw = std::atan2(d.y(), d.x());
    for (double s = 0.0; s < len; s += step) poses.push_back({(*way)[i] + d * (s / len), yaw});
  }
  poses.push_back({way->back(), poses.empty() ? 0.0 : poses.back().yaw_rad});

  std::string csv =
      "index,time_s,file,start_x,start_y,start_z,start_yaw,end_x,end_y,end_z,end_yaw,points\n";
  sim::Scan scan;
  std::size_t written = 0;
  for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
    if (max_scans != 0 && written >= max_scans) break;
    const double t = static_cast<double>(i) * period;
    sim::simulate_scan(*caster, *lo, poses[i], poses[i + 1], seed + i, scan, t);
    char name[32];
    std::snprintf(name, sizeof(name), "scan_%06zu.pcd", i);
    const fs::path file = fs::path(out_dir) / name;
    if (auto st =
            io::save_scan_pcd(file, scan.points, scan.origins, poses[i].position, poses[i].yaw_rad);
        !st) {
      return fail(st.error().message);
    }
    char row[512];
    std::snprintf(row, sizeof(row), "%zu,%.3f,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%zu\n", i,
                  t, name, poses[i].position.x(), poses[i].position.y(), poses[i].position.z(),
                  poses[i].yaw_rad, poses[i + 1].position.x(), poses[i + 1].position.y(),
                  poses[i + 1].position.z(), poses[i + 1].yaw_rad, scan.points.size());
    csv += row;
    ++written;
  }
  if (auto st = io::write_file_atomically(fs::path(out_dir) / "trajectory.csv", csv); !st) {
    return fail(st.error().message);
  }
  // What the sensor could see, for a replay's range sphere (sightline-agent).
  const sim::ElevationBand band = sim::swept_elevation_band(*lo);
  char sensor[256];
  std::snprintf(sensor, sizeof(sensor),
                "{\"lidar\": \"%s\", \"min_elevation_deg\": %.6f, \"max_elevation_deg\": %.6f}\n",
                lidar.c_str(), band.min_deg, band.max_deg);
  if (auto st = io::write_file_atomically(fs::path(out_dir) / "sensor.json", sensor); !st) {
    return fail(st.error().message);
  }
  std::printf("%s: %zu scans along %zu waypoints -> %s\n", w->name.c_str(), written, way->size(),
              out_dir.c_str());
  return 0;
}

}  // namespace sightline::tools
