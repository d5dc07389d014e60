#include "sightline/server/mission_state.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <utility>

namespace sightline::server {
namespace {

using nlohmann::json;

json vec_json(const core::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

std::optional<core::Vec3> vec_from(const json& j) {
  if (!j.is_array() || j.size() != 3) return std::nullopt;
  core::Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[static_cast<std::size_t>(i)].is_number()) return std::nullopt;
    v[i] = j[static_cast<std::size_t>(i)].get<double>();
  }
  return v;
}

// The enum value whose to_string() is `name`, among values 0..max.
template <typename E>
std::optional<E> enum_from(const json& j, int max) {
  if (!j.is_string()) return std::nullopt;
  const std::string name = j.get<std::string>();
  for (int i = 0; i <= max; ++i) {
    const auto e = static_cast<E>(i);
    if (name == api::to_string(e)) return e;
  }
  return std::nullopt;
}

storage::AgentKind storage_kind(api::VehicleKind kind) {
  return kind == api::VehicleKind::kUav ? storage::AgentKind::kUav : storage::AgentKind::kUgv;
}

core::TopoEdgeKind storage_edge_kind(api::TopoEdgeKind kind) {
  return kind == api::TopoEdgeKind::kTraversable ? core::TopoEdgeKind::kDetected
                                                 : core::TopoEdgeKind::kTrajectory;
}

storage::PoseRecord pose_record(core::AgentId agent, const core::TrajectoryPose& pose,
                                bool corrected) {
  storage::PoseRecord r;
  r.agent = agent;
  r.id = pose.id;
  r.stamp_s = pose.time_s;
  r.position = pose.pose.translation();
  r.orientation = Eigen::Quaterniond(pose.pose.rotation()).normalized();
  r.corrected = corrected;
  return r;
}

storage::TopoEdgeKey storage_edge_key(const api::TopoEdgeKey& k) {
  return storage::TopoEdgeKey{k.agent, k.from, k.agent, k.to};
}

}  // namespace

std::string encode_status_json(const api::AgentStatus& s) {
  json j;
  j["kind"] = api::to_string(s.kind);
  j["position"] = vec_json(s.position);
  j["yaw_rad"] = s.yaw_rad;
  j["mode"] = api::to_string(s.mode);
  j["sync_phase"] = api::to_string(s.sync_phase);
  j["goal"] = s.goal ? vec_json(*s.goal) : json(nullptr);
  j["goal_frontier"] = s.goal_frontier
                           ? json{{"owner", s.goal_frontier->owner}, {"uid", s.goal_frontier->uid}}
                           : json(nullptr);
  j["link"] = api::to_string(s.link);
  j["stamp_s"] = s.stamp_s;
  j["distance_m"] = s.distance_m;
  j["boot"] = s.boot;
  j["mission_area"] = s.mission_area ? json{{"min", vec_json(s.mission_area->first)},
                                            {"max", vec_json(s.mission_area->second)}}
                                     : json(nullptr);
  return j.dump();
}

std::optional<api::AgentStatus> decode_status_json(const std::string& text, core::AgentId agent) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("mode")) return std::nullopt;  // a placeholder "{}"
  api::AgentStatus s;
  s.agent = agent;
  auto kind = enum_from<api::VehicleKind>(j.value("kind", json()), 1);
  auto mode = enum_from<api::AgentMode>(j.value("mode", json()), 5);
  auto phase = enum_from<api::SyncPhase>(j.value("sync_phase", json()), 3);
  auto link = enum_from<api::LinkState>(j.value("link", json()), 1);
  auto position = vec_from(j.value("position", json()));
  if (!kind || !mode || !phase || !link || !position) return std::nullopt;
  s.kind = *kind;
  s.mode = *mode;
  s.sync_phase = *phase;
  s.link = *link;
  s.position = *position;
  s.yaw_rad = j.value("yaw_rad", 0.0);
  s.stamp_s = j.value("stamp_s", 0.0);
  s.distance_m = j.value("distance_m", 0.0);
  // Rows written before boots existed have none: boot 0.
  if (const json boot = j.value("boot", json(0));
      boot.is_number_integer() && boot.get<std::int64_t>() >= 0 &&
      boot.get<std::int64_t>() <= std::int64_t{core::kMaxBoot}) {
    s.boot = boot.get<core::Boot>();
  } else {
    return std::nullopt;
  }
  s.goal = vec_from(j.value("goal", json()));
  if (const json area = j.value("mission_area", json()); area.is_object()) {
    const auto lo = vec_from(area.value("min", json()));
    const auto hi = vec_from(area.value("max", json()));
    if (lo && hi && (lo->array() < hi->array()).all()) s.mission_area = std::make_pair(*lo, *hi);
  }
  const json gf = j.value("goal_frontier", json());
  if (gf.is_object()) {
    s.goal_frontier =
        core::FrontierKey{gf.value("owner", core::AgentId{0}), gf.value("uid", std::uint64_t{0})};
  }
  return s;
}

MissionState state_from_snapshot(const storage::MissionSnapshot& snap) {
  MissionState st;
  for (const auto& a : snap.agents) {
    AgentState& s = st.agents[a.id];
    s.id = a.id;
    s.kind = a.kind;
    s.last_heard_s = a.last_heard_s;
    s.status = decode_status_json(a.status_json, a.id);
    if (s.status) s.boot = s.status->boot;
  }
  for (const auto& p : snap.poses) {
    AgentState& s = st.agents[p.agent];
    s.id = p.agent;
    // Poses are in (agent, id) order: the last one of an agent is its latest.
    core::TrajectoryPose tp;
    tp.id = p.id;
    tp.time_s = p.stamp_s;
    tp.pose = Eigen::Isometry3d::Identity();
    tp.pose.linear() = p.orientation.normalized().toRotationMatrix();
    tp.pose.translation() = p.position;
    if (!s.latest_pose || s.latest_pose->id <= tp.id) s.latest_pose = tp;
  }
  for (const auto& v : snap.viewpoints) {
    auto vp = std::make_shared<api::Viewpoint>();
    vp->agent = v.agent;
    vp->viewpoint_id = v.id;
    vp->anchor = v.anchor;
    vp->stamp_s = v.stamp_s;
    vp->position = v.position;
    vp->mesh.vertices.reserve(v.vertices.size());
    for (const auto& x : v.vertices) vp->mesh.vertices.emplace_back(x[0], x[1], x[2]);
    vp->mesh.triangles.reserve(v.triangles.size());
    for (const auto& t : v.triangles) {
      vp->mesh.triangles.push_back({static_cast<std::int32_t>(t[0]),
                                    static_cast<std::int32_t>(t[1]),
                                    static_cast<std::int32_t>(t[2])});
    }
    st.viewpoints[api::ViewpointKey{v.agent, v.id}] = std::move(vp);
  }
  for (const auto& n : snap.topo_nodes) {
    api::TopoNode node;
    node.agent = n.agent;
    node.node_id = n.id;
    node.kind = n.kind;
    node.position = n.position;
    node.stamp_s = n.stamp_s;
    node.pose = n.pose;
    node.frontier = n.frontier;
    st.topo_nodes[api::TopoNodeRef{n.agent, n.id}] = node;
  }
  for (const auto& e : snap.topo_edges) {
    // Agents publish edges within their own map only (api::TopoEdge).
    if (e.key.to_agent != e.key.agent) continue;
    api::TopoEdge edge;
    edge.agent = e.key.agent;
    edge.from = e.key.from;
    edge.to = e.key.to;
    edge.kind = e.kind == core::TopoEdgeKind::kDetected ? api::TopoEdgeKind::kTraversable
                                                        : api::TopoEdgeKind::kTrajectory;
    const auto a = st.topo_nodes.find({edge.agent, edge.from});
    const auto b = st.topo_nodes.find({edge.agent, edge.to});
    if (a != st.topo_nodes.end() && b != st.topo_nodes.end()) {
      edge.length_m = (a->second.position - b->second.position).norm();
    }
    st.topo_edges[api::TopoEdgeKey{edge.agent, edge.from, edge.to}] = edge;
  }
  for (const auto& f : snap.frontiers) {
    st.frontiers[core::key_of(f.summary)] = f.summary;
  }
  return st;
}

storage::CommandState command_state_of(api::AckState ack) {
  switch (ack) {
    case api::AckState::kAccepted:
      return storage::CommandState::kAccepted;
    case api::AckState::kRejected:
      return storage::CommandState::kRejected;
    case api::AckState::kCompleted:
      return storage::CommandState::kCompleted;
    case api::AckState::kFailed:
      return storage::CommandState::kFailed;
  }
  return storage::CommandState::kFailed;
}

AgentState& MissionFolder::agent(core::AgentId id) {
  auto [it, inserted] = state_.agents.try_emplace(id);
  if (inserted) it->second.id = id;
  return it->second;
}

void MissionFolder::check(const storage::Status& s) {
  if (s) return;
  ++stats_.records_refused;
  stats_.last_refusal = s.error().message;
}

void MissionFolder::on_status(const api::AgentStatus& status, double now_s,
                              storage::WriteBatch& batch) {
  AgentState& a = agent(status.agent);
  if (status.boot < a.boot) {  // a process that has since restarted
    ++stats_.stale_boot;
    return;
  }
  const auto event = [&](storage::Severity severity, std::string message) {
    storage::EventRecord e;
    e.stamp_s = now_s;
    e.severity = severity;
    e.source = "agent/" + std::to_string(status.agent);
    e.message = std::move(message);
    check(batch.append_event(std::move(e)));
  };
  if (status.boot > a.boot) {
    // A new boot knows nothing of its predecessors' frontiers: nothing
    // will ever update or dispose them. Retire them (removed, with their
    // history kept), so no one is sent to a frontier no agent tracks.
    std::size_t retired = 0;
    for (auto it = state_.frontiers.lower_bound(core::FrontierKey{status.agent, 0});
         it != state_.frontiers.end() && it->first.owner == status.agent;) {
      if (core::boot_of_id(it->first.uid) >= status.boot) {
        ++it;
        continue;
      }
      check(batch.remove_frontier(it->first.owner, it->first.uid, now_s));
      it = state_.frontiers.erase(it);
      ++retired;
    }
    stats_.retired_frontiers += retired;
    if (a.status || retired > 0) {
      event(storage::Severity::kWarning, "agent restarted: boot " + std::to_string(a.boot) +
                                             " -> " + std::to_string(status.boot) + ", " +
                                             std::to_string(retired) +
                                             " frontiers of earlier boots retired");
    }
  }
  a.boot = status.boot;
  if (!a.reachable) {
    event(storage::Severity::kInfo, a.status ? "agent reachable again" : "agent joined");
  }
  // What the operator watches for: the agent's own view of its link, its
  // mode and the explore-sync cycle, as they change.
  if (const auto& was = a.status) {
    if (was->link != status.link) {
      event(status.link == api::LinkState::kUp ? storage::Severity::kInfo
                                               : storage::Severity::kWarning,
            std::string("link ") + api::to_string(status.link));
    }
    if (was->mode != status.mode) {
      event(storage::Severity::kInfo, std::string("mode ") + api::to_string(was->mode) + " -> " +
                                          api::to_string(status.mode));
    } else if (status.mode == api::AgentMode::kExploreSync &&
               was->sync_phase != status.sync_phase) {
      event(storage::Severity::kInfo,
            std::string("explore-sync: ") + api::to_string(status.sync_phase));
    }
  }
  a.kind = storage_kind(status.kind);
  a.status = status;
  a.last_heard_s = now_s;
  a.reachable = true;
  storage::AgentRecord r;
  r.id = status.agent;
  r.kind = a.kind;
  r.name = std::string(api::to_string(status.kind)) + "-" + std::to_string(status.agent);
  r.status_json = encode_status_json(status);
  r.last_heard_s = now_s;
  check(batch.upsert_agent(std::move(r)));
  changed();
}

void MissionFolder::on_agent_unreachable(core::AgentId id, double now_s,
                                         storage::WriteBatch& batch) {
  AgentState& a = agent(id);
  if (!a.reachable) return;
  a.reachable = false;
  storage::EventRecord e;
  e.stamp_s = now_s;
  e.severity = storage::Severity::kWarning;
  e.source = "agent/" + std::to_string(id);
  e.message = "agent unreachable (no DDS writer left: process gone or link down past the lease)";
  check(batch.append_event(std::move(e)));
  changed();
}

void MissionFolder::remember_pose_stamps(const std::vector<storage::PoseRecord>& poses) {
  for (const auto& p : poses) poses_[api::PoseKey{p.agent, p.id}] = {p.stamp_s, p.corrected};
}

void MissionFolder::on_trajectory(const api::TrajectorySample& sample, storage::WriteBatch& batch) {
  AgentState& a = agent(sample.agent);
  PoseMemo& memo = poses_[api::PoseKey{sample.agent, sample.pose.id}];
  if (memo.corrected) {  // a late raw estimate of a pose already corrected
    ++stats_.stale_poses;
    return;
  }
  memo.stamp_s = sample.pose.time_s;
  if (!a.latest_pose || a.latest_pose->id <= sample.pose.id) a.latest_pose = sample.pose;
  check(batch.upsert_pose(pose_record(sample.agent, sample.pose, false)));
  changed();
}

void MissionFolder::on_pose_correction(const api::PoseCorrection& c, storage::WriteBatch& batch) {
  AgentState& a = agent(c.agent);
  // The pose keeps its own time; a correction of a pose never seen (its
  // best-effort sample was lost, or is still to come) is stored at the
  // correction's time.
  const auto [it, unseen] =
      poses_.try_emplace(api::PoseKey{c.agent, c.correction.id}, PoseMemo{c.stamp_s, true});
  it->second.corrected = true;
  const double stamp = it->second.stamp_s;
  const core::TrajectoryPose tp{c.correction.id, stamp, c.correction.pose};
  if (a.latest_pose && a.latest_pose->id == c.correction.id) a.latest_pose = tp;
  if (unseen && (!a.latest_pose || a.latest_pose->id < c.correction.id)) a.latest_pose = tp;
  check(batch.upsert_pose(pose_record(c.agent, tp, true)));
  changed();
}

void MissionFolder::on_frontier(const core::FrontierSummary& f, storage::WriteBatch& batch) {
  if (core::boot_of_id(f.uid) < agent(f.owner).boot) {  // its process has since restarted
    ++stats_.stale_boot;
    return;
  }
  auto [it, inserted] = state_.frontiers.try_emplace(core::key_of(f), f);
  if (!inserted) {
    if (f.version <= it->second.version) {
      ++stats_.stale_frontiers;
      return;
    }
    it->second = f;
  }
  check(batch.upsert_frontier(f));
  changed();
}

void MissionFolder::on_frontier_removed(const core::FrontierKey& key, double now_s,
                                        storage::WriteBatch& batch) {
  state_.frontiers.erase(key);
  // Also when it was never seen alive here: the database may hold it from
  // before a restart, and removing an absent frontier is a no-op there.
  check(batch.remove_frontier(key.owner, key.uid, now_s));
  changed();
}

void MissionFolder::on_viewpoint(const api::Viewpoint& v, storage::WriteBatch& batch) {
  agent(v.agent);
  storage::ViewpointRecord r;
  r.agent = v.agent;
  r.id = v.viewpoint_id;
  r.anchor = v.anchor;
  r.stamp_s = v.stamp_s;
  r.position = v.position;
  r.vertices.reserve(v.mesh.vertices.size());
  for (const auto& p : v.mesh.vertices) {
    r.vertices.push_back(
        {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  }
  r.triangles.reserve(v.mesh.triangles.size());
  for (const auto& t : v.mesh.triangles) {
    r.triangles.push_back({static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]),
                           static_cast<std::uint32_t>(t[2])});
  }
  check(batch.upsert_viewpoint(std::move(r)));
  state_.viewpoints[api::ViewpointKey{v.agent, v.viewpoint_id}] =
      std::make_shared<const api::Viewpoint>(v);
  changed();
}

void MissionFolder::on_viewpoint_removed(const api::ViewpointKey& key, storage::WriteBatch& batch) {
  state_.viewpoints.erase(key);
  check(batch.remove_viewpoint(key.agent, key.viewpoint_id));
  changed();
}

void MissionFolder::on_topo_node(const api::TopoNode& n, storage::WriteBatch& batch) {
  agent(n.agent);
  storage::TopoNodeRecord r;
  r.agent = n.agent;
  r.id = n.node_id;
  r.kind = n.kind;
  r.pose = n.pose;
  r.stamp_s = n.stamp_s;
  r.position = n.position;
  r.frontier = n.frontier;
  check(batch.upsert_topo_node(r));
  state_.topo_nodes[api::TopoNodeRef{n.agent, n.node_id}] = n;
  changed();
}

void MissionFolder::on_topo_node_removed(const api::TopoNodeRef& key, storage::WriteBatch& batch) {
  state_.topo_nodes.erase(key);
  check(batch.remove_topo_node(key.agent, key.node_id));
  changed();
}

void MissionFolder::on_topo_edge(const api::TopoEdge& e, storage::WriteBatch& batch) {
  agent(e.agent);
  const api::TopoEdgeKey key{e.agent, e.from, e.to};
  check(batch.upsert_topo_edge(
      storage::TopoEdgeRecord{storage_edge_key(key), storage_edge_kind(e.kind)}));
  state_.topo_edges[key] = e;
  changed();
}

void MissionFolder::on_topo_edge_removed(const api::TopoEdgeKey& key, storage::WriteBatch& batch) {
  state_.topo_edges.erase(key);
  check(batch.remove_topo_edge(storage_edge_key(key)));
  changed();
}

void MissionFolder::on_command_ack(const api::CommandAck& ack) {
  state_.command_acks[api::CommandAckKey{ack.agent, ack.command_id}] = ack;
  changed();
}

void MissionFolder::on_coverage(const api::CoverageSample& sample) {
  state_.coverage[sample.index] = sample;
  changed();
}

}  // namespace sightline::server
