#include "explore.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "agent_node.h"
#include "boot_counter.h"
#include "coverage_feed.h"
#include "sightline/agent/agent.h"
#include "sightline/io/point_cloud_io.h"
#include "sightline/sim/comms.h"
#include "sightline/sim/ground_truth.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/reachability.h"
#include "sightline/sim/starts.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/vehicle.h"

namespace sightline::tools {

namespace {

using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

int fail(const std::string& message) {
  std::fprintf(stderr, "sightline-sim explore: error: %s\n", message.c_str());
  return 1;
}

struct TeamSpec {
  int ugvs = 0;
  int uavs = 0;
};

core::Result<TeamSpec> parse_team(const std::string& text) {
  TeamSpec t;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    const std::string part = text.substr(pos, end - pos);
    const std::size_t colon = part.find(':');
    const std::string kind = part.substr(0, colon);
    int n = 1;
    if (colon != std::string::npos) {
      try {
        std::size_t used = 0;
        n = std::stoi(part.substr(colon + 1), &used);
        if (used != part.size() - colon - 1) throw std::invalid_argument("trailing");
      } catch (const std::exception&) {
        return core::make_error(core::ErrorCode::kParse, "--agents: bad count in '" + part + "'");
      }
    }
    if (n < 0 || n > 20)
      return core::make_error(core::ErrorCode::kParse, "--agents: 0 to 20 per kind");
    if (kind == "ugv") {
      t.ugvs = n;
    } else if (kind == "uav") {
      t.uavs = n;
    } else {
      return core::make_error(core::ErrorCode::kParse,
                              "--agents: expected ugv:N,uav:M, got '" + part + "'");
    }
    pos = end + 1;
  }
  if (t.ugvs + t.uavs == 0) return core::make_error(core::ErrorCode::kParse, "--agents: no agents");
  return t;
}

struct Member {
  agent::Agent agent;
  sim::Vehicle vehicle;
  agent::VehicleKind kind;
  sim::Pose sensor_pose;  // at the end of the last scan
  std::map<std::string, double> mode_time_s;
  std::map<std::string, double> mode_distance_m;
  double compute_s = 0.0;  // every on_scan call: insertion and updates
  std::string phase;       // explore-sync phase, as last seen
  Json sync_events = Json::array();
  Json track = Json::array();  // [t, x, y, z] of the vehicle every 10 s
};

// Runs fn(i) for every i in [0, n) on the caller's thread and `threads - 1`
// workers kept for the whole run, and returns when every call is done (the
// first exception thrown is rethrown). Each index runs on one thread; which
// thread takes which index does not matter to the caller's results.
class WorkerPool {
 public:
  explicit WorkerPool(unsigned threads) {
    for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
  }
  ~WorkerPool() {
    {
      const std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  void run(std::size_t n, const std::function<void(std::size_t)>& fn) {
    if (workers_.empty() || n < 2) {
      for (std::size_t i = 0; i < n; ++i) fn(i);
      return;
    }
    {
      const std::lock_guard<std::mutex> lock(m_);
      fn_ = &fn;
      n_ = n;
      next_ = 0;
      busy_ = workers_.size();
      error_ = nullptr;
      ++generation_;
    }
    start_.notify_all();
    take(fn);
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [this] { return busy_ == 0; });
    fn_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void take(const std::function<void(std::size_t)>& fn) {
    for (std::size_t i = next_.fetch_add(1); i < n_; i = next_.fetch_add(1)) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(m_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  void work() {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(std::size_t)>* fn = nullptr;
      {
        std::unique_lock<std::mutex> lock(m_);
        start_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        fn = fn_;
      }
      take(*fn);
      const std::lock_guard<std::mutex> lock(m_);
      if (--busy_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t busy_ = 0;
  std::uint64_t generation_ = 0;
  std::exception_ptr error_;
  bool stop_ = false;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(v.size() - 1, i)];
}

// The median, or null when there is nothing to take it of (not a 0 that
// reads like a measurement).
Json median_or_null(const std::vector<double>& v) {
  return v.empty() ? Json(nullptr) : Json(percentile(v, 0.5));
}

}  // namespace

int run_explore(const ExploreArgs& a) {
  auto team = parse_team(a.agents);
  if (!team) return fail(team.error().message);
  if (!(a.duration_s > 0.0 && a.duration_s <= 86400.0))
    return fail("--duration must be in (0, 86400] s");
  if (a.selector != "paper" && a.selector != "nearest" && a.selector != "largest") {
    return fail("--selector must be paper, nearest or largest");
  }
  if (a.frontiers != "visibility" && a.frontiers != "octomap") {
    return fail("--frontiers must be visibility or octomap");
  }
  if (a.behaviour != "explore" && a.behaviour != "explore-sync" && a.behaviour != "goto") {
    return fail("--behaviour must be explore, explore-sync or goto");
  }
  std::optional<core::Vec3> goal;
  if (a.behaviour == "goto") {
    auto g = parse_pose(a.goal);
    if (a.goal.empty() || !g) return fail("--behaviour goto needs --goal X,Y,Z");
    goal = g->position;
  } else if (!a.goal.empty()) {
    return fail("--goal is for --behaviour goto");
  }
  auto lidar = lidar_preset(a.lidar);
  if (!lidar) return fail(lidar.error().message);
  auto world = resolve_world(a.world);
  if (!world) return fail(world.error().message);
  auto caster = sim::RayCaster::create(world->mesh);
  if (!caster) return fail(caster.error().message);
  const sim::UgvLimits ugv_limits;
  const sim::UavLimits uav_limits;
  auto surface = sim::WalkableSurface::build(*caster, world->bounds, ugv_limits);
  if (!surface) return fail(surface.error().message);

  // Starts: the world's, or placed around --start.
  if (!a.start.empty()) {
    auto p = parse_pose(a.start);
    if (!p) return fail("--start: " + p.error().message);
    const auto ground = surface->ground_below(p->position + core::Vec3(0, 0, 0.5), 5.0);
    if (!ground) return fail("--start: no drivable ground below " + a.start);
    sim::Bounds near{*ground - core::Vec3(6, 6, 0.5), *ground + core::Vec3(6, 6, 0.5)};
    world->ugv_starts.clear();
    world->uav_starts.clear();
    world->ugv_starts.push_back({*ground, p->yaw_rad});
    std::vector<core::Vec3> cells;
    for (const auto& c : surface->cells()) {
      if (c.state == sim::SurfaceState::kTraversable && near.contains(c.point) &&
          surface->connected(*ground, c.point)) {
        cells.push_back(c.point);
      }
    }
    std::sort(cells.begin(), cells.end(), [&](const core::Vec3& x, const core::Vec3& y) {
      return (x - *ground).squaredNorm() < (y - *ground).squaredNorm();
    });
    for (const core::Vec3& c : cells) {
      if (static_cast<int>(world->ugv_starts.size()) >= std::max(team->ugvs, team->uavs)) break;
      bool spaced = true;
      for (const auto& s : world->ugv_starts) spaced = spaced && (s.position - c).norm() >= 1.5;
      if (spaced) world->ugv_starts.push_back({c, p->yaw_rad});
    }
  }
  if (auto st = sim::place_default_starts(*world, *surface, *caster, std::max(team->ugvs, 1),
                                          std::max(team->uavs, 1));
      !st && (world->ugv_starts.size() < static_cast<std::size_t>(team->ugvs) ||
              world->uav_starts.size() < static_cast<std::size_t>(team->uavs))) {
    return fail(st.error().message);
  }
  while (world->uav_starts.size() < static_cast<std::size_t>(team->uavs) &&
         world->uav_starts.size() < world->ugv_starts.size()) {
    const sim::Pose& g = world->ugv_starts[world->uav_starts.size()];
    world->uav_starts.push_back({g.position + core::Vec3(0, 0, 1.0), g.yaw_rad});
  }
  if (world->ugv_starts.size() < static_cast<std::size_t>(team->ugvs) ||
      world->uav_starts.size() < static_cast<std::size_t>(team->uavs)) {
    return fail("not enough start places for the team");
  }

  // Ground truth over what the team can reach, at 0.5 m (coarser only for huge worlds).
  double cell = 0.5;
  while (world->bounds.size().prod() / std::pow(cell, 3) > 6.0e7) cell *= 1.5;
  auto reach = sim::analyse_reachability(*world, *caster, *surface, uav_limits, cell);
  if (!reach) return fail(reach.error().message);
  // The team's reachable free space: the union over its vehicle kinds.
  sim::VoxelMask team_mask = reach->ugv;
  for (std::size_t i = 0; i < team_mask.cell_count(); ++i) {
    team_mask.set_index(i, (team->ugvs > 0 && reach->ugv.get_index(i)) ||
                               (team->uavs > 0 && reach->uav.get_index(i)));
  }
  sim::GroundTruth truth(team_mask, lidar->max_range_m);

  sim::CommsOptions comms_options;
  comms_options.range_m = a.comms_range_m;
  const core::Vec3 base_station = world->ugv_starts.front().position + core::Vec3(0, 0, 1.0);
  sim::CommsModel comms(*caster, base_station, comms_options);

  // The team.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t pipeline_threads =
      std::min<std::size_t>(a.threads > 0 ? a.threads : cores, cores);
  std::vector<Member> members;
  auto add = [&](agent::VehicleKind kind, const sim::Pose& start) -> core::Status {
    agent::AgentOptions o;
    o.kind = kind;
    o.selector = a.selector;
    o.frontier_source = a.frontiers;
    o.explore_sync_s = a.sync_s;
    o.sensor_height_m = ugv_limits.sensor_height_m;
    o.shared_viewpoints = a.shared_viewpoints;
    // A second thread for an agent's ground stage whenever the pipeline
    // has two threads (--threads 1 turns it off): even with more agents
    // than threads, a step waits for its longest update while the other
    // threads idle (the 7-agent garage used its two cores 162 % of its 30
    // minutes with it off).
    o.concurrent_ground = pipeline_threads > 1;
    // The map knows walls to within a fine voxel, and the simulator tests the
    // footprint at its own 0.1 m cells: keep 8 cm more clearance than the
    // vehicle's half width (a 0.8 m door still passes). Office seeds 1-4,
    // 120 s: 95.3 % explored on the mean with 8 cm, 87.2 % with 3 cm
    // (docs/benchmarks.md, issue 4).
    o.terrain.footprint_radius_m = 0.5 * ugv_limits.width_m + 0.08;
    o.terrain.max_step_m = ugv_limits.max_step_m;
    o.terrain.body_height_m = ugv_limits.height_m;
    // The UAV keeps its radius and 5 cm from sensed surfaces, on a 0.25 m
    // lattice: every door of 1.2 m or more has a lattice line through it
    // (with 0.2 m more and a 0.4 m lattice no door under 1.6 m did, every
    // room was sealed, and the UAV failed 82 goals, nearly all for want of a
    // path, against 30 pursued in 300 s on the building; docs/benchmarks.md,
    // issue 4).
    o.flight.clearance_m = uav_limits.radius_m + 0.05;
    o.flight.cell_m = 0.25;
    // The operator's mission area is the world's explorable box (--bounds),
    // the volume the ground truth counts.
    o.mission_area = std::make_pair(world->bounds.min, world->bounds.max);
    // The range sphere covers what the LiDAR sees and no more: the rotating
    // mount is blind within 30 degrees of the vertical, and sphere points
    // there were frontiers above ceilings and below floors that no scan
    // could remove (docs/benchmarks.md, issue 4, "Ghost frontiers").
    if (const sim::ElevationBand band = sim::swept_elevation_band(*lidar);
        band.max_deg > band.min_deg) {  // (a single level beam sweeps no band)
      o.pipeline.range_sphere.min_elevation_deg = band.min_deg;
      o.pipeline.range_sphere.max_elevation_deg = band.max_deg;
    }
    auto vehicle = kind == agent::VehicleKind::kUgv
                       ? sim::Vehicle::create_ugv(ugv_limits, start, *caster, *surface)
                       : sim::Vehicle::create_uav(uav_limits, start, *caster);
    if (!vehicle) return vehicle.error();
    const auto id = static_cast<core::AgentId>(members.size() + 1);
    if (a.dds && !a.state_dir.empty()) {
      auto boot = take_boot(a.state_dir, id);
      if (!boot) return boot.error();
      o.boot = *boot;
    }
    members.push_back(Member{agent::Agent(id, o, start.position),
                             std::move(*vehicle),
                             kind,
                             {},
                             {},
                             {},
                             0.0,
                             {},
                             Json::array()});
    return core::Ok{};
  };
  for (int i = 0; i < team->ugvs; ++i) {
    if (auto st = add(agent::VehicleKind::kUgv, world->ugv_starts[i]); !st)
      return fail(st.error().message);
  }
  for (int i = 0; i < team->uavs; ++i) {
    if (auto st = add(agent::VehicleKind::kUav, world->uav_starts[i]); !st)
      return fail(st.error().message);
  }
  auto sensor_of = [&](const Member& m) {
    sim::Pose p = m.vehicle.pose();
    if (m.kind == agent::VehicleKind::kUgv) p.position.z() += ugv_limits.sensor_height_m;
    return p;
  };
  for (Member& m : members) m.sensor_pose = sensor_of(m);

  // run: one DDS node per agent (members is not resized from here on, so the
  // references the nodes keep stay valid).
  std::vector<std::unique_ptr<AgentNode>> nodes;
  if (a.dds) {
    for (Member& m : members) {
      AgentNodeOptions o;
      o.home = m.vehicle.pose().position;
      o.domain_id = a.domain_id;
      o.partition = a.partition;
      auto node = AgentNode::create(m.agent, o);
      if (!node) return fail(node.error().message);
      nodes.push_back(std::move(*node));
    }
  }
  std::unique_ptr<CoverageFeed> coverage_feed;  // the ground truth for the operator's plot
  if (a.dds) {
    auto feed = CoverageFeed::create(a.domain_id, a.partition);
    if (!feed) return fail(feed.error().message);
    coverage_feed = std::move(*feed);
  }
  bool coverage_feed_failed = false;

  const double dt = sim::scan_period_s(*lidar);
  const auto steps = static_cast<std::size_t>(std::ceil(a.duration_s / dt));
  std::vector<double> update_ms;
  std::vector<double> update_ms_first_100m;  // updates of agents that had driven < 100 m
  std::vector<double> update_ms_after_1km;   // ... >= 1 km
  Json frontier_timeline = Json::array();
  // One scan, status and timing per agent for the phases of a step.
  std::vector<sim::Scan> scans(members.size());
  // The ground truth takes each step's turns in the next step's parallel
  // phase, in pieces of kTruthRays rays after the agents' work, so that the
  // threads' loads even out (an agent due an update takes tens of
  // milliseconds, a piece about one). The counts do not depend on the order
  // (GroundTruth), and every sample waits for the turns before it (flush).
  constexpr std::size_t kTruthRays = 8192;
  std::vector<sim::Scan> truth_scans(members.size());
  bool truth_pending = false;
  std::vector<std::pair<std::size_t, std::size_t>> truth_pieces;  // (agent, first ray)
  auto plan_truth = [&] {
    truth_pieces.clear();
    if (!truth_pending) return;
    for (std::size_t i = 0; i < truth_scans.size(); ++i) {
      for (std::size_t first = 0; first < truth_scans[i].points.size(); first += kTruthRays) {
        truth_pieces.emplace_back(i, first);
      }
    }
  };
  auto add_truth_piece = [&](std::size_t k) {
    const auto [i, first] = truth_pieces[k];
    truth.add_rays(truth_scans[i], first, first + kTruthRays);
  };
  std::vector<sim::Pose> scan_from(members.size());  // the sensor at the turn's start
  std::vector<sim::MotionStatus> statuses(members.size(), sim::MotionStatus::kIdle);
  std::vector<char> updated(members.size(), 0);
  std::vector<double> scan_ms(members.size(), 0.0);
  std::vector<std::size_t> order;  // the agents in the order the threads take them
  WorkerPool pool(static_cast<unsigned>(std::min<std::size_t>(
      a.threads > 0 ? a.threads : cores, std::max<std::size_t>(1, members.size()))));
  const bool tty = a.progress && ::isatty(STDERR_FILENO) != 0;
  const auto wall0 = Clock::now();
  std::vector<double> last_distance(members.size(), 0.0);
  for (std::size_t step = 0; step <= steps; ++step) {
    const double t = static_cast<double>(step) * dt;
    if (a.dds && a.realtime > 0.0) {
      // Pacing a simulated clock for live consumers (the server), not a
      // wait for a condition.
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(t / a.realtime)));
    }
    // Per step, in three phases that give the results of one agent after
    // another (agents do not interact within a step; they exchange below):
    // the world moves each vehicle (main thread), each LiDAR turn is cast
    // and digested by its agent while the ground truth takes the previous
    // step's turns (in parallel; the ground truth's marks are atomic), then
    // each agent takes its feedback, DDS and new path (main thread).
    for (std::size_t i = 0; i < members.size(); ++i) {
      Member& m = members[i];
      if (step == 0) {
        if (goal) {
          m.agent.go_to(*goal);
        } else if (a.behaviour == "explore-sync") {
          m.agent.explore_sync(a.sync_s);
        } else {
          m.agent.explore();
        }
      }
      scan_from[i] = m.sensor_pose;
      statuses[i] = step == 0 ? m.vehicle.status() : m.vehicle.step(dt);
      m.sensor_pose = sensor_of(m);
      const double moved = m.vehicle.distance_travelled_m() - last_distance[i];
      last_distance[i] = m.vehicle.distance_travelled_m();
      truth.add_distance(i, moved);
      const std::string mode = agent::to_string(m.agent.mode());
      if (m.agent.mode() == agent::Mode::kExploreSync) {
        const std::string phase = agent::to_string(m.agent.sync_phase());
        if (phase != m.phase) {
          const core::Vec3& p = m.vehicle.pose().position;
          m.sync_events.push_back(
              {{"time_s", t}, {"phase", phase}, {"position", {p.x(), p.y(), p.z()}}});
          m.phase = phase;
        }
      }
      m.mode_time_s[mode] += dt;
      m.mode_distance_m[mode] += moved;
    }
    // Agents due an update (tens of milliseconds, against a few for the
    // others) start first, so that the threads finish together; the order
    // changes no result.
    order.resize(members.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_partition(order.begin(), order.end(), [&](std::size_t i) {
      return members[i].agent.update_due(t, members[i].sensor_pose.position);
    });
    plan_truth();
    pool.run(members.size() + truth_pieces.size(), [&](std::size_t k) {
      if (k >= members.size()) {
        add_truth_piece(k - members.size());
        return;
      }
      const std::size_t i = order[k];
      Member& m = members[i];
      // The LiDAR turn (the caster is read-only, the noise seeded per agent and step).
      sim::simulate_scan(*caster, *lidar, scan_from[i], m.sensor_pose,
                         a.seed * 1000003 + step * 31 + i, scans[i], t);
      const auto c0 = Clock::now();
      updated[i] = m.agent.on_scan(t, scans[i].points, scans[i].origins, m.sensor_pose.position,
                                   m.sensor_pose.yaw_rad);
      scan_ms[i] = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
    });
    std::swap(scans, truth_scans);  // this step's turns go to the ground truth next
    truth_pending = true;
    for (std::size_t i = 0; i < members.size(); ++i) {
      Member& m = members[i];
      const sim::MotionStatus status = statuses[i];
      m.compute_s += scan_ms[i] / 1000.0;
      if (updated[i]) {
        const double ms = scan_ms[i];
        update_ms.push_back(ms);
        // For the flatness check: the cost of an agent's updates in
        // its first 100 m against after its first kilometre.
        const double travelled = m.vehicle.distance_travelled_m();
        if (travelled < 100.0) update_ms_first_100m.push_back(ms);
        if (travelled >= 1000.0) update_ms_after_1km.push_back(ms);
      }
      if (status == sim::MotionStatus::kBlocked && std::getenv("SL_AGENT_DEBUG")) {
        std::fprintf(stderr, "t=%.1f vehicle %zu blocked at (%.2f %.2f %.2f): %s\n", t, i,
                     m.vehicle.pose().position.x(), m.vehicle.pose().position.y(),
                     m.vehicle.pose().position.z(), m.vehicle.blocked_reason().c_str());
      }
      m.agent.on_motion(t, {status == sim::MotionStatus::kArrived,
                            status == sim::MotionStatus::kBlocked, m.vehicle.blocked_at()});
      if (!nodes.empty()) {
        nodes[i]->after_scan(t, m.sensor_pose.position, m.sensor_pose.yaw_rad);
        nodes[i]->serve_commands(t, Clock::now());  // no wait: the loop keeps time
      }
      if (auto path = m.agent.take_path()) {
        if (path->empty()) {
          m.vehicle.stop();
        } else {
          (void)m.vehicle.set_path(std::move(*path));
        }
      }
    }
    // Links and exchange, once a second.
    if (step % static_cast<std::size_t>(std::lround(1.0 / dt)) == 0) {
      std::vector<core::Vec3> positions;
      for (const Member& m : members) positions.push_back(m.sensor_pose.position);
      const std::vector<bool> up = comms.connected_to_base_all(positions);
      comms.record(t, positions);
      for (std::size_t i = 0; i < members.size(); ++i) {
        if (nodes.empty()) {
          members[i].agent.set_link(t, up[i]);
        } else {
          nodes[i]->set_link(t, up[i]);  // gates publishing; forwards to the agent
        }
      }
      for (std::size_t i = 0; i < members.size(); ++i) {
        for (std::size_t j = 0; j < members.size(); ++j) {
          if (i == j) continue;
          const bool linked = (up[i] && up[j]) || comms.link_up(positions[i], positions[j]);
          if (linked) members[j].agent.receive(members[i].agent.summary(t));
        }
      }
    }
    if (step % static_cast<std::size_t>(std::lround(10.0 / dt)) == 0 || step == steps) {
      plan_truth();  // flush: the sample counts every turn up to now
      pool.run(truth_pieces.size(), add_truth_piece);
      truth_pending = false;
      const sim::GroundTruthSample gt = truth.sample(t);
      if (coverage_feed && !coverage_feed_failed) {
        if (auto st =
                coverage_feed->publish(t, gt.observed_free_m3, truth.reachable_m3(), gt.distance_m);
            !st) {
          std::fprintf(stderr, "sightline-sim: coverage not published: %s\n",
                       st.error().message.c_str());
          coverage_feed_failed = true;
        }
      }
      std::size_t frontiers = 0;
      for (Member& m : members) {
        frontiers += m.agent.stats().frontiers;
        const core::Vec3& p = m.vehicle.pose().position;
        m.track.push_back({t, p.x(), p.y(), p.z()});
      }
      frontier_timeline.push_back({{"time_s", t}, {"frontiers", frontiers}});
      if (tty) {
        const double f = static_cast<double>(step) / static_cast<double>(steps);
        const int bar = static_cast<int>(f * 30);
        std::fprintf(
            stderr,
            "\r[%-30s] %3.0f%% sim %6.0f/%0.f s, explored %5.1f%% (%7.0f m^3), %3zu frontiers",
            std::string(static_cast<std::size_t>(bar), '#').c_str(), 100 * f, t, a.duration_s,
            100 * truth.observed_fraction(), truth.observed_free_m3(), frontiers);
        std::fflush(stderr);
      }
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  for (auto& node : nodes) (void)node->flush(Clock::now() + std::chrono::seconds(5));
  if (coverage_feed) (void)coverage_feed->flush(Clock::now() + std::chrono::seconds(5));
  const double wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();

  Json doc;
  doc["world"] = {
      {"name", world->name},
      {"triangles", world->mesh.triangles.size()},
      {"bounds_min", {world->bounds.min.x(), world->bounds.min.y(), world->bounds.min.z()}},
      {"bounds_max", {world->bounds.max.x(), world->bounds.max.y(), world->bounds.max.z()}},
      {"reachable_m3", truth.reachable_m3()},
      {"ugv_reachable_m3", reach->ugv_m3},
      {"uav_reachable_m3", reach->uav_m3}};
  doc["run"] = {{"agents", a.agents},         {"selector", a.selector},
                {"behaviour", a.behaviour},   {"frontiers", a.frontiers},
                {"duration_s", a.duration_s}, {"seed", a.seed},
                {"lidar", a.lidar},           {"wall_s", wall_s}};
  Json timeline = Json::array();
  for (const auto& s : truth.timeline()) {
    timeline.push_back({{"time_s", s.time_s},
                        {"observed_free_m3", s.observed_free_m3},
                        {"fraction", s.fraction},
                        {"cmu_m3", s.cmu_m3},
                        {"distance_m", s.distance_m}});
  }
  doc["timeline"] = std::move(timeline);
  doc["frontier_counts"] = std::move(frontier_timeline);
  Json agents = Json::array();
  for (std::size_t i = 0; i < members.size(); ++i) {
    const Member& m = members[i];
    const agent::AgentStats s = m.agent.stats();
    agents.push_back({{"id", m.agent.id()},
                      {"kind", agent::to_string(m.kind)},
                      {"distance_m", m.vehicle.distance_travelled_m()},
                      {"time_per_mode_s", m.mode_time_s},
                      {"distance_per_mode_m", m.mode_distance_m},
                      {"updates", s.updates},
                      {"compute_s", m.compute_s},
                      {"viewpoints", s.viewpoints},
                      {"frontiers", s.frontiers},
                      {"goals_selected", s.goals_selected},
                      {"goals_failed", s.goals_failed},
                      {"paths_not_found", s.paths_not_found},
                      {"teammate_viewpoints", s.teammate_viewpoints},
                      {"frontiers_removed_by_teammates", s.frontiers_removed_by_teammates},
                      {"sync_events", m.sync_events},
                      {"track", m.track},
                      {"final_mode", agent::to_string(m.agent.mode())},
                      {"final_status", sim::to_string(m.vehicle.status())},
                      {"final_position",
                       {m.vehicle.pose().position.x(), m.vehicle.pose().position.y(),
                        m.vehicle.pose().position.z()}}});
  }
  doc["agents"] = std::move(agents);
  doc["update_compute_ms"] = {{"count", update_ms.size()},
                              {"median", percentile(update_ms, 0.5)},
                              {"p95", percentile(update_ms, 0.95)},
                              {"max", percentile(update_ms, 1.0)},
                              {"count_first_100m", update_ms_first_100m.size()},
                              {"median_first_100m", median_or_null(update_ms_first_100m)},
                              {"count_after_1km", update_ms_after_1km.size()},
                              {"median_after_1km", median_or_null(update_ms_after_1km)}};
  doc["final"] = {{"observed_free_m3", truth.observed_free_m3()},
                  {"fraction", truth.observed_fraction()},
                  {"cmu_m3", truth.cmu_volume_m3()}};
  const std::string text = doc.dump(1) + "\n";
  if (!a.out.empty()) {
    if (auto st = io::write_file_atomically(a.out, text); !st) return fail(st.error().message);
  }
  std::printf(
      "%s: %s for %.0f s: explored %.1f%% of %.0f m^3 (%.0f m^3; CMU %.0f m^3), %zu updates, "
      "median %.1f ms, wall %.1f s\n",
      world->name.c_str(), a.agents.c_str(), a.duration_s, 100 * truth.observed_fraction(),
      truth.reachable_m3(), truth.observed_free_m3(), truth.cmu_volume_m3(), update_ms.size(),
      percentile(update_ms, 0.5), wall_s);
  return 0;
}

}  // namespace sightline::tools
