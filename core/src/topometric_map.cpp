#include "sightline/core/topometric_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>

namespace sightline::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kCellBias = std::int64_t{1} << 20;
constexpr std::uint64_t kCellMask = (std::uint64_t{1} << 21) - 1;

std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  auto part = [](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kCellBias, 0, 2 * kCellBias)) &
           kCellMask;
  };
  return part(x) | (part(y) << 21) | (part(z) << 42);
}

std::int64_t coord(double v, double size) {
  return static_cast<std::int64_t>(std::clamp(std::floor(v / size), -1e9, 1e9));
}

}  // namespace

Status validate(const TopometricOptions& o) {
  if (!(o.node_spacing_m > 0.0 && o.node_spacing_m <= 1000.0)) {
    return make_error(ErrorCode::kInvalidArgument, "node_spacing_m must be in (0, 1000], got " +
                                                       std::to_string(o.node_spacing_m));
  }
  if (!(o.link_radius_m >= 0.0 && o.link_radius_m <= 100.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "link_radius_m must be in [0, 100], got " + std::to_string(o.link_radius_m));
  }
  return Ok{};
}

TopometricMap::TopometricMap(const TopometricOptions& options) : options_(options) {
  if (Status s = validate(options); !s.ok()) throw std::invalid_argument(s.error().message);
  cell_m_ = std::max(options_.node_spacing_m, options_.link_radius_m);
}

std::uint64_t TopometricMap::cell_of(const Vec3& p) const {
  return pack(coord(p.x(), cell_m_), coord(p.y(), cell_m_), coord(p.z(), cell_m_));
}

void TopometricMap::grid_insert(TopoNodeId id) {
  grid_[cell_of(nodes_[id].position)].push_back(id);
}

void TopometricMap::grid_erase(TopoNodeId id) {
  auto it = grid_.find(cell_of(nodes_[id].position));
  if (it == grid_.end()) throw std::logic_error("TopometricMap: node missing from the grid");
  auto pos = std::find(it->second.begin(), it->second.end(), id);
  if (pos == it->second.end()) throw std::logic_error("TopometricMap: node missing from the grid");
  it->second.erase(pos);
  if (it->second.empty()) grid_.erase(it);
}

TopoNodeId TopometricMap::push_node(const TopoNode& n) {
  const auto id = static_cast<TopoNodeId>(nodes_.size());
  nodes_.push_back(n);
  adjacency_.emplace_back();
  return id;
}

bool TopometricMap::connected(TopoNodeId a, TopoNodeId b) const {
  const auto& adj = adjacency_.at(a);
  return std::any_of(adj.begin(), adj.end(), [b](const TopoEdge& e) { return e.to == b; });
}

bool TopometricMap::add_edge(TopoNodeId a, TopoNodeId b, TopoEdgeKind kind) {
  if (a == b || connected(a, b)) return false;
  adjacency_[a].push_back(TopoEdge{b, kind});
  adjacency_[b].push_back(TopoEdge{a, kind});
  ++edge_count_;
  return true;
}

bool TopometricMap::remove_edge(TopoNodeId a, TopoNodeId b) {
  auto drop = [](std::vector<TopoEdge>& adj, TopoNodeId to) {
    auto it = std::find_if(adj.begin(), adj.end(), [to](const TopoEdge& e) { return e.to == to; });
    if (it == adj.end()) return false;
    adj.erase(it);
    return true;
  };
  const bool ab = drop(adjacency_[a], b);
  const bool ba = drop(adjacency_[b], a);
  if (ab != ba) throw std::logic_error("TopometricMap: asymmetric edge");
  if (ab) --edge_count_;
  return ab;
}

double TopometricMap::edge_length(TopoNodeId a, TopoNodeId b) const {
  return (nodes_.at(a).position - nodes_.at(b).position).norm();
}

std::optional<TopoNodeId> TopometricMap::add_pose(AgentId agent, PoseId pose, double time_s,
                                                  const Vec3& p) {
  if (!is_finite(p) || !std::isfinite(time_s)) return std::nullopt;
  if (pose_nodes_.count({agent, pose})) return std::nullopt;
  auto it = timelines_.find(agent);
  if (it != timelines_.end() && !it->second.empty()) {
    const auto& [last_t, last_id] = it->second.back();
    if (time_s < last_t) return std::nullopt;
    if ((p - nodes_[last_id].position).norm() < options_.node_spacing_m) return std::nullopt;
  }
  return add_trajectory_node(agent, pose, time_s, p).value();
}

Result<TopoNodeId> TopometricMap::add_trajectory_node(AgentId agent, PoseId pose, double time_s,
                                                      const Vec3& p) {
  if (!is_finite(p) || !std::isfinite(time_s)) {
    return make_error(ErrorCode::kNonFinite, "trajectory node position or time is not finite");
  }
  if (pose_nodes_.count({agent, pose})) {
    return make_error(ErrorCode::kInvalidArgument, "pose " + std::to_string(pose) + " of agent " +
                                                       std::to_string(agent) +
                                                       " is already a node");
  }
  TopoNode n;
  n.kind = TopoNodeKind::kTrajectory;
  n.agent = agent;
  n.pose = pose;
  n.time_s = time_s;
  n.position = p;
  const TopoNodeId id = push_node(n);
  pose_nodes_[{agent, pose}] = id;
  grid_insert(id);
  auto& line = timelines_[agent];
  // After every node of the same time, so equal times keep arrival order.
  const auto pos = std::upper_bound(
      line.begin(), line.end(), time_s,
      [](double t, const std::pair<double, TopoNodeId>& e) { return t < e.first; });
  // Plain ids and flags rather than std::optional: GCC's -Wmaybe-uninitialized
  // misfires on optionals here under -fsanitize=thread.
  const bool has_prev = pos != line.begin();
  const bool has_next = pos != line.end();
  const TopoNodeId prev = has_prev ? std::prev(pos)->second : TopoNodeId{};
  const TopoNodeId next = has_next ? pos->second : TopoNodeId{};
  line.insert(pos, {time_s, id});
  if (has_prev && has_next) {
    // The new node sits between them: the trajectory goes through it.
    const auto& adj = adjacency_[prev];
    const auto e = std::find_if(adj.begin(), adj.end(), [&](const TopoEdge& x) {
      return x.to == next && x.kind == TopoEdgeKind::kTrajectory;
    });
    if (e != adj.end()) remove_edge(prev, next);
  }
  if (has_prev) add_edge(prev, id, TopoEdgeKind::kTrajectory);
  if (has_next) add_edge(id, next, TopoEdgeKind::kTrajectory);
  return id;
}

bool TopometricMap::move_pose(AgentId agent, PoseId pose, const Vec3& p) {
  if (!is_finite(p)) return false;
  const auto it = pose_nodes_.find({agent, pose});
  if (it == pose_nodes_.end()) return false;
  grid_erase(it->second);
  nodes_[it->second].position = p;
  grid_insert(it->second);
  return true;
}

std::optional<TopoNodeId> TopometricMap::node_of_pose(AgentId agent, PoseId pose) const {
  const auto it = pose_nodes_.find({agent, pose});
  if (it == pose_nodes_.end()) return std::nullopt;
  return it->second;
}

std::optional<TopoNodeId> TopometricMap::latest_node(AgentId agent) const {
  const auto it = timelines_.find(agent);
  if (it == timelines_.end() || it->second.empty()) return std::nullopt;
  return it->second.back().second;
}

Status TopometricMap::add_detected_edge(TopoNodeId a, TopoNodeId b) {
  if (a >= nodes_.size() || b >= nodes_.size()) {
    return make_error(ErrorCode::kInvalidArgument, "detected edge names an unknown node");
  }
  if (a == b) return make_error(ErrorCode::kInvalidArgument, "detected edge is a self loop");
  if (nodes_[a].kind != TopoNodeKind::kTrajectory || nodes_[b].kind != TopoNodeKind::kTrajectory) {
    return make_error(ErrorCode::kInvalidArgument, "detected edges join trajectory nodes only");
  }
  add_edge(a, b, TopoEdgeKind::kDetected);
  return Ok{};
}

std::optional<TopoNodeId> TopometricMap::attach_target(AgentId owner, double time_s,
                                                       const Vec3& goal) const {
  const auto it = timelines_.find(owner);
  if (it != timelines_.end() && !it->second.empty()) {
    const auto& line = it->second;
    const auto pos = std::lower_bound(
        line.begin(), line.end(), time_s,
        [](const std::pair<double, TopoNodeId>& e, double t) { return e.first < t; });
    if (pos == line.begin()) return pos->second;
    if (pos == line.end()) return std::prev(pos)->second;
    // Ties go to the earlier node.
    const auto before = std::prev(pos);
    return (time_s - before->first <= pos->first - time_s) ? before->second : pos->second;
  }
  return nearest_node(goal);
}

Result<TopoNodeId> TopometricMap::set_frontier(const FrontierKey& key, const Vec3& goal,
                                               double updated_s) {
  if (!is_finite(goal) || !std::isfinite(updated_s)) {
    return make_error(ErrorCode::kNonFinite, "frontier goal or time is not finite");
  }
  const std::optional<TopoNodeId> anchor = attach_target(key.owner, updated_s, goal);
  if (!anchor) {
    return make_error(ErrorCode::kDegenerateInput, "no trajectory node to hang the frontier from");
  }
  TopoNodeId id;
  const auto it = frontier_nodes_.find(key);
  if (it != frontier_nodes_.end()) {
    id = it->second;
    while (!adjacency_[id].empty()) remove_edge(id, adjacency_[id].front().to);
  } else if (!free_frontier_nodes_.empty()) {
    id = free_frontier_nodes_.back();
    free_frontier_nodes_.pop_back();
  } else {
    id = push_node(TopoNode{});
  }
  TopoNode& n = nodes_[id];
  n.kind = TopoNodeKind::kFrontier;
  n.agent = key.owner;
  n.pose = 0;
  n.time_s = updated_s;
  n.position = goal;
  n.frontier = key;
  frontier_nodes_[key] = id;
  add_edge(id, *anchor, TopoEdgeKind::kFrontier);
  return id;
}

bool TopometricMap::remove_frontier(const FrontierKey& key) {
  const auto it = frontier_nodes_.find(key);
  if (it == frontier_nodes_.end()) return false;
  const TopoNodeId id = it->second;
  while (!adjacency_[id].empty()) remove_edge(id, adjacency_[id].front().to);
  frontier_nodes_.erase(it);
  free_frontier_nodes_.push_back(id);
  return true;
}

std::optional<TopoNodeId> TopometricMap::frontier_node(const FrontierKey& key) const {
  const auto it = frontier_nodes_.find(key);
  if (it == frontier_nodes_.end()) return std::nullopt;
  return it->second;
}

std::optional<TopoNodeId> TopometricMap::frontier_anchor(const FrontierKey& key) const {
  const auto id = frontier_node(key);
  if (!id || adjacency_[*id].empty()) return std::nullopt;
  return adjacency_[*id].front().to;
}

std::size_t TopometricMap::link_agents(const EdgeFilter& accept) {
  const double r = options_.link_radius_m;
  if (r <= 0.0) return 0;
  std::size_t added = 0;
  for (TopoNodeId i = 0; i < nodes_.size(); ++i) {
    if (nodes_[i].kind != TopoNodeKind::kTrajectory) continue;
    const Vec3& p = nodes_[i].position;
    const std::int64_t cx = coord(p.x(), cell_m_);
    const std::int64_t cy = coord(p.y(), cell_m_);
    const std::int64_t cz = coord(p.z(), cell_m_);
    std::vector<TopoNodeId> near;
    for (std::int64_t dz = -1; dz <= 1; ++dz) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = grid_.find(pack(cx + dx, cy + dy, cz + dz));
          if (it == grid_.end()) continue;
          for (const TopoNodeId j : it->second) {
            if (j > i) near.push_back(j);
          }
        }
      }
    }
    std::sort(near.begin(), near.end());
    for (const TopoNodeId j : near) {
      const TopoNode& a = nodes_[i];
      const TopoNode& b = nodes_[j];
      if (a.agent == b.agent && !options_.link_same_agent) continue;
      if ((a.position - b.position).norm() >= r || connected(i, j)) continue;
      if (accept && !accept(a, b)) continue;
      if (add_edge(i, j, TopoEdgeKind::kAgentLink)) ++added;
    }
  }
  return added;
}

std::size_t TopometricMap::merge(const TopometricMap& other, const EdgeFilter& accept) {
  std::size_t added = 0;
  std::vector<std::optional<TopoNodeId>> mapped(other.nodes_.size());
  for (TopoNodeId i = 0; i < other.nodes_.size(); ++i) {
    const TopoNode& n = other.nodes_[i];
    if (n.kind != TopoNodeKind::kTrajectory) continue;
    if (const auto here = node_of_pose(n.agent, n.pose)) {
      mapped[i] = *here;
      continue;
    }
    // Imported without its trajectory edges; other's own edges come next.
    const TopoNodeId id = push_node(n);
    pose_nodes_[{n.agent, n.pose}] = id;
    grid_insert(id);
    auto& line = timelines_[n.agent];
    const auto pos = std::upper_bound(
        line.begin(), line.end(), n.time_s,
        [](double t, const std::pair<double, TopoNodeId>& e) { return t < e.first; });
    line.insert(pos, {n.time_s, id});
    mapped[i] = id;
    ++added;
  }
  for (TopoNodeId i = 0; i < other.nodes_.size(); ++i) {
    if (!mapped[i]) continue;
    for (const TopoEdge& e : other.adjacency_[i]) {
      if (e.to > i && mapped[e.to]) add_edge(*mapped[i], *mapped[e.to], e.kind);
    }
  }
  for (const auto& [key, oid] : other.frontier_nodes_) {
    const TopoNode& n = other.nodes_[oid];
    const auto mine = frontier_node(key);
    if (mine && nodes_[*mine].time_s >= n.time_s) continue;
    const auto anchor = other.frontier_anchor(key);
    if (!mine) ++added;
    auto r = set_frontier(key, n.position, n.time_s);
    if (!r.ok()) continue;
    if (anchor && mapped[*anchor] && !connected(r.value(), *mapped[*anchor])) {
      // Keep other's attachment: it knew the owner's trajectory at that time.
      remove_edge(r.value(), adjacency_[r.value()].front().to);
      add_edge(r.value(), *mapped[*anchor], TopoEdgeKind::kFrontier);
    }
  }
  link_agents(accept);
  return added;
}

std::optional<TopoNodeId> TopometricMap::nearest_node(const Vec3& p,
                                                      std::optional<AgentId> agent) const {
  if (!is_finite(p)) return std::nullopt;
  std::optional<TopoNodeId> best;
  double best_d = kInf;
  auto consider = [&](TopoNodeId id) {
    const TopoNode& n = nodes_[id];
    if (agent && n.agent != *agent) return;
    const double d = (n.position - p).norm();
    if (d < best_d || (d == best_d && best && id < *best)) {
      best_d = d;
      best = id;
    }
  };
  // Rings of cells outwards; a node in ring k is at least (k - 1) cells away.
  const std::int64_t cx = coord(p.x(), cell_m_);
  const std::int64_t cy = coord(p.y(), cell_m_);
  const std::int64_t cz = coord(p.z(), cell_m_);
  constexpr std::int64_t kMaxRing = 4;
  for (std::int64_t k = 0; k <= kMaxRing; ++k) {
    if (best && static_cast<double>(k - 1) * cell_m_ > best_d) return best;
    for (std::int64_t dz = -k; dz <= k; ++dz) {
      for (std::int64_t dy = -k; dy <= k; ++dy) {
        for (std::int64_t dx = -k; dx <= k; ++dx) {
          if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != k) continue;
          const auto it = grid_.find(pack(cx + dx, cy + dy, cz + dz));
          if (it == grid_.end()) continue;
          for (const TopoNodeId id : it->second) consider(id);
        }
      }
    }
  }
  if (best && static_cast<double>(kMaxRing) * cell_m_ > best_d) return best;
  // Far from every node: scan them all.
  for (const auto& [key, id] : pose_nodes_) consider(id);
  return best;
}

std::vector<TopoNodeId> TopometricMap::nodes_within(const Vec3& p, double radius_m,
                                                    std::optional<AgentId> agent) const {
  std::vector<TopoNodeId> out;
  if (!is_finite(p) || !(radius_m >= 0.0) || !std::isfinite(radius_m)) return out;
  auto consider = [&](TopoNodeId id) {
    const TopoNode& n = nodes_[id];
    if (agent && n.agent != *agent) return;
    if ((n.position - p).norm() <= radius_m) out.push_back(id);
  };
  constexpr double kMaxReach = 8.0;  // cells each way; beyond, scan every node
  if (radius_m / cell_m_ > kMaxReach) {
    for (const auto& [key, id] : pose_nodes_) consider(id);
  } else {
    const auto reach = static_cast<std::int64_t>(std::ceil(radius_m / cell_m_));
    const std::int64_t cx = coord(p.x(), cell_m_);
    const std::int64_t cy = coord(p.y(), cell_m_);
    const std::int64_t cz = coord(p.z(), cell_m_);
    for (std::int64_t dz = -reach; dz <= reach; ++dz) {
      for (std::int64_t dy = -reach; dy <= reach; ++dy) {
        for (std::int64_t dx = -reach; dx <= reach; ++dx) {
          const auto it = grid_.find(pack(cx + dx, cy + dy, cz + dz));
          if (it == grid_.end()) continue;
          for (const TopoNodeId id : it->second) consider(id);
        }
      }
    }
  }
  std::sort(out.begin(), out.end(), [&](TopoNodeId a, TopoNodeId b) {
    const double da = (nodes_[a].position - p).norm();
    const double db = (nodes_[b].position - p).norm();
    return da != db ? da < db : a < b;
  });
  return out;
}

std::optional<TopoPath> TopometricMap::shortest_path(TopoNodeId from, TopoNodeId to) const {
  if (from >= nodes_.size() || to >= nodes_.size()) return std::nullopt;
  const Vec3& goal = nodes_[to].position;
  std::vector<double> g(nodes_.size(), kInf);
  std::vector<TopoNodeId> parent(nodes_.size(), from);
  std::vector<std::uint8_t> closed(nodes_.size(), 0);
  using Item = std::tuple<double, TopoNodeId>;  // f, node: ties by id, deterministic
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  g[from] = 0.0;
  open.emplace((nodes_[from].position - goal).norm(), from);
  while (!open.empty()) {
    const auto [f, u] = open.top();
    open.pop();
    if (closed[u]) continue;
    closed[u] = 1;
    if (u == to) break;
    for (const TopoEdge& e : adjacency_[u]) {
      if (closed[e.to]) continue;
      const double ng = g[u] + edge_length(u, e.to);
      if (ng < g[e.to]) {
        g[e.to] = ng;
        parent[e.to] = u;
        open.emplace(ng + (nodes_[e.to].position - goal).norm(), e.to);
      }
    }
  }
  if (!closed[to]) return std::nullopt;
  TopoPath path;
  for (TopoNodeId v = to;; v = parent[v]) {
    path.nodes.push_back(v);
    if (v == from) break;
  }
  std::reverse(path.nodes.begin(), path.nodes.end());
  for (const TopoNodeId v : path.nodes) path.waypoints.push_back(nodes_[v].position);
  path.length_m = g[to];
  return path;
}

std::vector<double> TopometricMap::distances_from(TopoNodeId from) const {
  std::vector<double> d(nodes_.size(), kInf);
  if (from >= nodes_.size()) return d;
  using Item = std::tuple<double, TopoNodeId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  d[from] = 0.0;
  open.emplace(0.0, from);
  while (!open.empty()) {
    const auto [du, u] = open.top();
    open.pop();
    if (du > d[u]) continue;
    for (const TopoEdge& e : adjacency_[u]) {
      const double nd = du + edge_length(u, e.to);
      if (nd < d[e.to]) {
        d[e.to] = nd;
        open.emplace(nd, e.to);
      }
    }
  }
  return d;
}

std::optional<TopoPath> TopometricMap::path_to_frontier(const Vec3& from, const FrontierKey& key,
                                                        std::optional<AgentId> start_agent) const {
  const auto target = frontier_node(key);
  if (!target) return std::nullopt;
  const auto start = nearest_node(from, start_agent);
  if (!start) return std::nullopt;
  auto path = shortest_path(*start, *target);
  if (path) path->length_m += (nodes_[*start].position - from).norm();
  return path;
}

std::optional<double> TopometricMap::distance_to_frontier(
    const Vec3& from, const FrontierKey& key, std::optional<AgentId> start_agent) const {
  const auto path = path_to_frontier(from, key, start_agent);
  if (!path) return std::nullopt;
  return path->length_m;
}

TopometricMap::FrontierDistances::FrontierDistances(const TopometricMap& map, const Vec3& from,
                                                    std::optional<AgentId> start_agent)
    : map_(&map), from_(from), start_agent_(start_agent) {}

void TopometricMap::FrontierDistances::search() {
  if (searched_) return;
  searched_ = true;
  start_ = map_->nearest_node(from_, start_agent_);
  if (start_) {
    metres_ = map_->distances_from(*start_);
    leg_m_ = (map_->nodes_[*start_].position - from_).norm();
  }
}

std::optional<double> TopometricMap::FrontierDistances::to_position(const Vec3& p) {
  search();
  if (!start_ || !is_finite(p)) return std::nullopt;
  const auto target = map_->nearest_node(p);
  if (!target || *target >= metres_.size() || !std::isfinite(metres_[*target])) {
    return std::nullopt;
  }
  return metres_[*target] + leg_m_ + (map_->nodes_[*target].position - p).norm();
}

std::optional<double> TopometricMap::FrontierDistances::operator()(const FrontierKey& key) {
  search();
  if (!start_) return std::nullopt;
  const auto target = map_->frontier_node(key);
  if (!target || *target >= metres_.size() || !std::isfinite(metres_[*target])) {
    return std::nullopt;
  }
  return metres_[*target] + leg_m_;
}

std::size_t waypoints_behind(const std::vector<Vec3>& route, const Vec3& from, double max_leg_m,
                             const std::function<bool(const Vec3&, double)>& reaches) {
  std::size_t first = 0;
  while (first + 1 < route.size()) {
    const Vec3& a = route[first];
    const Vec3& b = route[first + 1];
    if (!((b - from).norm() <= max_leg_m)) break;
    if (!reaches(b, (a - from).norm() + (b - a).norm())) break;
    ++first;
  }
  return first;
}

}  // namespace sightline::core
