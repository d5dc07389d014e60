#pragma once

// Multi-agent reward discount (paper III-D, eq. 14): a frontier's reward is
// multiplied by d(rho, eta_d, r) for every point of L within eta_d of its
// observer, L holding a point every 5 s of every agent's trajectory, the goals
// that failed, and the other agents' current goals.

#include <cstdint>
#include <map>
#include <optional>
#include <unordered_map>
#include <vector>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

struct DiscountOptions {
  /// rho: the factor for a point of L at the observer itself (eq. 14).
  /// Range [0, 1].
  double rho = 0.2;
  /// eta_d, metres: points of L at or beyond this distance do not discount.
  /// Range (0, 1000].
  double radius_m = 6.0;
  /// Trajectory points are kept one per this many seconds (the paper's 5 s).
  /// Range (0, 3600].
  double trajectory_interval_s = 5.0;
  /// Whether the trajectory of a frontier's own agent discounts it. The paper
  /// shares trajectories so that "if a remote agent's trajectory passes
  /// through a frontier from the local agent, its reward is discounted, and
  /// likewise" for the local trajectory and remote frontiers (III-D), which
  /// reads as off; its "a position previously visited by the agent" reads as
  /// on. Measured on the building (one UGV, run seeds 1-4, 30 minutes): off,
  /// a robot no longer forgets a storey it passed on the stairs (run seed 2:
  /// 93.7 % against 51.3 %), but nothing damps its flipping between two rooms'
  /// doors across a corridor (run seed 1: 12.9 % against 70.0 %; 4 seeds'
  /// mean 42.1 % against 72.6 %). So on.
  bool owner_trajectory = true;
  /// Vertical distances count this many times over: r = |(dx, dy, w dz)|.
  /// Not the paper's (its eq. 14 takes the plain distance, w = 1). A robot's
  /// trajectory one storey below an observer did not explore where that
  /// observer stands (a slab lies between), yet with w = 1 every point within
  /// 4.8 m across, under 3.5 m storeys, discounts it: after a robot had
  /// driven the ground floor, eq. 14's product gave nearly every frontier
  /// of the storeys above a factor below 0.001 (docs/benchmarks.md,
  /// twentieth session). With w = 3 a point one storey (2.8 m or more) away counts for
  /// nothing, and along a stair the points a few metres behind still do.
  /// Range [1, 10].
  double vertical_weight = 3.0;
};

Status validate(const DiscountOptions& options);

/// d_{rho,eta}(r) = rho + (1 - rho) sin^2(pi r / (2 eta)) for r < eta, else 1.
/// Negative r counts as 0.
double discount_factor(double rho, double eta_m, double r_m);

/// Eq. 14's r between a point of L and an observer: |(dx, dy, w dz)| with
/// w = options.vertical_weight.
double discount_distance(const DiscountOptions& options, const Vec3& a, const Vec3& b);

/// Keeps one sample per interval: a time is kept when it is the first or at
/// least `interval_s` after the last kept one. Earlier times are not kept.
class TrajectorySampler {
 public:
  explicit TrajectorySampler(double interval_s = 5.0) : interval_s_(interval_s) {}
  /// True when `time_s` is to be kept (and then remembered as the last).
  bool offer(double time_s);
  std::optional<double> last_kept_s() const { return last_; }

 private:
  double interval_s_;
  std::optional<double> last_;
};

/// What a point of L stands for.
enum class DiscountPointKind : std::uint8_t {
  kTrajectory = 0,   ///< an agent's position, one per 5 s
  kFailedGoal = 1,   ///< a goal found unreachable
  kCurrentGoal = 2,  ///< an agent's current goal
};

/// The set L with a hash-grid index (cells of eta_d), so a query touches only
/// the points near the observer however long the mission. Points have handles
/// so that a pose correction can move them.
class DiscountSet {
 public:
  using Handle = std::uint64_t;

  /// Throws std::invalid_argument if `options` fail validate().
  explicit DiscountSet(const DiscountOptions& options = {});

  const DiscountOptions& options() const { return options_; }

  /// Offers a trajectory sample of `agent`; kept (and its handle returned)
  /// when the agent's sampler keeps `time_s` (one per trajectory_interval_s).
  std::optional<Handle> offer_trajectory(AgentId agent, double time_s, const Vec3& p);
  /// Adds a point unconditionally (a trajectory point already sampled by its
  /// agent, or a failed goal). A non-finite point is a bug
  /// (std::invalid_argument); offer_trajectory() drops them instead.
  Handle add(DiscountPointKind kind, AgentId agent, const Vec3& p);
  Handle add_failed_goal(AgentId agent, const Vec3& p) {
    return add(DiscountPointKind::kFailedGoal, agent, p);
  }
  /// Sets (or, with nullopt, clears) the current goal of `agent`.
  void set_current_goal(AgentId agent, const std::optional<Vec3>& goal);

  /// Moves a point (pose correction); false when the handle is unknown.
  bool move(Handle handle, const Vec3& p);
  bool remove(Handle handle);

  /// The product of eq. 14 at `observer`. The current goal of `self` (an agent
  /// is not discounted by its own goal) is left out when given, and so are the
  /// trajectory points of the frontier's `owner` unless
  /// DiscountOptions::owner_trajectory.
  double factor(const Vec3& observer, std::optional<AgentId> self = std::nullopt,
                std::optional<AgentId> owner = std::nullopt) const;
  /// The same over the points of one kind only.
  double factor_of(DiscountPointKind kind, const Vec3& observer,
                   std::optional<AgentId> self = std::nullopt,
                   std::optional<AgentId> owner = std::nullopt) const;
  /// r_f times factor().
  double discounted(double reward, const Vec3& observer, std::optional<AgentId> self = std::nullopt,
                    std::optional<AgentId> owner = std::nullopt) const {
    return reward * factor(observer, self, owner);
  }

  std::size_t size() const { return points_.size(); }
  std::size_t count(DiscountPointKind kind) const;

 private:
  double factor_where(const Vec3& observer, std::optional<AgentId> self,
                      std::optional<AgentId> owner, std::optional<DiscountPointKind> only) const;
  struct Point {
    DiscountPointKind kind;
    AgentId agent;
    Vec3 p;
    std::uint64_t cell;
  };
  std::uint64_t cell_of(const Vec3& p) const;
  void insert_into_cell(Handle h, std::uint64_t cell);
  void erase_from_cell(Handle h, std::uint64_t cell);

  DiscountOptions options_;
  Handle next_ = 1;
  std::map<Handle, Point> points_;
  std::unordered_map<std::uint64_t, std::vector<Handle>> cells_;
  std::map<AgentId, TrajectorySampler> samplers_;
  std::map<AgentId, Handle> current_goals_;
};

}  // namespace sightline::core
