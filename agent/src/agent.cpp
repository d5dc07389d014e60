#include "sightline/agent/agent.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <future>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "sightline/core/frontier_selection.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::agent {

const char* to_string(VehicleKind kind) { return kind == VehicleKind::kUgv ? "ugv" : "uav"; }

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kExplore:
      return "explore";
    case Mode::kExploreSync:
      return "explore_sync";
    case Mode::kGoto:
      return "goto";
    case Mode::kStop:
      return "stop";
    case Mode::kReturnHome:
      return "return_home";
  }
  return "unknown";
}

const char* to_string(SyncPhase phase) {
  switch (phase) {
    case SyncPhase::kExploring:
      return "exploring";
    case SyncPhase::kReturning:
      return "returning";
    case SyncPhase::kSyncing:
      return "syncing";
    case SyncPhase::kResuming:
      return "resuming";
  }
  return "unknown";
}

core::Status validate(const AgentOptions& o) {
  auto prefixed = [](core::Status st, const char* what) -> core::Status {
    if (st) return st;
    return core::make_error(st.error().code, std::string(what) + "." + st.error().message);
  };
  if (auto st = prefixed(core::validate(o.pipeline), "pipeline"); !st) return st;
  if (o.boot > core::kMaxBoot)
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "boot must lie in [0, " + std::to_string(core::kMaxBoot) + "]");
  if (auto st = prefixed(core::validate(o.tracker), "tracker"); !st) return st;
  if (auto st = prefixed(core::validate(o.schedule), "schedule"); !st) return st;
  if (auto st = prefixed(core::validate(o.observers), "observers"); !st) return st;
  if (auto st = prefixed(core::validate(o.terrain), "terrain"); !st) return st;
  if (auto st = prefixed(core::validate(o.flight), "flight"); !st) return st;
  if (auto st = prefixed(core::validate(o.discount), "discount"); !st) return st;
  if (auto st = prefixed(core::validate(o.topometric), "topometric"); !st) return st;
  auto bad = [](const std::string& m) {
    return core::make_error(core::ErrorCode::kInvalidArgument, m);
  };
  if (o.selector != "paper" && o.selector != "nearest" && o.selector != "largest") {
    return bad("selector must be paper, nearest or largest, got '" + o.selector + "'");
  }
  if (o.frontier_source != "visibility" && o.frontier_source != "octomap") {
    return bad("frontier_source must be visibility or octomap, got '" + o.frontier_source + "'");
  }
  if (auto st = prefixed(validate(o.octomap), "octomap"); !st) return st;
  // Within the wire's coordinate range (api/limits.h kMaxCoordinateM): the
  // status carries the area, and the base station drops a status beyond it.
  constexpr double kMaxAreaM = 1.0e6;
  if (const auto& a = o.mission_area; a && !(a->first.allFinite() && a->second.allFinite() &&
                                             (a->first.array() < a->second.array()).all() &&
                                             a->first.cwiseAbs().maxCoeff() <= kMaxAreaM &&
                                             a->second.cwiseAbs().maxCoeff() <= kMaxAreaM)) {
    return bad("mission_area needs finite corners within +-1e6 m with min < max on every axis");
  }
  if (!(o.observer_fallback_radius_m > 0.0 && o.observer_fallback_radius_m <= 50.0))
    return bad("observer_fallback_radius_m must be in (0, 50]");
  if (!(o.sensor_height_m > 0.0 && o.sensor_height_m <= 5.0))
    return bad("sensor_height_m must be in (0, 5]");
  if (!(o.ground_under_base_m >= 0.0 && o.ground_under_base_m <= 3.0))
    return bad("ground_under_base_m must be in [0, 3]");
  if (!(o.goal_tolerance_m > 0.0 && o.goal_tolerance_m <= 10.0))
    return bad("goal_tolerance_m must be in (0, 10]");
  if (!(o.explore_sync_s > 0.0 && o.explore_sync_s <= 86400.0))
    return bad("explore_sync_s must be in (0, 86400]");
  if (!(o.sync_dwell_s >= 0.0 && o.sync_dwell_s <= 3600.0))
    return bad("sync_dwell_s must be in [0, 3600]");
  if (!(o.cache_radius_m >= o.pipeline.point_set.max_range_m && o.cache_radius_m <= 1000.0)) {
    return bad("cache_radius_m must be in [pipeline.point_set.max_range_m, 1000]");
  }
  if (!(o.replan_period_s > 0.0 && o.replan_period_s <= 600.0))
    return bad("replan_period_s must be in (0, 600]");
  if (!(o.retry_failed_s > 0.0 && o.retry_failed_s <= 3600.0))
    return bad("retry_failed_s must be in (0, 3600]");
  if (!(o.look_again_s >= 0.0 && o.look_again_s <= 60.0))
    return bad("look_again_s must be in [0, 60]");
  if (o.shared_viewpoints > 1000) return bad("shared_viewpoints must be in [0, 1000]");
  return core::Ok{};
}

namespace {

struct ObserverInfo {
  std::optional<core::Vec3> observer;
  double reward = 0.0;
  core::PoseId anchor = 0;  // OctoMap frontiers: the pose of their last update
  /// UGV: times the agent moved the observer closer (look_closer()).
  int closer_looks = 0;
  /// UGV: the observer is up a stair towards a frontier on the storey above
  /// (climb_towards()): discounted at the frontier's mean.
  bool climb = false;
  /// The frontier's area and mean when the observer was chosen (a
  /// teammate's viewpoint that trims the frontier scales the reward).
  double area_m2 = 0.0;
  core::Vec3 mean = core::Vec3::Zero();
};

// The paper's d_w (IV-B): height differences count twice.
double weighted_distance(const core::Vec3& a, const core::Vec3& b) {
  const core::Vec3 d = a - b;
  return std::sqrt(d.x() * d.x() + d.y() * d.y() + 4.0 * d.z() * d.z());
}

core::VoxelCache make_cache(double voxel_m) {
  core::VoxelCacheOptions o;
  o.voxel_size_m = voxel_m;
  return core::VoxelCache(o);
}

// The tracker numbers from the boot's base (AgentOptions::boot).
core::TrackerOptions tracker_options(const AgentOptions& o) {
  core::TrackerOptions t = o.tracker;
  t.id_base = core::boot_id_base(o.boot);
  return t;
}

}  // namespace

struct Agent::Impl {
  Impl(core::AgentId agent_id, const AgentOptions& o, const core::Vec3& home_base)
      : id(agent_id),
        options(o),
        home(home_base),
        frontier_cache(o.pipeline.voxel_cache),
        ground_cache(make_cache(o.terrain.cell_m)),
        tracker(trajectory, tracker_options(o)),
        scheduler(o.schedule),
        ground(o.terrain),
        topo(o.topometric),
        discount(o.discount) {
    const std::string name = o.selector == "paper"
                                 ? (o.kind == VehicleKind::kUgv ? "paper-ugv" : "paper-uav")
                                 : o.selector;
    selector = std::move(core::make_selector(name).value());
    if (o.kind == VehicleKind::kUgv) ground.add_footprint(home);
    // The mission area bounds the frontiers at their source (both kinds): a
    // frontier is only the part of an opening inside it.
    if (options.mission_area && !options.pipeline.frontier_region) {
      options.pipeline.frontier_region = options.mission_area;
    }
    if (options.mission_area && !options.octomap.region)
      options.octomap.region = options.mission_area;
    options.octomap.id_base = core::boot_id_base(o.boot);
    if (o.frontier_source == "octomap")
      octo = std::make_unique<OctomapFrontierMap>(options.octomap);
    next_pose = core::boot_id_base(o.boot) + 1;
  }

  // --- state ---
  core::AgentId id;
  AgentOptions options;
  core::Vec3 home;
  core::VoxelCache frontier_cache;
  core::VoxelCache ground_cache;  // UGV: the traversability map's finer voxels
  core::Trajectory trajectory;
  core::FrontierTracker tracker;
  core::UpdateScheduler scheduler;
  core::TraversabilityMap ground;
  core::TopometricMap topo;
  core::DiscountSet discount;
  std::unique_ptr<core::FrontierSelector> selector;
  std::unique_ptr<OctomapFrontierMap> octo;         // the dense baseline, when chosen
  std::map<std::uint64_t, ObserverInfo> observers;  // own frontiers by uid
  std::map<core::AgentId, AgentSummary> teammates;
  // Own stored viewpoints as shared (the latest shared_viewpoints), and per
  // teammate the lowest viewpoint id not yet applied to the own frontiers.
  std::deque<std::shared_ptr<const SharedViewpoint>> shared_views;
  std::map<core::AgentId, std::uint64_t> teammate_view_next;
  std::vector<core::Vec3> failed_goals;

  core::PoseId next_pose = 1;
  double now = 0.0;
  core::Vec3 sensor = core::Vec3::Zero();
  core::Vec3 base = core::Vec3::Zero();
  double yaw = 0.0;
  bool have_pose = false;

  Mode mode = Mode::kIdle;
  SyncPhase phase = SyncPhase::kExploring;
  double sync_started_s = 0.0;
  double sync_duration_s = 180.0;
  double link_up_since_s = -1.0;
  std::optional<core::Vec3> last_link_position;
  std::optional<core::Vec3> resume_position;
  std::optional<core::Vec3> target;  // goto / return / resume target

  std::optional<core::Vec3> goal_point;            // where the current path leads
  std::optional<core::Vec3> selected_goal;         // the selection's goal (a UAV may stop short)
  std::optional<core::FrontierKey> goal_frontier;  // when it is a frontier's
  std::optional<std::vector<core::Vec3>> pending_path;
  std::vector<core::Vec3> active_path;  // the last path handed over (path_ahead_lost())
  std::vector<std::uint8_t> on_ground;  // per point of it: the body fitted there when handed over
  double last_plan_s = -1e9;
  double last_failure_s = -1e9;
  double last_dump_s = -1e9;                     // SL_AGENT_DEBUG_FRONTIERS
  std::optional<core::FrontierKey> arrived_key;  // at this frontier's observer
  double arrived_s = 0.0;                        // when it got there ...
  core::Vec3 arrived_base = core::Vec3::Zero();  // ... and where
  std::size_t arrived_updates = 0;               // stats.updates when it looked again
  bool force_update = false;                     // update at the next scan
  // Where the base has been lately, newest last, kRecentSpacingM apart: the
  // way back out of a place the vehicle got stuck in.
  std::deque<core::Vec3> recent_bases;
  std::vector<core::Vec3f> with_ground, with_ground_origins;  // a scan plus ground under the base
  std::size_t blocks_on_goal = 0;             // the vehicle was blocked on its way to goal_point
  std::optional<core::Vec3> last_block_base;  // where the base was at the last block
  bool backing_off = false;                   // the pending path retreats along recent_bases
  bool path_active = false;                   // the vehicle has a path it has not finished
  double target_best_m = 0.0;                 // nearest the base got to the target ...
  double target_best_s = 0.0;                 // ... and when
  AgentStats stats;

  static constexpr double kRecentSpacingM = 0.1;
  static constexpr std::size_t kMaxRecentBases = 64;
  /// How far a retreat backs off along the way it came, metres.
  static constexpr double kBackOffM = 0.6;
  /// Blocked this many times on the way to one goal, the goal fails.
  static constexpr std::size_t kMaxBlocksPerGoal = 3;
  /// ... within this distance of each other, metres.
  static constexpr double kBlockPlaceM = 2.0;
  /// path_ahead_lost(): how far ahead of the base a path is checked, metres.
  static constexpr double kCheckAheadM = 4.0;
  /// Between updates, the ground map is rebuilt within this radius of the
  /// base at every scan, and the path checked against it, metres.
  static constexpr double kNearGroundM = 2.0;
  /// A teammate's summary older than this, seconds, no longer says where it
  /// is or goes (a link down for longer).
  static constexpr double kFreshTeammateS = 30.0;
  /// keep_active_path(): a new path replaces the active one to the same goal
  /// when shorter than what is left of it by this, metres ...
  static constexpr double kSwitchPathM = 1.0;
  /// ... plus this fraction of the new path's length.
  static constexpr double kSwitchPathFraction = 0.1;
  /// Legs of a topometric route longer than this are not refined, metres.
  static constexpr double kMaxRefinedLegM = 12.0;
  /// Revisit edges (detect_revisit_edges): to own nodes within this radius,
  /// metres, at most this many per new node, over ground paths at most this
  /// factor longer than the straight line (plus two cells).
  static constexpr double kRevisitRadiusM = 4.0;
  static constexpr std::size_t kMaxRevisitEdges = 4;
  static constexpr std::size_t kMaxRevisitAttempts = 8;
  static constexpr double kRevisitDetour = 1.3;
  /// ... and to nodes at most this much higher or lower (a flight of a
  /// 3.5 m storey rises about 1.7 m over 3 m), metres.
  static constexpr double kRevisitMaxRiseM = 1.0;
  /// look_closer(): at most this many times per frontier, within this
  /// radius of the frontier's mean, metres.
  static constexpr int kMaxCloserLooks = 16;
  static constexpr double kCloserRadiusM = 12.0;
  /// climb_towards(): the highest place at least kClimbGainM above the base,
  /// metres, within kClimbRadiusM of it that a path of at most kMaxClimbPathM
  /// reaches (kMinClimbM above the observer for the first move onto a
  /// stair); a goal up or down a stair is reached within kStairToleranceM.
  static constexpr double kClimbGainM = 0.15;
  static constexpr double kMinClimbM = 0.5;
  static constexpr double kClimbRadiusM = 8.0;
  static constexpr double kMaxClimbPathM = 30.0;
  static constexpr double kStairToleranceM = 0.3;
  /// goto / return-home / explore-sync legs: a target the map does not yet
  /// connect is approached by the known place nearest it and planned again
  /// at most every kTargetReplanS; it is abandoned when the base has not got
  /// kTargetProgressM nearer it (heights counted twice) for kTargetGiveUpS,
  /// or after kMaxBlocksPerGoal blocks at one place.
  static constexpr double kTargetReplanS = 1.0;
  static constexpr double kTargetGiveUpS = 60.0;
  static constexpr double kTargetProgressM = 0.5;
  // climb_place(): found once per update.
  std::size_t climb_update = static_cast<std::size_t>(-1);  // stats.updates when found
  std::optional<core::Vec3> climb_up;

  // --- helpers ---
  core::Vec3 base_of(const core::Vec3& sensor_position) const {
    return options.kind == VehicleKind::kUgv
               ? sensor_position - core::Vec3(0, 0, options.sensor_height_m)
               : sensor_position;
  }

  std::vector<core::FrontierSummary> own_frontiers() const {
    if (octo) return octomap_summaries();
    std::vector<core::FrontierSummary> out = tracker.summaries(id);
    for (auto& f : out) {
      auto it = observers.find(f.uid);
      if (it != observers.end()) {
        f.observer = it->second.observer;
        f.reward = it->second.reward;
        if (it->second.climb) f.discount_at = f.gaussian.mean;
      }
    }
    return out;
  }

  std::vector<core::FrontierSummary> octomap_summaries() const {
    std::vector<core::FrontierSummary> out;
    for (const OctomapFrontier& f : octo->frontiers()) {
      core::FrontierSummary s;
      s.owner = id;
      s.uid = f.uid;
      s.version = f.version;
      s.gaussian = f.gaussian;
      s.area_m2 = f.area_m2;
      s.updated_s = f.updated_s;
      if (auto it = observers.find(f.uid); it != observers.end()) {
        s.observer = it->second.observer;
        s.reward = it->second.reward;
        s.anchor = it->second.anchor;
        if (it->second.climb) s.discount_at = f.gaussian.mean;
      }
      out.push_back(std::move(s));
    }
    return out;
  }

  std::vector<core::FrontierSummary> candidate_frontiers() const {
    std::vector<core::FrontierSummary> all = own_frontiers();
    for (const auto& [other, s] : teammates) {
      all.insert(all.end(), s.frontiers.begin(), s.frontiers.end());
    }
    if (const auto& area = options.mission_area) {
      std::erase_if(all, [&](const core::FrontierSummary& f) {
        const core::Vec3& m = f.gaussian.mean;
        return (m.array() < area->first.array()).any() || (m.array() > area->second.array()).any();
      });
    }
    return all;
  }

  // The selection's teammates on the way: UGV teammates exploring towards a
  // frontier whose summary is within kFreshTeammateS of now, marked at their
  // position and their goal, with the route distance to each (the
  // topometric map, never below the straight line; the straight line when
  // the map does not reach the mark). A UAV's goal and position are in the
  // air, off any ground route; a teammate stopped, going home or to a
  // rendezvous will not see the frontiers past it.
  std::vector<core::TeammateMark> teammate_marks(
      core::TopometricMap::FrontierDistances& topo_distance) const {
    std::vector<core::TeammateMark> out;
    auto mark = [&](const core::Vec3& p) {
      if (!core::is_finite(p)) return;
      const double straight = (p - base).norm();
      out.push_back({p, std::max(topo_distance.to_position(p).value_or(straight), straight)});
    };
    for (const auto& [other, s] : teammates) {
      if (s.kind != VehicleKind::kUgv || !(std::abs(now - s.time_s) <= kFreshTeammateS)) continue;
      if (s.mode != Mode::kExplore && s.mode != Mode::kExploreSync) continue;
      if (!s.goal_frontier || !s.goal) continue;
      mark(s.position);
      mark(*s.goal);
    }
    return out;
  }

  std::vector<core::FrontierKey> taken() const {
    std::vector<core::FrontierKey> out;
    for (const auto& [other, s] : teammates) {
      if (s.goal_frontier) out.push_back(*s.goal_frontier);
    }
    return out;
  }

  // Plans a path for the vehicle from its base to `goal`.
  std::optional<std::vector<core::Vec3>> plan(const core::Vec3& goal,
                                              const std::optional<core::FrontierKey>& key) {
    ++stats.paths_planned;
    if (options.kind == VehicleKind::kUav) {
      auto p = core::plan_flight(frontier_cache, base, goal, options.flight);
      if (!p) ++stats.paths_not_found;
      if (!p && std::getenv("SL_AGENT_DEBUG")) {
        std::fprintf(stderr, "t=%.1f agent %u no flight: start %s, goal %s\n", now, id,
                     core::segment_clear(frontier_cache, base, base, options.flight.clearance_m)
                         ? "clear"
                         : "BLOCKED",
                     core::segment_clear(frontier_cache, goal, goal, options.flight.clearance_m)
                         ? "clear"
                         : "blocked");
      }
      return p;
    }
    if (auto p = ground.path(base, goal, 1.5)) {
      // The path starts at the cell nearest the base; start from the base
      // itself so the first leg never points into a wall the base is near.
      if (p->size() > 1) p->front() = base;
      return p;
    }
    // Too far or not seen from here: follow the topometric map (places some
    // robot has driven) to the frontier's node, or to the node nearest the point.
    std::optional<core::TopoPath> route;
    if (key) {
      route = topo.path_to_frontier(base, *key, id);
    } else {
      const auto a = topo.nearest_node(base, id);
      const auto b = topo.nearest_node(goal);
      if (a && b) route = topo.shortest_path(*a, *b);
    }
    if (!route || route->waypoints.empty()) {
      ++stats.paths_not_found;
      return std::nullopt;
    }
    std::vector<core::Vec3> nodes = route->waypoints;
    if (!key) nodes.push_back(goal);
    skip_nodes_behind(nodes);
    return refine_route(nodes);
  }

  // A route starts at the node nearest the base, which can lie behind it.
  // Re-planned every few seconds, such a path made a robot drive the same
  // small loop for minutes (mine, four UGVs): leading nodes the ground map
  // can skip are dropped (core::waypoints_behind).
  void skip_nodes_behind(std::vector<core::Vec3>& nodes) const {
    const std::size_t behind = core::waypoints_behind(
        nodes, base, kMaxRefinedLegM, [&](const core::Vec3& to, double max_length_m) {
          return ground.path_length(base, to, 1.0, max_length_m).has_value();
        });
    nodes.erase(nodes.begin(), nodes.begin() + static_cast<std::ptrdiff_t>(behind));
  }

  // A topometric route's nodes are places driven through, about 3 m apart; a
  // straight leg between them (or from the base to the first) can cut a door
  // frame the trajectory went round. Each leg the traversability map can
  // plan is replaced by its ground path (when not much longer: a detour means
  // the map is missing something the trajectory proved passable).
  std::vector<core::Vec3> refine_route(const std::vector<core::Vec3>& nodes) const {
    std::vector<core::Vec3> out{base};
    for (const core::Vec3& next : nodes) {
      const core::Vec3 from = out.back();
      const double straight = (next - from).norm();
      std::optional<std::vector<core::Vec3>> leg;
      if (straight > options.terrain.cell_m && straight <= kMaxRefinedLegM) {
        leg = ground.path(from, next, 1.0, 2.0 * straight + 1.0);
      }
      if (leg && leg->size() > 1) {
        out.insert(out.end(), leg->begin() + 1, leg->end());
      }
      if ((out.back() - next).norm() > 1e-6) out.push_back(next);
    }
    return out;
  }

  // Paper IV-C: detected edges join a new trajectory node to the agent's
  // older nodes nearby that its traversability map connects it to by a path
  // not much longer than the straight line (a revisit, a loop). Without them
  // the map is one long chain, and a place passed twice is as far from
  // itself as the drive in between: path distances (eq. 15) then jump as the
  // nearest node changes, and the selection thrashes.
  void detect_revisit_edges(core::TopoNodeId node) {
    const core::Vec3 p = topo.node(node).position;
    std::size_t added = 0, tried = 0;
    for (const core::TopoNodeId other : topo.nodes_within(p, kRevisitRadiusM, id)) {
      if (added >= kMaxRevisitEdges || tried >= kMaxRevisitAttempts) break;
      if (other == node || topo.connected(node, other)) continue;
      const core::Vec3 q = topo.node(other).position;
      if (std::abs(q.z() - p.z()) > kRevisitMaxRiseM) continue;  // another storey, not a revisit
      ++tried;
      const double straight = (q - p).norm();
      const double bound = kRevisitDetour * straight + options.terrain.cell_m * 2.0;
      if (!ground.path_length(p, q, 0.5, bound)) continue;  // bounded: cheap when unreachable
      if (topo.add_detected_edge(node, other).ok()) ++added;
    }
  }

  static double path_length(const std::vector<core::Vec3>& path) {
    double l = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
    return l;
  }

  void set_path(std::optional<std::vector<core::Vec3>> path) {
    pending_path = path ? std::move(*path) : std::vector<core::Vec3>{};
    path_active = pending_path->size() >= 2;
    last_plan_s = now;
    active_path = *pending_path;
    // Only points where the body fits now can be lost later (a route's
    // topometric nodes and a back-off's bases need not be such points).
    on_ground.assign(active_path.size(), 0);
    if (options.kind == VehicleKind::kUgv) {
      for (std::size_t i = 0; i < active_path.size(); ++i) {
        on_ground[i] = ground.fits_at(active_path[i]) ? 1 : 0;
      }
    }
  }

  // UGV: whether the map, since the path was handed over, has lost a point
  // of it within `ahead_m` of the base: one where the body fitted then and no
  // longer does (TraversabilityMap::fits_at; a wall seen at last beside a
  // stair's foot, the back of a door jamb). The vehicle would drive the old
  // path into it and be blocked. (Building, run seed 1: blocked at the same
  // stair foot by the spine wall, three times per goal, five goals; the path
  // was planned before that wall's face was seen.) A point whose cell only
  // moved its clear position is not lost.
  bool path_ahead_lost(double ahead_m = kCheckAheadM) const {
    if (options.kind != VehicleKind::kUgv || !path_active || backing_off ||
        active_path.size() < 2) {
      return false;
    }
    const std::size_t nearest = nearest_active_point();
    double ahead = 0.0;
    for (std::size_t i = nearest + 1; i < active_path.size(); ++i) {
      ahead += (active_path[i] - active_path[i - 1]).norm();
      if (ahead > ahead_m) break;
      if (on_ground[i] != 0 && !ground.fits_at(active_path[i])) return true;
    }
    return false;
  }

  // The index of the active path's point nearest the base.
  std::size_t nearest_active_point() const {
    std::size_t nearest = 0;
    for (std::size_t i = 1; i < active_path.size(); ++i) {
      if ((active_path[i] - base).squaredNorm() < (active_path[nearest] - base).squaredNorm()) {
        nearest = i;
      }
    }
    return nearest;
  }

  // UGV, a new path to `goal`, the goal the active path leads to: whether
  // to keep the active one. It is kept while the map has lost none of it and
  // the new one (each counted to the goal) is not shorter by kSwitchPathM
  // plus kSwitchPathFraction of its length than what is left of it; but not
  // when what is left has points the map cannot check (a topometric route's
  // nodes off the ground map) and the new one has none. Planned at every
  // update, two routes of nearly the same length (round a loop of drifts, or
  // from either of two topometric nodes) took turns: mine, four UGVs, run
  // seed 1, one robot drove between two such routes for 40 s and came no
  // nearer its goal.
  bool keep_active_path(const std::vector<core::Vec3>& fresh, const core::Vec3& goal) const {
    if (options.kind != VehicleKind::kUgv || !path_active || backing_off ||
        active_path.size() < 2 || fresh.size() < 2) {
      return false;
    }
    if (path_ahead_lost(std::numeric_limits<double>::infinity())) return false;
    const std::size_t nearest = nearest_active_point();
    bool unchecked = false;
    double left = (active_path[nearest] - base).norm() + (active_path.back() - goal).norm();
    for (std::size_t i = nearest + 1; i < active_path.size(); ++i) {
      left += (active_path[i] - active_path[i - 1]).norm();
      unchecked = unchecked || on_ground[i] == 0;
    }
    if (unchecked && std::all_of(fresh.begin() + 1, fresh.end(),
                                 [&](const core::Vec3& p) { return ground.fits_at(p); })) {
      return false;
    }
    double length = (fresh.back() - goal).norm();
    for (std::size_t i = 1; i < fresh.size(); ++i) length += (fresh[i] - fresh[i - 1]).norm();
    return length * (1.0 + kSwitchPathFraction) + kSwitchPathM >= left;
  }

  void clear_goal() {
    goal_point.reset();
    selected_goal.reset();
    goal_frontier.reset();
    blocks_on_goal = 0;
    backing_off = false;
    discount.set_current_goal(id, std::nullopt);
  }

  // Points on a cell_m grid within ground_under_base_m of the base, at its
  // height, measured from the sensor (appended to with_ground*).
  void append_ground_under_base(const core::Vec3& sensor_position) {
    const double r = options.ground_under_base_m;
    const double step = options.pipeline.voxel_cache.voxel_size_m / 2.0;
    const auto n = static_cast<int>(std::floor(r / step));
    const core::Vec3f origin = sensor_position.cast<float>();
    for (int i = -n; i <= n; ++i) {
      for (int j = -n; j <= n; ++j) {
        const double dx = i * step, dy = j * step;
        if (dx * dx + dy * dy > r * r) continue;
        with_ground.emplace_back(static_cast<float>(base.x() + dx),
                                 static_cast<float>(base.y() + dy), static_cast<float>(base.z()));
        with_ground_origins.push_back(origin);
      }
    }
  }

  void remember_base() {
    if (recent_bases.empty() || (recent_bases.back() - base).norm() >= kRecentSpacingM) {
      recent_bases.push_back(base);
      if (recent_bases.size() > kMaxRecentBases) recent_bases.pop_front();
    }
  }

  // Back along the way the base came, until kBackOffM from where it stands
  // (places it has just been, so the vehicle can go there); nullopt when it
  // has not come that far.
  std::optional<std::vector<core::Vec3>> back_off_path() const {
    std::vector<core::Vec3> path{base};
    for (auto it = recent_bases.rbegin(); it != recent_bases.rend(); ++it) {
      if ((*it - path.back()).norm() < 1e-6) continue;
      path.push_back(*it);
      if ((*it - base).norm() >= kBackOffM) return path;
    }
    return std::nullopt;
  }

  // Selects a frontier and plans a path to it; tries a few when paths fail.
  void select_and_plan() {
    for (int attempt = 0; attempt < 5; ++attempt) {
      const std::vector<core::FrontierSummary> frontiers = candidate_frontiers();
      const std::vector<core::FrontierKey> others = taken();
      core::SelectionContext ctx;
      ctx.time_s = now;
      ctx.agent = base;
      ctx.self = id;
      ctx.frontiers = frontiers;
      ctx.taken = others;
      ctx.discount = &discount;
      // One Dijkstra over the topometric map for all the frontiers scored
      // (an A* per frontier took most of a UGV's selection time on the garage).
      core::TopometricMap::FrontierDistances topo_distance(topo, base, id);
      std::vector<core::TeammateMark> marks;
      if (options.kind == VehicleKind::kUgv) {
        marks = teammate_marks(topo_distance);
        ctx.teammates = marks;
        // The topometric distance (IV-C), never below the straight line; the
        // chosen goal alone gets a full path below (plan()), and a goal it
        // cannot reach fails and the next one is tried.
        ctx.path_distance = [this, &topo_distance](const core::FrontierSummary& f,
                                                   const core::Vec3& g) -> std::optional<double> {
          const double straight = (g - base).norm();
          if (auto d = topo_distance(core::key_of(f))) return std::max(*d, straight);
          return straight;
        };
      }
      // SL_AGENT_DEBUG_FRONTIERS=PERIOD_S (20 when not a number above 0):
      // each candidate with its eq. 14 factor and topometric distance.
      const char* dump = std::getenv("SL_AGENT_DEBUG_FRONTIERS");
      const double dump_period_s = dump && std::atof(dump) > 0.0 ? std::atof(dump) : 20.0;
      if (dump && now - last_dump_s >= dump_period_s) {
        last_dump_s = now;
        for (const auto& f : frontiers) {
          const core::Vec3 m = f.gaussian.mean;
          const core::Vec3 o = f.observer.value_or(core::Vec3::Constant(-99));
          const double factor =
              f.observer ? discount.factor(f.discount_at.value_or(*f.observer), id, f.owner) : 0.0;
          const std::optional<double> d = topo_distance(core::key_of(f));
          std::fprintf(stderr,
                       "t=%.1f agent %u frontier %u/%lu mean (%.1f %.1f %.1f) area %.1f observer "
                       "(%.1f %.1f %.1f) reward %.2f factor %.3f topo %.1f\n",
                       now, id, f.owner, static_cast<unsigned long>(f.uid), m.x(), m.y(), m.z(),
                       f.area_m2, o.x(), o.y(), o.z(), f.reward, factor, d.value_or(-1.0));
        }
      }
      const core::Selection sel = selector->select(ctx);
      if (!sel.has_goal() && selector->failure_count() > 0 &&
          now - last_failure_s >= options.retry_failed_s) {
        // Nothing left but frontiers that failed: try them again, the map
        // has grown since.
        selector->forget_failures();
        last_failure_s = now;
        continue;
      }
      if (!sel.has_goal()) {
        clear_goal();
        set_path(std::vector<core::Vec3>{});
        return;
      }
      const bool same = goal_frontier && *goal_frontier == *sel.frontier && selected_goal &&
                        (*selected_goal - sel.goal).norm() < 0.5;
      if (same && now - last_plan_s < options.replan_period_s && !path_ahead_lost()) return;
      auto path = plan(sel.goal, sel.frontier);
      if (same && path && keep_active_path(*path, sel.goal)) {
        last_plan_s = now;
        return;
      }
      if (std::getenv("SL_AGENT_DEBUG")) {
        std::fprintf(stderr,
                     "t=%.1f agent %u select uid %lu of %u goal (%.1f %.1f %.1f) util %.2f dist "
                     "%.1f path %s (%zu pts)\n",
                     now, id, static_cast<unsigned long>(sel.frontier->uid), sel.frontier->owner,
                     sel.goal.x(), sel.goal.y(), sel.goal.z(), sel.utility, sel.distance_m,
                     path ? "yes" : "no", path ? path->size() : 0);
      }
      if (path) {
        if (!same) ++stats.goals_selected;
        // The block count belongs to the frontier (its observer may move
        // between updates), so moving it does not dodge the third block.
        if (!(goal_frontier && *goal_frontier == *sel.frontier)) blocks_on_goal = 0;
        backing_off = false;
        // A UAV's path may end short of a goal near a surface (the flight
        // planner's goal_tolerance_m): it arrives where the path ends.
        goal_point = options.kind == VehicleKind::kUav && !path->empty() ? path->back() : sel.goal;
        selected_goal = sel.goal;
        goal_frontier = sel.frontier;
        discount.set_current_goal(id, sel.goal);
        set_path(std::move(path));
        return;
      }
      fail_goal(sel.goal, "no path");
    }
  }

  void fail_goal(const core::Vec3& where, const char* why) {
    if (std::getenv("SL_AGENT_DEBUG")) {
      std::fprintf(stderr,
                   "t=%.1f agent %u FAIL goal (%.1f %.1f %.1f) at base (%.1f %.1f %.1f): %s\n", now,
                   id, where.x(), where.y(), where.z(), base.x(), base.y(), base.z(), why);
    }
    ++stats.goals_failed;
    last_failure_s = now;
    (void)selector->fail_current();
    discount.add_failed_goal(id, where);
    failed_goals.push_back(where);
    clear_goal();
  }

  void head_to(const core::Vec3& point) {
    target = point;
    goal_frontier.reset();
    goal_point = point;
    blocks_on_goal = 0;
    backing_off = false;
    target_best_m = std::numeric_limits<double>::infinity();
    target_best_s = now;
    set_path(plan_towards(point));
  }

  // A path to `point`, or (UGV) to the reachable known place nearest it,
  // heights counted twice, when that is at least half a metre nearer than the
  // base: a target up a stair the map has not seen is approached tread by
  // tread, planning again from each place reached.
  // (The topometric fallback of plan() would end in a straight leg to a
  // point the map has never seen, so the known place comes first.)
  std::optional<std::vector<core::Vec3>> plan_towards(const core::Vec3& point) {
    if (options.kind == VehicleKind::kUgv) {
      if (auto p = ground.path(base, point, 1.5); p && p->size() >= 2) {
        p->front() = base;
        return p;
      }
      const auto q = ground.nearest_traversable(point, kCloserRadiusM, 2.0);
      if (q && !near(*q) && weighted_distance(*q, point) + 0.5 <= weighted_distance(base, point)) {
        if (auto via = ground.path(base, *q, 0.5); via && via->size() >= 2) {
          via->front() = base;
          return via;
        }
      }
    }
    return plan(point, std::nullopt);
  }

  // Keeps the vehicle moving towards `target` (goto, return-home and the
  // explore-sync legs): plans again when the vehicle finished its path short
  // of the target or has none, as the map grows. False when the target is
  // given up: no progress towards it for kTargetGiveUpS (no path, or paths
  // that end where the vehicle already is).
  bool follow_target() {
    if (!target || near(*target)) return true;
    const double d = weighted_distance(base, *target);
    if (d < target_best_m - kTargetProgressM) {
      target_best_m = d;
      target_best_s = now;
    }
    if (now - target_best_s > kTargetGiveUpS) return false;
    if (!path_ahead_lost() && (path_active || now - last_plan_s < kTargetReplanS)) return true;
    set_path(plan_towards(*target));
    if (std::getenv("SL_AGENT_DEBUG")) {
      const core::Vec3 end = pending_path->empty() ? base : pending_path->back();
      std::fprintf(stderr,
                   "t=%.1f agent %u towards (%.1f %.1f %.1f): path of %zu to (%.1f %.1f %.1f)\n",
                   now, id, target->x(), target->y(), target->z(), pending_path->size(), end.x(),
                   end.y(), end.z());
    }
    return true;
  }

  // goto / return-home that cannot be completed: the agent stops and idles
  // (the node acknowledges the command as failed).
  void abandon_target(const char* why) {
    if (std::getenv("SL_AGENT_DEBUG") && target) {
      std::fprintf(
          stderr, "t=%.1f agent %u ABANDON target (%.1f %.1f %.1f) at base (%.1f %.1f %.1f): %s\n",
          now, id, target->x(), target->y(), target->z(), base.x(), base.y(), base.z(), why);
    }
    ++stats.goals_failed;
    mode = Mode::kIdle;
    target.reset();
    clear_goal();
    set_path(std::vector<core::Vec3>{});
  }

  bool near(const core::Vec3& p) const { return (p - base).norm() <= options.goal_tolerance_m; }
  // An observer reached: near(), but a UGV goal up or down a stair (more
  // than a step from the base's height) only within kStairToleranceM, so the
  // robot stands on the tread it was sent to and sees the next ones.
  bool reached(const core::Vec3& p) const {
    if (options.kind == VehicleKind::kUgv &&
        std::abs(p.z() - base.z()) > options.terrain.max_step_m) {
      return (p - base).norm() <= kStairToleranceM;
    }
    return near(p);
  }

  // Decides what to do next; called after every scan.
  void think(bool updated) {
    switch (mode) {
      case Mode::kIdle:
      case Mode::kStop:
        return;
      case Mode::kGoto:
      case Mode::kReturnHome:
        if (target && near(*target)) {
          mode = Mode::kIdle;
          clear_goal();
          set_path(std::vector<core::Vec3>{});
        } else if (!follow_target()) {
          abandon_target("no progress");
        }
        return;
      case Mode::kExplore:
        explore_step(updated);
        return;
      case Mode::kExploreSync:
        sync_step(updated);
        return;
    }
  }

  void explore_step(bool updated) {
    const core::GoalUpdate g = selector->track(now, base);
    if (g.progress == core::GoalProgress::kFailed) {
      fail_goal(g.goal, "no progress");
      select_and_plan();
      return;
    }
    if (g.progress == core::GoalProgress::kCompleted) {
      clear_goal();
      select_and_plan();
      return;
    }
    if (updated || !goal_point || (goal_point && reached(*goal_point)) || path_ahead_lost()) {
      select_and_plan();
    }
    // At the chosen frontier's observer: look again from here once the
    // sensor has swept all round (look_again_s; an update even without d_min
    // of motion); if the same frontier is still chosen with its goal here
    // after that, it cannot be resolved from here.
    // (An arrival is forgotten once the base has left the place: coming back
    // later waits and looks again.)
    if (arrived_key && (base - arrived_base).norm() > options.goal_tolerance_m) arrived_key.reset();
    if (goal_point && goal_frontier && reached(*goal_point)) {
      if (!arrived_key || !(*arrived_key == *goal_frontier)) {
        arrived_key = *goal_frontier;
        arrived_base = base;
        arrived_s = now;
        arrived_updates = std::numeric_limits<std::size_t>::max();
      } else if (arrived_updates == std::numeric_limits<std::size_t>::max()) {
        if (now - arrived_s >= options.look_again_s) {
          arrived_updates = stats.updates;
          force_update = true;
        }
      } else if (stats.updates > arrived_updates) {
        arrived_key.reset();
        if (!look_closer(*goal_frontier, *goal_point)) {
          fail_goal(*goal_point, "still chosen after looking again from its observer");
        }
        select_and_plan();
      }
    }
  }

  void sync_step(bool updated) {
    switch (phase) {
      case SyncPhase::kExploring:
        if (now - sync_started_s >= sync_duration_s) {
          phase = SyncPhase::kReturning;
          resume_position = base;
          head_to(last_link_position.value_or(home));
          return;
        }
        explore_step(updated);
        return;
      case SyncPhase::kReturning:
        if (link_up_since_s >= 0.0) {
          phase = SyncPhase::kSyncing;
          clear_goal();
          set_path(std::vector<core::Vec3>{});
          return;
        }
        if ((target && near(*target)) || !follow_target()) {
          head_to(home);  // no link where it last was (or no way there): go home
        }
        return;
      case SyncPhase::kSyncing:
        if (link_up_since_s >= 0.0 && now - link_up_since_s >= options.sync_dwell_s) {
          phase = SyncPhase::kResuming;
          head_to(resume_position.value_or(base));
        }
        return;
      case SyncPhase::kResuming:
        if (!target || near(*target) || !pending_path_ok() || !follow_target()) {
          phase = SyncPhase::kExploring;
          sync_started_s = now;
          clear_goal();
          select_and_plan();
        }
        return;
    }
  }

  // UGV, own frontier: the observer did not resolve it (a frontier up a
  // stair seen from its foot: eq. 10-13 find observers only on the mesh's
  // flat ground, and a stair's voxels have tilted normals). Move its observer
  // to the reachable traversable place nearest the frontier, heights counted
  // twice (so a tread beats the floor under a landing), when that is at least
  // a metre nearer than where the agent stands. At most kMaxCloserLooks times
  // per frontier; false when there is no such place (the goal then fails).
  bool look_closer(const core::FrontierKey& key, const core::Vec3& observer) {
    if (options.kind != VehicleKind::kUgv || key.owner != id) return false;
    const auto it = observers.find(key.uid);
    if (it == observers.end() || it->second.closer_looks >= kMaxCloserLooks) return false;
    std::optional<core::Vec3> mean;
    if (octo) {
      if (const auto f = octo->frontier(key.uid)) mean = f->gaussian.mean;
    } else if (const auto f = tracker.frontier(key.uid)) {
      mean = f->gaussian.mean;
    }
    if (!mean) return false;
    // Nearer by a metre (heights twice); for a frontier on the storey above,
    // the next place up the stair (the treads beyond show only from there).
    std::optional<core::Vec3> q;
    ObserverInfo climbed;
    climbed.observer = observer;
    climbed.climb = it->second.climb;
    climb_towards(*mean, climbed);
    const bool climbing = climbed.observer && (*climbed.observer - observer).norm() > 1e-6;
    if (climbing) {
      q = climbed.observer;
    } else {
      q = ground.nearest_traversable(*mean, kCloserRadiusM, 2.0);
      if (q && weighted_distance(*q, *mean) + 1.0 > weighted_distance(observer, *mean)) q.reset();
      // Up a stair, never back down: the nearest place to a frontier above
      // is often the floor under it, and going there and up again by turns
      // spent every look (building seed 1: 16 looks between the foot and
      // the landing for one frontier).
      if (q && it->second.climb && q->z() < observer.z() - kClimbGainM) q.reset();
    }
    if (!q || near(*q) || !ground.path_length(base, *q, 1.0, kMaxClimbPathM)) {
      if (std::getenv("SL_AGENT_DEBUG")) {
        const core::Vec3 qq = q.value_or(core::Vec3::Constant(-99));
        std::fprintf(stderr,
                     "t=%.1f agent %u no closer look at uid %lu (mean %.1f %.1f %.1f, climbing "
                     "%d): place (%.1f %.1f %.1f) near %d\n",
                     now, id, static_cast<unsigned long>(key.uid), mean->x(), mean->y(), mean->z(),
                     climbing ? 1 : 0, qq.x(), qq.y(), qq.z(), q && near(*q) ? 1 : 0);
      }
      return false;
    }
    if (std::getenv("SL_AGENT_DEBUG")) {
      std::fprintf(stderr, "t=%.1f agent %u closer look at uid %lu: (%.1f %.1f %.1f)\n", now, id,
                   static_cast<unsigned long>(key.uid), q->x(), q->y(), q->z());
    }
    it->second.observer = *q;
    it->second.climb = it->second.climb || climbing;
    ++it->second.closer_looks;
    (void)topo.set_frontier(key, *q, now);
    return true;
  }

  // UGV: a frontier above the level of its observer, seen up a stair from
  // its foot, is not resolved from that level: eq. 10-13 find observers
  // only on the mesh's flat ground, the treads above the LiDAR are seen only
  // from below, and on a switchback stair the way up first leads away from
  // the frontier. Its observer becomes the highest reachable known place
  // near the agent when that is higher than the observer: each tread reached
  // shows the next ones. Upwards only: climbing down as well kept a robot
  // going up and down a stairwell, its void a frontier above and below
  // (building, run seed 2: 18.2 % explored against 49.1 % up only); the
  // frontiers of a storey below keep the observers they got there.
  void climb_towards(const core::Vec3& mean, ObserverInfo& info) {
    if (!info.observer) return;
    if (mean.z() - info.observer->z() <= options.terrain.body_height_m) return;
    // Below the ceiling over the observer, the frontier is on its storey
    // (near a room's ceiling: seen through a doorway, or a hull's ghost
    // behind a wall), and nearer places on that storey resolve it; a stair
    // climbed for one led away from it (building, run seed 2: the robot spent
    // the mission on the stairs for frontiers at 2-3 m in the rooms).
    // (Not once on a stair: there the flight above is the ceiling.)
    if (const auto ceiling = info.climb ? std::nullopt : ground.ceiling_over(*info.observer);
        ceiling && mean.z() < *ceiling) {
      return;
    }
    const std::optional<core::Vec3>& q = climb_place();
    if (std::getenv("SL_AGENT_DEBUG_CLIMB")) {
      const core::Vec3 qq = q.value_or(core::Vec3::Constant(-99));
      std::fprintf(stderr,
                   "  climb t=%.1f mean (%.1f %.1f %.1f) obs (%.1f %.1f %.1f) base z %.2f place "
                   "(%.1f %.1f %.1f)\n",
                   now, mean.x(), mean.y(), mean.z(), info.observer->x(), info.observer->y(),
                   info.observer->z(), base.z(), qq.x(), qq.y(), qq.z());
    }
    // The first move onto a stair must rise kMinClimbM, a few risers: a
    // threshold or a kerb near the agent is no way to another storey; from a
    // tread on the way, each next tread will do.
    const double gain = info.climb ? kClimbGainM : kMinClimbM;
    if (q && q->z() >= info.observer->z() + gain) {
      info.observer = *q;
      info.climb = true;
    }
  }

  // The highest traversable place a path of at most kMaxClimbPathM reaches
  // within kClimbRadiusM of the base, at least kClimbGainM above it (nearer
  // first among places as high); found once per update.
  const std::optional<core::Vec3>& climb_place() {
    if (climb_update != stats.updates) {
      climb_update = stats.updates;
      climb_up.reset();
      std::vector<core::Vec3> cells;
      ground.reachable(base, 0.5, kMaxClimbPathM, cells);  // nearest first
      for (const core::Vec3& q : cells) {
        if ((q - base).head<2>().norm() > kClimbRadiusM) continue;
        if (q.z() >= base.z() + kClimbGainM && (!climb_up || q.z() > climb_up->z() + 0.05)) {
          climb_up = q;
        }
      }
    }
    return climb_up;
  }

  // An updated frontier whose observer look_closer() moved keeps that
  // observer (and its count) unless `info` now offers a place at least as
  // near the frontier's `mean`.
  void keep_closer_observer(std::uint64_t uid, const core::Vec3& mean, ObserverInfo& info) const {
    const auto old = observers.find(uid);
    if (old == observers.end() || old->second.closer_looks == 0) return;
    info.closer_looks = old->second.closer_looks;
    if (old->second.observer &&
        (!info.observer || weighted_distance(*info.observer, mean) >
                               weighted_distance(*old->second.observer, mean))) {
      info.observer = old->second.observer;
      info.climb = old->second.climb;
    }
  }

  // An updated frontier whose observer climb_towards() put up a stair keeps
  // it when the update offers only a lower place. climb_towards() looks from
  // where the base stands, and on the way up a place further up may not show
  // from there: the observer then dropped back to the foot at every other
  // update, and the robot, its goal gone each time, turned between the stair
  // and another goal (building, run seed 1: from 400 s to 430 s, and again
  // from 960 s to the end, with the owner's trajectory not discounting).
  // Upwards only, as climb_towards(); the goal's failure or arrival ends it.
  void keep_climb_observer(std::uint64_t uid, ObserverInfo& info) const {
    const auto old = observers.find(uid);
    if (old == observers.end() || !old->second.climb || !old->second.observer || info.climb) {
      return;
    }
    if (info.observer && info.observer->z() >= old->second.observer->z()) return;
    info.observer = old->second.observer;
    info.climb = true;
  }

  bool pending_path_ok() const { return !pending_path || !pending_path->empty(); }

  // UGV: the traversable place nearest `p`, if the agent's map connects it
  // to the agent (called for frontiers that just changed, so near the agent).
  // The first place found unreachable from a base costs a search of the
  // base's whole component (as the failed A* did); the component is then
  // kept, and answers the next questions from there until the map changes.
  std::optional<core::Vec3> reachable_place_near(const core::Vec3& p) {
    auto q = ground.nearest_traversable(p, options.observer_fallback_radius_m);
    if (!q) return q;
    if (reach && reach->revision == ground.revision() && reach_from == base) {
      if (!ground.reaches(*reach, *q, 1.5)) q.reset();
      return q;
    }
    if (!ground.path_length(base, *q, 1.5)) {
      q.reset();
      reach = ground.component_of(base, 1.5);
      reach_from = base;
    }
    return q;
  }
  std::optional<core::TraversabilityMap::Component> reach;  // see reachable_place_near()
  core::Vec3 reach_from = core::Vec3::Zero();

  // Between updates (UGV, following a path): the ground within
  // kNearGroundM of the base from this scan's voxels, so that a wall corner
  // seen on the way (a door jamb's back) is in the map before the vehicle
  // drives the path into it. (Building, run seed 1: blocked three times at
  // a jamb seen 0.8 s after the last update.)
  void update_ground_near() {
    std::vector<core::Vec3> voxels;
    std::vector<std::uint8_t> flags;
    // The same sphere as update_ground(): each column rebuilt gets the
    // voxels a full update gives it.
    ground_cache.collect_means_near(base, options.pipeline.point_set.max_range_m + 2.0,
                                    kNearGroundM + options.terrain.cell_m, voxels, flags);
    ground.update(voxels, base, kNearGroundM, flags);
  }

  void update_ground() {
    std::vector<core::Vec3> voxels;
    std::vector<std::uint8_t> flags;
    ground_cache.collect_means_in_range(base, options.pipeline.point_set.max_range_m + 2.0, voxels,
                                        flags);
    // Only surfaces seen from above and not walls are ground: the underside
    // of a flight seen from beneath it is not a ramp, nor a wall's face
    // below the sensor a ledge (core::voxel_flags).
    ground.update(voxels, base, options.pipeline.point_set.max_range_m, flags);
  }

  // The OctoMap baseline's update: frontier voxels regrown around the sensor;
  // observers by the nearest traversable place (UGV) or the mean (UAV).
  void update_octomap_frontiers(core::PoseId anchor) {
    const OctomapUpdateReport report = octo->update(sensor, now);
    ++stats.updates;
    for (const std::uint64_t uid : report.removed) {
      observers.erase(uid);
      topo.remove_frontier(core::FrontierKey{id, uid});
    }
    if (options.kind == VehicleKind::kUgv) update_ground();
    std::vector<std::uint64_t> changed = report.added;
    changed.insert(changed.end(), report.updated.begin(), report.updated.end());
    for (const std::uint64_t uid : changed) {
      const auto f = octo->frontier(uid);
      if (!f) continue;
      ObserverInfo info;
      info.anchor = anchor;
      info.reward = f->area_m2;
      if (options.kind == VehicleKind::kUgv) {
        // The nearest traversable place, if the agent's map connects it to
        // the agent (frontiers change only near the agent, so this is local).
        info.observer = reachable_place_near(f->gaussian.mean);
        climb_towards(f->gaussian.mean, info);
        keep_closer_observer(uid, f->gaussian.mean, info);
        keep_climb_observer(uid, info);
      } else {
        info.observer = f->gaussian.mean;
      }
      observers[uid] = info;
      if (info.observer) {
        (void)topo.set_frontier(core::FrontierKey{id, uid}, *info.observer, now);
      } else {
        topo.remove_frontier(core::FrontierKey{id, uid});
      }
    }
    (void)frontier_cache.evict_outside(sensor, options.cache_radius_m);
    if (options.kind == VehicleKind::kUgv)
      (void)ground_cache.evict_outside(sensor, options.cache_radius_m);
  }

  // The viewpoint the tracker stored last, for teammates' summaries.
  void share_latest_viewpoint() {
    if (options.shared_viewpoints == 0) return;
    const std::vector<core::StoredViewpointInfo> stored = tracker.viewpoints();
    if (stored.empty()) return;
    const core::StoredViewpointInfo& v = stored.back();
    auto mesh = tracker.viewpoint_mesh(v.id);
    if (!mesh) return;
    auto shared = std::make_shared<SharedViewpoint>();
    shared->id = v.id;
    shared->time_s = v.time_s;
    shared->origin = v.origin;
    shared->mesh = std::move(*mesh);
    shared_views.push_back(std::move(shared));
    while (shared_views.size() > options.shared_viewpoints) shared_views.pop_front();
  }

  // A teammate's viewpoint: what it observed of the own frontiers goes
  // (FrontierTracker::observe_from). A trimmed frontier keeps its observer,
  // its reward scaled by the area left; a remnant split off one takes the
  // observer of the nearest frontier the viewpoint changed, scaled likewise.
  // False when it could not be applied yet (no pose of its own so far).
  bool apply_teammate_view(const SharedViewpoint& v) {
    if (octo) return true;  // (the dense baseline's frontiers are voxels)
    const auto latest = trajectory.latest();
    if (!have_pose || !latest) return false;
    auto report = tracker.observe_from(v.origin, v.mesh, latest->id, now);
    if (!report) return true;  // a mesh it rejects stays rejected
    ++stats.teammate_viewpoints;
    if (goal_frontier && goal_frontier->owner == id &&
        std::binary_search(report->removed.begin(), report->removed.end(), goal_frontier->uid)) {
      force_update = true;  // choose again at the next scan: the goal was seen
    }
    std::vector<ObserverInfo> parents;
    for (const std::uint64_t uid : report->removed) {
      if (auto it = observers.find(uid); it != observers.end()) parents.push_back(it->second);
    }
    for (const auto& u : report->updated) {
      if (auto it = observers.find(u.uid); it != observers.end()) parents.push_back(it->second);
    }
    for (const std::uint64_t uid : report->removed) {
      observers.erase(uid);
      topo.remove_frontier(core::FrontierKey{id, uid});
    }
    stats.frontiers_removed_by_teammates += report->removed.size();
    auto rescale = [&](ObserverInfo& info, const core::TrackedFrontier& f) {
      if (info.area_m2 > 0.0) info.reward *= std::min(1.0, f.area_m2 / info.area_m2);
      info.area_m2 = f.area_m2;
      info.mean = f.gaussian.mean;
      if (options.kind == VehicleKind::kUav) {
        info.observer = f.gaussian.mean;  // as update_frontiers() (IV-B)
        info.reward = f.area_m2;
      }
    };
    auto place = [&](std::uint64_t uid, ObserverInfo info) {
      observers[uid] = info;
      if (info.observer) {
        (void)topo.set_frontier(core::FrontierKey{id, uid}, *info.observer, now);
      } else {
        topo.remove_frontier(core::FrontierKey{id, uid});
      }
    };
    for (const auto& u : report->updated) {
      const auto f = tracker.frontier(u.uid);
      auto it = observers.find(u.uid);
      if (!f || it == observers.end()) continue;
      ObserverInfo info = it->second;
      rescale(info, *f);
      place(u.uid, info);
    }
    for (const std::uint64_t uid : report->added) {
      const auto f = tracker.frontier(uid);
      if (!f) continue;
      // Without a parent: no observer for a UGV until its next update; a
      // UAV goes to the mean (rescale()).
      ObserverInfo info;
      if (!parents.empty()) {
        info = *std::min_element(parents.begin(), parents.end(),
                                 [&](const ObserverInfo& a, const ObserverInfo& b) {
                                   return (a.mean - f->gaussian.mean).squaredNorm() <
                                          (b.mean - f->gaussian.mean).squaredNorm();
                                 });
      }
      rescale(info, *f);
      place(uid, info);
    }
    return true;
  }

  // The frontier update (Algorithm 2 and III-C) for the current pose.
  // SL_AGENT_DEBUG_TIMING: milliseconds of an update's stages, one line each.
  static double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  double timing_ms[6] = {0, 0, 0, 0, 0, 0};  // insert, viewpoint, tracker, ground, observers, think

  void update_frontiers(core::PoseId anchor, bool store) {
    if (octo) {
      update_octomap_frontiers(anchor);
      return;
    }
    // The ground stage reads only the ground cache and writes only the
    // traversability map, which nothing below reads before ground.get().
    const bool ugv = options.kind == VehicleKind::kUgv;
    std::future<double> ground_ms;
    if (ugv) {
      ground_ms = std::async(options.concurrent_ground ? std::launch::async : std::launch::deferred,
                             [this] {
                               const auto start = std::chrono::steady_clock::now();
                               update_ground();
                               return ms_since(start);
                             });
    }
    auto t0 = std::chrono::steady_clock::now();
    auto vf = core::compute_viewpoint_frontiers(frontier_cache, sensor, options.pipeline, yaw);
    timing_ms[1] = ms_since(t0);
    std::optional<core::UpdateReport> report;
    if (vf) {  // (none with too few points so far, e.g. the first scans)
      t0 = std::chrono::steady_clock::now();
      if (auto r = tracker.update(*vf, anchor, now, store)) report = std::move(*r);
      timing_ms[2] = ms_since(t0);
    }
    timing_ms[3] = ground_ms.valid() ? ground_ms.get() : 0.0;
    if (!report) return;
    if (std::getenv("SL_AGENT_DEBUG_TRACKER")) {
      std::fprintf(stderr,
                   "t=%.1f agent %u update at (%.1f %.1f %.1f): %zu candidates (%zu tris, %zu "
                   "removed by %zu stored viewpoints), old %zu in range %zu updated %zu tris "
                   "removed, %zu clusters %zu below area, +%zu -%zu\n",
                   now, id, sensor.x(), sensor.y(), sensor.z(), report->candidates,
                   report->candidate_triangles, report->candidate_triangles_removed,
                   report->viewpoints_consulted, report->old_frontiers_in_range,
                   report->old_frontiers_updated, report->old_triangles_removed, report->clusters,
                   report->clusters_below_area, report->added.size(), report->removed.size());
      for (const auto& c : vf->frontiers) {
        const core::Vec3 m = c.gaussian.mean;
        std::fprintf(stderr, "t=%.1f agent %u   candidate mean (%.1f %.1f %.1f) area %.1f\n", now,
                     id, m.x(), m.y(), m.z(), c.area_m2);
      }
      // The largest tracked frontiers by triangle count (a frontier seen
      // again and again can pile up triangles over the same surface).
      std::vector<std::pair<std::size_t, std::uint64_t>> sizes;
      for (const auto& f : tracker.frontiers()) sizes.emplace_back(f.triangles.size(), f.uid);
      std::sort(sizes.rbegin(), sizes.rend());
      for (std::size_t i = 0; i < std::min<std::size_t>(3, sizes.size()); ++i) {
        std::fprintf(stderr, "t=%.1f agent %u   tracked uid %lu: %zu triangles\n", now, id,
                     static_cast<unsigned long>(sizes[i].second), sizes[i].first);
      }
    }
    ++stats.updates;
    for (const std::uint64_t uid : report->removed) {
      observers.erase(uid);
      topo.remove_frontier(core::FrontierKey{id, uid});
    }
    std::vector<std::uint64_t> changed = report->added;
    for (const auto& u : report->updated) changed.push_back(u.uid);
    t0 = std::chrono::steady_clock::now();
    core::TraversableGraph graph;
    if (options.kind == VehicleKind::kUgv && !changed.empty()) {
      if (auto g = core::build_traversable_graph(vf->mesh, base, options.observers)) graph = *g;
    }
    for (const std::uint64_t uid : changed) {
      const auto f = tracker.frontier(uid);
      if (!f) continue;
      ObserverInfo info;
      if (options.kind == VehicleKind::kUgv) {
        const auto tris = core::observer_triangles(f->vertices, f->triangles);
        const core::ObserverChoice c = core::best_observer(tris, graph, options.observers);
        if (c.observer && near(*c.observer)) {
          // The best observer is where the agent stands (e.g. it saw little
          // floor from a tight start): it would never move. Observe from the
          // traversable place nearest the frontier instead, if it can get there.
          if (auto q = reachable_place_near(f->gaussian.mean); q && !near(*q)) {
            info.observer = *q;
            info.reward = c.reward;
          } else {
            info.observer = c.observer;
            info.reward = c.reward;
          }
        } else if (c.observer) {
          info.observer = c.observer;
          info.reward = c.reward;
        } else if (auto old = observers.find(uid); old != observers.end()) {
          info = old->second;  // not updated from here: keep the previous observer
        }
        climb_towards(f->gaussian.mean, info);
        keep_closer_observer(uid, f->gaussian.mean, info);
        keep_climb_observer(uid, info);
      } else {
        info.observer = f->gaussian.mean;  // the UAV goes to the frontier's mean (IV-B)
        info.reward = f->area_m2;
      }
      info.area_m2 = f->area_m2;
      info.mean = f->gaussian.mean;
      observers[uid] = info;
      if (info.observer) {
        (void)topo.set_frontier(core::FrontierKey{id, uid}, *info.observer, now);
      }
    }
    if (report->viewpoint_stored) share_latest_viewpoint();
    (void)frontier_cache.evict_outside(sensor, options.cache_radius_m);
    if (options.kind == VehicleKind::kUgv)
      (void)ground_cache.evict_outside(sensor, options.cache_radius_m);
    timing_ms[4] = ms_since(t0);
  }
};

Agent::Agent(core::AgentId id, const AgentOptions& options, const core::Vec3& home) {
  if (auto st = validate(options); !st) throw std::invalid_argument(st.error().message);
  if (!home.allFinite()) throw std::invalid_argument("Agent: home must be finite");
  impl_ = std::make_unique<Impl>(id, options, home);
  impl_->base = home;
}

Agent::~Agent() = default;
Agent::Agent(Agent&&) noexcept = default;
Agent& Agent::operator=(Agent&&) noexcept = default;

core::AgentId Agent::id() const { return impl_->id; }
VehicleKind Agent::kind() const { return impl_->options.kind; }
std::optional<std::pair<core::Vec3, core::Vec3>> Agent::mission_area() const {
  return impl_->options.mission_area;
}

bool Agent::on_scan(double time_s, const std::vector<core::Vec3f>& points,
                    const std::vector<core::Vec3f>& origins, const core::Vec3& sensor_position,
                    double yaw_rad) {
  Impl& m = *impl_;
  if (!sensor_position.allFinite() || !std::isfinite(yaw_rad) || !std::isfinite(time_s) ||
      points.size() != origins.size() || (m.have_pose && time_s <= m.now)) {
    return false;  // a bad or out-of-order sample changes nothing
  }
  const auto t_scan = std::chrono::steady_clock::now();
  m.now = time_s;
  m.sensor = sensor_position;
  m.base = m.base_of(sensor_position);
  m.yaw = yaw_rad;
  m.have_pose = true;
  m.remember_base();
  ++m.stats.scans;
  if (m.options.kind == VehicleKind::kUgv && m.options.ground_under_base_m > 0.0) {
    // A UGV stands on ground its LiDAR cannot see (the cone under the
    // mount): add that ground, so the hull does not see "through" the floor
    // under the robot and put frontiers below it that nothing resolves.
    m.with_ground = points;
    m.with_ground_origins = origins;
    m.append_ground_under_base(sensor_position);
    (void)m.frontier_cache.insert(m.with_ground, m.with_ground_origins);
    if (m.octo) m.octo->insert(m.with_ground, sensor_position);
  } else {
    (void)m.frontier_cache.insert(points, origins);
    if (m.octo) m.octo->insert(points, sensor_position);
  }
  if (m.options.kind == VehicleKind::kUgv) {
    (void)m.ground_cache.insert(points, origins);
    m.ground.add_footprint(m.base);
  }
  const core::PoseId pose = m.next_pose++;
  const Eigen::Isometry3d iso =
      Eigen::Translation3d(sensor_position) * Eigen::AngleAxisd(yaw_rad, core::Vec3::UnitZ());
  if (!m.trajectory.add(pose, time_s, iso)) return false;
  const std::optional<core::TopoNodeId> node = m.topo.add_pose(m.id, pose, time_s, m.base);
  if (node && m.options.kind == VehicleKind::kUgv) m.detect_revisit_edges(*node);
  (void)m.discount.offer_trajectory(m.id, time_s, m.base);

  const core::ScheduleDecision d = m.scheduler.offer(sensor_position, time_s);
  const bool process = d.process || m.force_update;
  if (!process && m.options.kind == VehicleKind::kUgv && m.path_active) m.update_ground_near();
  m.timing_ms[0] = Impl::ms_since(t_scan);
  if (process) m.update_frontiers(pose, d.store_viewpoint || m.force_update);
  m.force_update = false;
  const auto t_think = std::chrono::steady_clock::now();
  m.think(process);
  m.timing_ms[5] = Impl::ms_since(t_think);
  if (process && std::getenv("SL_AGENT_DEBUG_TIMING")) {
    std::fprintf(stderr,
                 "timing t=%.1f agent %u insert %.2f viewpoint %.2f tracker %.2f ground %.2f "
                 "observers %.2f think %.2f frontiers %zu\n",
                 time_s, m.id, m.timing_ms[0], m.timing_ms[1], m.timing_ms[2], m.timing_ms[3],
                 m.timing_ms[4], m.timing_ms[5], m.tracker.frontiers().size());
  }
  return process;
}

bool Agent::update_due(double time_s, const core::Vec3& sensor_position) const {
  const Impl& m = *impl_;
  return m.force_update || m.scheduler.decide(sensor_position, time_s).process;
}

core::Status Agent::correct_poses(std::span<const core::PoseCorrection> corrections) {
  Impl& m = *impl_;
  if (auto st = m.trajectory.correct_many(corrections); !st) return st;
  for (const core::PoseCorrection& c : corrections) {
    (void)m.topo.move_pose(m.id, c.id, m.base_of(c.pose.translation()));
  }
  if (const auto latest = m.trajectory.latest()) {
    m.sensor = latest->pose.translation();
    m.base = m.base_of(m.sensor);
    const core::Vec3 forward = latest->pose.linear() * core::Vec3::UnitX();
    m.yaw = std::atan2(forward.y(), forward.x());
  }
  return core::Ok{};
}

void Agent::on_motion(double time_s, const MotionFeedback& feedback) {
  Impl& m = *impl_;
  m.now = std::max(m.now, time_s);
  if (feedback.blocked) m.path_active = false;  // the vehicle stopped
  if (feedback.blocked && m.options.kind == VehicleKind::kUgv) {
    // The base cannot go there: keep the planner from trying it again.
    // (The step that failed may be shorter than a cell: forbid the next cell
    // in its direction.)
    if (feedback.blocked_at) {
      core::Vec3 d = *feedback.blocked_at - m.base;
      d.z() = 0.0;
      if (d.norm() > 1e-6) {
        const double reach = std::max(d.norm(), m.options.terrain.cell_m);
        m.ground.forbid(m.base + d.normalized() * reach, m.base);
      }
    }
  }
  if (feedback.blocked && m.goal_point) {
    // The world disagreed with the map. The blocked place is forbidden above;
    // back off the way the vehicle came (a robot wedged against a door frame
    // blocks on every path that starts towards it) and plan again from
    // there. A goal blocked kMaxBlocksPerGoal times fails.
    // Blocks count towards failing the goal only where the vehicle keeps
    // getting stuck: one far from the last starts the count again.
    if (!m.last_block_base || (m.base - *m.last_block_base).norm() > Impl::kBlockPlaceM) {
      m.blocks_on_goal = 0;
    }
    m.last_block_base = m.base;
    ++m.blocks_on_goal;
    auto back = m.blocks_on_goal < Impl::kMaxBlocksPerGoal ? m.back_off_path() : std::nullopt;
    if (back) {
      m.set_path(std::move(back));
      m.backing_off = true;
    } else if (m.goal_frontier) {
      m.fail_goal(*m.goal_point, "vehicle blocked");
      if (m.mode == Mode::kExplore ||
          (m.mode == Mode::kExploreSync && m.phase == SyncPhase::kExploring)) {
        m.select_and_plan();
      }
    } else if (m.target && (m.mode == Mode::kGoto || m.mode == Mode::kReturnHome) &&
               m.blocks_on_goal >= Impl::kMaxBlocksPerGoal) {
      m.abandon_target("vehicle blocked");
    } else if (m.target) {
      m.backing_off = false;
      m.set_path(m.plan_towards(*m.target));
    }
  }
  if (feedback.arrived) m.path_active = false;
  if (feedback.arrived && m.backing_off) {
    m.backing_off = false;
    if (m.goal_point && !m.reached(*m.goal_point)) {
      m.set_path(m.plan(*m.goal_point, m.goal_frontier));
    }
  } else if (feedback.arrived && m.goal_point && m.goal_frontier && !m.reached(*m.goal_point)) {
    // Short of the goal, or near it but not on it (a goal up a stair or a
    // ledge, reached only within kStairToleranceM): plan again, with what
    // the map learnt on the way (blocked places are forbidden). Near was
    // enough before, and a robot that backed off from a ledge by the wall it
    // started at (mine) stood still until the progress window failed it.
    m.set_path(m.plan(*m.goal_point, m.goal_frontier));
  }
}

void Agent::set_link(double time_s, bool up) {
  Impl& m = *impl_;
  if (up) {
    if (m.link_up_since_s < 0.0) m.link_up_since_s = time_s;
    if (m.have_pose) m.last_link_position = m.base;
  } else {
    m.link_up_since_s = -1.0;
  }
}

AgentSummary Agent::summary(double time_s) const {
  const Impl& m = *impl_;
  AgentSummary s;
  s.id = m.id;
  s.kind = m.options.kind;
  s.time_s = time_s;
  s.position = m.base;
  s.mode = m.mode;
  s.goal = m.goal_point;
  s.goal_frontier = m.goal_frontier;
  s.frontiers = m.own_frontiers();
  for (std::size_t n = 0; n < m.topo.node_count(); ++n) {
    const core::TopoNode& node = m.topo.node(static_cast<core::TopoNodeId>(n));
    if (node.kind == core::TopoNodeKind::kTrajectory && node.agent == m.id) {
      s.trajectory.push_back({node.pose, node.time_s, node.position});
    }
  }
  s.failed_goals = m.failed_goals;
  s.viewpoints.assign(m.shared_views.begin(), m.shared_views.end());
  return s;
}

void Agent::receive(const AgentSummary& other) {
  Impl& m = *impl_;
  if (other.id == m.id) return;
  auto& known = m.teammates[other.id];
  const std::size_t seen = known.trajectory.size();
  for (std::size_t i = seen; i < other.trajectory.size(); ++i) {
    const TrajectorySample& t = other.trajectory[i];
    (void)m.topo.add_trajectory_node(other.id, t.pose, t.time_s, t.position);
    (void)m.discount.offer_trajectory(other.id, t.time_s, t.position);
  }
  if (other.trajectory.size() > seen) (void)m.topo.link_agents();
  for (std::size_t i = known.failed_goals.size(); i < other.failed_goals.size(); ++i) {
    m.discount.add_failed_goal(other.id, other.failed_goals[i]);
  }
  m.discount.set_current_goal(other.id, other.goal);
  if (m.options.shared_viewpoints > 0) {
    std::uint64_t& next = m.teammate_view_next[other.id];
    for (const auto& v : other.viewpoints) {  // oldest first
      if (!v || v->id < next) continue;
      if (!m.apply_teammate_view(*v)) break;  // again with the next summary
      next = v->id + 1;
    }
  }
  for (const core::FrontierSummary& f : other.frontiers) {
    if (f.observer) (void)m.topo.set_frontier(core::key_of(f), *f.observer, f.updated_s);
  }
  for (const core::FrontierSummary& f : known.frontiers) {
    const bool still = std::any_of(other.frontiers.begin(), other.frontiers.end(),
                                   [&](const core::FrontierSummary& g) { return g.uid == f.uid; });
    if (!still) m.topo.remove_frontier(core::key_of(f));
  }
  known = other;
}

void Agent::explore() {
  Impl& m = *impl_;
  m.mode = Mode::kExplore;
  m.target.reset();
  m.clear_goal();
  if (m.have_pose) m.select_and_plan();
}

void Agent::explore_sync(double duration_s) {
  Impl& m = *impl_;
  m.mode = Mode::kExploreSync;
  m.phase = SyncPhase::kExploring;
  m.sync_started_s = m.now;
  m.sync_duration_s =
      duration_s > 0.0 && std::isfinite(duration_s) ? duration_s : m.options.explore_sync_s;
  m.target.reset();
  m.clear_goal();
  if (m.have_pose) m.select_and_plan();
}

void Agent::go_to(const core::Vec3& target) {
  Impl& m = *impl_;
  if (!target.allFinite()) return;
  m.mode = Mode::kGoto;
  m.head_to(target);
}

void Agent::stop() {
  Impl& m = *impl_;
  m.mode = Mode::kStop;
  m.target.reset();
  m.clear_goal();
  m.set_path(std::vector<core::Vec3>{});
}

void Agent::return_home() {
  Impl& m = *impl_;
  m.mode = Mode::kReturnHome;
  m.head_to(m.home);
}

Mode Agent::mode() const { return impl_->mode; }
SyncPhase Agent::sync_phase() const { return impl_->phase; }
std::optional<core::Vec3> Agent::goal() const { return impl_->goal_point; }

bool Agent::arrived_at(const core::Vec3& p) const { return p.allFinite() && impl_->near(p); }

core::Boot Agent::boot() const { return impl_->options.boot; }

core::PoseId Agent::latest_pose_id() const {
  const auto latest = impl_->trajectory.latest();
  return latest ? latest->id : 0;
}

std::optional<std::vector<core::Vec3>> Agent::take_path() {
  auto p = std::move(impl_->pending_path);
  impl_->pending_path.reset();
  return p;
}

AgentStats Agent::stats() const {
  AgentStats s = impl_->stats;
  s.viewpoints = impl_->tracker.viewpoint_count();
  s.frontiers = impl_->octo ? impl_->octo->frontier_count() : impl_->tracker.frontier_count();
  s.remote_frontiers = 0;
  for (const auto& [other, summary] : impl_->teammates)
    s.remote_frontiers += summary.frontiers.size();
  return s;
}

std::vector<core::FrontierSummary> Agent::frontiers() const { return impl_->own_frontiers(); }

std::vector<core::StoredViewpointInfo> Agent::viewpoints() const {
  return impl_->tracker.viewpoints();
}

std::optional<core::TriangleMesh> Agent::viewpoint_mesh(std::uint64_t id) const {
  return impl_->tracker.viewpoint_mesh(id);
}

}  // namespace sightline::agent
