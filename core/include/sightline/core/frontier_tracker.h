#pragma once

// Sequential frontier update (paper III-B, eq. 9, Algorithm 2) with SLAM
// anchoring. The tracker owns one agent's frontiers and stored viewpoints for
// the whole mission. Each update takes the candidate frontiers of one
// viewpoint (compute_viewpoint_frontiers) and
//  (a) removes candidate triangles already observed by stored viewpoints in
//      range (NotVis, eq. 9: a triangle goes when one viewpoint observes all
//      its frontier points), found through a hash grid over their origins;
//  (b) removes triangles of old frontiers in range that the new viewpoint
//      observes; an old frontier that lost triangles is "updated";
//  (c) re-clusters candidates and updated frontiers (Euclidean clustering of
//      triangles over a k-d tree, paper ref. [18]);
//  (d) matches updated old frontiers to the new clusters by Jonker-Volgenant
//      assignment on the KL divergence of their Gaussians: a matched cluster
//      keeps the old uid, unmatched clusters get new uids, unmatched updated
//      frontiers are removed;
//  (e) drops clusters of area <= eta_area;
//  (f) stores the new viewpoint when asked.
// Two departures from the letter of Algorithm 2, both for uid stability:
// (e) runs before (d), so a sliver that the area filter drops cannot take an
// old uid from its larger neighbour; and in (b) an old frontier point lying on
// the new viewpoint's mesh counts as observed (supersede_distance_m), so a
// frontier re-detected in the same place is not duplicated.
//
// Geometry is stored relative to trajectory poses (the anchor of the update
// that observed it) and mapped to the world through the Trajectory on use, so
// a pose correction moves frontiers and viewpoints exactly with their pose.

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "sightline/core/assignment.h"
#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/segmentation.h"
#include "sightline/core/star_mesh_index.h"
#include "sightline/core/trajectory.h"

namespace sightline::core {

struct TrackerOptions {
  /// eta_vis, metres: a frontier point counts as observed by a viewpoint when
  /// the viewpoint's mesh lies at least this far beyond it along the ray
  /// (eq. 9). Range [0, 1].
  double visibility_margin_m = 0.005;
  /// d_max, metres: a viewpoint observes nothing beyond this range, and
  /// (frontier, viewpoint) pairs with no frontier point within it are skipped
  /// (range culling). Should equal the pipeline's range. Range (0, 1000].
  double max_range_m = 9.0;
  /// Beyond the paper, in (b) only: an old frontier point that lies within
  /// this distance of the new viewpoint's mesh (on it, rather than at least
  /// eta_vis in front of it) counts as observed: the newer view re-detected it
  /// as frontier (its candidate carries it) or saw surface there. Without it
  /// a discontinuity frontier across an opening, which lies on the mesh of
  /// every viewpoint that sees the opening from the same side, is duplicated
  /// at each update (neither NotVis direction removes it) until the agent
  /// sees through the opening. The test reaches this far beyond d_max, so a
  /// point of an older view's range sphere (at d_max from where that view
  /// stood) is superseded by a view a few centimetres away; without that an
  /// agent dwelling in place piled up a copy of its range-sphere frontier
  /// at every update. Half a voxel (d_vox / 2). Metres; 0 gives the paper's
  /// rule. Range [0, 10].
  double supersede_distance_m = 0.15;
  /// Re-clustering (c), not in the paper: two triangles join when a vertex of
  /// one lies within this distance of a vertex of the other, metres. 2 d_vox:
  /// triangles of one mesh share vertices (distance 0); the remnant of an old
  /// frontier and the candidate continuing it sample the same opening from
  /// viewpoints d_min apart and lie up to about a voxel or two apart, which
  /// this bridges; much wider would merge separate openings a metre apart.
  /// Range [0, 100].
  double cluster_tolerance_m = 0.6;
  /// Re-clustering (c): eta_dia, metres. A triangle joins a cluster only when
  /// its centroid lies within this distance of the centroid of the cluster's
  /// seed triangle, as in Algorithm 1; the segmentation's default d_max / 2,
  /// so re-clustered frontiers have the extent of fresh ones. Range [0.1, 1000].
  double cluster_diameter_m = 4.5;
  /// KL regulariser sigma, metres: added as sigma^2 to every variance before
  /// the KL divergence (d). Frontiers are thin patches (a near-zero variance
  /// across them), and a frontier continued from a viewpoint d_min = 1 m
  /// further on moves by about that much across its own plane; with sigma =
  /// 0.5 m that move costs 2 nats instead of thousands, while a move of 2 m
  /// or more reaches max_kl_cost. Range [1e-3, 100].
  double kl_min_sigma_m = 0.5;
  /// Maximum KL cost D(N(old) || N(new)), nats, for an old/new
  /// correspondence (d); dearer pairs are never matched, so the cluster gets a
  /// new uid and the old frontier is removed. A thin frontier moved d across
  /// itself costs about d^2 / (2 sigma^2) = 2 d^2 nats at sigma = 0.5 m, so 8
  /// nats rejects moves of 2 m or more across it (twice d_min). Matched
  /// frontiers in tests/core/frontier_tracker_test.cpp's scenes cost 0.05 to
  /// 2.3 nats per 1 m step (up to 4.5 when a wide frontier splits). Range
  /// (0, 1e6].
  double max_kl_cost = 8.0;
  /// eta_area, square metres: clusters with area <= this are dropped (e).
  /// Range [0, 1e6].
  double min_area_m2 = 0.2;
  /// Limit on stored viewpoints. When a new one would exceed it, the oldest
  /// stored viewpoint is evicted (reported): the recent ones cover the region
  /// where candidates appear. At d_vp = 5 m the default is 10 km of travel.
  /// Range [1, 1e7].
  std::size_t max_viewpoints = 2000;
  /// Limit on the bytes held by stored viewpoints (their meshes and direction
  /// indices); beyond it the oldest are evicted as for max_viewpoints. A
  /// viewpoint of the test corridor (4400 triangles) holds about 4.9 MB with
  /// the StarMeshIndex of this commit, so 1 GiB is about 1 km of travel.
  /// Range [1 MiB, 1 TiB].
  std::size_t max_viewpoint_bytes = std::size_t{1} << 30;
  /// Limit on frontiers held. When an update would exceed it, the frontiers of
  /// smallest area are dropped (reported as removed). Range [1, 1e7].
  std::size_t max_frontiers = 5000;
  /// Cell edge of the hash grid over stored viewpoint origins, metres.
  /// Queries have radius d_max plus a frontier's extent, so about d_max keeps
  /// them to a few cells. Range [0.5, 1000].
  double viewpoint_grid_cell_m = 9.0;
  /// Frontier uids start at id_base + 1 and viewpoint ids at id_base: an
  /// onboard process that restarts numbers from a new base, so its ids never
  /// repeat those of an earlier boot (see core::boot_id_base). Range
  /// [0, 2^62].
  std::uint64_t id_base = 0;
};

/// Names the offending field, e.g. "max_range_m must be in (0, 1000], got 0".
Status validate(const TrackerOptions& options);

/// What one NotVis pass (eq. 9) did.
struct NotVisCounts {
  bool in_range = false;  ///< some frontier point within d_max (else skipped)
  std::size_t tests = 0;  ///< visibility tests (ray casts) done
  std::size_t triangles_removed = 0;
};

/// NotVis (eq. 9) in place: removes the triangles of `frontier` whose frontier
/// points are all observed by `view` (StarMeshIndex::observes with eta_vis and
/// d_max), and shrinks V_f, F_f, mesh_vertices and mesh_triangles to what the
/// remaining triangles use; area and Gaussian are recomputed. `to_view` maps
/// the frontier's coordinates into the frame `view` was built in. A frontier
/// with no frontier point within d_max of the view is left untouched (range
/// culling). Triangles with no frontier point are never removed.
NotVisCounts apply_not_vis(Frontier& frontier, const StarMeshIndex& view, double eta_vis,
                           double d_max,
                           const Eigen::Isometry3d& to_view = Eigen::Isometry3d::Identity());

/// Non-iterative Euclidean clustering of triangles (paper ref. [18]) over a
/// k-d tree of `vertices`: triangles are connected when a vertex of one lies
/// within `tolerance_m` of a vertex of the other; a cluster grows from its
/// seed (the first unclustered triangle, in order) through connected
/// triangles whose centroid lies within `diameter_limit_m` of the seed's.
/// Returns each triangle's cluster, clusters numbered 0, 1, ... in seed order.
std::vector<std::int32_t> cluster_triangles(const std::vector<Vec3>& vertices,
                                            const std::vector<Triangle>& triangles,
                                            double tolerance_m, double diameter_limit_m);

/// KL costs D(N(old_i) || N(cluster_j)) regularised by `min_sigma_m`
/// (kl_divergence), rows = old frontiers, columns = clusters.
CostMatrix correspondence_costs(std::span<const Gaussian3> old_frontiers,
                                std::span<const Gaussian3> clusters, double min_sigma_m);

/// The old/new correspondence (d): minimum total KL cost, each old frontier
/// matched to at most one cluster and vice versa, pairs dearer than
/// `max_cost` never matched (an old frontier left unmatched costs max_cost).
Result<Assignment> match_frontiers(std::span<const Gaussian3> old_frontiers,
                                   std::span<const Gaussian3> clusters, double min_sigma_m,
                                   double max_cost);

/// A frontier held by the tracker, in world coordinates as of the
/// trajectory's current estimates.
struct TrackedFrontier {
  std::uint64_t uid = 0;
  std::uint32_t version = 0;  ///< 1 when added, +1 per update that changed it
  /// The anchor (pose) of the update that last changed it.
  PoseId anchor = 0;
  double updated_s = 0.0;  ///< time of that update, seconds
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;            ///< indices into `vertices`
  std::vector<std::int32_t> frontier_points;  ///< indices into `vertices`
  /// Per vertex: the pose it is stored relative to (the anchor of the update
  /// that observed it; remnants of older observations keep theirs).
  std::vector<PoseId> vertex_anchors;
  double area_m2 = 0.0;
  Gaussian3 gaussian;  ///< of `vertices`
};

struct FrontierVersion {
  std::uint64_t uid = 0;
  std::uint32_t version = 0;
};

/// What one update did. uids listed in increasing order.
struct UpdateReport {
  std::vector<std::uint64_t> added;      ///< new frontiers (version 1)
  std::vector<FrontierVersion> updated;  ///< frontiers changed, with their new version
  std::vector<std::uint64_t> removed;    ///< frontiers gone

  std::size_t candidates = 0;                   ///< candidate frontiers received
  std::size_t candidate_triangles = 0;          ///< their triangles
  std::size_t candidate_triangles_removed = 0;  ///< (a): observed by stored viewpoints
  std::size_t old_frontiers_in_range = 0;       ///< (b): tested against the new viewpoint
  std::size_t old_frontiers_updated = 0;        ///< (b): lost triangles
  std::size_t old_triangles_removed = 0;
  std::size_t clusters = 0;             ///< (c)
  std::size_t clusters_below_area = 0;  ///< (e)
  std::size_t notvis_tests = 0;         ///< ray casts in (a) and (b)
  /// (a): distinct stored viewpoints that tested at least one candidate.
  std::size_t viewpoints_consulted = 0;
  /// (a): (candidate, viewpoint) pairs the index returned but range culling skipped.
  std::size_t viewpoint_pairs_culled = 0;
  bool viewpoint_stored = false;
  std::size_t viewpoints_evicted = 0;          ///< oldest dropped at either viewpoint limit
  std::size_t frontiers_dropped_at_limit = 0;  ///< smallest dropped at max_frontiers
};

/// A stored viewpoint, origin in world coordinates.
struct StoredViewpointInfo {
  std::uint64_t id = 0;  ///< id_base, id_base + 1, ... in storage order; never reused
  PoseId anchor = 0;
  double time_s = 0.0;
  Vec3 origin = Vec3::Zero();
  std::size_t triangle_count = 0;
  std::size_t memory_bytes = 0;
};

class FrontierTracker {
 public:
  /// `trajectory` must outlive the tracker; anchors are looked up in it.
  /// Throws std::invalid_argument when `options` fail validate().
  explicit FrontierTracker(const Trajectory& trajectory, const TrackerOptions& options = {});

  /// One iteration of Algorithm 2 for the viewpoint `vf` (world coordinates as
  /// of the trajectory's current estimates) taken at pose `anchor` and time
  /// `time_s`. The candidates' uids are ignored: the tracker owns uids.
  /// Errors, with nothing changed: an anchor not in the trajectory, a time not
  /// finite or earlier than the previous update's, non-finite coordinates,
  /// triangle or frontier-point indices out of range.
  Result<UpdateReport> update(const ViewpointFrontiers& vf, PoseId anchor, double time_s,
                              bool store_viewpoint);

  /// Evidence from a viewpoint this tracker does not own (a teammate's,
  /// paper III-D shares frontiers only): `mesh`, the visible mesh seen from
  /// `origin` (world coordinates), removes what it observed of the frontiers
  /// in range, as a new viewpoint does in (b) with eta_vis and d_max (not
  /// the supersede distance: a frontier on the teammate's mesh is one it
  /// holds too, not one it observed), then (c) to (e) re-cluster, match and
  /// filter what is left. Nothing is stored and no candidate is added: the owner keeps
  /// its own copy of the frontiers it sees. Remnants are anchored at
  /// `anchor`. Errors as update()'s, with nothing changed.
  Result<UpdateReport> observe_from(const Vec3& origin, const TriangleMesh& mesh, PoseId anchor,
                                    double time_s);

  /// Every frontier, by increasing uid.
  std::vector<TrackedFrontier> frontiers() const;
  std::optional<TrackedFrontier> frontier(std::uint64_t uid) const;
  std::size_t frontier_count() const { return frontiers_.size(); }
  /// Summaries for sharing (paper III-D); observer and reward are left empty
  /// for observer planning to fill.
  std::vector<FrontierSummary> summaries(AgentId owner) const;

  std::size_t viewpoint_count() const { return viewpoints_.size(); }
  /// Bytes held by the stored viewpoints (meshes, indices, bookkeeping).
  std::size_t viewpoint_memory_bytes() const;
  /// Every stored viewpoint, by id.
  std::vector<StoredViewpointInfo> viewpoints() const;
  /// The visible mesh of stored viewpoint `id` in world coordinates as of the
  /// trajectory's current estimates (the triangles its index kept), or
  /// nullopt when no such viewpoint is stored (never stored, or evicted).
  std::optional<TriangleMesh> viewpoint_mesh(std::uint64_t id) const;
  /// Stored viewpoints whose origin lies within `radius_m` of `p` (world), by id.
  std::vector<StoredViewpointInfo> viewpoints_near(const Vec3& p, double radius_m) const;
  /// True when some stored viewpoint observes `p` (world): eta_vis and d_max.
  bool observed(const Vec3& p) const;

  const TrackerOptions& options() const { return options_; }
  const Trajectory& trajectory() const { return *trajectory_; }

 private:
  struct Viewpoint {
    std::uint64_t id = 0;
    PoseId anchor = 0;
    double time_s = 0.0;
    StarMeshIndex mesh;  // in the anchor's frame
    // World cache, valid for cache_revision_.
    Vec3 world_origin = Vec3::Zero();
    Eigen::Isometry3d world_to_anchor = Eigen::Isometry3d::Identity();
  };
  struct Stored {
    std::uint64_t uid = 0;
    std::uint32_t version = 0;
    PoseId anchor = 0;
    double updated_s = 0.0;
    std::vector<PoseId> anchors;               // distinct, increasing
    std::vector<std::uint32_t> vertex_anchor;  // index into anchors, per vertex
    std::vector<Vec3> local;                   // vertex relative to its anchor
    std::vector<Triangle> triangles;
    std::vector<std::int32_t> frontier_points;
    // World cache, valid for cache_revision_.
    double area_m2 = 0.0;
    Gaussian3 gaussian;
    Vec3 center = Vec3::Zero();  // bounding sphere of the frontier points
    double radius = 0.0;
  };
  struct Pool;

  Result<UpdateReport> update_with(const ViewpointFrontiers& vf, PoseId anchor, double time_s,
                                   bool store_viewpoint, double supersede_m);
  void sync();
  bool cache_fresh() const;
  Eigen::Isometry3d anchor_pose(PoseId id) const;
  std::vector<Vec3> world_vertices(const Stored& f) const;
  void refresh(Stored& f) const;
  TrackedFrontier to_tracked(const Stored& f) const;
  Vec3 viewpoint_origin(const Viewpoint& v) const;
  StoredViewpointInfo info_of(const Viewpoint& v) const;
  std::vector<std::uint64_t> grid_query(const Vec3& center, double radius) const;
  void grid_insert(const Viewpoint& v);
  void grid_erase(const Viewpoint& v);
  static std::uint64_t grid_key(const Vec3& p, double cell);

  const Trajectory* trajectory_;
  TrackerOptions options_;
  std::map<std::uint64_t, Stored> frontiers_;      // by uid
  std::map<std::uint64_t, Viewpoint> viewpoints_;  // by id
  std::unordered_map<std::uint64_t, std::vector<std::uint64_t>> grid_;
  std::uint64_t next_uid_ = 1;
  std::uint64_t next_viewpoint_id_ = 0;
  std::size_t viewpoint_bytes_ = 0;  // meshes and records, without the grid
  std::uint64_t cache_revision_ = 0;
  bool has_updated_ = false;
  double last_time_s_ = 0.0;
};

}  // namespace sightline::core
