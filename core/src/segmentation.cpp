#include "sightline/core/segmentation.h"

#include <algorithm>
#include <string>

namespace sightline::core {

Status validate(const SegmentationOptions& o) {
  if (!(o.diameter_limit_m >= 0.1 && o.diameter_limit_m <= 1000.0)) {
    return make_error(ErrorCode::kInvalidArgument, "diameter_limit_m must be in [0.1, 1000], got " +
                                                       std::to_string(o.diameter_limit_m));
  }
  if (!(o.min_area_m2 >= 0.0 && o.min_area_m2 <= 1e6)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "min_area_m2 must be in [0, 1e6], got " + std::to_string(o.min_area_m2));
  }
  return Ok{};
}

std::vector<Frontier> segment_frontiers(const FrontierMesh& mesh, const SegmentationOptions& o,
                                        std::uint64_t first_uid, SegmentationCounts* counts_out) {
  SegmentationCounts counts;
  const auto& V = mesh.vertices;
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size();
  const std::size_t nv = V.size();

  // U: triangles with a frontier vertex.
  std::vector<std::uint8_t> open(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& tri = T[t];
    if (mesh.is_frontier[tri[0]] || mesh.is_frontier[tri[1]] || mesh.is_frontier[tri[2]]) {
      open[t] = 1;
      ++counts.frontier_triangles;
    }
  }
  // Vertex -> frontier triangles (CSR).
  std::vector<std::int32_t> start(nv + 1, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    if (!open[t]) continue;
    for (const std::int32_t v : T[t]) ++start[v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::int32_t> incident(static_cast<std::size_t>(start[nv]));
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < nt; ++t) {
      if (!open[t]) continue;
      for (const std::int32_t v : T[t]) incident[fill[v]++] = static_cast<std::int32_t>(t);
    }
  }
  auto centroid = [&](std::size_t t) { return (V[T[t][0]] + V[T[t][1]] + V[T[t][2]]) / 3.0; };
  auto shares_edge = [&](const Triangle& a, const Triangle& b) {
    int shared = 0;
    for (const std::int32_t x : a) {
      if (x == b[0] || x == b[1] || x == b[2]) ++shared;
    }
    return shared >= 2;
  };

  const double limit2 = o.diameter_limit_m * o.diameter_limit_m;
  std::vector<Frontier> frontiers;
  std::vector<std::int32_t> group;
  std::vector<std::int32_t> queue;
  std::vector<std::int32_t> local(nv, -1);
  std::uint64_t uid = first_uid;
  for (std::size_t anchor = 0; anchor < nt; ++anchor) {
    if (!open[anchor]) continue;
    ++counts.groups;
    const Vec3 anchor_centroid = centroid(anchor);
    group.clear();
    queue.clear();
    open[anchor] = 0;
    queue.push_back(static_cast<std::int32_t>(anchor));
    while (!queue.empty()) {
      const std::int32_t r = queue.back();
      queue.pop_back();
      group.push_back(r);
      for (const std::int32_t v : T[r]) {
        for (std::int32_t k = start[v]; k < start[v + 1]; ++k) {
          const std::int32_t x = incident[k];
          if (!open[x]) continue;
          if (!o.grow_through_shared_vertex && !shares_edge(T[x], T[r])) continue;
          if ((centroid(x) - anchor_centroid).squaredNorm() > limit2) continue;
          open[x] = 0;
          queue.push_back(x);
        }
      }
    }
    double area = 0.0;
    for (const std::int32_t t : group) area += triangle_area(V[T[t][0]], V[T[t][1]], V[T[t][2]]);
    if (!(area > o.min_area_m2)) {
      ++counts.discarded_small;
      continue;
    }
    std::sort(group.begin(), group.end());
    Frontier f;
    f.uid = uid++;
    f.area_m2 = area;
    f.mesh_triangles = group;
    for (const std::int32_t t : group) {
      Triangle lt{};
      for (int c = 0; c < 3; ++c) {
        const std::int32_t v = T[t][c];
        if (local[v] < 0) {
          local[v] = static_cast<std::int32_t>(f.vertices.size());
          f.vertices.push_back(V[v]);
          f.mesh_vertices.push_back(v);
          if (mesh.is_frontier[v]) f.frontier_points.push_back(local[v]);
        }
        lt[c] = local[v];
      }
      f.triangles.push_back(lt);
    }
    for (const std::int32_t v : f.mesh_vertices) local[v] = -1;
    f.gaussian = fit_gaussian(f.vertices);
    frontiers.push_back(std::move(f));
  }
  if (counts_out != nullptr) *counts_out = counts;
  return frontiers;
}

}  // namespace sightline::core
