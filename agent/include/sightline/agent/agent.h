#pragma once

// One robot's onboard autonomy (paper III and IV): LiDAR scans and pose
// estimates in; frontier updates, goals and paths for its vehicle out. It
// plans only from what it has sensed: its voxel caches, its viewpoints, its
// own and its teammates' trajectories. Hosts: the simulator (in process) and,
// later, the sightline-agent process.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "sightline/agent/octomap_frontiers.h"
#include "sightline/core/flight_planner.h"
#include "sightline/core/frontier_discount.h"
#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/frontier_summary.h"
#include "sightline/core/frontier_tracker.h"
#include "sightline/core/observer_planning.h"
#include "sightline/core/topometric_map.h"
#include "sightline/core/traversability_map.h"
#include "sightline/core/update_scheduler.h"

namespace sightline::agent {

enum class VehicleKind { kUgv, kUav };
const char* to_string(VehicleKind kind);

/// What the agent is doing (commands set it; explore-sync cycles by itself).
enum class Mode { kIdle, kExplore, kExploreSync, kGoto, kStop, kReturnHome };
const char* to_string(Mode mode);

/// Phases of explore-sync: explore for the duration, return to where the
/// link was last up, upload, go back to where it turned, explore again.
enum class SyncPhase { kExploring, kReturning, kSyncing, kResuming };
const char* to_string(SyncPhase phase);

struct AgentOptions {
  VehicleKind kind = VehicleKind::kUgv;
  /// Frontier selection: "paper" (eq. 15 for UGVs, eq. 16 for UAVs),
  /// "nearest" or "largest" (the baselines).
  std::string selector = "paper";
  /// Where frontiers come from: "visibility" (the paper's pipeline) or
  /// "octomap" (the dense baseline, see octomap_frontiers.h; observers are
  /// then the traversable place nearest each frontier for a UGV, the
  /// frontier's mean for a UAV, and the reward is the frontier's area).
  std::string frontier_source = "visibility";
  OctomapFrontierOptions octomap;
  /// UGV: the traversable cell nearest a frontier's mean within this
  /// distance, metres, serves as its observer when eq. 10-13 give none away
  /// from where the agent stands, and always for OctoMap frontiers.
  double observer_fallback_radius_m = 4.0;
  core::FrontierPipelineOptions pipeline;
  core::TrackerOptions tracker;
  core::UpdateScheduleOptions schedule;
  core::ObserverOptions observers;
  core::TraversabilityOptions terrain;
  core::FlightPlannerOptions flight;
  core::DiscountOptions discount;
  core::TopometricOptions topometric;
  /// UGV: height of the LiDAR above the vehicle's base, metres.
  double sensor_height_m = 0.7;
  /// UGV: the ground within this radius of the base is added to every scan
  /// (points at the base's height): the robot stands on it, and a LiDAR does
  /// not see it (the cone under the mount). Without it the hull sees through
  /// that hole in the floor, and frontiers appear below the robot that no
  /// observer resolves. The simulated tilted spinning VLP-16 at 0.7 m is
  /// blind within about 0.4 m; 0.6 m explored the office better than 0.3 m
  /// (seeds 1 and 3 at 300 s: 98.5 and 99.1 % against 90.0 and 92.5 %). It
  /// reaches 0.3 m beyond the body's sides, so beside a drop (the top of a
  /// flight down) it lays floor over the first step until the robot moves
  /// on. Metres; 0 adds nothing. Range [0, 3].
  double ground_under_base_m = 0.6;
  /// A goal is reached within this distance, metres.
  double goal_tolerance_m = 0.8;
  /// Explore-sync: how long to explore before returning, seconds.
  double explore_sync_s = 180.0;
  /// Explore-sync: how long the link must have been up to call the upload
  /// done, seconds.
  double sync_dwell_s = 5.0;
  /// Voxels farther than this from the agent are dropped, metres.
  double cache_radius_m = 30.0;
  /// UGV: a frontier update rebuilds the traversability map on a second
  /// thread while the viewpoint pipeline and the tracker run on the
  /// caller's (they share nothing; the observers wait for both). It cuts an
  /// update's latency by the ground stage, not its CPU time, and a host
  /// with one core gains nothing from it; sightline-sim keeps it on with
  /// more agents than cores too, as its steps wait for their longest update.
  /// Either way the ground stage runs at every update, also one whose
  /// viewpoint pipeline finds too few points (before, it waited for the
  /// tracker).
  bool concurrent_ground = true;
  /// Viewpoint evidence for teammates (beyond the paper, whose agents share
  /// frontiers, trajectories and goals only): a summary carries the visible
  /// meshes of this many of the agent's most recently stored viewpoints
  /// (one per d_vp), and a teammate removes from its own frontiers what
  /// they observed, as its own viewpoints would (FrontierTracker::
  /// observe_from). A viewpoint stored while no link was up reaches the
  /// teammate while it is among the latest. 0 (the default) shares none,
  /// as the paper's agents: over ten seeds of four UGVs on the mine for 10
  /// minutes, 32 explored 45.6 % of the volume on the mean (45.0 % with the
  /// supersede rule applied too) against 46.9 % with 0, where one seed
  /// spreads by 8 to 10 points (docs/benchmarks.md, twenty-first session).
  /// Range [0, 1000].
  std::size_t shared_viewpoints = 0;
  /// A path is replanned at most this often while the goal stays, seconds:
  /// with 0.5 s (T_min), at every update (every d_min = 1 m travelled), on
  /// what the map has learnt since. With 5 s a UGV kept paths planned before
  /// it saw a stair's walls (building, run seeds 1-2, 10 minutes: 33.3 /
  /// 33.5 % explored with 5 s, 58.1 / 67.4 % with 0.5 s; docs/benchmarks.md).
  double replan_period_s = 0.5;
  /// When only failed frontiers are left, they are tried again this long
  /// after the last failure, seconds.
  double retry_failed_s = 20.0;
  /// At a frontier's observer, the agent waits this long before it looks
  /// again and judges whether the frontier is resolved from there: a full
  /// sweep of the sensor (the simulator's rotating mount turns in 2 s; a
  /// single scan sees a slice of the sphere). Seconds, range [0, 60].
  double look_again_s = 2.0;
  /// The mission area (a geofence), min and max corners in the map frame.
  /// It bounds the frontiers at their source (the pipeline's
  /// frontier_region and OctoMap's region, unless those are set): frontier
  /// points outside it are not frontier points. Frontiers whose mean still
  /// lies outside (a teammate's, or one straddling the fence) are never
  /// chosen. A LiDAR sees out of the area through windows and doorways, and
  /// the hull of a sparsely sampled outer wall shows sphere points beyond
  /// it; neither is the mission's. Unset: no limit.
  std::optional<std::pair<core::Vec3, core::Vec3>> mission_area;
  /// The onboard process's boot number (core::Boot): the agent's frontier
  /// uids, viewpoint ids and pose ids start at core::boot_id_base(boot), so
  /// a restarted process never reuses an id it sent before. Its host counts
  /// boots (sightline-agent --state-dir). Range [0, core::kMaxBoot]; the
  /// tracker's and OctoMap's id_base are set from it.
  core::Boot boot = 0;
};

/// Validates every component; the message names the field.
core::Status validate(const AgentOptions& options);

/// What the vehicle reports after moving.
struct MotionFeedback {
  bool arrived = false;  ///< the end of the path was reached
  bool blocked = false;  ///< stopped by geometry it did not know about
  /// Where the vehicle tried to put its base when it was blocked.
  std::optional<core::Vec3> blocked_at;
};

/// A trajectory place shared with teammates (a topometric node).
struct TrajectorySample {
  core::PoseId pose = 0;
  double time_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();
};

/// A stored viewpoint's visible mesh as a teammate receives it: world
/// coordinates as of when it was stored (a later loop closure does not move
/// it). Shared, not copied, between the summaries that carry it.
struct SharedViewpoint {
  std::uint64_t id = 0;  ///< the owner's stored-viewpoint id (increasing)
  double time_s = 0.0;
  core::Vec3 origin = core::Vec3::Zero();
  core::TriangleMesh mesh;
};

/// What an agent shares while a link is up (paper III-D: frontier summaries,
/// trajectory points and the current goal; it never sends its point cloud).
/// Beyond the paper: its latest stored viewpoints' meshes
/// (AgentOptions::shared_viewpoints), oldest first.
struct AgentSummary {
  core::AgentId id = 0;
  VehicleKind kind = VehicleKind::kUgv;
  double time_s = 0.0;
  core::Vec3 position = core::Vec3::Zero();
  Mode mode = Mode::kIdle;
  std::optional<core::Vec3> goal;
  std::optional<core::FrontierKey> goal_frontier;
  std::vector<core::FrontierSummary> frontiers;
  std::vector<TrajectorySample> trajectory;
  std::vector<core::Vec3> failed_goals;
  std::vector<std::shared_ptr<const SharedViewpoint>> viewpoints;
};

/// Counters for the harness and the dashboard.
struct AgentStats {
  std::size_t scans = 0;
  std::size_t updates = 0;
  std::size_t viewpoints = 0;
  std::size_t frontiers = 0;         ///< own, live
  std::size_t remote_frontiers = 0;  ///< teammates', as last received
  std::size_t goals_selected = 0;
  std::size_t goals_failed = 0;
  std::size_t paths_planned = 0;
  std::size_t paths_not_found = 0;
  /// Teammates' viewpoints applied to the own frontiers (shared_viewpoints).
  std::size_t teammate_viewpoints = 0;
  /// Own frontiers those removed outright.
  std::size_t frontiers_removed_by_teammates = 0;
};

class Agent {
 public:
  /// `home` is the vehicle's base at the start (UGV: on the ground).
  /// Throws std::invalid_argument on options that fail validate().
  Agent(core::AgentId id, const AgentOptions& options, const core::Vec3& home);
  ~Agent();
  Agent(Agent&&) noexcept;
  Agent& operator=(Agent&&) noexcept;

  core::AgentId id() const;
  VehicleKind kind() const;
  /// AgentOptions::mission_area (the agent tells the base station).
  std::optional<std::pair<core::Vec3, core::Vec3>> mission_area() const;

  /// One LiDAR turn: points with the sensor position each was measured from,
  /// and the pose estimate (sensor position, heading) at the end of the turn.
  /// Returns true when it ran a frontier update (hosts time these).
  bool on_scan(double time_s, const std::vector<core::Vec3f>& points,
               const std::vector<core::Vec3f>& origins, const core::Vec3& sensor_position,
               double yaw_rad);
  /// Whether on_scan(time_s, ..., sensor_position, ...) would run a frontier
  /// update (the schedule's d_min and T_min, or a forced one); changes
  /// nothing. A host running many agents starts those first.
  bool update_due(double time_s, const core::Vec3& sensor_position) const;
  /// A loop closure of the host's SLAM: new estimates (sensor to world, as
  /// on_scan's pose) of earlier poses, by the ids latest_pose_id() gave.
  /// What is anchored to them follows: the tracker's frontiers and
  /// viewpoints, and the topometric nodes placed at them (their positions
  /// become the corrected base). All or none: an unknown id or a pose that
  /// is not finite and rigid changes nothing and errors. Not moved: the
  /// voxel caches (local, renewed by the scans that follow), OctoMap's
  /// frontiers (world-frame voxels), the traversability map, the observers
  /// and rewards (recomputed at the next update), the discount's trajectory
  /// points and the goal and path being followed (replanned as usual).
  core::Status correct_poses(std::span<const core::PoseCorrection> corrections);
  /// The vehicle's report after the host moved it.
  void on_motion(double time_s, const MotionFeedback& feedback);
  /// Whether the link to the base station is up at `time_s`.
  void set_link(double time_s, bool up);

  AgentSummary summary(double time_s) const;
  /// A teammate's summary (only while a link between them is up).
  void receive(const AgentSummary& other);

  // Commands.
  void explore();
  void explore_sync(double duration_s);
  void go_to(const core::Vec3& target);
  void stop();
  void return_home();

  Mode mode() const;
  SyncPhase sync_phase() const;
  /// The goal the agent is heading for, if any.
  std::optional<core::Vec3> goal() const;
  /// True when the agent counts `p` as reached, the rule its goto and
  /// return-home end by: its base (a UGV's ground point under the sensor, a
  /// UAV's centre) within goal_tolerance_m.
  bool arrived_at(const core::Vec3& p) const;
  /// AgentOptions::boot.
  core::Boot boot() const;
  /// The id of the latest pose on_scan added (0 before the first).
  core::PoseId latest_pose_id() const;
  /// A new path for the vehicle (base positions, start first) when the agent
  /// changed its plan since the last call; an empty path means stop.
  std::optional<std::vector<core::Vec3>> take_path();

  AgentStats stats() const;
  /// Own live frontiers with observers and rewards filled in.
  std::vector<core::FrontierSummary> frontiers() const;
  /// The viewpoints the agent keeps (paper III-B), by id; their meshes are
  /// what it shares with the base station. Empty with the OctoMap source.
  std::vector<core::StoredViewpointInfo> viewpoints() const;
  /// The world-frame visible mesh of kept viewpoint `id`, or nullopt.
  std::optional<core::TriangleMesh> viewpoint_mesh(std::uint64_t id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::agent
