#include "sightline/server/team_planner.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <set>
#include <thread>
#include <utility>

#include "sightline/core/assignment.h"

namespace sightline::server {
namespace {

core::Error not_found(std::string message) {
  return core::Error{core::ErrorCode::kNotFound, std::move(message)};
}

std::string name_of(const core::FrontierKey& k) {
  return "frontier " + std::to_string(k.owner) + "/" + std::to_string(k.uid);
}

}  // namespace

core::Status validate(const TeamPlannerOptions& o) {
  if (auto s = core::validate(o.topometric); !s) {
    return core::Error{s.error().code, "topometric." + s.error().message};
  }
  if (auto s = core::validate(o.discount); !s) {
    return core::Error{s.error().code, "discount." + s.error().message};
  }
  if (!(o.min_distance_m > 0.0 && o.min_distance_m <= 1000.0)) {
    return core::Error{core::ErrorCode::kInvalidArgument, "min_distance_m must be in (0, 1000]"};
  }
  if (o.max_frontiers < 1 || o.max_frontiers > 100000) {
    return core::Error{core::ErrorCode::kInvalidArgument, "max_frontiers must be in [1, 100000]"};
  }
  if (o.threads < 0 || o.threads > 64) {
    return core::Error{core::ErrorCode::kInvalidArgument, "threads must be in [0, 64]"};
  }
  if (o.max_agents < 1 || o.max_agents > 1024) {
    return core::Error{core::ErrorCode::kInvalidArgument, "max_agents must be in [1, 1024]"};
  }
  if (!(o.observe_margin_m >= 0.0 && o.observe_margin_m <= 10.0)) {
    return core::Error{core::ErrorCode::kInvalidArgument, "observe_margin_m must be in [0, 10]"};
  }
  if (!(o.observe_extent_sigmas >= 0.0 && o.observe_extent_sigmas <= 10.0)) {
    return core::Error{core::ErrorCode::kInvalidArgument,
                       "observe_extent_sigmas must be in [0, 10]"};
  }
  if (!(o.observe_range_m > 0.0 && o.observe_range_m <= 1000.0)) {
    return core::Error{core::ErrorCode::kInvalidArgument, "observe_range_m must be in (0, 1000]"};
  }
  return core::Ok{};
}

namespace {

std::shared_ptr<const core::StarMeshIndex> index_of(const api::Viewpoint& v) {
  // World vertices (the index makes them relative to the origin itself).
  std::vector<core::Vec3f> vertices;
  vertices.reserve(v.mesh.vertices.size());
  for (const core::Vec3& p : v.mesh.vertices) vertices.push_back(p.cast<float>());
  return std::make_shared<const core::StarMeshIndex>(v.position, std::move(vertices),
                                                     v.mesh.triangles);
}

}  // namespace

std::shared_ptr<const core::StarMeshIndex> ViewpointIndexCache::get(
    const std::shared_ptr<const api::Viewpoint>& viewpoint) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto it = entries_.find(viewpoint.get());
    if (it != entries_.end() && it->second.viewpoint.lock() == viewpoint) return it->second.index;
  }
  auto index = index_of(*viewpoint);  // outside the lock: the costly part
  const std::lock_guard<std::mutex> lock(mutex_);
  entries_[viewpoint.get()] = {viewpoint, index};
  return index;
}

void ViewpointIndexCache::prune() {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::erase_if(entries_, [](const auto& kv) { return kv.second.viewpoint.expired(); });
}

std::size_t ViewpointIndexCache::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

bool can_reach_observer(storage::AgentKind agent, storage::AgentKind owner) {
  return !(agent == storage::AgentKind::kUgv && owner == storage::AgentKind::kUav);
}

TeamPlanner::TeamPlanner(const TeamPlannerOptions& options)
    : options_(options), map_(options.topometric) {}

core::Result<TeamPlanner> TeamPlanner::build(const MissionState& state,
                                             const TeamPlannerOptions& options,
                                             ViewpointIndexCache* cache) {
  if (auto s = validate(options); !s) return s.error();
  TeamPlanner p(options);
  p.revision_ = state.revision;

  // Trajectory nodes per agent in time order (add_trajectory_node joins each
  // to its neighbours in time, as the agent joined them).
  std::vector<std::pair<const api::TopoNodeRef*, const api::TopoNode*>> nodes;
  nodes.reserve(state.topo_nodes.size());
  for (const auto& [ref, n] : state.topo_nodes) {
    if (n.kind == core::TopoNodeKind::kTrajectory) nodes.emplace_back(&ref, &n);
  }
  std::sort(nodes.begin(), nodes.end(), [](const auto& a, const auto& b) {
    if (a.first->agent != b.first->agent) return a.first->agent < b.first->agent;
    if (a.second->stamp_s != b.second->stamp_s) return a.second->stamp_s < b.second->stamp_s;
    return a.first->node_id < b.first->node_id;
  });
  std::map<api::TopoNodeRef, core::TopoNodeId> ids;
  core::DiscountSet trajectory_points(options.discount);
  for (const auto& [ref, n] : nodes) {
    auto id = p.map_.add_trajectory_node(ref->agent, n->pose, n->stamp_s, n->position);
    if (!id) {
      ++p.skipped_;  // e.g. two nodes of one pose
      continue;
    }
    ids.emplace(*ref, *id);
    trajectory_points.add(core::DiscountPointKind::kTrajectory, ref->agent, n->position);
  }
  for (const auto& [key, e] : state.topo_edges) {
    if (e.kind != api::TopoEdgeKind::kTraversable) continue;  // trajectory edges: implied
    const auto a = ids.find({key.agent, key.from});
    const auto b = ids.find({key.agent, key.to});
    if (a == ids.end() || b == ids.end() || !p.map_.add_detected_edge(a->second, b->second)) {
      ++p.skipped_;
    }
  }
  p.map_.link_agents();

  for (const auto& [id, a] : state.agents) {
    AgentPlace place;
    if (a.latest_pose) {
      place.position = a.latest_pose->pose.translation();
    } else if (a.status) {
      place.position = a.status->position;
    } else {
      continue;
    }
    if (a.status) {
      place.goal = a.status->goal;
      place.mission_area = a.status->mission_area;
    }
    place.kind = a.kind;
    p.agents_.emplace(id, place);
  }

  if (p.map_.node_count() == 0) {
    p.compress();
    return p;  // frontiers need a node to hang from
  }
  // Viewpoints on a grid of observe_range_m cells: a frontier looks at the
  // 27 cells around its own only.
  const double cell = options.observe_range_m;
  const auto cell_of = [cell](const core::Vec3& q) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(q.x() / cell)),
                                       static_cast<std::int64_t>(std::floor(q.y() / cell)),
                                       static_cast<std::int64_t>(std::floor(q.z() / cell))};
  };
  std::map<std::array<std::int64_t, 3>, std::vector<const api::Viewpoint*>> grid;
  std::map<const api::Viewpoint*, const std::shared_ptr<const api::Viewpoint>*> owners;
  if (options.prune_observed) {
    for (const auto& [key, v] : state.viewpoints) {
      if (!v || v->mesh.triangles.empty() || !v->position.allFinite()) continue;
      grid[cell_of(v->position)].push_back(v.get());
      owners[v.get()] = &v;
    }
  }
  std::map<const api::Viewpoint*, std::shared_ptr<const core::StarMeshIndex>> local;
  const auto index = [&](const api::Viewpoint* v) {
    if (cache) return cache->get(*owners.at(v));
    auto& slot = local[v];
    if (!slot) slot = index_of(*v);
    return slot;
  };
  const auto observer_of = [&](const core::FrontierSummary& f) -> std::optional<api::ViewpointKey> {
    const core::Vec3& m = f.gaussian.mean;
    if (grid.empty() || !m.allFinite()) return std::nullopt;
    const auto c = cell_of(m);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (const api::Viewpoint* v : it->second) {
            if (v->agent == f.owner) continue;  // its own views made it
            const double r = (m - v->position).norm();
            if (!(r > 0.0 && r <= options.observe_range_m)) continue;
            // The frontier's far side along the teammate's ray.
            const core::Vec3 u = (m - v->position) / r;
            const double q = u.dot(f.gaussian.covariance * u);
            if (!std::isfinite(q)) continue;  // (ingest rejects such covariances)
            const double spread = std::sqrt(std::max(0.0, q));
            const core::Vec3 far = m + options.observe_extent_sigmas * spread * u;
            if (far.allFinite() &&
                index(v)->observes(far, options.observe_margin_m, options.observe_range_m)) {
              return api::ViewpointKey{v->agent, v->viewpoint_id};
            }
          }
        }
      }
    }
    return std::nullopt;
  };

  for (const auto& [key, f] : state.frontiers) {
    FrontierEntry e;
    e.observed_by = observer_of(f);
    e.key = key;
    if (const auto owner = state.agents.find(key.owner); owner != state.agents.end()) {
      e.owner_kind = owner->second.kind;
    }
    e.has_observer = f.observer.has_value();
    e.goal = f.observer ? *f.observer : f.gaussian.mean;
    e.mean = f.gaussian.mean;
    e.reward = f.reward;
    e.trajectory_discount = trajectory_points.factor(e.goal);
    auto node = p.map_.set_frontier(key, e.goal, f.updated_s);
    if (!node) {
      ++p.skipped_;
      continue;
    }
    e.node = *node;
    p.frontier_index_.emplace(key, p.frontiers_.size());
    p.frontiers_.push_back(e);
  }
  p.compress();
  return p;
}

std::optional<api::ViewpointKey> TeamPlanner::observed_by(const core::FrontierKey& frontier) const {
  const auto it = frontier_index_.find(frontier);
  if (it == frontier_index_.end()) return std::nullopt;
  return frontiers_[it->second].observed_by;
}

void TeamPlanner::compress() {
  const std::size_t n = map_.node_count();
  // Leaves: one neighbour, which has others (a two-node component keeps
  // both as junctions).
  std::vector<char> leaf(n, 0);
  for (core::TopoNodeId u = 0; u < n; ++u) {
    const auto& e = map_.edges(u);
    if (e.size() == 1 && map_.edges(e[0].to).size() >= 2) leaf[u] = 1;
  }
  const auto core_edges = [&](core::TopoNodeId u) {
    std::size_t k = 0;
    for (const core::TopoEdge& e : map_.edges(u)) k += leaf[e.to] == 0 ? 1 : 0;
    return k;
  };
  std::vector<char> junction(n, 0);
  for (core::TopoNodeId u = 0; u < n; ++u) {
    if (leaf[u] == 0 && core_edges(u) != 2) junction[u] = 1;
  }
  // A ring of two-neighbour nodes has no junction to walk from: one of its
  // nodes becomes one.
  for (core::TopoNodeId u = 0; u < n; ++u) {
    if (leaf[u] != 0 || junction[u] != 0) continue;
    core::TopoNodeId prev = u;
    core::TopoNodeId cur = u;
    bool closed = false;
    for (std::size_t steps = 0; steps <= n; ++steps) {
      core::TopoNodeId next = cur;
      for (const core::TopoEdge& e : map_.edges(cur)) {
        if (leaf[e.to] == 0 && e.to != prev) {
          next = e.to;
          break;
        }
      }
      if (junction[next] != 0 || next == cur) break;  // reaches a junction: a chain
      prev = cur;
      cur = next;
      if (cur == u) {
        closed = true;
        break;
      }
    }
    if (closed) junction[u] = 1;
  }
  junction_of_.assign(n, kNoJunction);
  junctions_.clear();
  for (core::TopoNodeId u = 0; u < n; ++u) {
    if (junction[u] != 0) {
      junction_of_[u] = static_cast<std::uint32_t>(junctions_.size());
      junctions_.push_back(u);
    }
  }
  chain_.assign(n, ChainPlace{});
  std::vector<std::vector<std::pair<std::uint32_t, double>>> adjacency(junctions_.size());
  std::vector<core::TopoNodeId> inside;
  std::vector<double> along;  // distance from a to each inside node
  std::uint32_t chains = 0;
  for (std::uint32_t j = 0; j < junctions_.size(); ++j) {
    const core::TopoNodeId a = junctions_[j];
    for (const core::TopoEdge& first : map_.edges(a)) {
      if (leaf[first.to] != 0) continue;
      // Walk from a through two-neighbour nodes to the next junction.
      inside.clear();
      along.clear();
      core::TopoNodeId prev = a;
      core::TopoNodeId cur = first.to;
      double length = map_.edge_length(a, cur);
      bool stuck = false;
      while (junction_of_[cur] == kNoJunction) {
        inside.push_back(cur);
        along.push_back(length);
        core::TopoNodeId next = cur;
        for (const core::TopoEdge& e : map_.edges(cur)) {
          if (leaf[e.to] == 0 && e.to != prev) {
            next = e.to;
            break;
          }
        }
        if (next == cur || inside.size() > n) {
          stuck = true;  // cannot happen: two non-leaf neighbours, rings cut above
          break;
        }
        length += map_.edge_length(cur, next);
        prev = cur;
        cur = next;
      }
      if (stuck) continue;
      const std::uint32_t b = junction_of_[cur];
      // Each chain is walked from both ends; keep it once (from the lower
      // junction, or from a for a loop back to itself).
      if (b < j) continue;
      if (b == j && !inside.empty() && inside.front() > inside.back()) continue;
      if (b != j) {
        adjacency[j].emplace_back(b, length);
        adjacency[b].emplace_back(j, length);
      }
      for (std::size_t k = 0; k < inside.size(); ++k) {
        chain_[inside[k]] = ChainPlace{j, b, along[k], length - along[k], 0.0, chains};
      }
      ++chains;
    }
  }
  // Leaves hang from their parent: a junction, or a place along a chain.
  for (core::TopoNodeId u = 0; u < n; ++u) {
    if (leaf[u] == 0) continue;
    const core::TopoNodeId parent = map_.edges(u)[0].to;
    const double spur = map_.edge_length(u, parent);
    if (const std::uint32_t jp = junction_of_[parent]; jp != kNoJunction) {
      chain_[u] = ChainPlace{jp, jp, 0.0, 0.0, spur, kNoJunction};
    } else {
      chain_[u] = chain_[parent];
      chain_[u].spur = spur;
    }
  }
  row_start_.assign(junctions_.size() + 1, 0);
  arcs_.clear();
  for (std::uint32_t j = 0; j < junctions_.size(); ++j) {
    row_start_[j] = static_cast<std::uint32_t>(arcs_.size());
    for (const auto& [b, len] : adjacency[j]) {
      arcs_.push_back(Arc{b, len});
    }
  }
  row_start_[junctions_.size()] = static_cast<std::uint32_t>(arcs_.size());
}

double TeamPlanner::distance_to(const std::vector<double>& distance, double lead,
                                core::TopoNodeId start, core::TopoNodeId node) const {
  const double inf = std::numeric_limits<double>::infinity();
  if (node >= junction_of_.size()) return inf;
  if (node == start) return lead;
  if (const std::uint32_t j = junction_of_[node]; j != kNoJunction) return distance[j];
  const ChainPlace& t = chain_[node];
  if (t.a == kNoJunction) return inf;
  double best = std::min(distance[t.a] + t.to_a, distance[t.b] + t.to_b) + t.spur;
  // Start and target on one chain: also straight along it.
  if (start < chain_.size() && junction_of_[start] == kNoJunction) {
    const ChainPlace& s = chain_[start];
    if (s.chain != kNoJunction && s.chain == t.chain) {
      best = std::min(best, lead + s.spur + std::abs(s.to_a - t.to_a) + t.spur);
    }
  }
  return best;
}

namespace {

// Dijkstra's queue: a radix heap (Ahuja, Mehlhorn, Orlin and Tarjan) over the
// distance's float bits. A non-negative float's bits order like the float,
// and Dijkstra pops keys in non-decreasing order, so a key is kept in the
// bucket of the highest bit in which it differs from the last key popped;
// a pop empties the lowest non-empty bucket into lower ones. Each entry moves
// down at most 32 times and usually once or twice: about 20 % faster than
// std::priority_queue on the assignment bench (docs/benchmarks.md). The float
// is only the order; distances accumulate in doubles, and a node improved
// after it was popped (within float rounding) is pushed again, so results
// are exact.
std::uint32_t order_key(double d) {
  const auto f = static_cast<float>(std::min(d, static_cast<double>(FLT_MAX)));
  std::uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

class RadixHeap {
 public:
  struct Entry {
    std::uint32_t key;
    std::uint32_t value;
  };

  bool empty() const { return size_ == 0; }

  /// key must not be below the last popped key (Dijkstra's monotonicity).
  void push(std::uint32_t key, std::uint32_t value) {
    buckets_[bucket_of(key)].push_back(Entry{key, value});
    ++size_;
  }

  /// The entry with the least key. The heap must not be empty.
  Entry pop() {
    if (buckets_[0].empty()) {
      std::size_t i = 1;
      while (buckets_[i].empty()) ++i;
      std::vector<Entry>& b = buckets_[i];
      std::uint32_t least = b.front().key;
      for (const Entry& e : b) least = std::min(least, e.key);
      last_ = least;
      for (const Entry& e : b) buckets_[bucket_of(e.key)].push_back(e);
      b.clear();
    }
    const Entry e = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    return e;
  }

 private:
  std::size_t bucket_of(std::uint32_t key) const {
    const std::uint32_t x = key ^ last_;
    return x == 0 ? 0 : 32 - static_cast<std::size_t>(std::countl_zero(x));
  }

  std::array<std::vector<Entry>, 33> buckets_;
  std::uint32_t last_ = 0;
  std::size_t size_ = 0;
};

}  // namespace

std::vector<double> TeamPlanner::junction_distances_from(core::TopoNodeId from) const {
  const std::size_t n = junctions_.size();
  std::vector<double> d(n, std::numeric_limits<double>::infinity());
  RadixHeap heap;
  const auto seed = [&](std::uint32_t j, double dist) {
    if (dist < d[j]) {
      d[j] = dist;
      heap.push(order_key(dist), j);
    }
  };
  if (from < junction_of_.size()) {
    if (junction_of_[from] != kNoJunction) {
      seed(junction_of_[from], 0.0);
    } else if (chain_[from].a != kNoJunction) {
      // Inside a chain, or a leaf (its spur first).
      seed(chain_[from].a, chain_[from].to_a + chain_[from].spur);
      seed(chain_[from].b, chain_[from].to_b + chain_[from].spur);
    }
  }
  while (!heap.empty()) {
    const RadixHeap::Entry top = heap.pop();
    const std::uint32_t u = top.value;
    if (order_key(d[u]) != top.key) continue;  // superseded by a shorter one
    const double du = d[u];
    for (std::uint32_t k = row_start_[u]; k < row_start_[u + 1]; ++k) {
      const std::uint32_t v = arcs_[k].to;
      const double nd = du + arcs_[k].length_m;
      if (nd < d[v]) {
        d[v] = nd;
        heap.push(order_key(nd), v);
      }
    }
  }
  return d;
}

std::optional<core::TopoNodeId> TeamPlanner::start_node(core::AgentId agent,
                                                        const core::Vec3& p) const {
  if (auto own = map_.nearest_node(p, agent)) return own;
  return map_.nearest_node(p);
}

core::Result<std::pair<core::Vec3, core::TopoNodeId>> TeamPlanner::resolve(
    const RouteEnd& end) const {
  if (const auto* agent = std::get_if<core::AgentId>(&end)) {
    const auto it = agents_.find(*agent);
    if (it == agents_.end()) {
      return not_found("agent " + std::to_string(*agent) + " has no known position");
    }
    const auto node = start_node(*agent, it->second.position);
    if (!node) return not_found("the map has no node");
    return std::make_pair(it->second.position, *node);
  }
  if (const auto* point = std::get_if<core::Vec3>(&end)) {
    if (!point->allFinite()) {
      return core::Error{core::ErrorCode::kInvalidArgument, "route point is not finite"};
    }
    const auto node = map_.nearest_node(*point);
    if (!node) return not_found("the map has no node");
    return std::make_pair(*point, *node);
  }
  const auto& key = std::get<core::FrontierKey>(end);
  const auto it = frontier_index_.find(key);
  if (it == frontier_index_.end()) return not_found(name_of(key) + " is not alive");
  const FrontierEntry& f = frontiers_[it->second];
  return std::make_pair(f.goal, f.node);
}

core::Result<Route> TeamPlanner::route(const RouteEnd& from, const RouteEnd& to) const {
  auto a = resolve(from);
  if (!a) return a.error();
  auto b = resolve(to);
  if (!b) return b.error();
  const auto path = map_.shortest_path(a->second, b->second);
  if (!path) return not_found("no route: the two ends are not connected on the map");
  Route r;
  r.waypoints.reserve(path->waypoints.size() + 2);
  r.waypoints.push_back(a->first);
  for (const core::Vec3& w : path->waypoints) r.waypoints.push_back(w);
  r.waypoints.push_back(b->first);
  // Consecutive duplicates (a start or end on its node) add nothing.
  r.waypoints.erase(std::unique(r.waypoints.begin(), r.waypoints.end(),
                                [](const core::Vec3& x, const core::Vec3& y) {
                                  return (x - y).squaredNorm() < 1e-18;
                                }),
                    r.waypoints.end());
  for (std::size_t i = 1; i < r.waypoints.size(); ++i) {
    r.length_m += (r.waypoints[i] - r.waypoints[i - 1]).norm();
  }
  return r;
}

core::Result<AssignmentResult> TeamPlanner::assign(std::span<const core::AgentId> agents) const {
  const std::set<core::AgentId> wanted(agents.begin(), agents.end());
  if (wanted.size() > options_.max_agents) {
    return core::Error{core::ErrorCode::kLimitExceeded, std::to_string(wanted.size()) +
                                                            " agents exceed max_agents " +
                                                            std::to_string(options_.max_agents)};
  }
  AssignmentResult out;
  // Rows: agents on the map, with their distances to every junction (every
  // frontier node is one), searched on up to `threads` threads.
  struct Row {
    core::AgentId agent = 0;
    storage::AgentKind kind = storage::AgentKind::kUnknown;
    std::optional<std::pair<core::Vec3, core::Vec3>> area;
    core::TopoNodeId start = 0;
    double lead = 0.0;             // from the agent to its start node
    std::vector<double> distance;  // per junction, metres from the agent
  };
  std::vector<Row> rows;
  for (const core::AgentId a : wanted) {
    const auto it = agents_.find(a);
    const auto node = it == agents_.end() ? std::nullopt : start_node(a, it->second.position);
    if (!node) {
      out.agents_not_on_map.push_back(a);
      continue;
    }
    rows.push_back(Row{a,
                       it->second.kind,
                       it->second.mission_area,
                       *node,
                       (it->second.position - map_.node(*node).position).norm(),
                       {}});
  }
  const std::size_t hardware = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t workers = std::min(
      rows.size(), options_.threads == 0 ? hardware : static_cast<std::size_t>(options_.threads));
  std::atomic<std::size_t> next{0};
  const auto search = [&] {
    for (std::size_t i = next++; i < rows.size(); i = next++) {
      rows[i].distance = junction_distances_from(rows[i].start);
      for (double& d : rows[i].distance) d += rows[i].lead;
    }
  };
  {
    std::vector<std::jthread> pool;
    for (std::size_t w = 1; w < workers; ++w) pool.emplace_back(search);
    search();
  }
  const auto distance = [&](const Row& r, core::TopoNodeId node) {
    return distance_to(r.distance, r.lead, r.start, node);
  };
  // Columns: assignable frontiers (with an observer and a positive reward),
  // the highest rewards first up to max_frontiers.
  std::vector<const FrontierEntry*> cols;
  for (const FrontierEntry& f : frontiers_) {
    if (f.observed_by) {
      ++out.frontiers_pruned;
      continue;
    }
    if (f.has_observer && f.reward > 0.0 && std::isfinite(f.reward)) cols.push_back(&f);
  }
  if (cols.size() > options_.max_frontiers) {
    std::stable_sort(cols.begin(), cols.end(), [](const FrontierEntry* x, const FrontierEntry* y) {
      return x->reward > y->reward;
    });
    cols.resize(options_.max_frontiers);
  }
  out.frontiers_considered = cols.size();
  if (rows.empty() || cols.empty()) return out;

  // Goals of the agents that keep their own selection discount too.
  std::vector<core::Vec3> other_goals;
  for (const auto& [id, place] : agents_) {
    if (wanted.count(id) == 0 && place.goal && place.goal->allFinite()) {
      other_goals.push_back(*place.goal);
    }
  }
  std::vector<double> discount(cols.size());
  for (std::size_t j = 0; j < cols.size(); ++j) {
    double d = cols[j]->trajectory_discount;
    for (const core::Vec3& g : other_goals) {
      d *= core::discount_factor(options_.discount.rho, options_.discount.radius_m,
                                 core::discount_distance(options_.discount, cols[j]->goal, g));
    }
    discount[j] = d;
  }

  const double inf = std::numeric_limits<double>::infinity();
  core::CostMatrix costs(rows.size(), cols.size(), inf);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (!can_reach_observer(rows[i].kind, cols[j]->owner_kind)) continue;  // forbidden
      if (const auto& area = rows[i].area;
          area && !((cols[j]->mean.array() >= area->first.array()).all() &&
                    (cols[j]->mean.array() <= area->second.array()).all())) {
        ++out.outside_mission_area;
        continue;  // outside the agent's geofence: as it would choose
      }
      const double dist = distance(rows[i], cols[j]->node);
      if (!std::isfinite(dist)) continue;  // not connected: forbidden
      const double utility =
          cols[j]->reward * discount[j] / std::max(dist, options_.min_distance_m);
      if (utility > 0.0) costs.at(i, j) = -utility;
    }
  }
  // Staying without a task costs 0, so every pair of positive utility is
  // worth taking and forbidden pairs never are.
  auto solved = core::solve_assignment(costs, 0.0);
  if (!solved) return solved.error();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::int32_t j = solved->row_to_col[i];
    if (j < 0) continue;
    const FrontierEntry& f = *cols[static_cast<std::size_t>(j)];
    TeamTask t;
    t.agent = rows[i].agent;
    t.frontier = f.key;
    t.goal = f.goal;
    t.reward = f.reward;
    t.discount = discount[static_cast<std::size_t>(j)];
    t.distance_m = distance(rows[i], f.node);
    t.utility = -costs.at(i, static_cast<std::size_t>(j));
    out.total_utility += t.utility;
    out.tasks.push_back(t);
  }
  return out;
}

}  // namespace sightline::server
