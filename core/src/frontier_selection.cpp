#include "sightline/core/frontier_selection.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace sightline::core {
namespace {

// The nearest selector's utility is 1 / distance, the distance at least this.
constexpr double kMinUtilityDistanceM = 0.1;

Error range_error(const char* field, const char* range, double value) {
  return make_error(ErrorCode::kInvalidArgument,
                    std::string(field) + " must be in " + range + ", got " + std::to_string(value));
}

Status prefixed(const Status& s, const char* prefix) {
  if (s.ok()) return s;
  return make_error(s.error().code, std::string(prefix) + s.error().message);
}

template <typename Options>
void check(const Options& o) {
  if (Status s = validate(o); !s.ok()) throw std::invalid_argument(s.error().message);
}

// True when candidate (score, key) beats the best so far: higher score, ties
// to the lower key, so the choice does not depend on input order.
bool better(double score, const FrontierKey& key, const Selection& best) {
  if (!best.frontier) return true;
  if (score != best.utility) return score > best.utility;
  return key < *best.frontier;
}

}  // namespace

Status validate(const ProgressOptions& o) {
  if (!(o.min_progress_m > 0.0 && o.min_progress_m <= 1000.0)) {
    return range_error("min_progress_m", "(0, 1000]", o.min_progress_m);
  }
  if (!(o.window_s > 0.0 && o.window_s <= 3600.0)) {
    return range_error("window_s", "(0, 3600]", o.window_s);
  }
  if (!(o.switch_ratio >= 1.0 && o.switch_ratio <= 100.0)) {
    return range_error("switch_ratio", "[1, 100]", o.switch_ratio);
  }
  if (!(o.keep_radius_m >= 0.0 && o.keep_radius_m <= 100.0)) {
    return range_error("keep_radius_m", "[0, 100]", o.keep_radius_m);
  }
  if (!(o.confirm_s >= 0.0 && o.confirm_s <= 600.0)) {
    return range_error("confirm_s", "[0, 600]", o.confirm_s);
  }
  if (!(o.hold_s >= 0.0 && o.hold_s <= 600.0)) {
    return range_error("hold_s", "[0, 600]", o.hold_s);
  }
  return Ok{};
}

Status validate(const UgvSelectionOptions& o) {
  if (!(o.failure_penalty >= 0.0 && o.failure_penalty <= 1e9)) {
    return range_error("failure_penalty", "[0, 1e9]", o.failure_penalty);
  }
  if (!(o.min_distance_m > 0.0 && o.min_distance_m <= 100.0)) {
    return range_error("min_distance_m", "(0, 100]", o.min_distance_m);
  }
  if (!(o.ahead_rho >= 0.0 && o.ahead_rho <= 1.0)) {
    return range_error("ahead_rho", "[0, 1]", o.ahead_rho);
  }
  if (!(o.ahead_slack_m >= 0.0 && o.ahead_slack_m <= 1000.0)) {
    return range_error("ahead_slack_m", "[0, 1000]", o.ahead_slack_m);
  }
  return prefixed(validate(o.progress), "progress.");
}

Status validate(const UavSelectionOptions& o) {
  if (!(o.max_size_m > 0.0 && o.max_size_m <= 1000.0)) {
    return range_error("max_size_m", "(0, 1000]", o.max_size_m);
  }
  if (!(o.blacklist_radius_m > 0.0 && o.blacklist_radius_m <= 1000.0)) {
    return range_error("blacklist_radius_m", "(0, 1000]", o.blacklist_radius_m);
  }
  if (!(o.min_area_m2 >= 0.0 && o.min_area_m2 <= 1e6)) {
    return range_error("min_area_m2", "[0, 1e6]", o.min_area_m2);
  }
  if (!(o.same_frontier_factor >= 1.0 && o.same_frontier_factor <= 1000.0)) {
    return range_error("same_frontier_factor", "[1, 1000]", o.same_frontier_factor);
  }
  if (!(o.direction_weight >= 1.0 && o.direction_weight <= 1000.0)) {
    return range_error("direction_weight", "[1, 1000]", o.direction_weight);
  }
  if (!(o.z_weight >= 0.0 && o.z_weight <= 100.0)) {
    return range_error("z_weight", "[0, 100]", o.z_weight);
  }
  return prefixed(validate(o.progress), "progress.");
}

Status validate(const BaselineSelectionOptions& o) {
  if (!(o.failed_goal_radius_m >= 0.0 && o.failed_goal_radius_m <= 100.0)) {
    return range_error("failed_goal_radius_m", "[0, 100]", o.failed_goal_radius_m);
  }
  return prefixed(validate(o.progress), "progress.");
}

const char* to_string(GoalProgress p) {
  switch (p) {
    case GoalProgress::kNoGoal:
      return "no_goal";
    case GoalProgress::kProgressing:
      return "progressing";
    case GoalProgress::kFailed:
      return "failed";
    case GoalProgress::kCompleted:
      return "completed";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------

ProgressMonitor::ProgressMonitor(const ProgressOptions& options) : options_(options) {
  check(options_);
}

void ProgressMonitor::start(double time_s, double distance_m) {
  active_ = true;
  failed_ = false;
  last_time_s_ = time_s;
  reference_time_s_ = time_s;
  reference_m_ = distance_m;
  best_m_ = distance_m;
}

GoalProgress ProgressMonitor::update(double time_s, double distance_m) {
  if (!active_) return GoalProgress::kNoGoal;
  if (failed_) return GoalProgress::kFailed;
  const double t = std::max(time_s, last_time_s_);
  last_time_s_ = t;
  if (std::isfinite(distance_m)) best_m_ = std::min(best_m_, distance_m);
  if (best_m_ <= reference_m_ - options_.min_progress_m) {
    reference_m_ = best_m_;
    reference_time_s_ = t;
  } else if (t - reference_time_s_ >= options_.window_s) {
    failed_ = true;
    return GoalProgress::kFailed;
  }
  return GoalProgress::kProgressing;
}

// ---------------------------------------------------------------------------

FrontierSelector::FrontierSelector(const ProgressOptions& progress)
    : progress_options_(progress), monitor_(progress) {}

bool FrontierSelector::is_taken(const SelectionContext& ctx, const FrontierKey& key) {
  return std::find(ctx.taken.begin(), ctx.taken.end(), key) != ctx.taken.end();
}

std::optional<double> FrontierSelector::distance(const SelectionContext& ctx,
                                                 const FrontierSummary& f, const Vec3& goal) {
  if (!ctx.path_distance) return (goal - ctx.agent).norm();
  const std::optional<double> d = ctx.path_distance(f, goal);
  if (!d || !std::isfinite(*d) || *d < 0.0) return std::nullopt;
  return d;
}

bool FrontierSelector::near_failed_goal(const Vec3& goal, double radius_m) const {
  if (!(radius_m > 0.0)) return false;
  return std::any_of(failed_goals_.begin(), failed_goals_.end(),
                     [&](const Vec3& g) { return (g - goal).norm() <= radius_m; });
}

bool FrontierSelector::failed_since_update(const FrontierSummary& f) const {
  const auto it = failed_.find(key_of(f));
  return it != failed_.end() && it->second == f.version;
}

namespace {

// Where a frontier stands for confirmation: its mean. (Not its observer:
// observers sit on the 0.8 m traversability graph and are shared, so some
// frontier nearly always has one near any other's.)
Vec3 site_of(const FrontierSummary& f) { return f.gaussian.mean; }

std::uint64_t site_cell(const Vec3& p, double size) {
  const auto c = [size](double v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / size)) & 0x1FFFFF);
  };
  return (c(p.x()) << 42) | (c(p.y()) << 21) | c(p.z());
}

}  // namespace

void FrontierSelector::refresh_sites(const SelectionContext& ctx) {
  const double r = progress_options_.keep_radius_m;
  const double cell = std::max(r, 0.5);
  // The sites of the selection before, on a grid of cells at least r wide,
  // so a lookup touches the 27 cells round a point however many there are.
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  for (std::size_t i = 0; i < sites_.size(); ++i) {
    if (is_finite(sites_[i].position)) grid[site_cell(sites_[i].position, cell)].push_back(i);
  }
  const std::map<FrontierKey, double> before = std::move(frontier_since_s_);
  frontier_since_s_.clear();
  std::vector<Site> next;
  next.reserve(ctx.frontiers.size());
  for (const FrontierSummary& f : ctx.frontiers) {
    const Vec3 p = site_of(f);
    double since = ctx.time_s;
    if (const auto it = before.find(key_of(f)); it != before.end()) {
      since = std::min(since, it->second);
    }
    if (is_finite(p)) {
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            const Vec3 q = p + cell * Vec3(dx, dy, dz);
            const auto it = grid.find(site_cell(q, cell));
            if (it == grid.end()) continue;
            for (const std::size_t i : it->second) {
              if ((sites_[i].position - p).norm() <= r) since = std::min(since, sites_[i].since_s);
            }
          }
        }
      }
    }
    next.push_back(Site{p, since});
    auto [it, inserted] = frontier_since_s_.emplace(key_of(f), since);
    if (!inserted) it->second = std::min(it->second, since);
  }
  sites_ = std::move(next);
}

bool FrontierSelector::confirmed(const FrontierKey& key, double time_s) const {
  const auto it = frontier_since_s_.find(key);
  return it == frontier_since_s_.end() || time_s - it->second >= progress_options_.confirm_s;
}

Selection FrontierSelector::select(const SelectionContext& ctx) {
  // Failures clear when the owner updates the frontier.
  for (const FrontierSummary& f : ctx.frontiers) {
    const auto it = failed_.find(key_of(f));
    if (it != failed_.end() && it->second != f.version) failed_.erase(it);
  }
  // The goal being pursued, even if its frontier is gone under that uid.
  const std::optional<Vec3> pursued =
      current_.frontier ? std::optional<Vec3>(current_.goal) : std::nullopt;
  const Selection held = current_;
  if (current_.frontier) {
    const bool present =
        std::any_of(ctx.frontiers.begin(), ctx.frontiers.end(),
                    [&](const FrontierSummary& f) { return key_of(f) == *current_.frontier; });
    if (!present) current_ = Selection{};
  }
  refresh_sites(ctx);
  Selection next = choose(ctx);
  const double keep = progress_options_.keep_radius_m;
  // By observer or by mean: a selector's goal is one or the other.
  const auto at_pursued = [&](const FrontierSummary& f) {
    return (f.observer && (*f.observer - *pursued).norm() <= keep) ||
           (f.gaussian.mean - *pursued).norm() <= keep;
  };
  if (next.frontier && pursued && commits() && progress_options_.confirm_s > 0.0 &&
      (next.goal - *pursued).norm() > keep && !confirmed(*next.frontier, ctx.time_s)) {
    // Confirmation: a frontier just seen does not take over the pursued
    // goal; the choice among those that have stood long enough (and those at
    // the pursued goal) does, when there is one.
    std::vector<FrontierSummary> settled;
    for (const FrontierSummary& f : ctx.frontiers) {
      if (confirmed(key_of(f), ctx.time_s) || at_pursued(f)) settled.push_back(f);
    }
    SelectionContext among = ctx;
    among.frontiers = settled;
    if (Selection alt = choose(among); alt.frontier) next = alt;
  }
  // The frontiers at the pursued goal scored on their own: whether the place
  // still offers a goal, and (commitment) whether that is worth keeping.
  Selection cont;
  if (pursued && commits()) {
    std::vector<FrontierSummary> here;
    for (const FrontierSummary& f : ctx.frontiers) {
      if (at_pursued(f)) here.push_back(f);
    }
    if (!here.empty()) {
      SelectionContext at = ctx;
      at.frontiers = here;
      cont = choose(at);
    }
    if (!(cont.frontier && cont.utility > 0.0)) cont = Selection{};
  }
  bool holding = false;
  if (pursued && commits() && !cont.frontier) {
    // The pursued goal's place offers nothing now. A place that did so
    // before and came back is held for hold_s since last seen (a frontier
    // whose observer comes and goes at alternate updates); otherwise it is
    // left, and remembered.
    if (goal_flickers_ && progress_options_.hold_s > 0.0 &&
        ctx.time_s - goal_seen_s_ < progress_options_.hold_s) {
      next = held;
      holding = true;
    } else {
      vanished_.push_back(Site{*pursued, ctx.time_s});
    }
  } else if (next.frontier && cont.frontier && progress_options_.switch_ratio > 1.0 &&
             next.utility > 0.0 && (next.goal - *pursued).norm() > keep &&
             cont.utility * progress_options_.switch_ratio >= next.utility) {
    // Commitment.
    next = cont;
  }
  if (next.frontier && !holding) {
    if (!pursued || (next.goal - *pursued).norm() > keep) {
      // A new place: does it flicker (left when it vanished, and back)?
      std::erase_if(vanished_, [&](const Site& v) {
        return ctx.time_s - v.since_s > progress_options_.window_s;
      });
      goal_flickers_ = std::any_of(vanished_.begin(), vanished_.end(), [&](const Site& v) {
        return (v.position - next.goal).norm() <= keep;
      });
    }
    goal_seen_s_ = ctx.time_s;
  }
  if (!next.frontier) {
    monitor_.stop();
  } else {
    // A new goal restarts the monitor: one more than min_progress_m and
    // keep_radius_m from the pursued goal. A frontier at the same place,
    // even under a new uid, is not new (the robot must still get nearer it
    // in time), nor is flipping between goals that close. Without
    // commitment (keep_radius_m 0) another frontier is new, as in the paper.
    const double moved = pursued ? (next.goal - *pursued).norm() : 0.0;
    const bool other =
        !current_.frontier || *current_.frontier != *next.frontier;  // (reset when absent)
    if (!pursued || !monitor_.active() ||
        moved > std::max(progress_options_.min_progress_m, keep) || (keep <= 0.0 && other)) {
      monitor_.start(ctx.time_s, next.distance_m);
    }
  }
  current_ = next;
  return current_;
}

GoalUpdate FrontierSelector::track(double time_s, const Vec3& agent,
                                   std::optional<double> goal_distance_m) {
  GoalUpdate u;
  if (!current_.frontier) return u;
  u.frontier = current_.frontier;
  u.goal = current_.goal;
  if (completed(agent)) {
    on_completed(*current_.frontier);
    current_ = Selection{};
    monitor_.stop();
    u.progress = GoalProgress::kCompleted;
    return u;
  }
  const double d = goal_distance_m.value_or((current_.goal - agent).norm());
  u.progress = monitor_.update(time_s, d);
  if (u.progress == GoalProgress::kFailed) return fail_current();
  return u;
}

GoalUpdate FrontierSelector::fail_current() {
  GoalUpdate u;
  if (!current_.frontier) return u;
  u.progress = GoalProgress::kFailed;
  u.frontier = current_.frontier;
  u.goal = current_.goal;
  failed_[*current_.frontier] = current_.version;
  failed_goals_.push_back(current_.goal);
  on_failed(*current_.frontier);
  current_ = Selection{};
  monitor_.stop();
  return u;
}

// ---------------------------------------------------------------------------

UgvSelector::UgvSelector(const UgvSelectionOptions& options)
    : FrontierSelector(options.progress), options_(options) {
  check(options_);
}

double UgvSelector::effective_reward(const SelectionContext& ctx, const FrontierSummary& f) const {
  if (!f.observer) return 0.0;
  double r = f.reward;
  if (ctx.discount) {
    if (f.discount_at && is_finite(*f.discount_at)) {
      // Discounted where the summary says; a goal that failed at its
      // observer still counts there (else a failed climb is chosen again
      // and again).
      r *= ctx.discount->factor(*f.discount_at, ctx.self, f.owner) *
           ctx.discount->factor_of(DiscountPointKind::kFailedGoal, *f.observer, ctx.self);
    } else {
      r = ctx.discount->discounted(r, *f.observer, ctx.self, f.owner);
    }
  }
  if (failed_since_update(f)) r -= options_.failure_penalty;
  return r;
}

double UgvSelector::ahead_factor(const SelectionContext& ctx, const Vec3& goal,
                                 double distance_m) const {
  if (!(options_.ahead_slack_m > 0.0)) return 1.0;
  double product = 1.0;
  for (const TeammateMark& m : ctx.teammates) {
    if (!is_finite(m.position) || !(m.distance_m < distance_m)) continue;
    const double detour = m.distance_m + (m.position - goal).norm() - distance_m;
    product *= discount_factor(options_.ahead_rho, options_.ahead_slack_m, detour);
  }
  return product;
}

Selection UgvSelector::choose(const SelectionContext& ctx) {
  Selection best;
  for (const FrontierSummary& f : ctx.frontiers) {
    const FrontierKey key = key_of(f);
    if (!f.observer || !is_finite(*f.observer) || is_taken(ctx, key)) continue;
    double r = effective_reward(ctx, f);
    if (!(r > 0.0)) continue;
    const std::optional<double> d = distance(ctx, f, *f.observer);
    if (!d) continue;
    r *= ahead_factor(ctx, *f.observer, *d);
    const double u = r / std::max(*d, options_.min_distance_m);
    if (better(u, key, best)) {
      best.frontier = key;
      best.version = f.version;
      best.goal = *f.observer;
      best.utility = u;
      best.distance_m = *d;
    }
  }
  return best;
}

// ---------------------------------------------------------------------------

UavSelector::UavSelector(const UavSelectionOptions& options)
    : FrontierSelector(options.progress), options_(options) {
  check(options_);
}

double UavSelector::reward(const Vec3& agent, const FrontierSummary& f) const {
  const Vec3& mean = f.gaussian.mean;
  Eigen::SelfAdjointEigenSolver<Mat3> eig(f.gaussian.covariance, Eigen::EigenvaluesOnly);
  const double lambda2 = std::max(0.0, eig.eigenvalues()[1]);  // ascending: the middle one
  const double size = std::min(
      {2.0 * std::sqrt(5.0 * lambda2), std::sqrt(std::max(0.0, f.area_m2)), options_.max_size_m});
  const Vec3 diff = mean - agent;
  const double dw = std::sqrt(diff.x() * diff.x() + diff.y() * diff.y() +
                              options_.z_weight * options_.z_weight * diff.z() * diff.z());
  const double s = (current().frontier && *current().frontier == key_of(f))
                       ? options_.same_frontier_factor
                       : 1.0;
  const double norm = diff.norm();
  const double alignment = (first_direction_ && norm > 1e-9)
                               ? std::clamp(diff.dot(*first_direction_) / norm, -1.0, 1.0)
                               : 0.0;
  const double p = s * std::pow(options_.direction_weight, alignment);
  return p * size * size / std::max(options_.blacklist_radius_m, dw);
}

bool UavSelector::completed(const Vec3& agent) const {
  return (current().goal - agent).norm() <= options_.blacklist_radius_m;
}

Selection UavSelector::choose(const SelectionContext& ctx) {
  // The goal reached before this decision is complete.
  if (current().frontier && completed(ctx.agent)) blacklist_.insert(*current().frontier);
  Selection best;
  for (const FrontierSummary& f : ctx.frontiers) {
    const FrontierKey key = key_of(f);
    if (f.area_m2 < options_.min_area_m2 || blacklist_.count(key)) continue;
    if (!is_finite(f.gaussian.mean)) continue;
    const double r = reward(ctx.agent, f);
    if (better(r, key, best)) {
      best.frontier = key;
      best.version = f.version;
      best.goal = f.gaussian.mean;
      best.utility = r;
      best.distance_m = (f.gaussian.mean - ctx.agent).norm();
    }
  }
  if (!best.frontier) {
    first_direction_.reset();
  } else if (!current().frontier || *current().frontier != *best.frontier) {
    const Vec3 diff = best.goal - ctx.agent;
    first_direction_ = diff.norm() > 1e-9 ? std::optional<Vec3>(diff.normalized()) : std::nullopt;
  }
  return best;
}

// ---------------------------------------------------------------------------

NearestSelector::NearestSelector(const BaselineSelectionOptions& options)
    : FrontierSelector(options.progress), options_(options) {
  check(options_);
}

Selection NearestSelector::choose(const SelectionContext& ctx) {
  Selection best;
  double best_area = 0.0;
  for (const FrontierSummary& f : ctx.frontiers) {
    const FrontierKey key = key_of(f);
    if (options_.goal_is_observer && !f.observer) continue;
    if (is_taken(ctx, key) || failed_since_update(f)) continue;
    const Vec3 goal = options_.goal_is_observer ? *f.observer : f.gaussian.mean;
    if (!is_finite(goal) || near_failed_goal(goal, options_.failed_goal_radius_m)) continue;
    const std::optional<double> d = distance(ctx, f, goal);
    if (!d) continue;
    const bool wins = !best.frontier || *d < best.distance_m ||
                      (*d == best.distance_m &&
                       (f.area_m2 > best_area || (f.area_m2 == best_area && key < *best.frontier)));
    if (!wins) continue;
    best.frontier = key;
    best.version = f.version;
    best.goal = goal;
    // Nearer is better, and positive: the commitment (select()) compares
    // utilities by ratio, so the nearest goal is kept until another is
    // switch_ratio times nearer, as the other selectors keep theirs. (With
    // -d it never committed and, in the building, flipped between the
    // frontiers round the start on every update: 1,546 goals in 30 min,
    // 8.8 % explored.)
    best.utility = 1.0 / std::max(*d, kMinUtilityDistanceM);
    best.distance_m = *d;
    best_area = f.area_m2;
  }
  return best;
}

LargestSelector::LargestSelector(const BaselineSelectionOptions& options)
    : FrontierSelector(options.progress), options_(options) {
  check(options_);
}

Selection LargestSelector::choose(const SelectionContext& ctx) {
  Selection best;
  for (const FrontierSummary& f : ctx.frontiers) {
    const FrontierKey key = key_of(f);
    if (options_.goal_is_observer && !f.observer) continue;
    if (is_taken(ctx, key) || failed_since_update(f)) continue;
    const Vec3 goal = options_.goal_is_observer ? *f.observer : f.gaussian.mean;
    if (!is_finite(goal) || near_failed_goal(goal, options_.failed_goal_radius_m)) continue;
    const std::optional<double> d = distance(ctx, f, goal);
    if (!d) continue;
    const bool wins = !best.frontier || f.area_m2 > best.utility ||
                      (f.area_m2 == best.utility &&
                       (*d < best.distance_m || (*d == best.distance_m && key < *best.frontier)));
    if (!wins) continue;
    best.frontier = key;
    best.version = f.version;
    best.goal = goal;
    best.utility = f.area_m2;
    best.distance_m = *d;
  }
  return best;
}

Result<std::unique_ptr<FrontierSelector>> make_selector(std::string_view name) {
  std::unique_ptr<FrontierSelector> s;
  if (name == "paper-ugv") {
    s = std::make_unique<UgvSelector>();
  } else if (name == "paper-uav") {
    s = std::make_unique<UavSelector>();
  } else if (name == "nearest") {
    s = std::make_unique<NearestSelector>();
  } else if (name == "largest") {
    s = std::make_unique<LargestSelector>();
  } else {
    return make_error(ErrorCode::kInvalidArgument,
                      "unknown selector '" + std::string(name) +
                          "' (expected paper-ugv, paper-uav, nearest or largest)");
  }
  return s;
}

}  // namespace sightline::core
