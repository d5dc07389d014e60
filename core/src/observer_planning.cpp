#include "sightline/core/observer_planning.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sightline::core {
namespace {

Error range_error(const char* field, const char* range, double value) {
  return make_error(ErrorCode::kInvalidArgument,
                    std::string(field) + " must be in " + range + ", got " + std::to_string(value));
}

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

// nanoflann adaptor over a vector of points (no copy).
struct PointCloudAdaptor {
  const std::vector<Vec3>& pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return pts[i][static_cast<Eigen::Index>(dim)];
  }
  template <class Box>
  bool kdtree_get_bbox(Box& /*bb*/) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloudAdaptor>,
                                        PointCloudAdaptor, 3, std::uint32_t>;

}  // namespace

Status validate(const ObserverOptions& o) {
  if (!(o.max_normal_angle_deg >= 0.0 && o.max_normal_angle_deg <= 90.0)) {
    return range_error("max_normal_angle_deg", "[0, 90]", o.max_normal_angle_deg);
  }
  if (!(o.clearance_m >= 0.0 && o.clearance_m <= 10.0)) {
    return range_error("clearance_m", "[0, 10]", o.clearance_m);
  }
  if (!(o.subsample_m >= 0.05 && o.subsample_m <= 10.0)) {
    return range_error("subsample_m", "[0.05, 10]", o.subsample_m);
  }
  if (!(o.max_edge_slope_deg >= 0.0 && o.max_edge_slope_deg <= 90.0)) {
    return range_error("max_edge_slope_deg", "[0, 90]", o.max_edge_slope_deg);
  }
  if (!(o.max_step_m >= 0.0 && o.max_step_m <= 10.0)) {
    return range_error("max_step_m", "[0, 10]", o.max_step_m);
  }
  if (!(o.start_radius_m > 0.0 && o.start_radius_m <= 100.0)) {
    return range_error("start_radius_m", "(0, 100]", o.start_radius_m);
  }
  if (!(o.max_range_m > 0.0 && o.max_range_m <= 1000.0)) {
    return range_error("max_range_m", "(0, 1000]", o.max_range_m);
  }
  if (!(o.max_observer_distance_m > 0.0 && o.max_observer_distance_m <= 1000.0)) {
    return range_error("max_observer_distance_m", "(0, 1000]", o.max_observer_distance_m);
  }
  if (!(o.min_range_m > 0.0 && o.min_range_m <= 100.0)) {
    return range_error("min_range_m", "(0, 100]", o.min_range_m);
  }
  return Ok{};
}

void TraversableGraph::append(const TraversableGraph& other) {
  const auto offset = static_cast<std::int32_t>(nodes.size());
  if (start < 0 && other.start >= 0) start = other.start + offset;
  nodes.insert(nodes.end(), other.nodes.begin(), other.nodes.end());
  for (const auto& [a, b] : other.edges) edges.emplace_back(a + offset, b + offset);
  counts.traversable += other.counts.traversable;
  counts.clear += other.counts.clear;
  counts.nodes += other.counts.nodes;
  counts.reachable += other.counts.reachable;
}

Result<TraversableGraph> build_traversable_graph(const FrontierMesh& mesh, const Vec3& agent,
                                                 const ObserverOptions& o) {
  if (Status s = validate(o); !s.ok()) return s.error();
  if (!is_finite(agent)) return make_error(ErrorCode::kNonFinite, "agent position is not finite");
  const std::size_t nv = mesh.vertices.size();
  if (mesh.normals.size() != nv) {
    throw std::logic_error("build_traversable_graph: mesh normals and vertices differ in size");
  }

  // Eq. 10.
  const double cos_norm = std::cos(deg_to_rad(o.max_normal_angle_deg));
  std::vector<std::uint8_t> traversable(nv, 0);
  std::vector<Vec3> blockers;
  TraversableGraph g;
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3 n = mesh.normals[i].cast<double>();
    const double len = n.norm();
    bool ok = is_finite(mesh.vertices[i]) && std::isfinite(len) && len > 1e-6;
    if (ok) {
      const double up = n.z() / len;
      ok = (o.absolute_normal_test ? std::abs(up) : up) >= cos_norm;
    }
    traversable[i] = ok ? 1 : 0;
    if (ok) {
      ++g.counts.traversable;
    } else if (is_finite(mesh.vertices[i])) {
      blockers.push_back(mesh.vertices[i]);
    }
  }

  // Eq. 11: nearest blocker farther than eta_trav.
  std::vector<std::uint8_t> clear(nv, 0);
  {
    const PointCloudAdaptor adaptor{blockers};
    KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    const double r2 = o.clearance_m * o.clearance_m;
    for (std::size_t i = 0; i < nv; ++i) {
      if (!traversable[i]) continue;
      bool ok = true;
      if (!blockers.empty()) {
        std::uint32_t idx = 0;
        double d2 = 0.0;
        tree.knnSearch(mesh.vertices[i].data(), 1, &idx, &d2);
        ok = d2 > r2;
      }
      clear[i] = ok ? 1 : 0;
      if (ok) ++g.counts.clear;
    }
  }

  // Mesh edges between clear vertices that are not too steep, as CSR.
  const double max_slope = std::tan(deg_to_rad(std::min(o.max_edge_slope_deg, 89.999)));
  std::vector<std::pair<std::int32_t, std::int32_t>> vedges;
  for (const Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      std::int32_t a = t[static_cast<std::size_t>(k)];
      std::int32_t b = t[static_cast<std::size_t>((k + 1) % 3)];
      if (a < 0 || b < 0 || static_cast<std::size_t>(a) >= nv ||
          static_cast<std::size_t>(b) >= nv) {
        throw std::logic_error("build_traversable_graph: triangle index out of range");
      }
      if (!clear[static_cast<std::size_t>(a)] || !clear[static_cast<std::size_t>(b)]) continue;
      const Vec3 d =
          mesh.vertices[static_cast<std::size_t>(b)] - mesh.vertices[static_cast<std::size_t>(a)];
      const double horizontal = std::hypot(d.x(), d.y());
      if (std::abs(d.z()) > max_slope * horizontal || std::abs(d.z()) > o.max_step_m) continue;
      if (a > b) std::swap(a, b);
      vedges.emplace_back(a, b);
    }
  }
  std::sort(vedges.begin(), vedges.end());
  vedges.erase(std::unique(vedges.begin(), vedges.end()), vedges.end());
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (const auto& [a, b] : vedges) {
    ++start[static_cast<std::size_t>(a) + 1];
    ++start[static_cast<std::size_t>(b) + 1];
  }
  for (std::size_t i = 0; i < nv; ++i) start[i + 1] += start[i];
  std::vector<std::int32_t> adj(start[nv]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& [a, b] : vedges) {
      adj[fill[static_cast<std::size_t>(a)]++] = b;
      adj[fill[static_cast<std::size_t>(b)]++] = a;
    }
  }

  // Subsampling: seeds in vertex order; each grows through unassigned clear
  // vertices within subsample_m of it, so a node's points are connected to it.
  std::vector<std::int32_t> cluster(nv, -1);
  std::vector<Vec3> seeds;
  std::vector<std::int32_t> queue;
  const double r2 = o.subsample_m * o.subsample_m;
  for (std::size_t s = 0; s < nv; ++s) {
    if (!clear[s] || cluster[s] >= 0) continue;
    const auto id = static_cast<std::int32_t>(seeds.size());
    const Vec3& seed = mesh.vertices[s];
    seeds.push_back(seed);
    cluster[s] = id;
    queue.assign(1, static_cast<std::int32_t>(s));
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto u = static_cast<std::size_t>(queue[q]);
      for (std::uint32_t e = start[u]; e < start[u + 1]; ++e) {
        const auto v = static_cast<std::size_t>(adj[e]);
        if (cluster[v] >= 0 || (mesh.vertices[v] - seed).squaredNorm() > r2) continue;
        cluster[v] = id;
        queue.push_back(static_cast<std::int32_t>(v));
      }
    }
  }
  g.counts.nodes = seeds.size();

  // Node edges: neighbourhoods joined by a vertex edge.
  std::vector<std::pair<std::int32_t, std::int32_t>> nedges;
  for (const auto& [a, b] : vedges) {
    std::int32_t ca = cluster[static_cast<std::size_t>(a)];
    std::int32_t cb = cluster[static_cast<std::size_t>(b)];
    if (ca == cb) continue;
    if (ca > cb) std::swap(ca, cb);
    nedges.emplace_back(ca, cb);
  }
  std::sort(nedges.begin(), nedges.end());
  nedges.erase(std::unique(nedges.begin(), nedges.end()), nedges.end());

  // Reachability from the node nearest to the agent.
  std::int32_t start_node = -1;
  double best = o.start_radius_m * o.start_radius_m;
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const double d2 = (seeds[i] - agent).squaredNorm();
    if (d2 <= best) {
      if (d2 < best || start_node < 0) start_node = static_cast<std::int32_t>(i);
      best = d2;
    }
  }
  if (start_node < 0) return g;
  const std::size_t nn = seeds.size();
  std::vector<std::uint32_t> nstart(nn + 1, 0);
  for (const auto& [a, b] : nedges) {
    ++nstart[static_cast<std::size_t>(a) + 1];
    ++nstart[static_cast<std::size_t>(b) + 1];
  }
  for (std::size_t i = 0; i < nn; ++i) nstart[i + 1] += nstart[i];
  std::vector<std::int32_t> nadj(nstart[nn]);
  {
    std::vector<std::uint32_t> fill(nstart.begin(), nstart.end() - 1);
    for (const auto& [a, b] : nedges) {
      nadj[fill[static_cast<std::size_t>(a)]++] = b;
      nadj[fill[static_cast<std::size_t>(b)]++] = a;
    }
  }
  std::vector<std::uint8_t> reached(nn, 0);
  reached[static_cast<std::size_t>(start_node)] = 1;
  queue.assign(1, start_node);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const auto u = static_cast<std::size_t>(queue[q]);
    for (std::uint32_t e = nstart[u]; e < nstart[u + 1]; ++e) {
      const auto v = static_cast<std::size_t>(nadj[e]);
      if (reached[v]) continue;
      reached[v] = 1;
      queue.push_back(static_cast<std::int32_t>(v));
    }
  }
  std::vector<std::int32_t> remap(nn, -1);
  for (std::size_t i = 0; i < nn; ++i) {
    if (!reached[i]) continue;
    remap[i] = static_cast<std::int32_t>(g.nodes.size());
    g.nodes.push_back(seeds[i]);
  }
  for (const auto& [a, b] : nedges) {
    const std::int32_t ra = remap[static_cast<std::size_t>(a)];
    const std::int32_t rb = remap[static_cast<std::size_t>(b)];
    if (ra >= 0 && rb >= 0) g.edges.emplace_back(ra, rb);
  }
  g.start = remap[static_cast<std::size_t>(start_node)];
  g.counts.reachable = g.nodes.size();
  return g;
}

std::int32_t nearest_node(const TraversableGraph& graph, const Vec3& p, double max_distance_m) {
  std::int32_t best_i = -1;
  double best = max_distance_m * max_distance_m;
  for (std::size_t i = 0; i < graph.nodes.size(); ++i) {
    const double d2 = (graph.nodes[i] - p).squaredNorm();
    if (d2 < best || (d2 == best && best_i < 0)) {
      best = d2;
      best_i = static_cast<std::int32_t>(i);
    }
  }
  return best_i;
}

std::vector<ObserverTriangle> observer_triangles(std::span<const Vec3> vertices,
                                                 std::span<const Triangle> triangles) {
  std::vector<ObserverTriangle> out;
  out.reserve(triangles.size());
  for (const Triangle& t : triangles) {
    for (const std::int32_t i : t) {
      if (i < 0 || static_cast<std::size_t>(i) >= vertices.size()) {
        throw std::logic_error("observer_triangles: vertex index out of range");
      }
    }
    const Vec3& a = vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = vertices[static_cast<std::size_t>(t[2])];
    const Vec3 cross = (b - a).cross(c - a);
    const double twice_area = cross.norm();
    if (!(twice_area > 1e-12)) continue;
    out.push_back(ObserverTriangle{(a + b + c) / 3.0, cross / twice_area, 0.5 * twice_area});
  }
  return out;
}

std::vector<ObserverTriangle> observer_triangles(const Frontier& frontier) {
  return observer_triangles(frontier.vertices, frontier.triangles);
}

double observer_reward(const Vec3& node, const ObserverTriangle& tri, const ObserverOptions& o) {
  const Vec3 to_node = node - tri.centroid;
  const double dist = to_node.norm();
  if (!(dist <= o.max_observer_distance_m)) return 0.0;
  const double cos_theta = dist > 1e-12 ? tri.normal.dot(to_node) / dist : 0.0;
  if (!(cos_theta > 0.0)) return 0.0;
  const double r = std::max(dist, o.min_range_m);
  const double d = o.max_range_m;
  const double far = o.reduced_dynamic_range ? d * d / r : d * d * d / (r * r);
  return std::max(0.0, tri.area_m2 * cos_theta / 3.0 * (far - r));
}

ObserverChoice best_observer(std::span<const ObserverTriangle> triangles,
                             const TraversableGraph& graph, const ObserverOptions& o) {
  ObserverChoice choice;
  for (std::size_t i = 0; i < graph.nodes.size(); ++i) {
    double sum = 0.0;
    for (const ObserverTriangle& t : triangles) sum += observer_reward(graph.nodes[i], t, o);
    if (sum > choice.reward) {
      choice.reward = sum;
      choice.node = static_cast<std::int32_t>(i);
    }
  }
  if (choice.node >= 0) choice.observer = graph.nodes[static_cast<std::size_t>(choice.node)];
  return choice;
}

}  // namespace sightline::core
