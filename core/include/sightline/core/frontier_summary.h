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

/// An onboard process's boot number: how many times it started before, as
/// the robot's own state directory counts them. Every id an agent makes
/// (frontier uids, viewpoint ids, pose ids; topometric node ids on the wire)
/// carries it in its top bits, so the ids of a restarted process never
/// repeat those of an earlier boot and the base station tells the boots
/// apart (docs/api.md, "Identity across restarts").
using Boot = std::uint32_t;
/// Boots run from 0 to kMaxBoot.
inline constexpr Boot kMaxBoot = 4095;
/// 64-bit ids: the boot above bit 40 (2^40 ids per boot).
inline constexpr int kBootShift64 = 40;
/// 32-bit ids (topometric nodes): the boot above bit 20 (2^20 per boot).
inline constexpr int kBootShift32 = 20;
/// The first 64-bit id of boot `b` (ids of that boot are id_base + n, n >= 0).
constexpr std::uint64_t boot_id_base(Boot b) { return std::uint64_t{b} << kBootShift64; }
/// The boot a 64-bit id was made in.
constexpr Boot boot_of_id(std::uint64_t id) { return static_cast<Boot>(id >> kBootShift64); }
/// The boot a 32-bit id was made in.
constexpr Boot boot_of_id32(std::uint32_t id) { return id >> kBootShift32; }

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
