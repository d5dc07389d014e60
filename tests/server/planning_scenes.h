#pragma once

// Hand-built mission states for the planning tests (TeamPlanner, Assigner):
// agents driving straight lines, frontiers with an observer.

#include <algorithm>
#include <cmath>
#include <memory>

#include "sightline/server/mission_state.h"
#include "sightline/server/team_planner.h"

namespace sightline::server::test {

using core::Vec3;

// Agent `agent`'s trajectory nodes every `step` metres from `a` to `b`
// (stamps continue the agent's clock, node ids its numbering).
inline void drive(MissionState& s, core::AgentId agent, const Vec3& a, const Vec3& b,
                  double step = 3.0) {
  std::uint32_t next_id = 0;
  double t = 0.0;
  for (const auto& [ref, n] : s.topo_nodes) {
    if (ref.agent != agent) continue;
    next_id = std::max(next_id, ref.node_id + 1);
    t = std::max(t, n.stamp_s + 1.0);
  }
  const double len = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::round(len / step)));
  for (int i = 0; i <= steps; ++i) {
    api::TopoNode n;
    n.agent = agent;
    n.node_id = next_id;
    n.kind = core::TopoNodeKind::kTrajectory;
    n.position = a + (b - a) * (static_cast<double>(i) / steps);
    n.stamp_s = t;
    n.pose = next_id + 1;
    s.topo_nodes[{agent, next_id}] = n;
    ++next_id;
    t += 1.0;
  }
  AgentState& st = s.agents[agent];
  st.id = agent;
  core::TrajectoryPose pose;
  pose.id = next_id;
  pose.time_s = t;
  pose.pose.translation() = b;
  st.latest_pose = pose;
}

inline void put_agent(MissionState& s, core::AgentId agent, const Vec3& at) {
  AgentState& st = s.agents[agent];
  st.id = agent;
  core::TrajectoryPose pose;
  pose.pose.translation() = at;
  st.latest_pose = pose;
}

inline core::FrontierKey frontier(MissionState& s, core::AgentId owner, std::uint64_t uid,
                                  const Vec3& observer, double reward, double updated_s = 0.0) {
  core::FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = 1;
  f.gaussian.mean = observer + Vec3(0.5, 0, 0);
  f.gaussian.covariance = core::Mat3::Identity() * 0.1;
  f.area_m2 = 1.0;
  f.observer = observer;
  f.reward = reward;
  f.updated_s = updated_s;
  s.frontiers[core::key_of(f)] = f;
  return core::key_of(f);
}

// No discount: utilities are reward / distance, easy to reason about.
inline TeamPlannerOptions plain() {
  TeamPlannerOptions o;
  o.discount.rho = 1.0;
  return o;
}

// A closed cube of half-size h around `at`, each face split into 24 x 24
// squares (a visible mesh's triangles are small; the index bins them by
// direction): the visible mesh of a viewpoint that saw h metres all round.
inline std::shared_ptr<const api::Viewpoint> cube_view(core::AgentId agent, std::uint64_t id,
                                                       const Vec3& at, double h) {
  auto v = std::make_shared<api::Viewpoint>();
  v->agent = agent;
  v->viewpoint_id = id;
  v->position = at;
  constexpr int n = 24;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      const auto first = static_cast<std::int32_t>(v->mesh.vertices.size());
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          Vec3 q;
          q[axis] = side;
          q[(axis + 1) % 3] = -1.0 + 2.0 * i / n;
          q[(axis + 2) % 3] = -1.0 + 2.0 * j / n;
          v->mesh.vertices.push_back(at + h * q);
        }
      }
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          const std::int32_t c = first + i * (n + 1) + j;
          v->mesh.triangles.push_back({c, c + n + 1, c + n + 2});
          v->mesh.triangles.push_back({c, c + n + 2, c + 1});
        }
      }
    }
  }
  return v;
}

}  // namespace sightline::server::test
