#pragma once

// One valid value of every wire type, with every field away from its
// default so that a field lost in conversion shows.

#include <Eigen/Geometry>
#include <cmath>

#include "sightline/api/types.h"

namespace sightline::api::testing {

inline core::FrontierSummary example_frontier(core::AgentId owner = 3, std::uint64_t uid = 17) {
  core::FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = 4;
  f.gaussian.mean = core::Vec3(12.5, -3.25, 1.75);
  f.gaussian.covariance << 0.8, 0.1, -0.05,  //
      0.1, 0.6, 0.02,                        //
      -0.05, 0.02, 0.01;
  f.area_m2 = 2.4;
  f.reward = 31.5;
  f.observer = core::Vec3(10.0, -2.0, 0.7);
  f.anchor = 41;
  f.updated_s = 123.25;
  return f;
}

inline AgentStatus example_status(core::AgentId agent = 2) {
  AgentStatus s;
  s.agent = agent;
  s.kind = VehicleKind::kUav;
  s.position = core::Vec3(4.0, 5.0, 2.5);
  s.yaw_rad = -1.25;
  s.mode = AgentMode::kExploreSync;
  s.sync_phase = SyncPhase::kReturning;
  s.goal = core::Vec3(8.0, 9.0, 1.0);
  s.goal_frontier = core::FrontierKey{3, 17};
  s.link = LinkState::kUp;
  s.stamp_s = 77.5;
  s.distance_m = 142.0;
  s.mission_area = std::make_pair(core::Vec3(-1, -2, -3), core::Vec3(40, 15.5, 9));
  return s;
}

inline Eigen::Isometry3d example_pose(double yaw_rad, const core::Vec3& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw_rad, core::Vec3::UnitZ()) *
                   Eigen::AngleAxisd(0.1, core::Vec3::UnitX()))
                      .toRotationMatrix();
  pose.translation() = t;
  return pose;
}

inline TrajectorySample example_trajectory_sample(core::AgentId agent = 2, core::PoseId id = 9) {
  TrajectorySample s;
  s.agent = agent;
  s.pose.id = id;
  s.pose.time_s = 0.1 * static_cast<double>(id);
  s.pose.pose = example_pose(0.3, core::Vec3(1.0, 2.0, 0.5 + static_cast<double>(id)));
  return s;
}

inline PoseCorrection example_pose_correction(core::AgentId agent = 2, core::PoseId id = 9) {
  PoseCorrection c;
  c.agent = agent;
  c.correction.id = id;
  c.correction.pose = example_pose(-2.0, core::Vec3(-1.0, 0.25, 3.0));
  c.stamp_s = 300.0;
  return c;
}

/// A closed octahedron: 6 vertices, 8 triangles.
inline Viewpoint example_viewpoint(core::AgentId agent = 2, std::uint64_t id = 5) {
  Viewpoint v;
  v.agent = agent;
  v.viewpoint_id = id;
  v.anchor = 33;
  v.stamp_s = 50.5;
  v.position = core::Vec3(3.0, 3.0, 0.7);
  v.mesh.vertices = {{4.0, 3.0, 0.7}, {2.0, 3.0, 0.7}, {3.0, 4.0, 0.7},
                     {3.0, 2.0, 0.7}, {3.0, 3.0, 1.7}, {3.0, 3.0, -0.3}};
  v.mesh.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return v;
}

inline TopoNode example_topo_node(core::AgentId agent = 2, std::uint32_t id = 7) {
  TopoNode n;
  n.agent = agent;
  n.node_id = id;
  n.kind = core::TopoNodeKind::kFrontier;
  n.position = core::Vec3(6.0, -1.0, 0.0);
  n.stamp_s = 88.0;
  n.pose = 19;
  n.frontier = core::FrontierKey{3, 17};
  return n;
}

inline TopoEdge example_topo_edge(core::AgentId agent = 2) {
  TopoEdge e;
  e.agent = agent;
  e.from = 7;
  e.to = 8;
  e.kind = TopoEdgeKind::kTraversable;
  e.length_m = 3.2;
  return e;
}

inline Command example_command(core::AgentId target = 2, std::uint64_t id = 1001) {
  Command c;
  c.command_id = id;
  c.target = target;
  c.kind = CommandKind::kExploreSync;
  c.duration_s = 180.0;
  c.target_point = core::Vec3(1.0, 2.0, 3.0);
  c.explore_after = true;
  c.frontier = core::FrontierKey{3, 17};
  c.node = TopoNodeRef{4, 12};
  c.issued_s = 99.0;
  return c;
}

inline CommandAck example_ack(core::AgentId agent = 2, std::uint64_t id = 1001) {
  CommandAck a;
  a.command_id = id;
  a.agent = agent;
  a.state = AckState::kRejected;
  a.reason = "goal unreachable: no path within 40 m (Zugang gesperrt \xc3\xbc)";
  a.stamp_s = 101.5;
  return a;
}

}  // namespace sightline::api::testing
