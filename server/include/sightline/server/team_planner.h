#pragma once

// The base station's global planning (issue 6): the team's merged
// topometric map, A* routes on it, and the frontier-to-agent assignment.
//
// A TeamPlanner is built from one MissionState snapshot and is immutable:
// REST handlers and the assignment cycle build one per revision they need and
// share it read-only between threads.
//
// Map: every agent's trajectory nodes as it reported them (joined in time
// order, as the agent joins them), the traversable edges it detected, links
// between trajectory nodes of different agents closer than
// topometric.link_radius_m (places both drove through; core has no map to
// check walls against, see core/topometric_map.h), and one node per alive
// frontier at its observer (or, without one, its mean), hung from its owner's
// trajectory node closest in time to its last update.
//
// Assignment: utility(agent a, frontier f) = r_f * D_a(f) / max(dist(a, f),
// min_distance_m), where dist is the A* (here: Dijkstra from a, the same
// metric) path length from a's latest position over the merged map, and
// D_a(f) the eq. 14 discount at f's observer over L = every agent's
// trajectory nodes plus the current goals of agents not being assigned (those
// keep their own selection; the others' goals are what this assignment
// chooses). The assignment maximises the total utility with each frontier
// given to at most one agent and each agent at most one frontier (optimal,
// Jonker-Volgenant on the agents x frontiers matrix), so that the team
// spreads out where greedy choice sends two robots to the same place.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "sightline/core/frontier_discount.h"
#include "sightline/core/result.h"
#include "sightline/core/star_mesh_index.h"
#include "sightline/core/topometric_map.h"
#include "sightline/server/mission_state.h"

namespace sightline::server {

struct TeamPlannerOptions {
  core::TopometricOptions topometric;
  core::DiscountOptions discount;
  /// Path lengths below this count as this, metres: a frontier at an agent's
  /// feet gets a large utility, not an infinite one. Range (0, 1000].
  double min_distance_m = 1.0;
  /// Most frontiers considered by one assignment (the highest rewards first);
  /// bounds the matrix at max_agents x max_frontiers. Range [1, 100000].
  std::size_t max_frontiers = 20000;
  /// Most agents assigned at once. Range [1, 1024].
  std::size_t max_agents = 256;
  /// Threads for the agents' path searches in assign(); 0: one per core.
  /// Range [0, 64].
  int threads = 0;
  /// Cross-agent pruning, beyond the paper (whose agents could only discount
  /// near each other's trajectories): a frontier is not assigned when a
  /// teammate's stored viewpoint observed it, i.e. eq. 9's NotVis across
  /// agents on the frontier's summary: StarMeshIndex::observes of the point
  /// observe_extent_sigmas standard deviations of the frontier's Gaussian
  /// beyond its mean along the teammate's ray (the teammate's visible mesh
  /// lies at least observe_margin_m beyond that point, within
  /// observe_range_m of its sensor). The frontier stays in the map (routes
  /// reach it).
  bool prune_observed = true;
  /// Range [0, 10]. Where the frontier is seen edge-on, its points lie near
  /// its mean; a teammate that only saw the same boundary has its mesh there
  /// too, within this.
  double observe_margin_m = 0.25;
  /// Range [0, 10]. A frontier's mean lies inside its owner's visible
  /// region, not on its boundary: a cap of the range sphere (the typical
  /// open frontier) has its mean up to a few metres short of d_max, so a
  /// teammate at the same place, whose mesh there is the same sphere, would
  /// "observe" the mean. Measured in the dashboard's office run 10 s in: 60
  /// of 142 frontiers pruned on the mean, robots at the start pruning each
  /// other's, and 19 on the far side (docs/architecture.md). Testing it
  /// instead (the points of a uniform cap lie within about 1.7 sigma of its
  /// mean along the ray) leaves those alone.
  double observe_extent_sigmas = 2.0;
  /// d_max of the viewpoints, metres. Range (0, 1000].
  double observe_range_m = 9.0;
};

/// Ray-casting indices (StarMeshIndex) of stored viewpoints, kept across
/// planner builds: a viewpoint never changes (a new sample is a new object),
/// so each is indexed once. Thread-safe.
class ViewpointIndexCache {
 public:
  std::shared_ptr<const core::StarMeshIndex> get(
      const std::shared_ptr<const api::Viewpoint>& viewpoint);
  /// Forgets viewpoints no longer held by anyone.
  void prune();
  std::size_t size() const;

 private:
  struct Entry {
    std::weak_ptr<const api::Viewpoint> viewpoint;
    std::shared_ptr<const core::StarMeshIndex> index;
  };
  mutable std::mutex mutex_;
  std::map<const api::Viewpoint*, Entry> entries_;
};

core::Status validate(const TeamPlannerOptions& options);

/// Whether an agent of kind `agent` can go to the observer of a frontier
/// that an agent of kind `owner` reported. A UAV's observers are sampled in
/// free space, metres above any floor, so no UGV reaches them; every other
/// pair can (a UAV flies to a UGV's observer, which lies above the floor;
/// an unknown kind is not held against anyone).
bool can_reach_observer(storage::AgentKind agent, storage::AgentKind owner);

/// A place a route starts or ends at: an agent (its latest position), a
/// point (world, metres) or a frontier (its observer).
using RouteEnd = std::variant<core::AgentId, core::Vec3, core::FrontierKey>;

struct Route {
  /// Start position, then the map nodes' positions, then the end position.
  std::vector<core::Vec3> waypoints;
  double length_m = 0.0;
};

/// One agent's task.
struct TeamTask {
  core::AgentId agent = 0;
  core::FrontierKey frontier;
  core::Vec3 goal = core::Vec3::Zero();  ///< the frontier's observer
  double reward = 0.0;                   ///< r_f as reported
  double discount = 1.0;                 ///< D_a(f), eq. 14
  double distance_m = 0.0;               ///< path length from the agent
  double utility = 0.0;
};

struct AssignmentResult {
  std::vector<TeamTask> tasks;  ///< by agent id; agents without a task are absent
  double total_utility = 0.0;
  std::size_t frontiers_considered = 0;
  /// Agents that could not be placed on the map (no position or no node).
  std::vector<core::AgentId> agents_not_on_map;
  /// (agent, frontier) pairs left out: the frontier's mean outside the
  /// agent's mission area (its geofence, which its own selection keeps to).
  std::size_t outside_mission_area = 0;
  /// Frontiers left out because a teammate's viewpoint observed them.
  std::size_t frontiers_pruned = 0;
};

class TeamPlanner {
 public:
  /// Builds the merged map from `state`. Errors: options that fail validate().
  /// Inconsistent reports (a pose reported twice, an edge to an unknown node)
  /// are skipped and counted in skipped_reports().
  /// `cache`, when given, keeps the viewpoints' indices between builds.
  static core::Result<TeamPlanner> build(const MissionState& state,
                                         const TeamPlannerOptions& options = {},
                                         ViewpointIndexCache* cache = nullptr);

  /// The shortest route over the merged map: from the start to its nearest
  /// trajectory node (the agent's own, for an agent), A*, then on to the end.
  /// Errors: kInvalidArgument for a non-finite point; kNotFound for an
  /// unknown agent or frontier, an empty map, or ends that are not connected
  /// (the message says which).
  core::Result<Route> route(const RouteEnd& from, const RouteEnd& to) const;

  /// The team assignment for `agents` (duplicates ignored). Errors: more than
  /// max_agents agents.
  core::Result<AssignmentResult> assign(std::span<const core::AgentId> agents) const;

  const core::TopometricMap& map() const { return map_; }
  const TeamPlannerOptions& options() const { return options_; }
  std::size_t skipped_reports() const { return skipped_; }
  /// Nodes of the contracted graph assign() searches (degree other than 2).
  std::size_t junction_count() const { return junctions_.size(); }
  /// The teammate's viewpoint that observed `frontier`, when one did
  /// (prune_observed).
  std::optional<api::ViewpointKey> observed_by(const core::FrontierKey& frontier) const;
  std::uint64_t revision() const { return revision_; }

 private:
  explicit TeamPlanner(const TeamPlannerOptions& options);

  struct AgentPlace {
    core::Vec3 position = core::Vec3::Zero();
    std::optional<core::Vec3> goal;
    storage::AgentKind kind = storage::AgentKind::kUnknown;
    /// Its geofence (AgentStatus::mission_area): no task outside.
    std::optional<std::pair<core::Vec3, core::Vec3>> mission_area;
  };
  struct FrontierEntry {
    core::FrontierKey key;
    storage::AgentKind owner_kind = storage::AgentKind::kUnknown;
    core::Vec3 goal = core::Vec3::Zero();
    core::Vec3 mean = core::Vec3::Zero();  ///< of its Gaussian
    bool has_observer = false;
    double reward = 0.0;
    double trajectory_discount = 1.0;  ///< eq. 14 over trajectory nodes only
    core::TopoNodeId node = 0;
    std::optional<api::ViewpointKey> observed_by;  ///< a teammate's, if any
  };
  std::optional<core::TopoNodeId> start_node(core::AgentId agent, const core::Vec3& p) const;
  core::Result<std::pair<core::Vec3, core::TopoNodeId>> resolve(const RouteEnd& end) const;
  void compress();
  /// Dijkstra over the contracted graph: metres from node `from` to every
  /// junction (junctions_ order).
  std::vector<double> junction_distances_from(core::TopoNodeId from) const;

  // The map contracted for the many-source searches of assign(), with this
  // snapshot's lengths (an immutable planner needs no live ones), as
  // compressed rows (docs/benchmarks.md). Leaves (nodes of degree 1 on a
  // larger component: every frontier node, dead ends) are left out of the
  // search: each hangs from its parent by a spur. Of the rest, nodes with
  // two neighbours (the inside of corridors, also where a frontier hangs)
  // are folded into one edge per chain between junctions (every other node;
  // one node of a ring without any is made one).
  static constexpr std::uint32_t kNoJunction = 0xFFFFFFFFU;
  struct ChainPlace {
    std::uint32_t a = kNoJunction;  ///< the chain's ends (junction indices)
    std::uint32_t b = kNoJunction;
    double to_a = 0.0;  ///< metres along the chain to each end (of the parent, for a leaf)
    double to_b = 0.0;
    double spur = 0.0;                  ///< a leaf's edge to its parent, metres
    std::uint32_t chain = kNoJunction;  ///< which chain (none: a leaf of a junction)
  };
  /// Metres to any node from a search's start node: `distance` from
  /// junction_distances_from(start) plus `lead` (from the agent to the
  /// start node) to each junction.
  double distance_to(const std::vector<double>& distance, double lead, core::TopoNodeId start,
                     core::TopoNodeId node) const;
  TeamPlannerOptions options_;
  core::TopometricMap map_;
  std::map<core::AgentId, AgentPlace> agents_;
  std::vector<FrontierEntry> frontiers_;  ///< in key order
  std::map<core::FrontierKey, std::size_t> frontier_index_;

  std::vector<std::uint32_t> junction_of_;  ///< per map node, or kNoJunction
  std::vector<core::TopoNodeId> junctions_;
  std::vector<ChainPlace> chain_;  ///< per map node inside a chain
  std::vector<std::uint32_t> row_start_;
  struct Arc {
    std::uint32_t to = 0;  ///< junction index
    double length_m = 0.0;
  };
  std::vector<Arc> arcs_;  ///< target and length together: one cache line per arc
  std::size_t skipped_ = 0;
  std::uint64_t revision_ = 0;
};

}  // namespace sightline::server
