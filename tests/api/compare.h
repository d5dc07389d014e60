#pragma once

// Field-by-field comparison of wire values (gtest expectations).

#include <gtest/gtest.h>

#include "../common/frontier_compare.h"
#include "sightline/api/types.h"

namespace sightline::api::testing {

inline void expect_near(const core::Vec3& a, const core::Vec3& b, double tol) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol) << a.transpose() << " vs " << b.transpose();
}

inline void expect_near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double tol) {
  EXPECT_NEAR((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 0.0, tol);
}

inline void expect_equal(const core::FrontierSummary& a, const core::FrontierSummary& b) {
  sightline::testing::expect_same_frontier(a, b);
}

inline void expect_equal(const AgentStatus& a, const AgentStatus& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.sync_phase, b.sync_phase);
  ASSERT_EQ(a.goal.has_value(), b.goal.has_value());
  if (a.goal) {
    EXPECT_EQ(*a.goal, *b.goal);
  }
  EXPECT_EQ(a.goal_frontier, b.goal_frontier);
  EXPECT_EQ(a.link, b.link);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_EQ(a.distance_m, b.distance_m);
  EXPECT_EQ(a.boot, b.boot);
  EXPECT_EQ(a.mission_area, b.mission_area);
}

inline void expect_equal(const TrajectorySample& a, const TrajectorySample& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.pose.id, b.pose.id);
  EXPECT_EQ(a.pose.time_s, b.pose.time_s);
  expect_near(a.pose.pose, b.pose.pose, 1e-12);
}

inline void expect_equal(const PoseCorrection& a, const PoseCorrection& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.correction.id, b.correction.id);
  expect_near(a.correction.pose, b.correction.pose, 1e-12);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
}

/// Vertices travel as floats: equal within float precision.
inline void expect_equal(const Viewpoint& a, const Viewpoint& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.viewpoint_id, b.viewpoint_id);
  EXPECT_EQ(a.anchor, b.anchor);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_EQ(a.position, b.position);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) {
    expect_near(a.mesh.vertices[i], b.mesh.vertices[i], 1e-6 * (1.0 + a.mesh.vertices[i].norm()));
  }
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
}

inline void expect_equal(const TopoNode& a, const TopoNode& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.node_id, b.node_id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.frontier, b.frontier);
}

inline void expect_equal(const TopoEdge& a, const TopoEdge& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.from, b.from);
  EXPECT_EQ(a.to, b.to);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.length_m, b.length_m);
}

inline void expect_equal(const Command& a, const Command& b) {
  EXPECT_EQ(a.command_id, b.command_id);
  EXPECT_EQ(a.target, b.target);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.target_point, b.target_point);
  EXPECT_EQ(a.explore_after, b.explore_after);
  EXPECT_EQ(a.frontier, b.frontier);
  EXPECT_EQ(a.node, b.node);
  EXPECT_EQ(a.issued_s, b.issued_s);
}

inline void expect_equal(const CommandAck& a, const CommandAck& b) {
  EXPECT_EQ(a.command_id, b.command_id);
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
}

}  // namespace sightline::api::testing
