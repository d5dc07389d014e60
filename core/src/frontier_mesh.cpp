#include "sightline/core/frontier_mesh.h"

#include <algorithm>
#include <string>
#include <unordered_map>

namespace sightline::core {

std::size_t FrontierMesh::frontier_point_count() const {
  return static_cast<std::size_t>(std::count(is_frontier.begin(), is_frontier.end(), 1));
}

FrontierMesh make_frontier_mesh(const PointSet& p, const VisibilityResult& vis) {
  FrontierMesh m;
  const std::size_t n = vis.visible.size();
  m.vertices.reserve(n);
  m.kinds.reserve(n);
  m.is_frontier.reserve(n);
  m.source.reserve(n);
  m.normals.reserve(n);
  std::vector<std::int32_t> remap(p.size(), -1);
  for (const std::int32_t i : vis.visible) {
    remap[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(m.vertices.size());
    m.vertices.push_back(p.points[i]);
    m.kinds.push_back(p.kinds[i]);
    m.is_frontier.push_back(p.kinds[i] == PointKind::kSphere ? 1 : 0);  // eq. 6
    m.source.push_back(i);
    m.normals.push_back(p.normals[i]);
  }
  m.triangles.reserve(vis.triangles.size());
  for (const Triangle& t : vis.triangles) {
    m.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  }
  return m;
}

Status validate(const DiscontinuityOptions& o) {
  if (!(o.long_edge_m >= 0.05 && o.long_edge_m <= 100.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "long_edge_m must be in [0.05, 100], got " + std::to_string(o.long_edge_m));
  }
  if (!(o.surface_check_radius_m >= 0.0 && o.surface_check_radius_m <= 5.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "surface_check_radius_m must be in [0, 5], got " +
                          std::to_string(o.surface_check_radius_m));
  }
  if (o.max_levels < 1 || o.max_levels > 8) {
    return make_error(ErrorCode::kInvalidArgument,
                      "max_levels must be in [1, 8], got " + std::to_string(o.max_levels));
  }
  return Ok{};
}

namespace {

std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

}  // namespace

DiscontinuityCounts split_long_edges(FrontierMesh& m, const DiscontinuityOptions& o,
                                     const SurfaceIndex* surfaces) {
  DiscontinuityCounts counts;
  const double limit2 = o.long_edge_m * o.long_edge_m;
  const bool check_surface =
      surfaces != nullptr && o.surface_check_radius_m > 0.0 && surfaces->size() > 0;
  const double check_radius =
      check_surface ? std::min(o.surface_check_radius_m, surfaces->cell_size()) : 0.0;
  constexpr std::int32_t kOnSurface = -1;
  // Per long edge: its midpoint's vertex index, or kOnSurface. Shared by the
  // triangles on both sides of the edge, so they agree and stay watertight.
  std::unordered_map<std::uint64_t, std::int32_t> midpoint;
  std::vector<Triangle> next;
  for (int level = 0; level < o.max_levels; ++level) {
    midpoint.clear();
    auto split_point = [&](std::int32_t a, std::int32_t b) -> std::int32_t {
      if ((m.vertices[a] - m.vertices[b]).squaredNorm() <= limit2) return kOnSurface;
      auto [it, fresh] = midpoint.try_emplace(edge_key(a, b), kOnSurface);
      if (fresh) {
        const Vec3 x = 0.5 * (m.vertices[a] + m.vertices[b]);
        if (check_surface && surfaces->any_within(x, check_radius)) {
          ++counts.on_surface;
          return kOnSurface;
        }
        it->second = static_cast<std::int32_t>(m.vertices.size());
        m.vertices.push_back(x);
        m.kinds.push_back(PointKind::kSplit);
        m.is_frontier.push_back(1);  // eq. 7: F+ = F- u {x}
        m.source.push_back(-1);
        m.normals.push_back(Vec3f::Zero());
        ++counts.long_edges;
      }
      return it->second;
    };
    next.clear();
    next.reserve(m.triangles.size() + m.triangles.size() / 4);
    bool any = false;
    for (const Triangle& t : m.triangles) {
      const std::int32_t x[3] = {split_point(t[0], t[1]), split_point(t[1], t[2]),
                                 split_point(t[2], t[0])};
      const bool l[3] = {x[0] != kOnSurface, x[1] != kOnSurface, x[2] != kOnSurface};
      const int k = int{l[0]} + int{l[1]} + int{l[2]};
      if (k == 0) {
        next.push_back(t);
        continue;
      }
      any = true;
      if (k == 1) {
        // Rotate so the long edge is (a, b); y = c is the opposite vertex.
        const int r = l[0] ? 0 : (l[1] ? 1 : 2);
        const std::int32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
        const std::int32_t xab = x[r];
        next.push_back({a, xab, c});
        next.push_back({xab, b, c});
        ++counts.triangles_one_long;
      } else if (k == 2) {
        // Rotate so the short edge is (b, c): long edges (a, b) and (c, a).
        const int r = !l[0] ? 2 : (!l[1] ? 0 : 1);
        const std::int32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
        const std::int32_t xab = x[r];
        const std::int32_t xca = x[(r + 2) % 3];
        next.push_back({a, xab, xca});
        // Quad (xab, b, c, xca): cut along the shorter diagonal.
        const double d1 = (m.vertices[xab] - m.vertices[c]).squaredNorm();
        const double d2 = (m.vertices[b] - m.vertices[xca]).squaredNorm();
        if (d1 <= d2) {
          next.push_back({xab, b, c});
          next.push_back({xab, c, xca});
        } else {
          next.push_back({xab, b, xca});
          next.push_back({b, c, xca});
        }
        ++counts.triangles_two_long;
      } else {
        const std::int32_t a = t[0], b = t[1], c = t[2];
        const std::int32_t xab = x[0], xbc = x[1], xca = x[2];
        next.push_back({a, xab, xca});
        next.push_back({xab, b, xbc});
        next.push_back({xca, xbc, c});
        next.push_back({xab, xbc, xca});
        ++counts.triangles_three_long;
      }
    }
    m.triangles.swap(next);
    if (!any) break;
  }
  return counts;
}

}  // namespace sightline::core
