#include "frontiers_tool.h"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "sightline/core/voxel_cache.h"
#include "sightline/io/point_cloud_io.h"

namespace sightline::tools {

namespace {

using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Rounded to micrometres: keeps files small, loses nothing a LiDAR resolves.
double round6(double v) { return std::round(v * 1e6) / 1e6; }

Json vec_json(const core::Vec3& v) {
  return Json::array({round6(v.x()), round6(v.y()), round6(v.z())});
}

Json mat_json(const core::Mat3& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) {
    rows.push_back(Json::array({round6(m(r, 0)), round6(m(r, 1)), round6(m(r, 2))}));
  }
  return rows;
}

Json triangles_json(const std::vector<core::Triangle>& tris) {
  Json out = Json::array();
  for (const auto& t : tris) out.push_back(Json::array({t[0], t[1], t[2]}));
  return out;
}

const char* kind_name(core::PointKind k) {
  switch (k) {
    case core::PointKind::kVoxelMean:
      return "voxel";
    case core::PointKind::kSubsample:
      return "subsample";
    case core::PointKind::kSphere:
      return "sphere";
    case core::PointKind::kSplit:
      return "split";
  }
  return "unknown";
}

// Times the pipeline's stages with the tool's clock (core has none).
class StageTimer : public core::StageObserver {
 public:
  explicit StageTimer(std::map<std::string, double>& timings) : timings_(timings) {}
  void stage_done(core::PipelineStage stage) override {
    timings_[core::to_string(stage)] = ms_since(last_);
    last_ = Clock::now();
  }
  void restart() { last_ = Clock::now(); }

 private:
  std::map<std::string, double>& timings_;
  Clock::time_point last_ = Clock::now();
};

int fail(const std::string& message) {
  std::fprintf(stderr, "sightline-frontiers: error: %s\n", message.c_str());
  return 1;
}

core::Status write_outputs(const FrontiersToolArgs& args, const Json& doc,
                           const std::vector<core::Vec3>& vertices,
                           const std::vector<core::Triangle>& triangles,
                           const std::vector<io::Rgb>& colors) {
  if (!args.mesh_path.empty()) {
    if (auto st = io::save_ply_mesh(args.mesh_path, vertices, triangles, colors); !st) return st;
  }
  if (!args.json_path.empty()) {
    const std::string text = doc.dump(1) + "\n";
    if (args.json_path == "-") {
      std::fwrite(text.data(), 1, text.size(), stdout);
      std::fflush(stdout);
    } else if (auto st = io::write_file_atomically(args.json_path, text); !st) {
      return st;
    }
  }
  return core::Ok{};
}

Json timing_json(const std::map<std::string, double>& t) {
  Json j = Json::object();
  double total = 0.0;
  for (const auto& [k, v] : t) {
    j[k] = std::round(v * 1000.0) / 1000.0;
    total += v;
  }
  j["total"] = std::round(total * 1000.0) / 1000.0;
  return j;
}

int run_visibility_only(const FrontiersToolArgs& args, const io::LoadedCloud& cloud,
                        std::map<std::string, double>& timings) {
  std::vector<core::Vec3> points;
  points.reserve(cloud.points.size());
  for (const auto& p : cloud.points) points.push_back(p.cast<double>());
  const auto t0 = Clock::now();
  auto vis = core::compute_visibility(points, args.viewpoint, args.options.visibility);
  timings["visibility"] = ms_since(t0);
  if (!vis) return fail(args.cloud_path + ": " + vis.error().message);

  // Mesh vertices are the visible points, in the order of `visible`.
  std::vector<std::int32_t> remap(points.size(), -1);
  std::vector<core::Vec3> vertices;
  vertices.reserve(vis->visible.size());
  for (const std::int32_t i : vis->visible) {
    remap[i] = static_cast<std::int32_t>(vertices.size());
    vertices.push_back(points[i]);
  }
  std::vector<core::Triangle> triangles;
  triangles.reserve(vis->triangles.size());
  for (const auto& t : vis->triangles) triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});

  Json doc;
  doc["viewpoint"] = vec_json(args.viewpoint);
  doc["input_points"] = points.size();
  doc["kernel"] = core::to_string(args.options.visibility.kernel);
  doc["qhull_options"] = vis->qhull_options_used;
  doc["visible"] = vis->visible;
  Json verts = Json::array();
  for (const auto& v : vertices) verts.push_back(vec_json(v));
  doc["mesh"] = {{"vertices", std::move(verts)},
                 {"triangles", triangles_json(triangles)},
                 {"input_index", vis->visible}};
  doc["frontiers"] = Json::array();
  doc["timing_ms"] = timing_json(timings);
  if (auto st = write_outputs(args, doc, vertices, triangles, {}); !st) {
    return fail(st.error().message);
  }
  if (args.json_path != "-") {
    std::printf("%s: %zu points, %zu visible, %zu triangles (%.2f ms visibility)\n",
                args.cloud_path.c_str(), points.size(), vis->visible.size(), triangles.size(),
                timings["visibility"]);
  }
  return 0;
}

int run_full(const FrontiersToolArgs& args, const io::LoadedCloud& cloud,
             std::map<std::string, double>& timings) {
  const core::FrontierPipelineOptions& o = args.options;
  core::VoxelCache cache(o.voxel_cache);
  auto t0 = Clock::now();
  const core::InsertCounts inserted = cache.insert(cloud.points, args.viewpoint.cast<float>());
  timings["insert"] = ms_since(t0);

  StageTimer timer(timings);
  timer.restart();
  auto result = core::compute_viewpoint_frontiers(cache, args.viewpoint, o, 0.0, 1, &timer);
  if (!result) return fail(args.cloud_path + ": " + result.error().message);
  const core::ViewpointFrontiers& vf = *result;

  // Input points are visible when the voxel they fell into has a visible point.
  std::unordered_set<core::VoxelKey> visible_voxels;
  for (std::size_t v = 0; v < vf.visible_points; ++v) {
    const core::PointKind k = vf.mesh.kinds[v];
    if (k == core::PointKind::kVoxelMean || k == core::PointKind::kSubsample) {
      visible_voxels.insert(vf.point_set.voxels[vf.mesh.source[v]]);
    }
  }
  std::vector<std::int64_t> visible_inputs;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const core::VoxelKey key = cache.key_of(cloud.points[i].cast<double>());
    if (key != core::VoxelCache::kNoVoxel && visible_voxels.contains(key)) {
      visible_inputs.push_back(static_cast<std::int64_t>(i));
    }
  }

  Json doc;
  doc["viewpoint"] = vec_json(args.viewpoint);
  doc["input_points"] = cloud.points.size();
  doc["kernel"] = core::to_string(o.visibility.kernel);
  doc["qhull_options"] = vf.qhull_options_used;
  doc["visible"] = visible_inputs;
  Json verts = Json::array();
  Json kinds = Json::array();
  Json frontier_flags = Json::array();
  std::vector<io::Rgb> colors;
  colors.reserve(vf.mesh.vertex_count());
  for (std::size_t v = 0; v < vf.mesh.vertex_count(); ++v) {
    verts.push_back(vec_json(vf.mesh.vertices[v]));
    kinds.push_back(kind_name(vf.mesh.kinds[v]));
    frontier_flags.push_back(vf.mesh.is_frontier[v] != 0);
    colors.push_back(vf.mesh.is_frontier[v] ? io::Rgb{255, 0, 255} : io::Rgb{200, 200, 200});
  }
  doc["mesh"] = {{"vertices", std::move(verts)},
                 {"triangles", triangles_json(vf.mesh.triangles)},
                 {"kind", std::move(kinds)},
                 {"frontier", std::move(frontier_flags)}};
  Json frontiers = Json::array();
  for (const core::Frontier& f : vf.frontiers) {
    Json fv = Json::array();
    for (const auto& p : f.vertices) fv.push_back(vec_json(p));
    frontiers.push_back({{"uid", f.uid},
                         {"area_m2", round6(f.area_m2)},
                         {"mean", vec_json(f.gaussian.mean)},
                         {"covariance", mat_json(f.gaussian.covariance)},
                         {"vertices", std::move(fv)},
                         {"triangles", triangles_json(f.triangles)},
                         {"frontier_points", f.frontier_points}});
  }
  doc["frontiers"] = std::move(frontiers);
  doc["counts"] = {{"inserted_points", inserted.inserted},
                   {"rejected_non_finite", inserted.rejected_non_finite},
                   {"rejected_at_viewpoint", inserted.rejected_at_origin},
                   {"voxels", cache.voxel_count()},
                   {"voxels_in_range", vf.point_set_counts.voxels_in_range},
                   {"back_facing_excluded", vf.point_set_counts.back_facing_excluded},
                   {"subsampled_voxels", vf.point_set_counts.subsampled_voxels},
                   {"sphere_points", vf.point_set_counts.sphere_points},
                   {"point_set", vf.point_set.size()},
                   {"visible_points", vf.visible_points},
                   {"long_edges_split", vf.discontinuity_counts.long_edges},
                   {"frontier_points", vf.mesh.frontier_point_count()},
                   {"frontier_triangles", vf.segmentation_counts.frontier_triangles},
                   {"discarded_small", vf.segmentation_counts.discarded_small}};
  doc["timing_ms"] = timing_json(timings);
  if (auto st = write_outputs(args, doc, vf.mesh.vertices, vf.mesh.triangles, colors); !st) {
    return fail(st.error().message);
  }
  if (args.json_path != "-") {
    std::printf(
        "%s: %zu points -> %zu voxels in range, %zu in P, %zu visible, %zu triangles, "
        "%zu frontiers (%.2f ms pipeline)\n",
        args.cloud_path.c_str(), cloud.points.size(), vf.point_set_counts.voxels_in_range,
        vf.point_set.size(), vf.visible_points, vf.mesh.triangles.size(), vf.frontiers.size(),
        timings["point_set"] + timings["visibility"] + timings["discontinuity"] +
            timings["segmentation"] + timings["gather"]);
  }
  return 0;
}

}  // namespace

core::Result<core::Vec3> parse_vec3(const std::string& text) {
  core::Vec3 v;
  std::size_t pos = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t end = k < 2 ? text.find(',', pos) : text.size();
    if (end == std::string::npos) {
      return core::make_error(core::ErrorCode::kParse,
                              "expected X,Y,Z (three comma-separated numbers), got '" + text + "'");
    }
    std::string_view tok(text.data() + pos, end - pos);
    while (!tok.empty() && tok.front() == ' ') tok.remove_prefix(1);
    while (!tok.empty() && tok.back() == ' ') tok.remove_suffix(1);
    if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
    double value = 0.0;
    auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), value);
    if (tok.empty() || ec != std::errc() || ptr != tok.data() + tok.size() ||
        !std::isfinite(value)) {
      return core::make_error(core::ErrorCode::kParse,
                              "malformed number '" + std::string(tok) + "' in '" + text + "'");
    }
    v[k] = value;
    pos = end + 1;
  }
  return v;
}

int run_frontiers_tool(const FrontiersToolArgs& args) {
  if (auto st = core::validate(args.options); !st) return fail(st.error().message);
  std::map<std::string, double> timings;
  const auto t0 = Clock::now();
  auto cloud = io::load_point_cloud(args.cloud_path);
  timings["load"] = ms_since(t0);
  if (!cloud) return fail(cloud.error().message);
  if (cloud->points.empty()) return fail(args.cloud_path + ": the cloud has no points");
  return args.visibility_only ? run_visibility_only(args, *cloud, timings)
                              : run_full(args, *cloud, timings);
}

}  // namespace sightline::tools
