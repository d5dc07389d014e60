#include "sightline/core/frontier_tracker.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace sightline::core {

namespace {

Status check_range(const char* name, double value, double lo, double hi, bool lo_open = false) {
  const bool ok = (lo_open ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    return make_error(ErrorCode::kInvalidArgument, std::string(name) + " must be in " +
                                                       (lo_open ? "(" : "[") + std::to_string(lo) +
                                                       ", " + std::to_string(hi) + "], got " +
                                                       std::to_string(value));
  }
  return Ok{};
}

Status check_count(const char* name, std::size_t value, std::size_t lo, std::size_t hi) {
  if (value < lo || value > hi) {
    return make_error(ErrorCode::kInvalidArgument,
                      std::string(name) + " must be in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "], got " + std::to_string(value));
  }
  return Ok{};
}

// nanoflann adaptor over a vertex array, without copying it.
struct VertexCloud {
  const std::vector<Vec3>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*points)[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*box*/) const {
    return false;
  }
};
using VertexTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, VertexCloud>,
                                        VertexCloud, 3, std::size_t>;

Vec3 centroid(const std::vector<Vec3>& v, const Triangle& t) {
  return (v[t[0]] + v[t[1]] + v[t[2]]) / 3.0;
}

// Eq. 9's test, and with supersede_m > 0 also true when p lies within
// supersede_m of the view's mesh (on it rather than in front of it).
bool observed_or_superseded(const StarMeshIndex& view, const Vec3& p, double eta_vis, double d_max,
                            double supersede_m) {
  if (supersede_m <= 0.0) return view.observes(p, eta_vis, d_max);
  const double r = (p - view.origin()).norm();
  // A point on the view's range sphere lies at d_max give or take rounding
  // and the agent's small moves: it can lie on the mesh up to supersede_m
  // beyond d_max.
  if (!(r <= d_max + supersede_m)) return false;
  const auto hit = view.first_hit(p);
  if (!hit.has_value()) return false;
  return (r <= d_max && *hit >= r + eta_vis) || std::abs(*hit - r) <= supersede_m;
}

// Eq. 9 over arrays: marks in `removed` the triangles (not yet removed) whose
// frontier vertices are all observed by `view`. `state` is per vertex scratch
// (-1 unknown, 0 not observed, 1 observed), reset here.
NotVisCounts not_vis_masks(const std::vector<Vec3>& vertices, const std::vector<Triangle>& tris,
                           const std::vector<std::uint8_t>& is_fp,
                           std::vector<std::uint8_t>& removed, const StarMeshIndex& view,
                           const Eigen::Isometry3d& to_view, double eta_vis, double d_max,
                           double supersede_m, std::vector<std::int8_t>& state) {
  NotVisCounts counts;
  // Range culling: skip when no live frontier point is within d_max (plus
  // supersede_m, see observed_or_superseded).
  const double reach = d_max + std::max(0.0, supersede_m);
  const double d_max2 = reach * reach;
  for (std::size_t t = 0; t < tris.size() && !counts.in_range; ++t) {
    if (removed[t]) continue;
    for (const std::int32_t v : tris[t]) {
      if (is_fp[v] && (to_view * vertices[v] - view.origin()).squaredNorm() <= d_max2) {
        counts.in_range = true;
        break;
      }
    }
  }
  if (!counts.in_range) return counts;
  state.assign(vertices.size(), -1);
  for (std::size_t t = 0; t < tris.size(); ++t) {
    if (removed[t]) continue;
    bool has_fp = false;
    bool all_observed = true;
    for (const std::int32_t v : tris[t]) {
      if (!is_fp[v]) continue;
      has_fp = true;
      if (state[v] < 0) {
        state[v] = observed_or_superseded(view, to_view * vertices[v], eta_vis, d_max, supersede_m)
                       ? 1
                       : 0;
        ++counts.tests;
      }
      if (state[v] == 0) {
        all_observed = false;
        break;
      }
    }
    if (has_fp && all_observed) {
      removed[t] = 1;
      ++counts.triangles_removed;
    }
  }
  return counts;
}

struct Bounds {
  Vec3 center = Vec3::Zero();
  double radius = 0.0;
};

// Bounding sphere (box centre, farthest point) of the frontier points, or of
// all vertices when there are none.
Bounds bounds_of(const std::vector<Vec3>& world, const std::vector<std::int32_t>& fps) {
  Bounds b;
  if (world.empty()) return b;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  auto each = [&](auto&& fn) {
    if (fps.empty()) {
      for (const Vec3& p : world) fn(p);
    } else {
      for (const std::int32_t i : fps) fn(world[i]);
    }
  };
  each([&](const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  });
  b.center = 0.5 * (lo + hi);
  each([&](const Vec3& p) { b.radius = std::max(b.radius, (p - b.center).norm()); });
  return b;
}

double area_of(const std::vector<Vec3>& v, const std::vector<Triangle>& tris) {
  double a = 0.0;
  for (const Triangle& t : tris) a += triangle_area(v[t[0]], v[t[1]], v[t[2]]);
  return a;
}

}  // namespace

Status validate(const TrackerOptions& o) {
  if (Status s = check_range("visibility_margin_m", o.visibility_margin_m, 0.0, 1.0); !s.ok()) {
    return s;
  }
  if (Status s = check_range("max_range_m", o.max_range_m, 0.0, 1000.0, true); !s.ok()) return s;
  if (Status s = check_range("cluster_tolerance_m", o.cluster_tolerance_m, 0.0, 100.0); !s.ok()) {
    return s;
  }
  if (Status s = check_range("cluster_diameter_m", o.cluster_diameter_m, 0.1, 1000.0); !s.ok()) {
    return s;
  }
  if (Status s = check_range("kl_min_sigma_m", o.kl_min_sigma_m, 1e-3, 100.0); !s.ok()) return s;
  if (Status s = check_range("max_kl_cost", o.max_kl_cost, 0.0, 1e6, true); !s.ok()) return s;
  if (Status s = check_range("supersede_distance_m", o.supersede_distance_m, 0.0, 10.0); !s.ok()) {
    return s;
  }
  if (Status s = check_range("min_area_m2", o.min_area_m2, 0.0, 1e6); !s.ok()) return s;
  if (Status s = check_count("max_viewpoints", o.max_viewpoints, 1, 10'000'000); !s.ok()) return s;
  if (Status s = check_count("max_viewpoint_bytes", o.max_viewpoint_bytes, std::size_t{1} << 20,
                             std::size_t{1} << 40);
      !s.ok()) {
    return s;
  }
  if (Status s = check_count("max_frontiers", o.max_frontiers, 1, 10'000'000); !s.ok()) return s;
  if (o.id_base > (std::uint64_t{1} << 62)) {
    return make_error(ErrorCode::kInvalidArgument, "id_base must lie in [0, 2^62]");
  }
  return check_range("viewpoint_grid_cell_m", o.viewpoint_grid_cell_m, 0.5, 1000.0);
}

NotVisCounts apply_not_vis(Frontier& f, const StarMeshIndex& view, double eta_vis, double d_max,
                           const Eigen::Isometry3d& to_view) {
  std::vector<std::uint8_t> is_fp(f.vertices.size(), 0);
  for (const std::int32_t i : f.frontier_points) is_fp[i] = 1;
  std::vector<std::uint8_t> removed(f.triangles.size(), 0);
  std::vector<std::int8_t> state;
  const NotVisCounts counts = not_vis_masks(f.vertices, f.triangles, is_fp, removed, view, to_view,
                                            eta_vis, d_max, 0.0, state);
  if (counts.triangles_removed == 0) return counts;

  const bool has_mesh_vertices = f.mesh_vertices.size() == f.vertices.size();
  const bool has_mesh_triangles = f.mesh_triangles.size() == f.triangles.size();
  std::vector<std::int32_t> remap(f.vertices.size(), -1);
  Frontier out;
  out.uid = f.uid;
  for (std::size_t t = 0; t < f.triangles.size(); ++t) {
    if (removed[t]) continue;
    Triangle nt{};
    for (int c = 0; c < 3; ++c) {
      const std::int32_t v = f.triangles[t][c];
      if (remap[v] < 0) {
        remap[v] = static_cast<std::int32_t>(out.vertices.size());
        out.vertices.push_back(f.vertices[v]);
        if (has_mesh_vertices) out.mesh_vertices.push_back(f.mesh_vertices[v]);
      }
      nt[c] = remap[v];
    }
    out.triangles.push_back(nt);
    if (has_mesh_triangles) out.mesh_triangles.push_back(f.mesh_triangles[t]);
  }
  // F_f+ keeps the order of F_f-.
  for (const std::int32_t i : f.frontier_points) {
    if (remap[i] >= 0) out.frontier_points.push_back(remap[i]);
  }
  out.area_m2 = area_of(out.vertices, out.triangles);
  out.gaussian = fit_gaussian(out.vertices);
  f = std::move(out);
  return counts;
}

std::vector<std::int32_t> cluster_triangles(const std::vector<Vec3>& vertices,
                                            const std::vector<Triangle>& triangles,
                                            double tolerance_m, double diameter_limit_m) {
  const std::size_t nt = triangles.size();
  const std::size_t nv = vertices.size();
  std::vector<std::int32_t> cluster(nt, -1);
  if (nt == 0) return cluster;
  for (const Triangle& t : triangles) {
    for (const std::int32_t v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= nv) {
        throw std::logic_error("cluster_triangles: vertex index out of range");
      }
    }
  }
  // Vertex -> triangles (CSR).
  std::vector<std::size_t> start(nv + 1, 0);
  for (const Triangle& t : triangles) {
    for (const std::int32_t v : t) ++start[static_cast<std::size_t>(v) + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::int32_t> incident(start[nv]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < nt; ++t) {
      for (const std::int32_t v : triangles[t]) incident[fill[v]++] = static_cast<std::int32_t>(t);
    }
  }
  std::vector<Vec3> centroids(nt);
  for (std::size_t t = 0; t < nt; ++t) centroids[t] = centroid(vertices, triangles[t]);

  const VertexCloud cloud{&vertices};
  VertexTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  // nanoflann keeps distances strictly below the radius: squared tolerance
  // nudged up one ulp so that "within" includes equality.
  const double search_r2 =
      std::nextafter(tolerance_m * tolerance_m, std::numeric_limits<double>::infinity());
  const double limit2 = diameter_limit_m * diameter_limit_m;
  nanoflann::SearchParams params;
  params.sorted = false;

  std::vector<std::int32_t> expanded(nv, -1);  // cluster that searched around the vertex
  std::vector<std::pair<std::size_t, double>> matches;
  std::vector<std::int32_t> queue;
  std::int32_t next = 0;
  for (std::size_t seed = 0; seed < nt; ++seed) {
    if (cluster[seed] >= 0) continue;
    const std::int32_t id = next++;
    const Vec3 c0 = centroids[seed];
    cluster[seed] = id;
    queue.assign(1, static_cast<std::int32_t>(seed));
    while (!queue.empty()) {
      const std::int32_t r = queue.back();
      queue.pop_back();
      for (const std::int32_t v : triangles[r]) {
        if (expanded[v] == id) continue;
        expanded[v] = id;
        matches.clear();
        tree.radiusSearch(vertices[v].data(), search_r2, matches, params);
        auto visit = [&](std::size_t u) {
          for (std::size_t k = start[u]; k < start[u + 1]; ++k) {
            const std::int32_t x = incident[k];
            if (cluster[x] >= 0) continue;
            if ((centroids[x] - c0).squaredNorm() > limit2) continue;
            cluster[x] = id;
            queue.push_back(x);
          }
        };
        visit(static_cast<std::size_t>(v));  // shared vertices, even at zero tolerance
        for (const auto& m : matches) visit(m.first);
      }
    }
  }
  return cluster;
}

CostMatrix correspondence_costs(std::span<const Gaussian3> old_frontiers,
                                std::span<const Gaussian3> clusters, double min_sigma_m) {
  CostMatrix c(old_frontiers.size(), clusters.size());
  for (std::size_t i = 0; i < old_frontiers.size(); ++i) {
    for (std::size_t j = 0; j < clusters.size(); ++j) {
      c.at(i, j) = kl_divergence(old_frontiers[i], clusters[j], min_sigma_m);
    }
  }
  return c;
}

Result<Assignment> match_frontiers(std::span<const Gaussian3> old_frontiers,
                                   std::span<const Gaussian3> clusters, double min_sigma_m,
                                   double max_cost) {
  if (!(min_sigma_m > 0.0) || !std::isfinite(min_sigma_m)) {
    return make_error(ErrorCode::kInvalidArgument, "min_sigma_m must be positive and finite");
  }
  if (!(max_cost > 0.0) || !std::isfinite(max_cost)) {
    return make_error(ErrorCode::kInvalidArgument, "max_cost must be positive and finite");
  }
  CostMatrix c = correspondence_costs(old_frontiers, clusters, min_sigma_m);
  for (double& x : c.cost) {
    // Non-finite input gives NaN: treat as forbidden, like a cost over the limit.
    if (!(x <= max_cost)) x = std::numeric_limits<double>::infinity();
  }
  return solve_assignment(c, max_cost);
}

// ---------------------------------------------------------------------------

// Triangles gathered for re-clustering: new candidates and the remnants of
// updated old frontiers, each vertex with its world position (for clustering)
// and its position relative to the pose it is anchored to (kept exactly).
struct FrontierTracker::Pool {
  std::vector<Vec3> world;
  std::vector<Vec3> local;
  std::vector<PoseId> anchor;
  std::vector<std::uint8_t> is_fp;
  std::vector<Triangle> triangles;

  std::int32_t add_vertex(const Vec3& w, const Vec3& l, PoseId a, bool fp) {
    world.push_back(w);
    local.push_back(l);
    anchor.push_back(a);
    is_fp.push_back(fp ? 1 : 0);
    return static_cast<std::int32_t>(world.size() - 1);
  }
};

FrontierTracker::FrontierTracker(const Trajectory& trajectory, const TrackerOptions& options)
    : trajectory_(&trajectory), options_(options) {
  if (Status s = validate(options); !s.ok()) {
    throw std::invalid_argument("TrackerOptions: " + s.error().message);
  }
  cache_revision_ = trajectory.revision();
  next_uid_ = options.id_base + 1;
  next_viewpoint_id_ = options.id_base;
}

bool FrontierTracker::cache_fresh() const { return cache_revision_ == trajectory_->revision(); }

Eigen::Isometry3d FrontierTracker::anchor_pose(PoseId id) const {
  const auto pose = trajectory_->pose(id);
  // Poses are never removed and anchors are checked when stored.
  if (!pose) throw std::logic_error("anchor pose " + std::to_string(id) + " not in trajectory");
  return *pose;
}

std::vector<Vec3> FrontierTracker::world_vertices(const Stored& f) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(f.anchors.size());
  for (const PoseId a : f.anchors) poses.push_back(anchor_pose(a));
  std::vector<Vec3> w(f.local.size());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = poses[f.vertex_anchor[i]] * f.local[i];
  return w;
}

void FrontierTracker::refresh(Stored& f) const {
  const std::vector<Vec3> w = world_vertices(f);
  f.area_m2 = area_of(w, f.triangles);
  f.gaussian = fit_gaussian(w);
  const Bounds b = bounds_of(w, f.frontier_points);
  f.center = b.center;
  f.radius = b.radius;
}

Vec3 FrontierTracker::viewpoint_origin(const Viewpoint& v) const {
  if (cache_fresh()) return v.world_origin;
  return anchor_pose(v.anchor) * v.mesh.origin();
}

std::uint64_t FrontierTracker::grid_key(const Vec3& p, double cell) {
  constexpr std::int64_t kHalf = 1 << 20;
  std::uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const double c = std::floor(p[a] / cell);
    const std::int64_t i =
        std::clamp(static_cast<std::int64_t>(std::clamp(c, -1e9, 1e9)), -kHalf, kHalf - 1);
    key = (key << 21) | static_cast<std::uint64_t>(i + kHalf);
  }
  return key;
}

void FrontierTracker::grid_insert(const Viewpoint& v) {
  grid_[grid_key(v.world_origin, options_.viewpoint_grid_cell_m)].push_back(v.id);
}

void FrontierTracker::grid_erase(const Viewpoint& v) {
  const auto it = grid_.find(grid_key(v.world_origin, options_.viewpoint_grid_cell_m));
  if (it == grid_.end()) return;
  auto& ids = it->second;
  ids.erase(std::remove(ids.begin(), ids.end(), v.id), ids.end());
  if (ids.empty()) grid_.erase(it);
}

std::vector<std::uint64_t> FrontierTracker::grid_query(const Vec3& center, double radius) const {
  std::vector<std::uint64_t> out;
  const double r2 = radius * radius;
  const double cell = options_.viewpoint_grid_cell_m;
  const Vec3 lo = ((center.array() - radius) / cell).floor();
  const Vec3 hi = ((center.array() + radius) / cell).floor();
  const double cells = (hi - lo + Vec3::Ones()).prod();
  if (!std::isfinite(cells) || cells > static_cast<double>(grid_.size())) {
    // A query wider than the grid is populated: scan the occupied cells.
    for (const auto& [key, ids] : grid_) {
      (void)key;
      for (const std::uint64_t id : ids) {
        if ((viewpoints_.at(id).world_origin - center).squaredNorm() <= r2) out.push_back(id);
      }
    }
  } else {
    for (double x = lo.x(); x <= hi.x(); ++x) {
      for (double y = lo.y(); y <= hi.y(); ++y) {
        for (double z = lo.z(); z <= hi.z(); ++z) {
          const Vec3 p = (Vec3(x, y, z) + Vec3::Constant(0.5)) * cell;
          const auto it = grid_.find(grid_key(p, cell));
          if (it == grid_.end()) continue;
          for (const std::uint64_t id : it->second) {
            if ((viewpoints_.at(id).world_origin - center).squaredNorm() <= r2) out.push_back(id);
          }
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void FrontierTracker::sync() {
  if (cache_fresh()) return;
  grid_.clear();
  for (auto& [id, v] : viewpoints_) {
    (void)id;
    const Eigen::Isometry3d pose = anchor_pose(v.anchor);
    v.world_origin = pose * v.mesh.origin();
    v.world_to_anchor = pose.inverse();
    grid_insert(v);
  }
  for (auto& [uid, f] : frontiers_) {
    (void)uid;
    refresh(f);
  }
  cache_revision_ = trajectory_->revision();
}

Result<UpdateReport> FrontierTracker::observe_from(const Vec3& origin, const TriangleMesh& mesh,
                                                   PoseId anchor, double time_s) {
  ViewpointFrontiers vf;  // no candidates: (a) and (f) do nothing
  vf.viewpoint = origin;
  vf.mesh.vertices = mesh.vertices;
  vf.mesh.triangles = mesh.triangles;
  // The supersede distance is for the tracker's own re-detections (its newer
  // candidate carries the point); a teammate's copy is the teammate's, so
  // only what its viewpoint observed (eq. 9) goes.
  return update_with(vf, anchor, time_s, false, 0.0);
}

Result<UpdateReport> FrontierTracker::update(const ViewpointFrontiers& vf, PoseId anchor,
                                             double time_s, bool store_viewpoint) {
  return update_with(vf, anchor, time_s, store_viewpoint, options_.supersede_distance_m);
}

Result<UpdateReport> FrontierTracker::update_with(const ViewpointFrontiers& vf, PoseId anchor,
                                                  double time_s, bool store_viewpoint,
                                                  double supersede_m) {
  // ---- Input checks: nothing changes on an error.
  if (!trajectory_->contains(anchor)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "anchor pose " + std::to_string(anchor) + " is not in the trajectory");
  }
  if (!std::isfinite(time_s)) return make_error(ErrorCode::kNonFinite, "update time not finite");
  if (has_updated_ && time_s < last_time_s_) {
    return make_error(ErrorCode::kInvalidArgument, "update time " + std::to_string(time_s) +
                                                       " is before the previous " +
                                                       std::to_string(last_time_s_));
  }
  if (!vf.viewpoint.allFinite()) return make_error(ErrorCode::kNonFinite, "viewpoint not finite");
  const auto index_ok = [](const std::vector<Triangle>& tris, std::size_t n) {
    for (const Triangle& t : tris) {
      for (const std::int32_t v : t) {
        if (v < 0 || static_cast<std::size_t>(v) >= n) return false;
      }
    }
    return true;
  };
  for (const Vec3& p : vf.mesh.vertices) {
    if (!p.allFinite()) return make_error(ErrorCode::kNonFinite, "mesh vertex not finite");
  }
  if (!index_ok(vf.mesh.triangles, vf.mesh.vertices.size())) {
    return make_error(ErrorCode::kInvalidArgument, "mesh triangle index out of range");
  }
  for (std::size_t c = 0; c < vf.frontiers.size(); ++c) {
    const Frontier& f = vf.frontiers[c];
    for (const Vec3& p : f.vertices) {
      if (!p.allFinite()) {
        return make_error(ErrorCode::kNonFinite,
                          "vertex of candidate frontier " + std::to_string(c) + " not finite");
      }
    }
    bool fp_ok = true;
    for (const std::int32_t i : f.frontier_points) {
      fp_ok = fp_ok && i >= 0 && static_cast<std::size_t>(i) < f.vertices.size();
    }
    if (!fp_ok || !index_ok(f.triangles, f.vertices.size())) {
      return make_error(ErrorCode::kInvalidArgument,
                        "index out of range in candidate frontier " + std::to_string(c));
    }
  }

  sync();
  const TrackerOptions& o = options_;
  UpdateReport report;
  report.candidates = vf.frontiers.size();
  const Eigen::Isometry3d anchor_to_world = anchor_pose(anchor);
  const Eigen::Isometry3d world_to_anchor = anchor_to_world.inverse();

  // The new viewpoint's mesh, indexed in the anchor's frame: used for (b) and
  // stored in (f).
  std::vector<Vec3f> mesh_local;
  mesh_local.reserve(vf.mesh.vertices.size());
  for (const Vec3& p : vf.mesh.vertices) mesh_local.push_back((world_to_anchor * p).cast<float>());
  StarMeshIndex view(world_to_anchor * vf.viewpoint, std::move(mesh_local), vf.mesh.triangles);

  Pool pool;
  std::vector<std::uint8_t> is_fp;
  std::vector<std::uint8_t> removed;
  std::vector<std::int8_t> state;
  std::vector<std::uint64_t> consulted;

  // ---- (a) New candidates against the stored viewpoints in range.
  std::vector<std::int32_t> mesh_to_pool(vf.mesh.vertices.size(), -1);
  for (const Frontier& cand : vf.frontiers) {
    if (cand.triangles.empty()) continue;
    report.candidate_triangles += cand.triangles.size();
    is_fp.assign(cand.vertices.size(), 0);
    for (const std::int32_t i : cand.frontier_points) is_fp[i] = 1;
    removed.assign(cand.triangles.size(), 0);
    const Bounds b = bounds_of(cand.vertices, cand.frontier_points);
    for (const std::uint64_t id : grid_query(b.center, o.max_range_m + b.radius)) {
      const Viewpoint& v = viewpoints_.at(id);
      const NotVisCounts c =
          not_vis_masks(cand.vertices, cand.triangles, is_fp, removed, v.mesh, v.world_to_anchor,
                        o.visibility_margin_m, o.max_range_m, 0.0, state);
      if (!c.in_range) {
        ++report.viewpoint_pairs_culled;
        continue;
      }
      consulted.push_back(id);
      report.notvis_tests += c.tests;
      report.candidate_triangles_removed += c.triangles_removed;
    }
    // Survivors join the pool; vertices shared between candidates (the same
    // mesh vertex) stay shared.
    bool use_mesh = cand.mesh_vertices.size() == cand.vertices.size();
    for (const std::int32_t m : cand.mesh_vertices) {
      use_mesh = use_mesh && m >= 0 && static_cast<std::size_t>(m) < mesh_to_pool.size();
    }
    std::vector<std::int32_t> local_to_pool(cand.vertices.size(), -1);
    for (std::size_t t = 0; t < cand.triangles.size(); ++t) {
      if (removed[t]) continue;
      Triangle pt{};
      for (int k = 0; k < 3; ++k) {
        const std::int32_t v = cand.triangles[t][k];
        std::int32_t& slot = use_mesh ? mesh_to_pool[cand.mesh_vertices[v]] : local_to_pool[v];
        if (slot < 0) {
          slot = pool.add_vertex(cand.vertices[v], world_to_anchor * cand.vertices[v], anchor,
                                 is_fp[v] != 0);
        } else if (is_fp[v]) {
          pool.is_fp[slot] = 1;
        }
        pt[k] = slot;
      }
      pool.triangles.push_back(pt);
    }
  }
  std::sort(consulted.begin(), consulted.end());
  report.viewpoints_consulted =
      static_cast<std::size_t>(std::unique(consulted.begin(), consulted.end()) - consulted.begin());

  // ---- (b) Old frontiers in range against the new viewpoint.
  std::vector<std::uint64_t> updated_uids;
  std::vector<Gaussian3> updated_gaussians;  // as they were before this update
  for (const auto& [uid, f] : frontiers_) {
    if ((f.center - vf.viewpoint).norm() - f.radius > o.max_range_m + supersede_m) {
      continue;
    }
    ++report.old_frontiers_in_range;
    const std::vector<Vec3> w = world_vertices(f);
    is_fp.assign(w.size(), 0);
    for (const std::int32_t i : f.frontier_points) is_fp[i] = 1;
    removed.assign(f.triangles.size(), 0);
    const NotVisCounts c = not_vis_masks(w, f.triangles, is_fp, removed, view, world_to_anchor,
                                         o.visibility_margin_m, o.max_range_m, supersede_m, state);
    report.notvis_tests += c.tests;
    if (c.triangles_removed == 0) continue;
    ++report.old_frontiers_updated;
    report.old_triangles_removed += c.triangles_removed;
    updated_uids.push_back(uid);
    updated_gaussians.push_back(f.gaussian);
    std::vector<std::int32_t> local_to_pool(w.size(), -1);
    for (std::size_t t = 0; t < f.triangles.size(); ++t) {
      if (removed[t]) continue;
      Triangle pt{};
      for (int k = 0; k < 3; ++k) {
        const std::int32_t v = f.triangles[t][k];
        if (local_to_pool[v] < 0) {
          local_to_pool[v] =
              pool.add_vertex(w[v], f.local[v], f.anchors[f.vertex_anchor[v]], is_fp[v] != 0);
        }
        pt[k] = local_to_pool[v];
      }
      pool.triangles.push_back(pt);
    }
  }

  // ---- (c) Re-clustering, (e) the area filter.
  const std::vector<std::int32_t> cluster_of =
      cluster_triangles(pool.world, pool.triangles, o.cluster_tolerance_m, o.cluster_diameter_m);
  std::int32_t n_clusters = 0;
  for (const std::int32_t c : cluster_of) n_clusters = std::max(n_clusters, c + 1);
  report.clusters = static_cast<std::size_t>(n_clusters);
  std::vector<std::vector<std::int32_t>> members(static_cast<std::size_t>(n_clusters));
  for (std::size_t t = 0; t < cluster_of.size(); ++t) {
    members[static_cast<std::size_t>(cluster_of[t])].push_back(static_cast<std::int32_t>(t));
  }
  std::vector<Stored> clusters;
  std::vector<std::int32_t> remap(pool.world.size(), -1);
  for (const auto& tris : members) {
    Stored s;
    std::vector<std::int32_t> used;
    for (const std::int32_t t : tris) {
      Triangle lt{};
      for (int k = 0; k < 3; ++k) {
        const std::int32_t v = pool.triangles[t][k];
        if (remap[v] < 0) {
          remap[v] = static_cast<std::int32_t>(used.size());
          used.push_back(v);
        }
        lt[k] = remap[v];
      }
      s.triangles.push_back(lt);
    }
    for (const std::int32_t v : used) s.anchors.push_back(pool.anchor[v]);
    std::sort(s.anchors.begin(), s.anchors.end());
    s.anchors.erase(std::unique(s.anchors.begin(), s.anchors.end()), s.anchors.end());
    std::vector<Vec3> w;
    w.reserve(used.size());
    for (std::size_t i = 0; i < used.size(); ++i) {
      const std::int32_t v = used[i];
      w.push_back(pool.world[v]);
      s.local.push_back(pool.local[v]);
      s.vertex_anchor.push_back(static_cast<std::uint32_t>(
          std::lower_bound(s.anchors.begin(), s.anchors.end(), pool.anchor[v]) -
          s.anchors.begin()));
      if (pool.is_fp[v]) s.frontier_points.push_back(static_cast<std::int32_t>(i));
      remap[v] = -1;
    }
    s.area_m2 = area_of(w, s.triangles);
    // A cluster that the area filter drops cannot take an old uid (the paper
    // filters after the assignment; filtering first keeps a sliver from
    // inheriting the uid that its larger neighbour should).
    if (!(s.area_m2 > o.min_area_m2)) {
      ++report.clusters_below_area;
      continue;
    }
    s.gaussian = fit_gaussian(w);
    const Bounds b = bounds_of(w, s.frontier_points);
    s.center = b.center;
    s.radius = b.radius;
    s.anchor = anchor;
    s.updated_s = time_s;
    clusters.push_back(std::move(s));
  }

  // ---- (d) Old/new correspondence.
  std::vector<Gaussian3> cluster_gaussians;
  cluster_gaussians.reserve(clusters.size());
  for (const Stored& s : clusters) cluster_gaussians.push_back(s.gaussian);
  auto matched =
      match_frontiers(updated_gaussians, cluster_gaussians, o.kl_min_sigma_m, o.max_kl_cost);
  if (!matched.ok()) {
    // Finite, validated inputs: the solver has no reason to fail.
    throw std::logic_error("frontier correspondence failed: " + matched.error().message);
  }
  const Assignment& assignment = matched.value();
  for (std::size_t i = 0; i < updated_uids.size(); ++i) {
    if (assignment.row_to_col[i] < 0) report.removed.push_back(updated_uids[i]);
  }
  std::vector<std::uint32_t> old_versions;
  for (const std::uint64_t uid : updated_uids) old_versions.push_back(frontiers_.at(uid).version);
  for (const std::uint64_t uid : updated_uids) frontiers_.erase(uid);
  for (std::size_t j = 0; j < clusters.size(); ++j) {
    Stored& s = clusters[j];
    const std::int32_t row = assignment.col_to_row[j];
    if (row >= 0) {
      s.uid = updated_uids[static_cast<std::size_t>(row)];
      s.version = old_versions[static_cast<std::size_t>(row)] + 1;
      report.updated.push_back({s.uid, s.version});
    } else {
      s.uid = next_uid_++;
      s.version = 1;
      report.added.push_back(s.uid);
    }
    frontiers_.emplace(s.uid, std::move(s));
  }

  // ---- Frontier limit: drop the smallest (the newest first on equal area).
  if (frontiers_.size() > o.max_frontiers) {
    std::vector<std::pair<double, std::uint64_t>> by_area;
    for (const auto& [uid, f] : frontiers_) by_area.emplace_back(f.area_m2, uid);
    std::sort(by_area.begin(), by_area.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first < b.first : a.second > b.second;
    });
    const std::size_t excess = frontiers_.size() - o.max_frontiers;
    for (std::size_t k = 0; k < excess; ++k) {
      const std::uint64_t uid = by_area[k].second;
      frontiers_.erase(uid);
      ++report.frontiers_dropped_at_limit;
      const auto a = std::find(report.added.begin(), report.added.end(), uid);
      if (a != report.added.end()) {
        report.added.erase(a);  // never announced
        continue;
      }
      const auto u = std::find_if(report.updated.begin(), report.updated.end(),
                                  [uid](const FrontierVersion& fv) { return fv.uid == uid; });
      if (u != report.updated.end()) report.updated.erase(u);
      report.removed.push_back(uid);
    }
  }
  std::sort(report.added.begin(), report.added.end());
  std::sort(report.removed.begin(), report.removed.end());
  std::sort(report.updated.begin(), report.updated.end(),
            [](const FrontierVersion& a, const FrontierVersion& b) { return a.uid < b.uid; });

  // ---- (f) Store the viewpoint.
  if (store_viewpoint) {
    const std::size_t new_bytes = sizeof(Viewpoint) + view.memory_bytes();
    while (!viewpoints_.empty() && (viewpoints_.size() >= o.max_viewpoints ||
                                    viewpoint_bytes_ + new_bytes > o.max_viewpoint_bytes)) {
      const auto oldest = viewpoints_.begin();
      viewpoint_bytes_ -= sizeof(Viewpoint) + oldest->second.mesh.memory_bytes();
      grid_erase(oldest->second);
      viewpoints_.erase(oldest);
      ++report.viewpoints_evicted;
    }
    viewpoint_bytes_ += new_bytes;
    Viewpoint v;
    v.id = next_viewpoint_id_++;
    v.anchor = anchor;
    v.time_s = time_s;
    v.mesh = std::move(view);
    v.world_origin = vf.viewpoint;
    v.world_to_anchor = world_to_anchor;
    grid_insert(v);
    viewpoints_.emplace(v.id, std::move(v));
    report.viewpoint_stored = true;
  }
  has_updated_ = true;
  last_time_s_ = time_s;
  return report;
}

TrackedFrontier FrontierTracker::to_tracked(const Stored& f) const {
  TrackedFrontier t;
  t.uid = f.uid;
  t.version = f.version;
  t.anchor = f.anchor;
  t.updated_s = f.updated_s;
  t.vertices = world_vertices(f);
  t.triangles = f.triangles;
  t.frontier_points = f.frontier_points;
  t.vertex_anchors.reserve(f.vertex_anchor.size());
  for (const std::uint32_t a : f.vertex_anchor) t.vertex_anchors.push_back(f.anchors[a]);
  t.area_m2 = area_of(t.vertices, t.triangles);
  t.gaussian = fit_gaussian(t.vertices);
  return t;
}

std::vector<TrackedFrontier> FrontierTracker::frontiers() const {
  std::vector<TrackedFrontier> out;
  out.reserve(frontiers_.size());
  for (const auto& [uid, f] : frontiers_) {
    (void)uid;
    out.push_back(to_tracked(f));
  }
  return out;
}

std::optional<TrackedFrontier> FrontierTracker::frontier(std::uint64_t uid) const {
  const auto it = frontiers_.find(uid);
  if (it == frontiers_.end()) return std::nullopt;
  return to_tracked(it->second);
}

std::vector<FrontierSummary> FrontierTracker::summaries(AgentId owner) const {
  std::vector<FrontierSummary> out;
  out.reserve(frontiers_.size());
  const bool fresh = cache_fresh();
  for (const auto& [uid, f] : frontiers_) {
    FrontierSummary s;
    s.owner = owner;
    s.uid = uid;
    s.version = f.version;
    if (fresh) {
      s.gaussian = f.gaussian;
      s.area_m2 = f.area_m2;
    } else {
      const std::vector<Vec3> w = world_vertices(f);
      s.gaussian = fit_gaussian(w);
      s.area_m2 = area_of(w, f.triangles);
    }
    s.anchor = f.anchor;
    s.updated_s = f.updated_s;
    out.push_back(s);
  }
  return out;
}

std::size_t FrontierTracker::viewpoint_memory_bytes() const {
  std::size_t bytes = viewpoint_bytes_;
  for (const auto& [key, ids] : grid_) {
    (void)key;
    bytes += sizeof(key) + sizeof(ids) + ids.capacity() * sizeof(std::uint64_t);
  }
  return bytes;
}

std::vector<StoredViewpointInfo> FrontierTracker::viewpoints_near(const Vec3& p,
                                                                  double radius_m) const {
  std::vector<StoredViewpointInfo> out;
  if (!p.allFinite() || !(radius_m >= 0.0)) return out;
  std::vector<std::uint64_t> ids;
  if (cache_fresh()) {
    ids = grid_query(p, radius_m);
  } else {
    for (const auto& [id, v] : viewpoints_) {
      if ((viewpoint_origin(v) - p).norm() <= radius_m) ids.push_back(id);
    }
  }
  for (const std::uint64_t id : ids) out.push_back(info_of(viewpoints_.at(id)));
  return out;
}

StoredViewpointInfo FrontierTracker::info_of(const Viewpoint& v) const {
  return {v.id,
          v.anchor,
          v.time_s,
          viewpoint_origin(v),
          v.mesh.triangle_count(),
          sizeof(Viewpoint) + v.mesh.memory_bytes()};
}

std::vector<StoredViewpointInfo> FrontierTracker::viewpoints() const {
  std::vector<StoredViewpointInfo> out;
  out.reserve(viewpoints_.size());
  for (const auto& [id, v] : viewpoints_) out.push_back(info_of(v));
  return out;
}

std::optional<TriangleMesh> FrontierTracker::viewpoint_mesh(std::uint64_t id) const {
  const auto it = viewpoints_.find(id);
  if (it == viewpoints_.end()) return std::nullopt;
  const Viewpoint& v = it->second;
  const Eigen::Isometry3d to_world = anchor_pose(v.anchor);
  const std::vector<Vec3f>& relative = v.mesh.relative_vertices();
  // Only the vertices the kept triangles use, renumbered in first-use order.
  constexpr std::int32_t kUnused = -1;
  std::vector<std::int32_t> index(relative.size(), kUnused);
  TriangleMesh mesh;
  mesh.triangles.reserve(v.mesh.triangles().size());
  for (const Triangle& t : v.mesh.triangles()) {
    Triangle out{};
    for (int k = 0; k < 3; ++k) {
      std::int32_t& i = index[static_cast<std::size_t>(t[k])];
      if (i == kUnused) {
        i = static_cast<std::int32_t>(mesh.vertices.size());
        mesh.vertices.push_back(
            to_world * (v.mesh.origin() + relative[static_cast<std::size_t>(t[k])].cast<double>()));
      }
      out[k] = i;
    }
    mesh.triangles.push_back(out);
  }
  return mesh;
}

bool FrontierTracker::observed(const Vec3& p) const {
  const bool fresh = cache_fresh();
  for (const StoredViewpointInfo& info : viewpoints_near(p, options_.max_range_m)) {
    const Viewpoint& v = viewpoints_.at(info.id);
    const Eigen::Isometry3d to_anchor = fresh ? v.world_to_anchor : anchor_pose(v.anchor).inverse();
    if (v.mesh.observes(to_anchor * p, options_.visibility_margin_m, options_.max_range_m)) {
      return true;
    }
  }
  return false;
}

}  // namespace sightline::core
