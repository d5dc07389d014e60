#pragma once

// Hand-built mission states for the planning tests (TeamPlanner, Assigner):
// agents driving straight lines, frontiers with an observer.

#include <algorithm>
#include <cmath>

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

}  // namespace sightline::server::test
