#include "sightline/api/convert.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "sightline/api/limits.h"

namespace sightline::api {
namespace {

void put(const core::Vec3& v, double (&out)[3]) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

core::Vec3 get(const double (&in)[3]) { return core::Vec3(in[0], in[1], in[2]); }

void put_pose(const Eigen::Isometry3d& pose, double (&position)[3], double (&orientation)[4]) {
  put(pose.translation(), position);
  const Eigen::Quaterniond q(pose.rotation());
  orientation[0] = q.x();
  orientation[1] = q.y();
  orientation[2] = q.z();
  orientation[3] = q.w();
}

Eigen::Isometry3d get_pose(const double (&position)[3], const double (&orientation)[4]) {
  Eigen::Quaterniond q(orientation[3], orientation[0], orientation[1], orientation[2]);
  // Validation guarantees a norm near 1; anything else becomes the identity
  // rather than NaN.
  const double norm = q.norm();
  if (std::isfinite(norm) && norm > 0.5) {
    q.coeffs() /= norm;
  } else {
    q = Eigen::Quaterniond::Identity();
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = get(position);
  return pose;
}

// A received boolean read as its byte: from_msg() promises no undefined
// behaviour even on an unvalidated message.
bool flag(const bool& b) {
  std::uint8_t raw = 0;
  std::memcpy(&raw, &b, 1);
  return raw != 0;
}

// Wire enumerations: validated values map one to one; anything else (only
// reachable without validation) maps to the first value.
template <typename E>
E enum_from_wire(std::uint8_t v, std::uint8_t last) {
  return v <= last ? static_cast<E>(v) : static_cast<E>(0);
}

template <typename E>
std::uint8_t enum_to_wire(E v) {
  return static_cast<std::uint8_t>(v);
}

}  // namespace

msg::AgentStatus to_msg(const AgentStatus& v) {
  msg::AgentStatus m{};
  m.agent = v.agent;
  m.kind = enum_to_wire(v.kind);
  put(v.position, m.position);
  m.yaw_rad = v.yaw_rad;
  m.mode = enum_to_wire(v.mode);
  m.sync_phase = enum_to_wire(v.sync_phase);
  m.has_goal = v.goal.has_value();
  put(v.goal.value_or(core::Vec3::Zero()), m.goal);
  m.has_goal_frontier = v.goal_frontier.has_value();
  if (v.goal_frontier) {
    m.goal_frontier_owner = v.goal_frontier->owner;
    m.goal_frontier_uid = v.goal_frontier->uid;
  }
  m.link = enum_to_wire(v.link);
  m.stamp_s = v.stamp_s;
  m.distance_m = v.distance_m;
  m.boot = v.boot;
  m.has_mission_area = v.mission_area.has_value();
  if (v.mission_area) {
    put(v.mission_area->first, m.mission_area_min);
    put(v.mission_area->second, m.mission_area_max);
  }
  return m;
}

AgentStatus from_msg(const msg::AgentStatus& m) {
  AgentStatus v;
  v.agent = m.agent;
  v.kind = enum_from_wire<VehicleKind>(m.kind, sightline_msg_dds__AgentStatus_Constants_KIND_UAV);
  v.position = get(m.position);
  v.yaw_rad = m.yaw_rad;
  v.mode =
      enum_from_wire<AgentMode>(m.mode, sightline_msg_dds__AgentStatus_Constants_MODE_RETURN_HOME);
  v.sync_phase = enum_from_wire<SyncPhase>(m.sync_phase,
                                           sightline_msg_dds__AgentStatus_Constants_SYNC_RESUMING);
  if (flag(m.has_goal)) v.goal = get(m.goal);
  if (flag(m.has_goal_frontier))
    v.goal_frontier = core::FrontierKey{m.goal_frontier_owner, m.goal_frontier_uid};
  v.link = enum_from_wire<LinkState>(m.link, sightline_msg_dds__AgentStatus_Constants_LINK_UP);
  v.stamp_s = m.stamp_s;
  v.distance_m = m.distance_m;
  v.boot = m.boot;
  if (flag(m.has_mission_area)) {
    v.mission_area = std::make_pair(get(m.mission_area_min), get(m.mission_area_max));
  }
  return v;
}

msg::TrajectorySample to_msg(const TrajectorySample& v) {
  msg::TrajectorySample m{};
  m.agent = v.agent;
  m.pose_id = v.pose.id;
  m.stamp_s = v.pose.time_s;
  put_pose(v.pose.pose, m.position, m.orientation);
  return m;
}

TrajectorySample from_msg(const msg::TrajectorySample& m) {
  TrajectorySample v;
  v.agent = m.agent;
  v.pose.id = m.pose_id;
  v.pose.time_s = m.stamp_s;
  v.pose.pose = get_pose(m.position, m.orientation);
  return v;
}

msg::PoseCorrection to_msg(const PoseCorrection& v) {
  msg::PoseCorrection m{};
  m.agent = v.agent;
  m.pose_id = v.correction.id;
  put_pose(v.correction.pose, m.position, m.orientation);
  m.stamp_s = v.stamp_s;
  return m;
}

PoseCorrection from_msg(const msg::PoseCorrection& m) {
  PoseCorrection v;
  v.agent = m.agent;
  v.correction.id = m.pose_id;
  v.correction.pose = get_pose(m.position, m.orientation);
  v.stamp_s = m.stamp_s;
  return v;
}

msg::FrontierSummary to_msg(const core::FrontierSummary& v) {
  msg::FrontierSummary m{};
  m.owner = v.owner;
  m.uid = v.uid;
  m.version = v.version;
  put(v.gaussian.mean, m.mean);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.covariance[3 * i + j] = v.gaussian.covariance(i, j);
  }
  m.area_m2 = v.area_m2;
  m.reward = v.reward;
  m.has_observer = v.observer.has_value();
  put(v.observer.value_or(core::Vec3::Zero()), m.observer);
  m.anchor_pose_id = v.anchor;
  m.updated_s = v.updated_s;
  return m;
}

core::FrontierSummary from_msg(const msg::FrontierSummary& m) {
  core::FrontierSummary v;
  v.owner = m.owner;
  v.uid = m.uid;
  v.version = m.version;
  v.gaussian.mean = get(m.mean);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) v.gaussian.covariance(i, j) = m.covariance[3 * i + j];
  }
  v.area_m2 = m.area_m2;
  v.reward = m.reward;
  if (flag(m.has_observer)) v.observer = get(m.observer);
  v.anchor = m.anchor_pose_id;
  v.updated_s = m.updated_s;
  return v;
}

msg::Viewpoint to_msg(const Viewpoint& v, ViewpointBuffers& buffers) {
  buffers.vertices.clear();
  buffers.vertices.reserve(3 * v.mesh.vertices.size());
  for (const core::Vec3& p : v.mesh.vertices) {
    buffers.vertices.push_back(static_cast<float>(p.x()));
    buffers.vertices.push_back(static_cast<float>(p.y()));
    buffers.vertices.push_back(static_cast<float>(p.z()));
  }
  buffers.triangles.clear();
  buffers.triangles.reserve(3 * v.mesh.triangles.size());
  for (const core::Triangle& t : v.mesh.triangles) {
    for (std::int32_t i : t) buffers.triangles.push_back(static_cast<std::uint32_t>(i));
  }
  msg::Viewpoint m{};
  m.agent = v.agent;
  m.viewpoint_id = v.viewpoint_id;
  m.anchor_pose_id = v.anchor;
  m.stamp_s = v.stamp_s;
  put(v.position, m.position);
  // Lengths beyond uint32 are clamped to a value that fails validation.
  const auto length = [](std::size_t n) {
    return static_cast<std::uint32_t>(std::min<std::size_t>(n, UINT32_MAX - 2));
  };
  m.vertices._maximum = length(buffers.vertices.size());
  m.vertices._length = m.vertices._maximum;
  m.vertices._buffer = buffers.vertices.empty() ? nullptr : buffers.vertices.data();
  m.vertices._release = false;
  m.triangles._maximum = length(buffers.triangles.size());
  m.triangles._length = m.triangles._maximum;
  m.triangles._buffer = buffers.triangles.empty() ? nullptr : buffers.triangles.data();
  m.triangles._release = false;
  return m;
}

Viewpoint from_msg(const msg::Viewpoint& m) {
  Viewpoint v;
  v.agent = m.agent;
  v.viewpoint_id = m.viewpoint_id;
  v.anchor = m.anchor_pose_id;
  v.stamp_s = m.stamp_s;
  v.position = get(m.position);
  const std::uint32_t nv = m.vertices._buffer != nullptr ? m.vertices._length / 3 : 0;
  v.mesh.vertices.reserve(nv);
  for (std::uint32_t i = 0; i < nv; ++i) {
    const float* p = m.vertices._buffer + 3 * i;
    v.mesh.vertices.emplace_back(p[0], p[1], p[2]);
  }
  const std::uint32_t nt = m.triangles._buffer != nullptr ? m.triangles._length / 3 : 0;
  v.mesh.triangles.reserve(nt);
  for (std::uint32_t i = 0; i < nt; ++i) {
    const std::uint32_t* t = m.triangles._buffer + 3 * i;
    // Indices are < kMaxViewpointVertices after validation, so they fit.
    v.mesh.triangles.push_back(
        {static_cast<std::int32_t>(std::min<std::uint32_t>(t[0], INT32_MAX)),
         static_cast<std::int32_t>(std::min<std::uint32_t>(t[1], INT32_MAX)),
         static_cast<std::int32_t>(std::min<std::uint32_t>(t[2], INT32_MAX))});
  }
  return v;
}

msg::TopoNode to_msg(const TopoNode& v) {
  msg::TopoNode m{};
  m.agent = v.agent;
  m.node_id = v.node_id;
  m.kind = v.kind == core::TopoNodeKind::kFrontier
               ? sightline_msg_dds__TopoNode_Constants_KIND_FRONTIER
               : sightline_msg_dds__TopoNode_Constants_KIND_TRAJECTORY;
  put(v.position, m.position);
  m.stamp_s = v.stamp_s;
  m.pose_id = v.pose;
  m.frontier_owner = v.frontier.owner;
  m.frontier_uid = v.frontier.uid;
  return m;
}

TopoNode from_msg(const msg::TopoNode& m) {
  TopoNode v;
  v.agent = m.agent;
  v.node_id = m.node_id;
  v.kind = m.kind == sightline_msg_dds__TopoNode_Constants_KIND_FRONTIER
               ? core::TopoNodeKind::kFrontier
               : core::TopoNodeKind::kTrajectory;
  v.position = get(m.position);
  v.stamp_s = m.stamp_s;
  v.pose = m.pose_id;
  v.frontier = core::FrontierKey{m.frontier_owner, m.frontier_uid};
  return v;
}

msg::TopoEdge to_msg(const TopoEdge& v) {
  msg::TopoEdge m{};
  m.agent = v.agent;
  m.from_node = v.from;
  m.to_node = v.to;
  m.kind = enum_to_wire(v.kind);
  m.length_m = v.length_m;
  return m;
}

TopoEdge from_msg(const msg::TopoEdge& m) {
  TopoEdge v;
  v.agent = m.agent;
  v.from = m.from_node;
  v.to = m.to_node;
  v.kind =
      enum_from_wire<TopoEdgeKind>(m.kind, sightline_msg_dds__TopoEdge_Constants_KIND_TRAVERSABLE);
  v.length_m = m.length_m;
  return v;
}

msg::Command to_msg(const Command& v) {
  msg::Command m{};
  m.target_agent = v.target;
  m.command_id = v.command_id;
  m.kind = enum_to_wire(v.kind);
  m.duration_s = v.duration_s;
  put(v.target_point, m.target_point);
  m.explore_after = v.explore_after;
  m.frontier_owner = v.frontier.owner;
  m.frontier_uid = v.frontier.uid;
  m.node_agent = v.node.agent;
  m.node_id = v.node.node_id;
  m.issued_s = v.issued_s;
  return m;
}

Command from_msg(const msg::Command& m) {
  Command v;
  v.target = m.target_agent;
  v.command_id = m.command_id;
  v.kind =
      enum_from_wire<CommandKind>(m.kind, sightline_msg_dds__Command_Constants_KIND_RETURN_HOME);
  v.duration_s = m.duration_s;
  v.target_point = get(m.target_point);
  v.explore_after = m.explore_after;
  v.frontier = core::FrontierKey{m.frontier_owner, m.frontier_uid};
  v.node = TopoNodeRef{m.node_agent, m.node_id};
  v.issued_s = m.issued_s;
  return v;
}

msg::CommandAck to_msg(const CommandAck& v) {
  msg::CommandAck m{};
  m.agent = v.agent;
  m.command_id = v.command_id;
  m.state = enum_to_wire(v.state);
  std::size_t n = std::min(v.reason.size(), kMaxAckReasonBytes);
  // Back off continuation bytes so a cut never splits a character.
  if (n < v.reason.size()) {
    while (n > 0 && (static_cast<unsigned char>(v.reason[n]) & 0xc0) == 0x80) --n;
  }
  std::memcpy(m.reason, v.reason.data(), n);
  m.reason[n] = '\0';
  m.stamp_s = v.stamp_s;
  return m;
}

CommandAck from_msg(const msg::CommandAck& m) {
  CommandAck v;
  v.agent = m.agent;
  v.command_id = m.command_id;
  v.state = enum_from_wire<AckState>(m.state, sightline_msg_dds__CommandAck_Constants_STATE_FAILED);
  const void* nul = std::memchr(m.reason, '\0', sizeof m.reason);
  const std::size_t length =
      nul != nullptr ? static_cast<std::size_t>(static_cast<const char*>(nul) - m.reason)
                     : sizeof m.reason;
  v.reason.assign(m.reason, length);
  v.stamp_s = m.stamp_s;
  return v;
}

msg::CoverageSample to_msg(const CoverageSample& v) {
  msg::CoverageSample m{};
  m.index = v.index;
  m.stamp_s = v.stamp_s;
  m.explored_m3 = v.explored_m3;
  m.reachable_m3 = v.reachable_m3;
  m.distance_m = v.distance_m;
  return m;
}

CoverageSample from_msg(const msg::CoverageSample& m) {
  return {m.index, m.stamp_s, m.explored_m3, m.reachable_m3, m.distance_m};
}

AgentKey key_of(const msg::AgentStatus& m) { return {m.agent}; }
AgentKey key_of(const msg::TrajectorySample& m) { return {m.agent}; }
PoseKey key_of(const msg::PoseCorrection& m) { return {m.agent, m.pose_id}; }
core::FrontierKey key_of(const msg::FrontierSummary& m) { return {m.owner, m.uid}; }
ViewpointKey key_of(const msg::Viewpoint& m) { return {m.agent, m.viewpoint_id}; }
TopoNodeRef key_of(const msg::TopoNode& m) { return {m.agent, m.node_id}; }
TopoEdgeKey key_of(const msg::TopoEdge& m) { return {m.agent, m.from_node, m.to_node}; }
AgentKey key_of(const msg::Command& m) { return {m.target_agent}; }
CommandAckKey key_of(const msg::CommandAck& m) { return {m.agent, m.command_id}; }
CoverageKey key_of(const msg::CoverageSample& m) { return {m.index}; }

void set_key(msg::AgentStatus& m, const AgentKey& k) { m.agent = k.agent; }
void set_key(msg::TrajectorySample& m, const AgentKey& k) { m.agent = k.agent; }
void set_key(msg::PoseCorrection& m, const PoseKey& k) {
  m.agent = k.agent;
  m.pose_id = k.pose;
}
void set_key(msg::FrontierSummary& m, const core::FrontierKey& k) {
  m.owner = k.owner;
  m.uid = k.uid;
}
void set_key(msg::Viewpoint& m, const ViewpointKey& k) {
  m.agent = k.agent;
  m.viewpoint_id = k.viewpoint_id;
}
void set_key(msg::TopoNode& m, const TopoNodeRef& k) {
  m.agent = k.agent;
  m.node_id = k.node_id;
}
void set_key(msg::TopoEdge& m, const TopoEdgeKey& k) {
  m.agent = k.agent;
  m.from_node = k.from;
  m.to_node = k.to;
}
void set_key(msg::Command& m, const AgentKey& k) { m.target_agent = k.agent; }
void set_key(msg::CoverageSample& m, const CoverageKey& k) { m.index = k.index; }
void set_key(msg::CommandAck& m, const CommandAckKey& k) {
  m.agent = k.agent;
  m.command_id = k.command_id;
}

}  // namespace sightline::api
