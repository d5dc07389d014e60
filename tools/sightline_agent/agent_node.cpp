#include "agent_node.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "sightline/api/dds.h"
#include "sightline/api/messages.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"

namespace sightline::tools {
namespace {

api::AgentMode wire_mode(agent::Mode m) {
  switch (m) {
    case agent::Mode::kIdle:
      return api::AgentMode::kIdle;
    case agent::Mode::kExplore:
      return api::AgentMode::kExplore;
    case agent::Mode::kExploreSync:
      return api::AgentMode::kExploreSync;
    case agent::Mode::kGoto:
      return api::AgentMode::kGoto;
    case agent::Mode::kStop:
      return api::AgentMode::kStop;
    case agent::Mode::kReturnHome:
      return api::AgentMode::kReturnHome;
  }
  return api::AgentMode::kIdle;
}

api::SyncPhase wire_phase(agent::SyncPhase p) {
  switch (p) {
    case agent::SyncPhase::kExploring:
      return api::SyncPhase::kExploring;
    case agent::SyncPhase::kReturning:
      return api::SyncPhase::kReturning;
    case agent::SyncPhase::kSyncing:
      return api::SyncPhase::kSyncing;
    case agent::SyncPhase::kResuming:
      return api::SyncPhase::kResuming;
  }
  return api::SyncPhase::kExploring;
}

// A command being carried out whose completion the node watches.
struct ActiveCommand {
  std::uint64_t id = 0;
  api::CommandKind kind = api::CommandKind::kStop;
  core::Vec3 target = core::Vec3::Zero();
  bool explore_after = false;  ///< on arrival (goto frontier always)
};

}  // namespace

struct AgentNode::Impl {
  AgentNodeOptions options;
  agent::Agent& agent;
  bool link = true;
  std::optional<api::Participant> participant;
  std::optional<api::Publication<api::msg::AgentStatus>> status;
  std::optional<api::Publication<api::msg::TrajectorySample>> trajectory;
  std::optional<api::Publication<api::msg::PoseCorrection>> corrections;
  std::optional<api::Publication<api::msg::FrontierSummary>> frontiers;
  std::optional<api::Publication<api::msg::Viewpoint>> viewpoints;
  std::optional<api::Publication<api::msg::TopoNode>> topo_nodes;
  std::optional<api::Publication<api::msg::TopoEdge>> topo_edges;
  std::optional<api::Publication<api::msg::CommandAck>> acks;
  std::optional<api::Subscription<api::msg::Command>> commands;
  std::optional<api::GuardCondition> wake_guard;
  std::optional<api::WaitSet> waitset;

  // Own frontiers as last sent. The wire version counts every change the
  // base must see: the tracker's version (geometry) or a new observer or
  // reward (recomputed at every update without a version bump).
  struct OnWire {
    std::uint32_t tracker_version = 0;
    std::optional<core::Vec3> observer;
    double reward = 0.0;
    core::Vec3 mean = core::Vec3::Zero();  // moves with a pose correction
    std::uint32_t wire_version = 0;
    bool retry = false;  // the last publish failed
  };
  std::map<std::uint64_t, OnWire> on_wire;
  // Viewpoint ids on the wire (a kept viewpoint never changes; it is sent
  // once and disposed when the agent evicts it).
  std::set<std::uint64_t> viewpoints_on_wire;
  std::vector<agent::TrajectorySample> published_nodes;  // node id = index
  // Corrections not yet sent (the link was down), the latest per pose; and
  // the poses corrected since the last publish (what is anchored to them is
  // sent again).
  std::map<core::PoseId, api::PoseCorrection> pending_corrections;
  std::set<core::PoseId> moved_poses;
  core::PoseId last_pose_sent = 0;
  std::set<std::uint64_t> handled_commands;
  std::deque<std::uint64_t> ack_order;  // registered ack instances, oldest first
  std::optional<ActiveCommand> active;
  core::Vec3 position = core::Vec3::Zero();
  double yaw_rad = 0.0;
  double distance_m = 0.0;
  bool have_position = false;
  AgentNodeStats stats;

  Impl(agent::Agent& a, const AgentNodeOptions& o) : options(o), agent(a) {}
  core::AgentId id() const { return agent.id(); }

  // Counts and logs a failed publish; true when `s` is ok.
  bool count(const core::Status& s, const char* what) {
    if (s) return true;
    ++stats.publish_errors;
    spdlog::warn("publish {}: {}", what, s.error().message);
    return false;
  }

  void publish_state(double time_s);
  void publish_corrections();
  void ack(std::uint64_t command_id, api::AckState state, std::string reason, double time_s);
  void execute(const api::Command& c, double time_s);
  void watch_active(double time_s);
};

core::Result<std::unique_ptr<AgentNode>> AgentNode::create(agent::Agent& agent,
                                                           const AgentNodeOptions& options) {
  auto impl = std::make_unique<Impl>(agent, options);
  auto p = api::Participant::create({options.domain_id, options.partition});
  if (!p) return p.error();
  impl->participant.emplace(std::move(*p));
  const api::Participant& part = *impl->participant;
#define SIGHTLINE_OPEN(member, Kind, Msg)            \
  do {                                               \
    auto e = api::Kind<api::msg::Msg>::create(part); \
    if (!e) return e.error();                        \
    impl->member.emplace(std::move(*e));             \
  } while (false)
  SIGHTLINE_OPEN(status, Publication, AgentStatus);
  SIGHTLINE_OPEN(trajectory, Publication, TrajectorySample);
  SIGHTLINE_OPEN(corrections, Publication, PoseCorrection);
  SIGHTLINE_OPEN(frontiers, Publication, FrontierSummary);
  SIGHTLINE_OPEN(viewpoints, Publication, Viewpoint);
  SIGHTLINE_OPEN(topo_nodes, Publication, TopoNode);
  SIGHTLINE_OPEN(topo_edges, Publication, TopoEdge);
  SIGHTLINE_OPEN(acks, Publication, CommandAck);
  SIGHTLINE_OPEN(commands, Subscription, Command);
#undef SIGHTLINE_OPEN
  auto guard = api::GuardCondition::create(part);
  if (!guard) return guard.error();
  impl->wake_guard.emplace(std::move(*guard));
  auto ws = api::WaitSet::create(part);
  if (!ws) return ws.error();
  impl->waitset.emplace(std::move(*ws));
  if (auto s = impl->waitset->attach(impl->commands->reader(), 1); !s) return s.error();
  if (auto s = impl->waitset->attach(*impl->wake_guard, 0); !s) return s.error();
  impl->position = options.home;
  return std::unique_ptr<AgentNode>(new AgentNode(std::move(impl)));
}

AgentNode::AgentNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AgentNode::~AgentNode() = default;

AgentNodeStats AgentNode::stats() const { return impl_->stats; }

bool AgentNode::flush(std::chrono::steady_clock::time_point deadline) {
  Impl& m = *impl_;
  bool all = true;
  auto one = [&](const auto& pub) {
    auto r = pub->writer().wait_for_acks(deadline);
    all = all && r && *r;
  };
  one(m.status);
  one(m.corrections);
  one(m.frontiers);
  one(m.viewpoints);
  one(m.topo_nodes);
  one(m.topo_edges);
  one(m.acks);
  return all;
}

void AgentNode::wake() {
  if (auto s = impl_->wake_guard->trigger(); !s) spdlog::error("wake: {}", s.error().message);
}

void AgentNode::after_scan(double time_s, const core::Vec3& sensor_position, double yaw_rad) {
  Impl& m = *impl_;
  if (m.have_position) m.distance_m += (sensor_position - m.position).norm();
  m.position = sensor_position;
  m.yaw_rad = yaw_rad;
  m.have_position = true;
  ++m.stats.scans;
  m.watch_active(time_s);
  if (!m.link) return;  // the latest state goes out when the link is back

  // The agent's pose of this scan (ids from its boot's base, one per scan it
  // took): none when it refused the scan (out of order, not finite), so
  // that no earlier pose is overwritten.
  if (const core::PoseId pose = m.agent.latest_pose_id(); pose != 0 && pose != m.last_pose_sent) {
    api::TrajectorySample sample;
    sample.agent = m.id();
    sample.pose.id = pose;
    sample.pose.time_s = time_s;
    sample.pose.pose = Eigen::Isometry3d::Identity();
    sample.pose.pose.linear() = Eigen::AngleAxisd(yaw_rad, core::Vec3::UnitZ()).toRotationMatrix();
    sample.pose.pose.translation() = sensor_position;
    m.count(m.trajectory->publish(sample), "trajectory");
    m.last_pose_sent = pose;
  }
  m.publish_corrections();
  m.publish_state(time_s);
  publish_status(time_s);
}

void AgentNode::set_link(double time_s, bool up) {
  Impl& m = *impl_;
  m.agent.set_link(time_s, up);
  const bool was = m.link;
  m.link = up;
  if (up && !was) {
    m.publish_corrections();
    m.publish_state(time_s);
    publish_status(time_s);
  }
}

bool AgentNode::link_up() const { return impl_->link; }

void AgentNode::on_corrections(double time_s, std::span<const core::PoseCorrection> corrections) {
  Impl& m = *impl_;
  for (const core::PoseCorrection& c : corrections) {
    api::PoseCorrection out;
    out.agent = m.id();
    out.correction = c;
    out.stamp_s = time_s;
    m.pending_corrections[c.id] = out;
    m.moved_poses.insert(c.id);
  }
  if (!m.link) return;  // sent when it is back
  m.publish_corrections();
  m.publish_state(time_s);
}

void AgentNode::Impl::publish_corrections() {
  for (auto it = pending_corrections.begin(); it != pending_corrections.end();) {
    const core::Status st = corrections->publish(it->second);
    if (!st) {  // kept, to be tried again with the next publish
      count(st, "pose correction");
      ++it;
      continue;
    }
    ++stats.corrections_published;
    it = pending_corrections.erase(it);
  }
}

void AgentNode::publish_status(double time_s) {
  Impl& m = *impl_;
  const agent::AgentSummary s = m.agent.summary(time_s);
  api::AgentStatus st;
  st.agent = m.id();
  st.kind =
      m.agent.kind() == agent::VehicleKind::kUav ? api::VehicleKind::kUav : api::VehicleKind::kUgv;
  st.position = m.position;
  st.yaw_rad = m.yaw_rad;
  st.mode = wire_mode(m.agent.mode());
  st.sync_phase = wire_phase(m.agent.sync_phase());
  st.goal = s.goal;
  st.goal_frontier = s.goal_frontier;
  st.link = m.link ? api::LinkState::kUp : api::LinkState::kDown;
  st.stamp_s = time_s;
  st.distance_m = m.distance_m;
  st.mission_area = m.agent.mission_area();
  st.boot = m.agent.boot();
  m.count(m.status->publish(st), "status");
}

void AgentNode::Impl::publish_state(double time_s) {
  const agent::AgentSummary s = agent.summary(time_s);
  // Frontiers: a change is published with the next wire version, a
  // frontier gone is disposed.
  std::map<std::uint64_t, OnWire> next;
  for (const core::FrontierSummary& f : s.frontiers) {
    const auto it = on_wire.find(f.uid);
    const bool known = it != on_wire.end();
    if (known && !it->second.retry && it->second.tracker_version == f.version &&
        it->second.observer.has_value() == f.observer.has_value() &&
        (!f.observer || (*it->second.observer - *f.observer).norm() <= 1e-9) &&
        std::abs(it->second.reward - f.reward) <= 1e-9 &&
        (it->second.mean - f.gaussian.mean).norm() <= 1e-9) {
      next.emplace(f.uid, it->second);
      continue;
    }
    OnWire w{
        f.version, f.observer, f.reward, f.gaussian.mean, known ? it->second.wire_version + 1 : 1,
        false};
    core::FrontierSummary out = f;
    out.version = w.wire_version;
    if (auto st = frontiers->publish(out); st) {
      ++stats.frontiers_published;
      next.emplace(f.uid, w);
    } else {
      count(st, "frontier");
      if (known) {  // still on the wire as before: try again, never dispose it for this
        OnWire old = it->second;
        old.retry = true;
        next.emplace(f.uid, old);
      }
    }
  }
  for (const auto& [uid, w] : on_wire) {
    if (next.count(uid) != 0) continue;
    count(frontiers->dispose(core::FrontierKey{id(), uid}), "frontier dispose");
    ++stats.frontiers_disposed;
  }
  on_wire = std::move(next);

  // What a correction moved is sent again until every piece of it went out:
  // the corrected poses stay in moved_poses until then.
  bool moved_sent = true;

  // Viewpoints: each kept one once; too large for the wire is reported once
  // and never retried (the same mesh would fail again).
  std::set<std::uint64_t> kept;
  for (const core::StoredViewpointInfo& info : agent.viewpoints()) {
    kept.insert(info.id);
    // Sent already, and its anchor not corrected since: nothing new.
    if (viewpoints_on_wire.count(info.id) != 0 && moved_poses.count(info.anchor) == 0) continue;
    std::optional<core::TriangleMesh> mesh = agent.viewpoint_mesh(info.id);
    if (!mesh) continue;
    api::Viewpoint v;
    v.agent = id();
    v.viewpoint_id = info.id;
    v.anchor = info.anchor;
    v.stamp_s = info.time_s;
    v.position = info.origin;
    v.mesh = std::move(*mesh);
    const core::Status st = viewpoints->publish(v);
    if (st) {
      ++stats.viewpoints_published;
      viewpoints_on_wire.insert(info.id);
    } else {
      count(st, "viewpoint");
      if (st.error().code != core::ErrorCode::kLimitExceeded) moved_sent = false;
      if (st.error().code == core::ErrorCode::kLimitExceeded) {
        ++stats.viewpoints_too_large;
        viewpoints_on_wire.insert(info.id);
      }
    }
  }
  for (auto it = viewpoints_on_wire.begin(); it != viewpoints_on_wire.end();) {
    if (kept.count(*it) != 0) {
      ++it;
      continue;
    }
    count(viewpoints->dispose(api::ViewpointKey{id(), *it}), "viewpoint dispose");
    ++stats.viewpoints_disposed;
    it = viewpoints_on_wire.erase(it);
  }

  // Topometric nodes: the agent's own trajectory nodes, appended in order;
  // consecutive ones are joined by trajectory edges. Wire ids carry the boot
  // (core::kBootShift32): a boot has room for 2^20 nodes, and the ones
  // beyond are counted and not sent.
  const std::uint32_t node_base = agent.boot() << core::kBootShift32;
  constexpr std::size_t kNodesPerBoot = std::size_t{1} << core::kBootShift32;
  auto send_node = [&](std::size_t i) {
    const agent::TrajectorySample& t = s.trajectory[i];
    api::TopoNode n;
    n.agent = id();
    n.node_id = node_base | static_cast<std::uint32_t>(i);
    n.kind = core::TopoNodeKind::kTrajectory;
    n.position = t.position;
    n.stamp_s = t.time_s;
    n.pose = t.pose;
    ++stats.topo_nodes_published;
    return count(topo_nodes->publish(n), "topo node");
  };
  auto send_edge = [&](std::size_t i) {  // node i - 1 to node i
    api::TopoEdge e;
    e.agent = id();
    e.from = node_base | static_cast<std::uint32_t>(i - 1);
    e.to = node_base | static_cast<std::uint32_t>(i);
    e.kind = api::TopoEdgeKind::kTrajectory;
    e.length_m = (s.trajectory[i].position - s.trajectory[i - 1].position).norm();
    return count(topo_edges->publish(e), "topo edge");
  };
  // Nodes sent before whose pose a correction moved: again, with their edges.
  if (!moved_poses.empty()) {
    const std::size_t sent = std::min({published_nodes.size(), s.trajectory.size(), kNodesPerBoot});
    std::set<std::size_t> edges;
    for (std::size_t i = 0; i < sent; ++i) {
      if (moved_poses.count(s.trajectory[i].pose) == 0) continue;
      moved_sent = send_node(i) && moved_sent;
      published_nodes[i] = s.trajectory[i];
      if (i > 0) edges.insert(i);
      if (i + 1 < sent) edges.insert(i + 1);
    }
    for (const std::size_t i : edges) moved_sent = send_edge(i) && moved_sent;
  }
  for (std::size_t i = published_nodes.size(); i < s.trajectory.size(); ++i) {
    if (i >= kNodesPerBoot) {
      if (i == kNodesPerBoot) spdlog::error("topometric nodes beyond 2^20 in one boot: not sent");
      ++stats.topo_nodes_dropped;
    } else {
      (void)send_node(i);
      if (i > 0) (void)send_edge(i);
    }
    published_nodes.push_back(s.trajectory[i]);
  }
  if (moved_sent) moved_poses.clear();  // everything anchored to them is on the wire again
}

void AgentNode::Impl::ack(std::uint64_t command_id, api::AckState state, std::string reason,
                          double time_s) {
  api::CommandAck a;
  a.command_id = command_id;
  a.agent = id();
  a.state = state;
  a.reason = std::move(reason);
  a.stamp_s = time_s;
  count(acks->publish(a), "ack");
  spdlog::info("command {}: {}{}{}", command_id, api::to_string(state),
               a.reason.empty() ? "" : ": ", a.reason);
  if (ack_order.empty() || ack_order.back() != command_id) ack_order.push_back(command_id);
  // Keep the writer's history bounded: readers that have an old ack keep it.
  while (ack_order.size() > options.acks_kept) {
    count(acks->unregister(api::CommandAckKey{id(), ack_order.front()}), "ack unregister");
    ack_order.pop_front();
  }
}

void AgentNode::Impl::execute(const api::Command& c, double time_s) {
  // A command in progress ends when another is accepted (not when one is
  // rejected: the agent keeps doing what it was doing).
  auto supersede = [&] {
    if (!active) return;
    ack(active->id, api::AckState::kFailed, "superseded by command " + std::to_string(c.command_id),
        time_s);
    active.reset();
  };
  auto accept = [&] {
    supersede();
    ack(c.command_id, api::AckState::kAccepted, {}, time_s);
  };
  auto accept_and_watch = [&](const core::Vec3& target) {
    accept();
    active = ActiveCommand{c.command_id, c.kind, target,
                           c.kind == api::CommandKind::kGotoFrontier || c.explore_after};
  };
  switch (c.kind) {
    case api::CommandKind::kExplore:
      agent.explore();
      accept();
      break;
    case api::CommandKind::kExploreSync:
      agent.explore_sync(c.duration_s);
      accept();
      break;
    case api::CommandKind::kGotoPoint:
      agent.go_to(c.target_point);
      accept_and_watch(c.target_point);
      break;
    case api::CommandKind::kGotoFrontier: {
      if (c.frontier.owner != id()) {
        ack(c.command_id, api::AckState::kRejected, "frontier of another agent", time_s);
        ++stats.commands_rejected;
        break;
      }
      std::optional<core::Vec3> observer;
      bool known = false;
      for (const auto& f : agent.frontiers()) {
        if (f.uid == c.frontier.uid) {
          known = true;
          observer = f.observer;
        }
      }
      if (!known || !observer) {
        ack(c.command_id, api::AckState::kRejected,
            known ? "frontier has no observer" : "unknown frontier", time_s);
        ++stats.commands_rejected;
        break;
      }
      agent.go_to(*observer);
      accept_and_watch(*observer);
      break;
    }
    case api::CommandKind::kGotoNode: {
      // This boot's nodes only: an earlier boot's map died with its process.
      const std::uint32_t index = c.node.node_id & ((std::uint32_t{1} << core::kBootShift32) - 1);
      if (c.node.agent != id() || core::boot_of_id32(c.node.node_id) != agent.boot() ||
          index >= published_nodes.size()) {
        ack(c.command_id, api::AckState::kRejected,
            core::boot_of_id32(c.node.node_id) != agent.boot() && c.node.agent == id()
                ? "unknown topometric node: it is of boot " +
                      std::to_string(core::boot_of_id32(c.node.node_id)) +
                      ", this process is boot " + std::to_string(agent.boot())
                : std::string("unknown topometric node"),
            time_s);
        ++stats.commands_rejected;
        break;
      }
      const core::Vec3 p = published_nodes[index].position;
      agent.go_to(p);
      accept_and_watch(p);
      break;
    }
    case api::CommandKind::kStop:
      agent.stop();
      accept();
      ack(c.command_id, api::AckState::kCompleted, {}, time_s);
      break;
    case api::CommandKind::kReturnHome:
      agent.return_home();
      accept_and_watch(options.home);
      break;
  }
}

void AgentNode::Impl::watch_active(double time_s) {
  if (!active) return;
  // The agent's own rule (its base within its goal tolerance: it stops
  // there), or the sensor within arrive_tolerance_m. The sensor alone judged
  // a UGV that stopped 0.72 m from a point on the floor, its sensor 0.7 m
  // higher, as short of it: the goto was acknowledged failed on arrival.
  const bool near = agent.arrived_at(active->target) ||
                    (position - active->target).norm() <= options.arrive_tolerance_m;
  const agent::Mode expected =
      active->kind == api::CommandKind::kReturnHome ? agent::Mode::kReturnHome : agent::Mode::kGoto;
  if (near) {
    ack(active->id, api::AckState::kCompleted, {}, time_s);
    // A frontier reached (the base station's assignment or the operator's
    // pick; a teammate's comes as its observer point with explore_after) is
    // explored from: the agent goes on with its own selection, so that one
    // out of contact afterwards keeps exploring instead of idling.
    if (active->explore_after) agent.explore();
    active.reset();
  } else if (agent.mode() != expected) {
    ack(active->id, api::AckState::kFailed, "goal abandoned (no path or blocked)", time_s);
    active.reset();
  }
}

void AgentNode::serve_commands(double time_s, std::chrono::steady_clock::time_point deadline) {
  Impl& m = *impl_;
  if (!m.link) return;  // commands wait in the reader (keep-last-1 per agent)
  for (;;) {
    auto taken = m.commands->take();
    if (!taken) {
      spdlog::error("commands: {}", taken.error().message);
      return;
    }
    bool any = false;
    for (const auto& u : *taken) {
      if (!u.value || u.value->target != m.id()) continue;
      if (!m.handled_commands.insert(u.value->command_id).second) continue;  // seen before
      ++m.stats.commands_received;
      any = true;
      m.execute(*u.value, time_s);
    }
    if (any) publish_status(time_s);
    if (auto t = m.wake_guard->triggered(); t && *t) {
      (void)m.wake_guard->reset();
      return;
    }
    if (std::chrono::steady_clock::now() >= deadline) return;
    auto woke = m.waitset->wait_until(deadline);
    if (!woke) {
      spdlog::error("wait: {}", woke.error().message);
      return;
    }
    if (woke->empty()) return;  // deadline
  }
}

}  // namespace sightline::tools
