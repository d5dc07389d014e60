#pragma once

// Multi-agent topometric map (paper IV-C): a graph whose nodes are points
// along the agents' trajectories (about every 3 m) and the frontiers, whose
// edges follow the trajectories, join places where a traversable path was
// detected (III-C) or where two agents' trajectories come close, and hang each
// frontier from the trajectory node closest in time to its last update. A*
// over it gives the path distance of eq. 15 and the route to a far frontier.
//
// Nodes are keyed by (agent, pose): a pose-graph correction moves a node with
// move_pose(), and edge lengths are always the current Euclidean distances
// between their nodes' positions, so corrections need no other update.
//
// Inter-agent edges are added between trajectory nodes of different agents
// closer than link_radius_m with no wall check: core has no map to check
// against. The caller passes a filter that can veto an edge (e.g. a line of
// sight test in its own mesh).

#include <compare>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

/// A frontier across the team: its owner and its uid there.
struct FrontierKey {
  AgentId owner = 0;
  std::uint64_t uid = 0;
  friend auto operator<=>(const FrontierKey&, const FrontierKey&) = default;
};

inline FrontierKey key_of(const FrontierSummary& f) { return FrontierKey{f.owner, f.uid}; }

struct TopometricOptions {
  /// Trajectory nodes are added when the agent is at least this far from its
  /// previous node, metres (the paper's "around 3 m"). Range (0, 1000].
  double node_spacing_m = 3.0;
  /// Trajectory nodes of different agents closer than this are joined by
  /// link_agents(), metres. Two agents that drove the same corridor with nodes
  /// 3 m apart pass within about 1.5 m (along) of each other's nodes; 2 m
  /// allows for a lateral offset. Range [0, 100].
  double link_radius_m = 2.0;
  /// Also join nodes of the same agent closer than link_radius_m that are not
  /// already joined (revisits). The paper relies on detected edges for these.
  bool link_same_agent = false;
};

Status validate(const TopometricOptions& options);

using TopoNodeId = std::uint32_t;

enum class TopoNodeKind : std::uint8_t { kTrajectory = 0, kFrontier = 1 };

enum class TopoEdgeKind : std::uint8_t {
  kTrajectory = 0,  ///< consecutive nodes of one agent's trajectory
  kDetected = 1,    ///< a traversable path found by the caller (III-C)
  kAgentLink = 2,   ///< trajectory nodes (of different agents) close together
  kFrontier = 3,    ///< a frontier node to its trajectory node
};

struct TopoNode {
  TopoNodeKind kind = TopoNodeKind::kTrajectory;
  /// The trajectory's agent, or the frontier's owner.
  AgentId agent = 0;
  PoseId pose = 0;      ///< trajectory nodes only
  double time_s = 0.0;  ///< pose time, or the frontier's last update
  Vec3 position = Vec3::Zero();
  FrontierKey frontier;  ///< frontier nodes only
};

struct TopoEdge {
  TopoNodeId to = 0;
  TopoEdgeKind kind = TopoEdgeKind::kTrajectory;
};

/// A route through the map.
struct TopoPath {
  std::vector<TopoNodeId> nodes;
  std::vector<Vec3> waypoints;  ///< the nodes' positions
  /// Metres along the waypoints, plus the leg from the start position to the
  /// first node when the path was asked from a position.
  double length_m = 0.0;
};

class TopometricMap {
 public:
  /// Throws std::invalid_argument if `options` fail validate().
  explicit TopometricMap(const TopometricOptions& options = {});

  const TopometricOptions& options() const { return options_; }

  // -- trajectories ---------------------------------------------------------

  /// Feeds one pose of `agent`'s trajectory (times non-decreasing per agent).
  /// A node is added, joined to the agent's previous node, when the pose is at
  /// least node_spacing_m from that node (the first pose always); returns it.
  /// Poses earlier than the agent's latest node, non-finite ones and poses
  /// already in the map are not added.
  std::optional<TopoNodeId> add_pose(AgentId agent, PoseId pose, double time_s, const Vec3& p);
  /// Adds a trajectory node without the spacing test (e.g. a node received
  /// from another agent), joined by trajectory edges to the agent's nodes
  /// before and after it in time. Errors: non-finite input, a pose already
  /// present.
  Result<TopoNodeId> add_trajectory_node(AgentId agent, PoseId pose, double time_s, const Vec3& p);
  /// Moves the node of (agent, pose) (a pose correction); false when absent.
  bool move_pose(AgentId agent, PoseId pose, const Vec3& p);
  std::optional<TopoNodeId> node_of_pose(AgentId agent, PoseId pose) const;
  /// The latest trajectory node of `agent`.
  std::optional<TopoNodeId> latest_node(AgentId agent) const;

  /// Joins two trajectory nodes the caller found a traversable path between.
  /// Existing edges are kept as they are. Errors: unknown ids, a self loop, a
  /// frontier node.
  Status add_detected_edge(TopoNodeId a, TopoNodeId b);

  // -- frontiers ------------------------------------------------------------

  /// Adds or updates the node of frontier `key` at `goal` (its observer, or
  /// its mean), hung from the owner's trajectory node closest in time to
  /// `updated_s`; when the map has no node of the owner, from the trajectory
  /// node nearest to `goal`. An update moves the node and re-hangs it.
  /// Errors: non-finite input, no trajectory node at all.
  Result<TopoNodeId> set_frontier(const FrontierKey& key, const Vec3& goal, double updated_s);
  bool remove_frontier(const FrontierKey& key);
  std::optional<TopoNodeId> frontier_node(const FrontierKey& key) const;
  /// The trajectory node the frontier hangs from.
  std::optional<TopoNodeId> frontier_anchor(const FrontierKey& key) const;

  // -- merging --------------------------------------------------------------

  /// Decides whether an automatic link between two trajectory nodes is kept.
  using EdgeFilter = std::function<bool(const TopoNode& a, const TopoNode& b)>;

  /// Joins trajectory nodes of different agents (and of the same agent when
  /// link_same_agent) closer than link_radius_m that are not yet joined and
  /// that `accept` (if given) accepts. Returns the number of edges added.
  std::size_t link_agents(const EdgeFilter& accept = {});
  /// Imports the nodes and edges of `other` that this map lacks (trajectory
  /// nodes by (agent, pose); frontiers by key, taking other's when it was
  /// updated later), then link_agents(accept). Positions of nodes present in
  /// both are kept. Returns the number of nodes added.
  std::size_t merge(const TopometricMap& other, const EdgeFilter& accept = {});

  // -- queries --------------------------------------------------------------

  /// The trajectory node nearest to `p` (of `agent` only, when given).
  std::optional<TopoNodeId> nearest_node(const Vec3& p,
                                         std::optional<AgentId> agent = std::nullopt) const;
  /// Trajectory nodes within `radius_m` of `p` (of `agent` only, when given),
  /// nearest first (ties by id). Radius range [0, inf); else empty.
  std::vector<TopoNodeId> nodes_within(const Vec3& p, double radius_m,
                                       std::optional<AgentId> agent = std::nullopt) const;
  /// A* with the Euclidean heuristic; nullopt when `to` is not reachable.
  std::optional<TopoPath> shortest_path(TopoNodeId from, TopoNodeId to) const;
  /// Dijkstra from `from`: metres to every node (infinity when unreachable),
  /// for evaluating many frontiers at once.
  std::vector<double> distances_from(TopoNodeId from) const;
  /// From a position: to its nearest trajectory node (of `start_agent` when
  /// given, e.g. the agent itself), then A* to the frontier's node.
  std::optional<TopoPath> path_to_frontier(const Vec3& from, const FrontierKey& key,
                                           std::optional<AgentId> start_agent = std::nullopt) const;
  std::optional<double> distance_to_frontier(
      const Vec3& from, const FrontierKey& key,
      std::optional<AgentId> start_agent = std::nullopt) const;

  /// distance_to_frontier() for many frontiers from one position, by a single
  /// Dijkstra from the position's nearest trajectory node (run on the first
  /// query) instead of an A* per frontier. The map must not change while the
  /// object is in use.
  class FrontierDistances {
   public:
    FrontierDistances(const TopometricMap& map, const Vec3& from,
                      std::optional<AgentId> start_agent = std::nullopt);
    /// The same value as map.distance_to_frontier(from, key, start_agent),
    /// to rounding where routes of equal length exist.
    std::optional<double> operator()(const FrontierKey& key);
    /// Metres along the map to `p`: to the trajectory node nearest `p` (of
    /// any agent), then straight on; nullopt when that node is unreachable or
    /// the map has no node.
    std::optional<double> to_position(const Vec3& p);

   private:
    void search();
    const TopometricMap* map_;
    Vec3 from_;
    std::optional<AgentId> start_agent_;
    bool searched_ = false;
    std::optional<TopoNodeId> start_;
    double leg_m_ = 0.0;
    std::vector<double> metres_;
  };

  std::size_t node_count() const { return nodes_.size(); }
  std::size_t edge_count() const { return edge_count_; }
  const TopoNode& node(TopoNodeId id) const { return nodes_.at(id); }
  const std::vector<TopoEdge>& edges(TopoNodeId id) const { return adjacency_.at(id); }
  bool connected(TopoNodeId a, TopoNodeId b) const;
  /// Metres between two nodes' current positions.
  double edge_length(TopoNodeId a, TopoNodeId b) const;

 private:
  using PoseKey = std::pair<AgentId, PoseId>;
  TopoNodeId push_node(const TopoNode& n);
  bool add_edge(TopoNodeId a, TopoNodeId b, TopoEdgeKind kind);
  bool remove_edge(TopoNodeId a, TopoNodeId b);
  std::uint64_t cell_of(const Vec3& p) const;
  void grid_insert(TopoNodeId id);
  void grid_erase(TopoNodeId id);
  std::optional<TopoNodeId> attach_target(AgentId owner, double time_s, const Vec3& goal) const;

  TopometricOptions options_;
  std::vector<TopoNode> nodes_;
  std::vector<std::vector<TopoEdge>> adjacency_;
  std::size_t edge_count_ = 0;
  std::map<PoseKey, TopoNodeId> pose_nodes_;
  /// Per agent: (time, node) in time order.
  std::map<AgentId, std::vector<std::pair<double, TopoNodeId>>> timelines_;
  std::map<FrontierKey, TopoNodeId> frontier_nodes_;
  std::vector<TopoNodeId> free_frontier_nodes_;  ///< removed frontiers' nodes, reused
  /// Trajectory nodes by grid cell (cells of max(spacing, link radius)).
  std::unordered_map<std::uint64_t, std::vector<TopoNodeId>> grid_;
  double cell_m_ = 3.0;
};

/// How many leading waypoints of a route from `from` lie behind it. A route
/// starts at the node nearest `from`, which can lie behind a robot that drove
/// on past it: the route then goes there and back past the robot. Leading
/// nodes are dropped while `reaches(to, max_length_m)` (a ground path from
/// `from` to the next node of at most that length, e.g. the traversability
/// map's) holds for a next node within `max_leg_m` of `from`, no longer than
/// the way through the dropped node. The last waypoint is never dropped.
std::size_t waypoints_behind(
    const std::vector<Vec3>& route, const Vec3& from, double max_leg_m,
    const std::function<bool(const Vec3& to, double max_length_m)>& reaches);

}  // namespace sightline::core
