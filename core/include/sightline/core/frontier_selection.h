#pragma once

// Frontier selection (paper IV): the UGV's reward per path distance (eq. 15,
// Algorithm 3) with exclusion of frontiers other agents hold, the failure
// penalty and the progress monitor; the UAV's size / distance reward with
// momentum and a blacklist (eq. 16); and the nearest- and largest-frontier
// baselines behind the same FrontierSelector interface, so a harness can
// swap them.
//
// Use: call select() whenever the frontiers change and track() at every
// control tick (core has no clock: times are the caller's mission seconds).
// track() reports kFailed when the closest distance reached to the goal has
// not improved by min_progress_m within window_s; the caller then adds the
// goal to its DiscountSet as a failed goal (eq. 14) and selects again.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string_view>
#include <vector>

#include "sightline/core/frontier_discount.h"
#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/topometric_map.h"

namespace sightline::core {

struct ProgressOptions {
  /// The closest distance reached to the goal must shrink by at least this,
  /// metres (the paper's 1 m) ... Range (0, 1000].
  double min_progress_m = 1.0;
  /// ... within every window of this many seconds (the paper's 15 s), else
  /// the goal has failed. Range (0, 3600].
  double window_s = 15.0;
  /// Beyond the paper: commitment. The goal being pursued is kept unless the
  /// best other choice scores at least this many times more; a frontier whose
  /// goal lies within keep_radius_m of the current goal counts as it (the
  /// tracker may have replaced it under a new uid). Without it the choice
  /// flipped, update after update, between a near frontier that came and
  /// went and a far one, and the robot went nowhere (office seed 3 stalled
  /// at 92.8 %). 1 disables it (the paper). Range [1, 100].
  double switch_ratio = 1.5;
  /// Metres. Range [0, 100].
  double keep_radius_m = 1.5;
  /// Beyond the paper: confirmation. While a goal is pursued, a frontier
  /// present for less than this many seconds does not take it over. Present
  /// means under its key or at its place (its mean within keep_radius_m of a
  /// frontier's mean) at every selection since; one that vanishes and comes
  /// back starts again. Without it
  /// a frontier that one viewpoint shows and the next resolves pulled the
  /// robot back and forth: on the building (run seed 1, the owner's
  /// trajectory not discounting) it drove to and fro over 2 m from 60 s to
  /// the end, 1,215 goals in 30 minutes, a door frontier seen at every
  /// fourth update. 0 disables it. Range [0, 600].
  double confirm_s = 1.0;
  /// Beyond the paper: hold. When no frontier at the pursued goal's place
  /// (keep_radius_m) offers a goal, the goal is left, and the place is
  /// remembered for window_s. A goal chosen at a place so remembered (it came
  /// back) is held through its place offering nothing for up to this many
  /// seconds since it last did, so it is not left at every other update.
  /// The progress window still runs. Without it the robot on the building
  /// (run seed 1, the owner's trajectory not discounting) alternated between
  /// two goals at every update for minutes, one of them a frontier whose
  /// observer came and went. 0 disables it. Range [0, 600].
  double hold_s = 3.0;
};

Status validate(const ProgressOptions& options);

enum class GoalProgress : std::uint8_t {
  kNoGoal = 0,
  kProgressing = 1,
  kFailed = 2,     ///< no progress within the window (or reported by the caller)
  kCompleted = 3,  ///< UAV: within chi_blacklist of the frontier's centre
};

const char* to_string(GoalProgress progress);

/// The 1 m / 15 s test: fails once window_s has passed since the closest
/// distance last improved by min_progress_m (or since the start). Times are
/// non-decreasing; an earlier time counts as no time passing.
class ProgressMonitor {
 public:
  explicit ProgressMonitor(const ProgressOptions& options = {});
  void start(double time_s, double distance_m);
  void stop() { active_ = false; }
  bool active() const { return active_; }
  /// kProgressing, or kFailed once failed (until the next start()); kNoGoal
  /// when not started.
  GoalProgress update(double time_s, double distance_m);
  /// Closest distance reached so far, metres.
  double best_distance_m() const { return best_m_; }

 private:
  ProgressOptions options_;
  bool active_ = false;
  bool failed_ = false;
  double last_time_s_ = 0.0;
  double reference_time_s_ = 0.0;
  double reference_m_ = 0.0;
  double best_m_ = 0.0;
};

/// Path distance, metres, from the agent to `goal` (the observer o_f, or the
/// frontier's mean) of `frontier`, e.g. A* on the topometric map; nullopt when
/// unreachable. An empty function means straight-line distance.
using PathDistanceFn =
    std::function<std::optional<double>(const FrontierSummary& frontier, const Vec3& goal)>;

/// A teammate's position or current goal, with the deciding agent's route
/// distance to it (the measure of SelectionContext::path_distance).
struct TeammateMark {
  Vec3 position = Vec3::Zero();
  double distance_m = 0.0;
};

/// What a selector sees at one decision.
struct SelectionContext {
  double time_s = 0.0;
  Vec3 agent = Vec3::Zero();
  /// The deciding agent (its own current goal in L does not discount).
  std::optional<AgentId> self;
  std::span<const FrontierSummary> frontiers;
  /// M: frontiers currently selected by other agents.
  std::span<const FrontierKey> taken;
  /// L (eq. 14); null means no discount.
  const DiscountSet* discount = nullptr;
  PathDistanceFn path_distance;
  /// Teammates' positions and current goals (UgvSelectionOptions::ahead_rho).
  std::span<const TeammateMark> teammates;
};

struct Selection {
  std::optional<FrontierKey> frontier;
  std::uint32_t version = 0;  ///< of the frontier when selected
  Vec3 goal = Vec3::Zero();   ///< where to go: o_f (UGV) or the mean (UAV)
  double utility = 0.0;       ///< the selector's score of the choice
  double distance_m = 0.0;    ///< path (UGV) or straight-line distance to the goal
  bool has_goal() const { return frontier.has_value(); }
};

/// What track() found.
struct GoalUpdate {
  GoalProgress progress = GoalProgress::kNoGoal;
  /// The goal tracked; on kFailed / kCompleted the one just dropped.
  std::optional<FrontierKey> frontier;
  Vec3 goal = Vec3::Zero();
};

/// Common to every selector: the current goal, the progress monitor, and the
/// failures (a frontier failed at a version stays failed until its owner
/// updates it).
class FrontierSelector {
 public:
  virtual ~FrontierSelector() = default;
  virtual std::string_view name() const = 0;

  /// Chooses the goal among ctx.frontiers and makes it current. A current goal
  /// whose frontier is gone from ctx.frontiers is dropped first. The progress
  /// monitor restarts when the frontier changes or its goal moves by more than
  /// min_progress_m (an update moved the observer).
  Selection select(const SelectionContext& ctx);
  /// The progress check; `goal_distance_m` (e.g. the path distance) defaults
  /// to the straight-line distance from `agent` to the goal.
  GoalUpdate track(double time_s, const Vec3& agent,
                   std::optional<double> goal_distance_m = std::nullopt);
  /// The caller found the current goal unreachable (e.g. no local path).
  GoalUpdate fail_current();
  const Selection& current() const { return current_; }
  /// True when `frontier` failed at its present version.
  bool failed_since_update(const FrontierSummary& frontier) const;
  std::size_t failure_count() const { return failed_.size(); }
  /// True when `goal` lies within `radius_m` of the goal of a frontier that
  /// failed (at any version): the place, not the frontier, is what failed
  /// when several frontiers share an observer.
  bool near_failed_goal(const Vec3& goal, double radius_m) const;
  /// Gives every failed frontier, and every failed goal's place, another
  /// chance (e.g. when nothing else is left and the agent's map has changed
  /// since).
  void forget_failures() {
    failed_.clear();
    failed_goals_.clear();
  }

 protected:
  explicit FrontierSelector(const ProgressOptions& progress);
  virtual Selection choose(const SelectionContext& ctx) = 0;
  virtual void on_failed(const FrontierKey& /*frontier*/) {}
  /// UAV: true when the goal is reached and complete.
  virtual bool completed(const Vec3& /*agent*/) const { return false; }
  virtual void on_completed(const FrontierKey& /*frontier*/) {}
  /// Whether ProgressOptions' commitment applies (it needs utilities that
  /// are positive and scale with worth; the UAV has eq. 16's momentum).
  virtual bool commits() const { return true; }
  static bool is_taken(const SelectionContext& ctx, const FrontierKey& key);
  /// Path distance from ctx (straight line when it has none).
  static std::optional<double> distance(const SelectionContext& ctx, const FrontierSummary& f,
                                        const Vec3& goal);

 private:
  // Places frontiers have stood at since the selection before, and since
  // when (ProgressOptions::confirm_s).
  struct Site {
    Vec3 position;
    double since_s;
  };
  void refresh_sites(const SelectionContext& ctx);
  bool confirmed(const FrontierKey& key, double time_s) const;

  ProgressOptions progress_options_;
  ProgressMonitor monitor_;
  Selection current_;
  std::vector<Site> sites_;
  // Goals left because their place offered nothing, and when (pruned after
  // window_s); whether the current goal's place is one of them; when it last
  // offered a goal (ProgressOptions::hold_s).
  std::vector<Site> vanished_;
  bool goal_flickers_ = false;
  double goal_seen_s_ = 0.0;
  std::map<FrontierKey, double> frontier_since_s_;  // of ctx.frontiers, refreshed by select()
  std::map<FrontierKey, std::uint32_t> failed_;     // version at failure
  std::vector<Vec3> failed_goals_;                  // goals of the failures since forgotten
};

struct UgvSelectionOptions {
  /// rho_fail: subtracted from the discounted reward (m^3, the unit of eq. 12)
  /// of a frontier that failed and was not updated since (Algorithm 3); a
  /// frontier left with no positive reward is not selected. The paper gives
  /// no value. 20 m^3 is about the reward of a small doorway (0.8 m: 19 m^3
  /// from its best observer in the test room); with the failed goal also in L
  /// (x rho = 0.2 at its observer) a failed frontier stays a candidate only
  /// when r_f > 100 m^3, a 2.4 m opening (138 m^3) but not a 1 m door
  /// (75 m^3). Range [0, 1e9].
  double failure_penalty = 20.0;
  /// Path distances below this count as this in eq. 15, metres, so a frontier
  /// whose observer the agent stands on does not win by division by ~0.
  /// Range (0, 100].
  double min_distance_m = 1.0;
  /// Teammates on the way (beyond the paper). A frontier whose route passes a
  /// teammate's position or current goal X, with the detour
  /// e = D(a, X) + |X - o_f| - d(o_f, a) below `ahead_slack_m`, has its reward
  /// scaled by d_{ahead_rho, ahead_slack_m}(e) (eq. 14's kernel over the
  /// detour): the teammate sees it first. Eq. 14 discounts other agents'
  /// current goals only within eta_d of them, so a robot behind another in a
  /// drift chose the frontiers just behind the leader's goal (mine, four
  /// UGVs, run seed 1: three robots down one drift from 125 s to 185 s).
  /// Range [0, 1].
  double ahead_rho = 0.2;
  /// Metres of detour below which a teammate counts as on the way; 0 turns
  /// the discount off. Range [0, 1000].
  double ahead_slack_m = 6.0;
  ProgressOptions progress;
};

Status validate(const UgvSelectionOptions& options);

/// Eq. 15 / Algorithm 3: f* = argmax (discounted r_f - penalty) / d(o_f, a)
/// over frontiers with an observer, not in M, reachable.
class UgvSelector : public FrontierSelector {
 public:
  /// Throws std::invalid_argument if `options` fail validate().
  explicit UgvSelector(const UgvSelectionOptions& options = {});
  std::string_view name() const override { return "paper-ugv"; }
  /// The reward after discount and penalty (before dividing by distance).
  double effective_reward(const SelectionContext& ctx, const FrontierSummary& f) const;
  /// The factor for teammates on the way to `goal`, `distance_m` from the
  /// agent (ahead_rho); 1 with no teammate on the way.
  double ahead_factor(const SelectionContext& ctx, const Vec3& goal, double distance_m) const;

 protected:
  Selection choose(const SelectionContext& ctx) override;

 private:
  UgvSelectionOptions options_;
};

struct UavSelectionOptions {
  /// chi_size, metres: cap on the frontier's size term (eq. 16). Range (0, 1000].
  double max_size_m = 5.0;
  /// chi_blacklist, metres: floor of the weighted distance in eq. 16, and the
  /// distance to the centre at which a frontier is complete. Range (0, 1000].
  double blacklist_radius_m = 3.0;
  /// Frontiers smaller than this are not considered, m^2 (the paper's 1.7,
  /// which it labels chi_size). Range [0, 1e6].
  double min_area_m2 = 1.7;
  /// s_f for the frontier selected at the previous iteration. Range [1, 1000].
  double same_frontier_factor = 4.0;
  /// w, raised to v . v' (momentum). Range [1, 1000].
  double direction_weight = 2.0;
  /// Weight of the z component in d_w. Range [0, 100].
  double z_weight = 2.0;
  ProgressOptions progress;
};

Status validate(const UavSelectionOptions& options);

/// Eq. 16: r = p_f min{2 sqrt(5 lambda_2), sqrt(A), chi_size}^2 /
/// max{chi_blacklist, d_w(mean, a)}, p_f = s_f w^(v . v'). The goal is the
/// frontier's mean. v' is the direction to the current goal when it was first
/// selected and applies to every candidate (the momentum of travel); without a
/// current goal p_f = 1. Independent of other agents: M, L and the path
/// distance are not used. Frontiers that fail the progress test or are
/// completed are blacklisted for good.
class UavSelector : public FrontierSelector {
 public:
  explicit UavSelector(const UavSelectionOptions& options = {});
  std::string_view name() const override { return "paper-uav"; }
  /// Eq. 16 for `f` given the current state (previous goal and v').
  double reward(const Vec3& agent, const FrontierSummary& f) const;
  bool blacklisted(const FrontierKey& key) const { return blacklist_.count(key) > 0; }
  std::size_t blacklist_size() const { return blacklist_.size(); }

 protected:
  Selection choose(const SelectionContext& ctx) override;
  void on_failed(const FrontierKey& frontier) override { blacklist_.insert(frontier); }
  bool commits() const override { return false; }  // eq. 16 has momentum
  bool completed(const Vec3& agent) const override;
  void on_completed(const FrontierKey& frontier) override { blacklist_.insert(frontier); }

 private:
  UavSelectionOptions options_;
  std::optional<Vec3> first_direction_;  // v'
  std::set<FrontierKey> blacklist_;
};

struct BaselineSelectionOptions {
  /// Go to the observer o_f (frontiers without one are skipped), as the UGV
  /// does; false goes to the frontier's mean.
  bool goal_is_observer = true;
  /// A frontier whose goal lies within this many metres of a goal that
  /// failed is skipped (until the failures are forgotten), as a goal
  /// blacklist does in common frontier explorers. Without it a robot that
  /// started against a wall in the mine chose one unreachable observer that
  /// all the first frontiers shared, under each uid in turn, for the whole
  /// run (2.2 % explored in 30 minutes). The paper's selector has eq. 14's
  /// failed goals in L instead. 0 skips only the failed frontier itself.
  /// Range [0, 100].
  double failed_goal_radius_m = 1.0;
  ProgressOptions progress;
};

Status validate(const BaselineSelectionOptions& options);

/// Baseline: the frontier with the shortest path distance to its goal. Like
/// the paper's selector it skips M and unreachable frontiers; failed frontiers
/// are skipped until updated, and frontiers whose goal is a failed goal's
/// place (BaselineSelectionOptions::failed_goal_radius_m). No discount.
class NearestSelector : public FrontierSelector {
 public:
  explicit NearestSelector(const BaselineSelectionOptions& options = {});
  std::string_view name() const override { return "nearest"; }

 protected:
  Selection choose(const SelectionContext& ctx) override;

 private:
  BaselineSelectionOptions options_;
};

/// Baseline: the frontier with the largest area (ties: the nearer), with the
/// same exclusions as NearestSelector.
class LargestSelector : public FrontierSelector {
 public:
  explicit LargestSelector(const BaselineSelectionOptions& options = {});
  std::string_view name() const override { return "largest"; }

 protected:
  Selection choose(const SelectionContext& ctx) override;

 private:
  BaselineSelectionOptions options_;
};

/// "paper-ugv", "paper-uav", "nearest" or "largest" with default options;
/// an unknown name is an error naming it.
Result<std::unique_ptr<FrontierSelector>> make_selector(std::string_view name);

}  // namespace sightline::core
