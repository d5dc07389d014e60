#pragma once

// What agents share about a frontier (paper III-D) and what the base station
// stores: its Gaussian summary, reward and best observer, not its mesh.

#include <cstdint>
#include <optional>

#include "sightline/core/geometry.h"

namespace sightline::core {

/// Identifies an agent of the team.
using AgentId = std::uint32_t;

/// Identifies a pose of an agent's trajectory (frontiers and viewpoints are
/// anchored to one, paper III-B).
using PoseId = std::uint64_t;

struct FrontierSummary {
  AgentId owner = 0;
  /// Unique within the owner; stable across updates while the frontier lives.
  std::uint64_t uid = 0;
  /// Increases each time the owner changes the frontier.
  std::uint32_t version = 0;
  /// World frame, metres, as of the owner's latest pose estimates.
  Gaussian3 gaussian;
  double area_m2 = 0.0;
  /// Best observer position o_f and its reward r_f (eq. 13); no observer when
  /// none was found (e.g. not reachable).
  std::optional<Vec3> observer;
  double reward = 0.0;
  /// Beyond the paper: where eq. 14's discount is evaluated when not at the
  /// observer (a UGV sets the frontier's mean for a frontier on another storey
  /// whose observer is up or down a stair: the trajectory at the stair's foot
  /// saw nothing of the storey above). Goals that failed at the observer still
  /// discount it there. Local to the agent: not on the wire.
  std::optional<Vec3> discount_at;
  /// The trajectory pose the frontier's geometry is stored relative to.
  PoseId anchor = 0;
  /// Time of the last update that changed it, seconds (mission clock).
  double updated_s = 0.0;
};

}  // namespace sightline::core
