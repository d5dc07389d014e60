#pragma once

// Observer planning (paper III-C, eq. 10-13): from the visible mesh of one
// viewpoint, the ground a UGV can stand on (traversable vertices, eq. 10-11),
// subsampled into a graph and cut to what is reachable from the agent; then,
// per frontier, the node that would observe the most new volume (eq. 12-13).
//
// Decisions where the paper is silent or loose:
// - Eq. 10 writes |e_z . xi| >= cos eta_norm, which also accepts ceilings. The
//   mesh's normals face the sensor, so a floor's normal points up and a
//   ceiling's down: we test e_z . xi >= cos eta_norm (signed).
//   `absolute_normal_test` restores the paper's form.
// - Eq. 11 checks every vertex of V, so sphere points, split midpoints and
//   voxels without a normal (which cannot pass eq. 10) block ground within
//   eta_trav as walls do: ground next to unobserved space is not trusted.
// - Connectivity of the constituent points is the mesh's: two traversable
//   vertices are connected when a mesh edge joins them and that edge rises at
//   most `max_edge_slope_deg` and `max_step_m` (a step down seen from above
//   has no wall points, only edges across its shadow). A 0.8 m neighbourhood is grown from a seed
//   vertex through these edges, so every node's points are connected to it.
// - Observers come from the current update's graph, as in the paper
//   ("observer positions for frontiers that are not updated in a given
//   iteration are left unchanged"); append() joins graphs of several updates
//   when a caller wants candidates from more than one viewpoint.

#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "sightline/core/frontier_mesh.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/segmentation.h"

namespace sightline::core {

struct ObserverOptions {
  /// eta_norm, degrees: a vertex is traversable when its normal is within this
  /// angle of +z (eq. 10). Range [0, 90].
  double max_normal_angle_deg = 30.0;
  /// The paper's |e_z . xi| (true) also accepts downward normals (ceilings);
  /// the default tests the signed e_z . xi (normals face the sensor).
  bool absolute_normal_test = false;
  /// eta_trav, metres: a traversable vertex is kept only when no other vertex
  /// of the mesh that is not traversable lies within this distance (eq. 11).
  /// Range [0, 10].
  double clearance_m = 0.5;
  /// Observer subsampling, metres: one node per neighbourhood of this radius
  /// (the paper's 0.8 m); nodes of one connected patch are at least this far
  /// apart. Range [0.05, 10].
  double subsample_m = 0.8;
  /// Beyond the paper: a mesh edge between two traversable vertices connects
  /// them only when its elevation angle is at most this, degrees. Default
  /// eta_norm. Range [0, 90].
  double max_edge_slope_deg = 30.0;
  /// Beyond the paper: ... and rises at most this, metres. Mesh edges between
  /// ground vertices this far apart in height span an unobserved gap (the
  /// shadow behind a step down), whatever their slope. Default about a UGV's
  /// step limit (the simulator's is 0.22 m). Range [0, 10].
  double max_step_m = 0.25;
  /// The start node is the node nearest to the agent (the sensor, standing
  /// above its ground) within this distance, metres; with none, nothing is
  /// reachable. Range (0, 100].
  double start_radius_m = 3.0;
  /// d_max, metres: the range to which new volume is counted (eq. 12).
  /// Range (0, 1000].
  double max_range_m = 9.0;
  /// Eq. 12 with d_max^2 / r in place of d_max^3 / r^2 (the paper's reduced
  /// dynamic range, which it found to select better).
  bool reduced_dynamic_range = true;
  /// Triangles farther than this from a node add nothing to its reward,
  /// metres (eq. 12 is negative beyond d_max). Range (0, 1000].
  double max_observer_distance_m = 9.0;
  /// Ranges below this count as this in eq. 12, metres, which grows as 1/r
  /// near a triangle; the sensor stands above its node, so a node under a
  /// frontier is not much closer to it than this. Range (0, 100].
  double min_range_m = 1.0;
};

Status validate(const ObserverOptions& options);

/// Counts from building the graph, for diagnostics.
struct TraversableCounts {
  std::size_t traversable = 0;  ///< |A'| (eq. 10)
  std::size_t clear = 0;        ///< |A''| (eq. 11)
  std::size_t nodes = 0;        ///< nodes after subsampling, before reachability
  std::size_t reachable = 0;    ///< nodes kept (|A| after subsampling)
};

/// The subsampled, reachable traversable points A with their connectivity.
struct TraversableGraph {
  std::vector<Vec3> nodes;  ///< positions: mesh vertices retained as node seeds
  /// Node pairs (i < j) whose neighbourhoods share a mesh edge; sorted.
  std::vector<std::pair<std::int32_t, std::int32_t>> edges;
  /// The node the agent stands on (nearest to it), or -1 when none was found;
  /// after append() the start of the first graph.
  std::int32_t start = -1;
  TraversableCounts counts;

  bool empty() const { return nodes.empty(); }
  /// Adds another graph's nodes and edges (indices shifted). Both should be in
  /// the same frame; each graph's nodes were reachable when it was built.
  void append(const TraversableGraph& other);
};

/// Eq. 10-11, subsampling and reachability from `agent` (the sensor position
/// of the viewpoint the mesh was built from). Errors: invalid options or a
/// non-finite agent. Parallel arrays of the mesh that disagree in size are a
/// bug (std::logic_error).
Result<TraversableGraph> build_traversable_graph(const FrontierMesh& mesh, const Vec3& agent,
                                                 const ObserverOptions& options);

/// Index of the node nearest to `p` within `max_distance_m`, or -1.
std::int32_t nearest_node(const TraversableGraph& graph, const Vec3& p, double max_distance_m);

/// A frontier triangle as observer planning needs it, world frame.
struct ObserverTriangle {
  Vec3 centroid = Vec3::Zero();
  /// Unit normal on the side the triangle was observed from.
  Vec3 normal = Vec3::UnitZ();
  double area_m2 = 0.0;
};

/// Triangles of a frontier, normals by winding ((b - a) x (c - a) faces the
/// viewpoint, as the visible mesh is built). Degenerate triangles are skipped;
/// an index out of range is a bug (std::logic_error).
std::vector<ObserverTriangle> observer_triangles(std::span<const Vec3> vertices,
                                                 std::span<const Triangle> triangles);
std::vector<ObserverTriangle> observer_triangles(const Frontier& frontier);

/// Eq. 12: estimated new volume (m^3) seen through `triangle` from `node`,
/// A cos+(theta) / 3 (d_max^2 / r - r) (reduced) or A cos+(theta) / 3
/// (d_max^3 / r^2 - r), r from the node to the centroid (at least min_range_m),
/// theta between the normal and the direction to the node; 0 beyond
/// max_observer_distance_m and never negative.
double observer_reward(const Vec3& node, const ObserverTriangle& triangle,
                       const ObserverOptions& options);

/// Eq. 13's result for one frontier.
struct ObserverChoice {
  /// o_f, or none when the graph is empty or no node has a positive reward.
  std::optional<Vec3> observer;
  /// r_f = the summed eq. 12 reward of the observer, m^3 (0 without one).
  double reward = 0.0;
  std::int32_t node = -1;  ///< index into the graph's nodes, or -1
};

/// Eq. 13: the node maximising the summed reward over the frontier's
/// triangles; ties go to the lower node index.
ObserverChoice best_observer(std::span<const ObserverTriangle> triangles,
                             const TraversableGraph& graph, const ObserverOptions& options);

}  // namespace sightline::core
