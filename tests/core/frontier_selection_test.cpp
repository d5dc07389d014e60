// Frontier selection (paper IV-A, IV-B) and the nearest / largest baselines.
#include "sightline/core/frontier_selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <span>
#include <vector>

namespace sightline::core {
namespace {

FrontierSummary frontier(AgentId owner, std::uint64_t uid, const Vec3& observer, double reward,
                         double area) {
  FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = 1;
  f.gaussian.mean = observer + Vec3(0, 0, 1);
  f.gaussian.covariance = Vec3(0.01, 4.0, 9.0).asDiagonal();
  f.area_m2 = area;
  f.observer = observer;
  f.reward = reward;
  return f;
}

// Three frontiers seen from an agent at the origin (distances are straight
// lines): A near and small, B mid-way with the best reward per metre, C far
// and largest.
struct ThreeFrontiers {
  std::vector<FrontierSummary> f = {
      frontier(1, 1, Vec3(2, 0, 0), 5.0, 1.0),     // u = 2.5
      frontier(1, 2, Vec3(0, 6, 0), 60.0, 5.0),    // u = 10
      frontier(2, 3, Vec3(-30, 0, 0), 100.0, 50),  // u = 3.33
  };
  SelectionContext context(double t = 0.0) const {
    SelectionContext c;
    c.time_s = t;
    c.agent = Vec3::Zero();
    c.self = 1;
    c.frontiers = f;
    return c;
  }
};

const FrontierKey kA{1, 1};
const FrontierKey kB{1, 2};
const FrontierKey kC{2, 3};

TEST(ProgressMonitor, FailsAfterTheWindowWithoutOneMetreOfProgress) {
  ProgressMonitor m;
  EXPECT_EQ(m.update(0, 10), GoalProgress::kNoGoal);
  m.start(0.0, 10.0);
  // 0.9 m of progress is not enough; failure comes at 15 s, not before.
  for (double t = 0.5; t < 15.0 - 1e-9; t += 0.5) {
    EXPECT_EQ(m.update(t, 10.0 - 0.9 * t / 15.0), GoalProgress::kProgressing) << t;
  }
  EXPECT_EQ(m.update(15.0, 9.1), GoalProgress::kFailed);
  EXPECT_EQ(m.update(16.0, 0.0), GoalProgress::kFailed);  // stays failed
  // A restart clears it.
  m.start(20.0, 5.0);
  EXPECT_EQ(m.update(34.9, 5.0), GoalProgress::kProgressing);
  EXPECT_EQ(m.update(35.0, 5.0), GoalProgress::kFailed);
}

TEST(ProgressMonitor, ImprovingAMetreRestartsTheWindow) {
  ProgressMonitor m;
  m.start(0.0, 10.0);
  EXPECT_EQ(m.update(10.0, 9.0), GoalProgress::kProgressing);  // 1 m at 10 s
  EXPECT_EQ(m.update(24.9, 8.5), GoalProgress::kProgressing);
  EXPECT_EQ(m.update(25.0, 8.5), GoalProgress::kFailed);
  // Steady progress at 0.1 m/s (1.5 m per 15 s) never fails.
  ProgressMonitor steady;
  steady.start(0.0, 50.0);
  for (double t = 0.1; t < 300.0; t += 0.1) {
    ASSERT_EQ(steady.update(t, 50.0 - 0.1 * t), GoalProgress::kProgressing) << t;
  }
  // The closest distance counts, not the latest: going away and back is no
  // progress.
  ProgressMonitor back;
  back.start(0.0, 10.0);
  EXPECT_EQ(back.update(5.0, 14.0), GoalProgress::kProgressing);
  EXPECT_EQ(back.update(14.0, 9.5), GoalProgress::kProgressing);
  EXPECT_EQ(back.update(15.0, 9.5), GoalProgress::kFailed);
  EXPECT_DOUBLE_EQ(back.best_distance_m(), 9.5);
  // Time going backwards does not count as time passing.
  ProgressMonitor odd;
  odd.start(10.0, 10.0);
  EXPECT_EQ(odd.update(5.0, 10.0), GoalProgress::kProgressing);
  EXPECT_EQ(odd.update(24.9, 10.0), GoalProgress::kProgressing);
}

TEST(FrontierSelection, OptionsValidate) {
  EXPECT_TRUE(validate(UgvSelectionOptions{}).ok());
  EXPECT_TRUE(validate(UavSelectionOptions{}).ok());
  EXPECT_TRUE(validate(BaselineSelectionOptions{}).ok());
  UgvSelectionOptions u;
  u.failure_penalty = -1;
  EXPECT_NE(validate(u).error().message.find("failure_penalty"), std::string::npos);
  u = {};
  u.progress.window_s = 0;
  EXPECT_NE(validate(u).error().message.find("progress.window_s"), std::string::npos);
  u = {};
  u.ahead_rho = 1.5;
  EXPECT_NE(validate(u).error().message.find("ahead_rho"), std::string::npos);
  u = {};
  u.ahead_slack_m = -1;
  EXPECT_NE(validate(u).error().message.find("ahead_slack_m"), std::string::npos);
  UavSelectionOptions a;
  a.direction_weight = 0.5;
  EXPECT_NE(validate(a).error().message.find("direction_weight"), std::string::npos);
  EXPECT_THROW(UavSelector{a}, std::invalid_argument);
  EXPECT_FALSE(make_selector("random").ok());
  for (const char* name : {"paper-ugv", "paper-uav", "nearest", "largest"}) {
    auto s = make_selector(name);
    ASSERT_TRUE(s.ok()) << name;
    EXPECT_EQ((*s)->name(), name);
  }
}

TEST(FrontierSelection, RewardPerDistanceDiffersFromNearestAndLargest) {
  const ThreeFrontiers s;
  UgvSelector paper;
  NearestSelector nearest;
  LargestSelector largest;
  const Selection p = paper.select(s.context());
  ASSERT_TRUE(p.has_goal());
  EXPECT_EQ(*p.frontier, kB);
  EXPECT_NEAR(p.utility, 10.0, 1e-12);
  EXPECT_EQ(p.goal, Vec3(0, 6, 0));
  EXPECT_EQ(*nearest.select(s.context()).frontier, kA);
  EXPECT_EQ(*largest.select(s.context()).frontier, kC);
  // Path distances from the caller (e.g. A* on the topometric map): B lies
  // behind a long detour, so C wins; an unreachable frontier is skipped.
  std::map<std::uint64_t, std::optional<double>> path = {{1, 2.0}, {2, 40.0}, {3, 30.0}};
  SelectionContext c = s.context();
  c.path_distance = [&](const FrontierSummary& f, const Vec3&) { return path.at(f.uid); };
  UgvSelector with_paths;
  EXPECT_EQ(*with_paths.select(c).frontier, kC);
  path[3] = std::nullopt;
  EXPECT_EQ(*with_paths.select(c).frontier, kA);
  path[1] = std::nullopt;
  EXPECT_EQ(*with_paths.select(c).frontier, kB);
  path[2] = std::nullopt;
  EXPECT_FALSE(with_paths.select(c).has_goal());
  EXPECT_FALSE(with_paths.current().has_goal());
}

TEST(FrontierSelection, FrontiersWithoutObserverAreNotUgvGoals) {
  ThreeFrontiers s;
  s.f[1].observer.reset();
  UgvSelector paper;
  EXPECT_EQ(*paper.select(s.context()).frontier, kC);
  NearestSelector nearest;
  s.f[0].observer.reset();
  EXPECT_EQ(*nearest.select(s.context()).frontier, kC);
  // The baselines can go to the mean instead.
  BaselineSelectionOptions to_mean;
  to_mean.goal_is_observer = false;
  NearestSelector nearest_mean(to_mean);
  const Selection m = nearest_mean.select(s.context());
  EXPECT_EQ(*m.frontier, kA);
  EXPECT_EQ(m.goal, s.f[0].gaussian.mean);
}

TEST(FrontierSelection, FrontiersHeldByOthersAreExcluded) {
  const ThreeFrontiers s;
  const std::vector<FrontierKey> taken = {kB};
  SelectionContext c = s.context();
  c.taken = taken;
  UgvSelector paper;
  EXPECT_EQ(*paper.select(c).frontier, kC);
  NearestSelector nearest;
  const std::vector<FrontierKey> taken_a = {kA};
  c.taken = taken_a;
  EXPECT_EQ(*nearest.select(c).frontier, kB);
  LargestSelector largest;
  const std::vector<FrontierKey> taken_c = {kC};
  c.taken = taken_c;
  EXPECT_EQ(*largest.select(c).frontier, kB);
}

// Two equal frontiers either side of the agent at the origin: E 10 m east,
// W 12 m west; alone, the agent takes the nearer E.
struct EastAndWest {
  std::vector<FrontierSummary> f = {
      frontier(1, 1, Vec3(10, 0, 0), 60.0, 5.0),
      frontier(1, 2, Vec3(-12, 0, 0), 60.0, 5.0),
  };
  SelectionContext context(std::span<const TeammateMark> marks) const {
    SelectionContext c;
    c.agent = Vec3::Zero();
    c.self = 1;
    c.frontiers = f;
    c.teammates = marks;
    return c;
  }
};

TEST(FrontierSelection, ATeammateOnTheWayDiscountsWhatLiesBeyondIt) {
  const EastAndWest s;
  const FrontierKey east{1, 1};
  const FrontierKey west{1, 2};
  EXPECT_EQ(*UgvSelector{}.select(s.context({})).frontier, east);
  // A teammate 4 m east, on the way to E: E's detour is 0, so E is worth
  // rho = 0.2 of its reward (1.2 per metre against W's 5).
  const std::vector<TeammateMark> ahead = {{Vec3(4, 0, 0), 4.0}};
  UgvSelector with_ahead;
  const Selection a = with_ahead.select(s.context(ahead));
  ASSERT_TRUE(a.has_goal());
  EXPECT_EQ(*a.frontier, west);
  EXPECT_NEAR(with_ahead.ahead_factor(s.context(ahead), Vec3(10, 0, 0), 10.0), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(with_ahead.ahead_factor(s.context(ahead), Vec3(-12, 0, 0), 12.0), 1.0);
  // The kernel over the detour: 3 m of it, half the slack, gives
  // 0.2 + 0.8 sin^2(pi / 4) = 0.6; a detour of the slack's width (9 + 7 -
  // 10 m) gives 1, and so does a teammate no nearer than the goal.
  const std::vector<TeammateMark> off = {{Vec3(4, 0, 0), 7.0}};
  EXPECT_NEAR(with_ahead.ahead_factor(s.context(off), Vec3(10, 0, 0), 10.0), 0.6, 1e-12);
  const std::vector<TeammateMark> slack = {{Vec3(3, 0, 0), 9.0}};
  EXPECT_DOUBLE_EQ(with_ahead.ahead_factor(s.context(slack), Vec3(10, 0, 0), 10.0), 1.0);
  const std::vector<TeammateMark> level = {{Vec3(4, 0, 0), 10.0}};
  EXPECT_DOUBLE_EQ(with_ahead.ahead_factor(s.context(level), Vec3(10, 0, 0), 10.0), 1.0);
  // A teammate beside the agent, 8 m north, is on neither way (detours of
  // 10.8 and 10.4 m), and one behind E's observer, 14 m east, is farther
  // than E itself: E stays the choice in both cases.
  const std::vector<TeammateMark> aside = {{Vec3(0, 8, 0), 8.0}, {Vec3(14, 0, 0), 14.0}};
  EXPECT_EQ(*UgvSelector{}.select(s.context(aside)).frontier, east);
  // Route distances count, not straight lines: the same teammate 4 m east
  // but 9 m away along the map is a 5 m detour (x 0.95), and E stays the
  // choice (5.7 per metre against W's 5).
  const std::vector<TeammateMark> round = {{Vec3(4, 0, 0), 9.0}};
  EXPECT_GT(with_ahead.ahead_factor(s.context(round), Vec3(10, 0, 0), 10.0), 0.94);
  EXPECT_EQ(*UgvSelector{}.select(s.context(round)).frontier, east);
  // ahead_slack_m = 0 turns the discount off.
  UgvSelectionOptions off_options;
  off_options.ahead_slack_m = 0.0;
  EXPECT_EQ(*UgvSelector{off_options}.select(s.context(ahead)).frontier, east);
}

TEST(FrontierSelection, DiscountSteersAwayFromVisitedPlaces) {
  const ThreeFrontiers s;
  DiscountSet L;
  SelectionContext c = s.context();
  c.discount = &L;
  // Another agent's trajectory passed B's observer: 60 * 0.2 / 6 = 2 < 3.33.
  L.add(DiscountPointKind::kTrajectory, 2, Vec3(0, 6, 0));
  UgvSelector paper;
  EXPECT_NEAR(paper.effective_reward(c, s.f[1]), 12.0, 1e-12);
  EXPECT_EQ(*paper.select(c).frontier, kC);
  // Our own current goal there does not discount; another agent's does.
  DiscountSet goals;
  goals.set_current_goal(1, Vec3(0, 6, 0));
  c.discount = &goals;
  UgvSelector own;
  EXPECT_EQ(*own.select(c).frontier, kB);
  goals.set_current_goal(1, std::nullopt);
  goals.set_current_goal(3, Vec3(0, 6, 0));
  UgvSelector other;
  EXPECT_EQ(*other.select(c).frontier, kC);
  // Without DiscountOptions::owner_trajectory: B is our own frontier, and our
  // trajectory past its observer leaves it to our own viewpoints (paper
  // III-D); C is agent 2's, and our trajectory past its observer discounts it
  // (100 * 0.2 / 30 = 0.67 < A's 2.5).
  DiscountOptions others_only;
  others_only.owner_trajectory = false;
  DiscountSet ours(others_only);
  ours.add(DiscountPointKind::kTrajectory, 1, Vec3(0, 6, 0));
  ours.add(DiscountPointKind::kTrajectory, 1, Vec3(-30, 0, 0));
  c.discount = &ours;
  EXPECT_NEAR(UgvSelector().effective_reward(c, s.f[1]), 60.0, 1e-12);
  EXPECT_NEAR(UgvSelector().effective_reward(c, s.f[2]), 20.0, 1e-12);
  const std::vector<FrontierSummary> a_and_c = {s.f[0], s.f[2]};
  SelectionContext without_b = c;
  without_b.frontiers = a_and_c;
  EXPECT_EQ(*UgvSelector().select(without_b).frontier, kA);
  // With it (the default) our trajectory discounts B as well.
  DiscountSet all;
  all.add(DiscountPointKind::kTrajectory, 1, Vec3(0, 6, 0));
  c.discount = &all;
  EXPECT_NEAR(UgvSelector().effective_reward(c, s.f[1]), 12.0, 1e-12);
}

// A frontier up a stair whose summary says to discount it at its mean (3 m
// above its observer at the stair's foot): a teammate's trajectory at the
// foot saw nothing of the floor above. A goal that failed at the observer
// still discounts it. Without discount_at the observer is where (the paper).
TEST(FrontierSelection, ASummaryCanSayWhereItIsDiscounted) {
  FrontierSummary up = frontier(1, 1, Vec3(2, 0, 0), 30.0, 3.0);
  up.gaussian.mean = Vec3(2.5, 0, 3.0);
  DiscountSet L;
  for (int i = 0; i < 4; ++i) L.add(DiscountPointKind::kTrajectory, 2, Vec3(2.0 + 0.2 * i, 0, 0));
  SelectionContext c;
  c.self = 1;
  c.discount = &L;
  const UgvSelector paper;
  EXPECT_NEAR(paper.effective_reward(c, up), 30.0 * L.factor(*up.observer, 1), 1e-9);
  EXPECT_LT(paper.effective_reward(c, up), 30.0 * 0.01);
  up.discount_at = up.gaussian.mean;
  const double at_mean = 30.0 * L.factor(up.gaussian.mean, 1);
  EXPECT_NEAR(paper.effective_reward(c, up), at_mean, 1e-9);
  // 4 points 3 m below the mean: a storey away, they do not count
  // (DiscountOptions::vertical_weight).
  EXPECT_DOUBLE_EQ(at_mean, 30.0);
  // A failed climb from the foot: discounted at the observer by that point.
  L.add_failed_goal(1, Vec3(2, 0, 0));
  EXPECT_NEAR(paper.effective_reward(c, up), 30.0 * L.factor(up.gaussian.mean, 1) * 0.2, 1e-9);
}

TEST(FrontierSelection, FailurePenaltyAppliesUntilTheFrontierIsUpdated) {
  ThreeFrontiers s;
  UgvSelector paper;
  ASSERT_EQ(*paper.select(s.context(0.0)).frontier, kB);
  // The agent is stuck 6 m from B: no progress for 15 s.
  EXPECT_EQ(paper.track(10.0, Vec3::Zero()).progress, GoalProgress::kProgressing);
  const GoalUpdate u = paper.track(15.0, Vec3::Zero());
  EXPECT_EQ(u.progress, GoalProgress::kFailed);
  EXPECT_EQ(*u.frontier, kB);
  EXPECT_EQ(u.goal, Vec3(0, 6, 0));  // to be added to L as a failed goal
  EXPECT_FALSE(paper.current().has_goal());
  EXPECT_TRUE(paper.failed_since_update(s.f[1]));
  EXPECT_NEAR(paper.effective_reward(s.context(), s.f[1]),
              60.0 - UgvSelectionOptions{}.failure_penalty, 1e-12);
  // (60 - 20) / 6 = 6.7 still beats C's 3.3: the penalty is subtracted, so a
  // valuable frontier can be retried ...
  EXPECT_EQ(*paper.select(s.context(16.0)).frontier, kB);
  paper.fail_current();
  // ... but one with little reward left is not.
  s.f[1].reward = 25.0;  // (25 - 20) / 6 = 0.8 < 2.5 of A and 3.3 of C
  EXPECT_EQ(*paper.select(s.context(17.0)).frontier, kC);
  s.f[1].reward = 15.0;  // below the penalty: not a candidate at all
  std::vector<FrontierSummary> only_b = {s.f[1]};
  SelectionContext cb = s.context(18.0);
  cb.frontiers = only_b;
  UgvSelector probe;
  EXPECT_TRUE(probe.select(cb).has_goal());  // no failure recorded in probe
  EXPECT_FALSE(paper.select(cb).has_goal());
  {
    // forget_failures() gives it another chance (the agent does so when only
    // failed frontiers are left, some time after the last failure).
    UgvSelector retry = paper;
    retry.forget_failures();
    EXPECT_EQ(retry.failure_count(), 0u);
    EXPECT_TRUE(retry.select(cb).has_goal());
  }
  // Its owner updates it: the penalty is cleared.
  s.f[1].reward = 60.0;
  s.f[1].version = 2;
  EXPECT_FALSE(paper.failed_since_update(s.f[1]));
  EXPECT_EQ(*paper.select(s.context(19.0)).frontier, kB);
  EXPECT_EQ(paper.failure_count(), 0u);
}

TEST(FrontierSelection, ProgressIsTrackedAcrossReselections) {
  const ThreeFrontiers s;
  UgvSelector paper;
  paper.select(s.context(0.0));
  // Re-selecting the same goal every second does not restart the window.
  for (int t = 1; t < 15; ++t) {
    ASSERT_EQ(*paper.select(s.context(t)).frontier, kB);
    ASSERT_EQ(paper.track(t, Vec3::Zero()).progress, GoalProgress::kProgressing);
  }
  EXPECT_EQ(paper.track(15.0, Vec3::Zero()).progress, GoalProgress::kFailed);
  // A caller-supplied distance (path length) is what is monitored.
  UgvSelector paths;
  paths.select(s.context(0.0));
  EXPECT_EQ(paths.track(14.0, Vec3::Zero(), 4.9).progress, GoalProgress::kProgressing);
  EXPECT_EQ(paths.track(28.9, Vec3::Zero(), 4.9).progress, GoalProgress::kProgressing);
  EXPECT_EQ(paths.track(29.0, Vec3::Zero(), 4.9).progress, GoalProgress::kFailed);
}

// Commitment (beyond the paper): the pursued goal is kept against a better
// one unless that scores switch_ratio times more, also when the tracker
// replaced its frontier under a new uid at the same place; the replacement
// does not restart the progress window. switch_ratio 1 is the paper.
TEST(FrontierSelection, ThePursuedGoalIsKeptUnlessAnotherIsWorthMore) {
  std::vector<FrontierSummary> f = {frontier(1, 1, Vec3(4, 0, 0), 20.0, 2.0)};  // u = 5
  SelectionContext c;
  c.self = 1;
  c.frontiers = f;
  UgvSelector paper;
  ASSERT_EQ(paper.select(c).frontier->uid, 1u);
  // A better one (u = 6.7) does not win against 5 x 1.5 ...
  f.push_back(frontier(1, 2, Vec3(0, -6, 0), 40.0, 2.0));
  c.frontiers = f;
  c.time_s = 5.0;
  EXPECT_EQ(paper.select(c).frontier->uid, 1u);
  UgvSelector fresh;
  EXPECT_EQ(fresh.select(c).frontier->uid, 2u);
  UgvSelectionOptions paper_only;
  paper_only.progress.switch_ratio = 1.0;
  paper_only.progress.confirm_s = 0.0;
  UgvSelector plain(paper_only);
  (void)plain.select(
      SelectionContext{0.0, Vec3::Zero(), 1, std::span(f).first(1), {}, nullptr, {}, {}});
  EXPECT_EQ(plain.select(c).frontier->uid, 2u);
  // ... the tracker replaces frontier 1 by 7 at nearly the same place: kept,
  // and the window started at t = 0 still runs out at t = 15.
  f[0] = frontier(1, 7, Vec3(4.2, 0.2, 0), 20.0, 2.0);  // u = 4.76
  c.frontiers = f;
  c.time_s = 10.0;
  EXPECT_EQ(paper.select(c).frontier->uid, 7u);
  EXPECT_EQ(paper.track(14.0, Vec3::Zero()).progress, GoalProgress::kProgressing);
  EXPECT_EQ(paper.track(15.5, Vec3::Zero()).progress, GoalProgress::kFailed);
  // Flipping between two goals 1.2 m apart (within keep_radius_m) does not
  // restart the window either: it runs out 15 s after the first choice.
  UgvSelector flip;
  std::vector<FrontierSummary> a = {frontier(1, 11, Vec3(4, 0, 0), 20.0, 2.0)};
  std::vector<FrontierSummary> b = {frontier(1, 12, Vec3(4, 1.2, 0), 20.0, 2.0)};
  SelectionContext cf;
  cf.self = 1;
  for (int t = 0; t <= 14; ++t) {
    cf.time_s = t;
    cf.frontiers =
        (t % 2 == 0) ? std::span<const FrontierSummary>(a) : std::span<const FrontierSummary>(b);
    ASSERT_TRUE(flip.select(cf).has_goal());
    ASSERT_EQ(flip.track(t, Vec3::Zero()).progress, GoalProgress::kProgressing) << t;
  }
  EXPECT_EQ(flip.track(15.5, Vec3::Zero()).progress, GoalProgress::kFailed);
  // Worth twice as much: switched.
  UgvSelector again;
  f = {frontier(1, 1, Vec3(4, 0, 0), 20.0, 2.0)};
  c.frontiers = f;
  ASSERT_EQ(again.select(c).frontier->uid, 1u);
  f.push_back(frontier(1, 3, Vec3(0, -6, 0), 61.0, 2.0));  // u = 10.2
  c.frontiers = f;
  EXPECT_EQ(again.select(c).frontier->uid, 1u);  // just seen (confirm_s)
  c.time_s += 1.0;
  EXPECT_EQ(again.select(c).frontier->uid, 3u);
  UgvSelectionOptions bad;
  bad.progress.switch_ratio = 0.5;
  EXPECT_NE(validate(bad).error().message.find("switch_ratio"), std::string::npos);
  bad = {};
  bad.progress.keep_radius_m = -1.0;
  EXPECT_NE(validate(bad).error().message.find("keep_radius_m"), std::string::npos);
}

TEST(FrontierSelection, GoalWhoseFrontierVanishedIsDropped) {
  ThreeFrontiers s;
  UgvSelector paper;
  ASSERT_EQ(*paper.select(s.context()).frontier, kB);
  s.f.erase(s.f.begin() + 1);  // B observed and removed by its owner
  EXPECT_EQ(*paper.select(s.context(1.0)).frontier, kC);
  EXPECT_EQ(paper.failure_count(), 0u);
  EXPECT_EQ(paper.track(2.0, Vec3::Zero()).progress, GoalProgress::kProgressing);
}

TEST(FrontierSelection, TiesDoNotDependOnInputOrder) {
  std::vector<FrontierSummary> f = {frontier(3, 1, Vec3(5, 0, 0), 10, 2),
                                    frontier(1, 9, Vec3(0, 5, 0), 10, 2),
                                    frontier(2, 4, Vec3(-5, 0, 0), 10, 2)};
  for (int round = 0; round < 2; ++round) {
    SelectionContext c;
    c.frontiers = f;
    UgvSelector paper;
    NearestSelector nearest;
    LargestSelector largest;
    UavSelector uav;
    EXPECT_EQ(*paper.select(c).frontier, (FrontierKey{1, 9}));
    EXPECT_EQ(*nearest.select(c).frontier, (FrontierKey{1, 9}));
    EXPECT_EQ(*largest.select(c).frontier, (FrontierKey{1, 9}));
    EXPECT_EQ(*uav.select(c).frontier, (FrontierKey{1, 9}));
    std::reverse(f.begin(), f.end());
  }
}

// UAV: frontiers at their mean; eq. 16.
FrontierSummary uav_frontier(std::uint64_t uid, const Vec3& mean, double area) {
  FrontierSummary f;
  f.owner = 1;
  f.uid = uid;
  f.version = 1;
  f.gaussian.mean = mean;
  f.gaussian.covariance = Vec3(0.01, 100.0, 100.0).asDiagonal();  // size from the area
  f.area_m2 = area;
  return f;
}

TEST(UavSelection, RewardFollowsEquation16) {
  UavSelector uav;
  const Vec3 a = Vec3::Zero();
  // Size: min{2 sqrt(5 lambda_2), sqrt(A), 5}^2 over max{3, d_w}.
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(8, 0, 0), 4.0)), 4.0 / 8.0, 1e-12);
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(8, 0, 0), 100.0)), 25.0 / 8.0, 1e-12);
  FrontierSummary thin = uav_frontier(1, Vec3(8, 0, 0), 100.0);
  thin.gaussian.covariance = Vec3(0.0, 0.05, 30.0).asDiagonal();  // 2 sqrt(0.25) = 1
  EXPECT_NEAR(uav.reward(a, thin), 1.0 / 8.0, 1e-12);
  // z counts twice: 4 m up weighs as 8 m across.
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(0, 0, 4), 4.0)), 4.0 / 8.0, 1e-12);
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(0, 3, 4), 4.0)), 4.0 / std::sqrt(73.0), 1e-12);
  // Closer than chi_blacklist counts as chi_blacklist.
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(1, 0, 0), 4.0)),
              uav.reward(a, uav_frontier(1, Vec3(2.9, 0, 0), 4.0)), 1e-12);
  EXPECT_NEAR(uav.reward(a, uav_frontier(1, Vec3(1, 0, 0), 4.0)), 4.0 / 3.0, 1e-12);
}

TEST(UavSelection, MomentumKeepsTheGoalAgainstASlightlyBetterOne) {
  UavSelector uav;
  std::vector<FrontierSummary> f = {uav_frontier(1, Vec3(10, 0, 0), 4.0)};
  SelectionContext c;
  c.frontiers = f;
  ASSERT_EQ(uav.select(c).frontier->uid, 1u);
  // A slightly better frontier appears to the side (closer, same size): F1
  // keeps winning, 4 * 2^1 * 0.4 = 3.2 against 2^0 * 4 / 9 = 0.44.
  f.push_back(uav_frontier(2, Vec3(0, 9, 0), 4.0));
  c.frontiers = f;
  c.agent = Vec3(0.5, 0, 0);
  const Selection kept = uav.select(c);
  EXPECT_EQ(kept.frontier->uid, 1u);
  EXPECT_NEAR(kept.utility, 4.0 * 2.0 * 4.0 / 9.5, 1e-9);
  // Without momentum (a fresh selector) the other one is better.
  UavSelector fresh;
  EXPECT_EQ(fresh.select(c).frontier->uid, 2u);
  // A much better one wins: large and 3 m away, 25 / 3 = 8.3 > 3.4.
  f.push_back(uav_frontier(3, Vec3(0.5, 3, 0), 30.0));
  c.frontiers = f;
  EXPECT_EQ(uav.select(c).frontier->uid, 3u);
}

TEST(UavSelection, DirectionWeightFavoursContinuingTheSameWay) {
  UavSelector uav;
  std::vector<FrontierSummary> f = {uav_frontier(1, Vec3(20, 0, 0), 4.0)};
  SelectionContext c;
  c.frontiers = f;
  uav.select(c);  // v' = +x
  const FrontierSummary ahead = uav_frontier(5, Vec3(6, 0, 0), 4.0);
  const FrontierSummary behind = uav_frontier(6, Vec3(-6, 0, 0), 4.0);
  const FrontierSummary side = uav_frontier(7, Vec3(0, 6, 0), 4.0);
  EXPECT_NEAR(uav.reward(Vec3::Zero(), ahead) / uav.reward(Vec3::Zero(), behind), 4.0, 1e-9);
  EXPECT_NEAR(uav.reward(Vec3::Zero(), ahead) / uav.reward(Vec3::Zero(), side), 2.0, 1e-9);
  // v' stays the direction at first selection while the UAV moves.
  EXPECT_NEAR(uav.reward(Vec3(10, 5, 0), f[0]),
              4.0 * std::pow(2.0, Vec3(10, -5, 0).normalized().x()) * 4.0 / Vec3(10, -5, 0).norm(),
              1e-9);
}

TEST(UavSelection, SmallFrontiersAreIgnored) {
  UavSelector uav;
  std::vector<FrontierSummary> f = {uav_frontier(1, Vec3(4, 0, 0), 1.6),
                                    uav_frontier(2, Vec3(40, 0, 0), 1.8)};
  SelectionContext c;
  c.frontiers = f;
  EXPECT_EQ(uav.select(c).frontier->uid, 2u);
}

TEST(UavSelection, NoProgressBlacklistsForGood) {
  UavSelector uav;
  std::vector<FrontierSummary> f = {uav_frontier(1, Vec3(10, 0, 0), 4.0),
                                    uav_frontier(2, Vec3(-30, 0, 0), 4.0)};
  SelectionContext c;
  c.frontiers = f;
  ASSERT_EQ(uav.select(c).frontier->uid, 1u);
  EXPECT_EQ(uav.track(15.0, Vec3::Zero()).progress, GoalProgress::kFailed);
  EXPECT_TRUE(uav.blacklisted(FrontierKey{1, 1}));
  // Even after an update.
  f[0].version = 5;
  c.frontiers = f;
  EXPECT_EQ(uav.select(c).frontier->uid, 2u);
}

TEST(UavSelection, ReachingChiBlacklistOfTheCentreCompletesTheFrontier) {
  UavSelector uav;
  std::vector<FrontierSummary> f = {uav_frontier(1, Vec3(10, 0, 0), 4.0),
                                    uav_frontier(2, Vec3(-30, 0, 0), 4.0)};
  SelectionContext c;
  c.frontiers = f;
  ASSERT_EQ(uav.select(c).frontier->uid, 1u);
  EXPECT_EQ(uav.track(1.0, Vec3(6.5, 0, 0)).progress, GoalProgress::kProgressing);
  const GoalUpdate done = uav.track(2.0, Vec3(7.1, 0, 0));
  EXPECT_EQ(done.progress, GoalProgress::kCompleted);
  EXPECT_EQ(done.frontier->uid, 1u);
  EXPECT_TRUE(uav.blacklisted(FrontierKey{1, 1}));
  c.agent = Vec3(7.1, 0, 0);
  EXPECT_EQ(uav.select(c).frontier->uid, 2u);
  // Also when the UAV got there between selections without track().
  UavSelector direct;
  c.agent = Vec3::Zero();
  ASSERT_EQ(direct.select(c).frontier->uid, 1u);
  c.agent = Vec3(8, 0, 0);
  EXPECT_EQ(direct.select(c).frontier->uid, 2u);
  EXPECT_EQ(direct.blacklist_size(), 1u);
}

// Confirmation (beyond the paper): while a goal is pursued, a frontier must
// have stood at its place for confirm_s before it takes over; one that comes
// and goes never does, one re-segmented under new uids at the same place
// keeps its age, and with no goal pursued a new frontier is chosen at once.
TEST(FrontierSelection, AFrontierJustSeenDoesNotTakeOverThePursuedGoal) {
  const FrontierSummary pursued = frontier(1, 1, Vec3(6, 0, 0), 30.0, 2.0);  // u = 5
  SelectionContext c;
  c.self = 1;
  std::vector<FrontierSummary> f = {pursued};
  c.frontiers = f;
  UgvSelector paper;
  ASSERT_EQ(paper.select(c).frontier->uid, 1u);
  // A door frontier worth 4 times as much shows at every fourth selection.
  std::uint64_t uid = 10;
  for (int t = 1; t <= 39; ++t) {
    c.time_s = t;
    f = {pursued};
    if (t % 4 == 0) f.push_back(frontier(1, ++uid, Vec3(0, 3, 0), 60.0, 2.0));  // u = 20
    c.frontiers = f;
    ASSERT_EQ(paper.select(c).frontier->uid, 1u) << t;
  }
  // Seen at two selections 1 s apart (under two uids, 0.4 m apart): taken.
  c.time_s = 41.0;
  f = {pursued, frontier(1, 100, Vec3(0, 3, 0), 60.0, 2.0)};
  c.frontiers = f;
  EXPECT_EQ(paper.select(c).frontier->uid, 1u);
  c.time_s = 41.9;
  f = {pursued, frontier(1, 101, Vec3(0.4, 3, 0), 60.0, 2.0)};
  c.frontiers = f;
  EXPECT_EQ(paper.select(c).frontier->uid, 1u);  // 0.9 s < confirm_s
  c.time_s = 42.0;
  EXPECT_EQ(paper.select(c).frontier->uid, 101u);
  // With nothing pursued, a new frontier is chosen at once; with
  // confirm_s 0 it takes over at once.
  UgvSelector fresh;
  EXPECT_EQ(fresh.select(c).frontier->uid, 101u);
  UgvSelectionOptions unconfirmed;
  unconfirmed.progress.confirm_s = 0.0;
  UgvSelector eager(unconfirmed);
  f = {pursued};
  c.frontiers = f;
  ASSERT_EQ(eager.select(c).frontier->uid, 1u);
  f = {pursued, frontier(1, 102, Vec3(0, 3, 0), 60.0, 2.0)};
  c.frontiers = f;
  EXPECT_EQ(eager.select(c).frontier->uid, 102u);
  UgvSelectionOptions bad;
  bad.progress.confirm_s = -1.0;
  EXPECT_NE(validate(bad).error().message.find("confirm_s"), std::string::npos);
}

// A frontier re-segmented under a new uid keeps its age when its place (its
// mean, 1 m over its observer) is within keep_radius_m of the old one, also
// in another cell of the site grid (up on two axes; up on one and down into
// negative indices on another), and not beyond.
TEST(FrontierSelection, AFrontiersAgeFollowsItsPlaceAcrossTheSiteGrid) {
  const FrontierSummary pursued = frontier(1, 1, Vec3(6, 0, 0), 30.0, 2.0);  // u = 5
  const Vec3 place(1.45, 2.95, -0.9);  // its mean at (1.45, 2.95, 0.1): 1.5 m cells
  const auto taken_at_42 = [&](const Vec3& moved_to) {
    UgvSelector paper;
    SelectionContext c;
    c.self = 1;
    std::vector<FrontierSummary> f = {pursued};
    c.frontiers = f;
    EXPECT_EQ(paper.select(c).frontier->uid, 1u);
    c.time_s = 41.0;
    f = {pursued, frontier(1, 100, place, 60.0, 2.0)};
    c.frontiers = f;
    EXPECT_EQ(paper.select(c).frontier->uid, 1u);  // just seen
    c.time_s = 42.0;
    f = {pursued, frontier(1, 101, moved_to, 60.0, 2.0)};
    c.frontiers = f;
    return paper.select(c).frontier->uid == 101u;
  };
  EXPECT_TRUE(taken_at_42(place + Vec3(0.1, 0.1, 0.0)));    // 0.14 m, x and y up a cell
  EXPECT_TRUE(taken_at_42(place + Vec3(-0.9, 1.0, -0.5)));  // 1.44 m, y up, z to cell -1
  EXPECT_FALSE(taken_at_42(place + Vec3(0.0, 1.6, 0.0)));   // beyond 1.5 m: new
  EXPECT_FALSE(taken_at_42(place + Vec3(1.1, 0.0, 1.1)));   // 1.56 m
}

// Hold (beyond the paper): a goal left because its place offered nothing,
// chosen again when it came back, is held through its place offering
// nothing for up to hold_s since it last did; the progress window runs on.
TEST(FrontierSelection, AGoalThatCameBackIsHeldThroughItsNextAbsence) {
  const Vec3 place(4, 0, 0);
  FrontierSummary a = frontier(1, 1, place, 40.0, 2.0);  // u = 10
  FrontierSummary gone = a;
  gone.observer.reset();  // its observer comes and goes
  const FrontierSummary b = frontier(1, 2, Vec3(0, -8, 0), 40.0, 2.0);  // u = 5
  const auto run = [&](UgvSelector& sel, int from, int to, std::vector<std::uint64_t>& chosen) {
    for (int t = from; t <= to; ++t) {
      std::vector<FrontierSummary> f = {(t % 2 == 0) ? a : gone, b};
      SelectionContext c;
      c.time_s = t;
      c.self = 1;
      c.frontiers = f;
      const Selection s = sel.select(c);
      chosen.push_back(s.has_goal() ? s.frontier->uid : 0);
    }
  };
  UgvSelector paper;
  std::vector<std::uint64_t> chosen;
  run(paper, 0, 8, chosen);
  // Left at its first absence (t = 1), held from its second (t = 3) on.
  EXPECT_EQ(chosen, (std::vector<std::uint64_t>{1, 2, 1, 1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(paper.current().goal, place);
  // The window started when it was first chosen at t = 2 runs out at 17.
  EXPECT_EQ(paper.track(16.5, Vec3::Zero()).progress, GoalProgress::kProgressing);
  EXPECT_EQ(paper.track(17.0, Vec3::Zero()).progress, GoalProgress::kFailed);
  // Gone for good: held for hold_s (3 s) after it was last seen, then left.
  UgvSelector held;
  chosen.clear();
  run(held, 0, 4, chosen);
  for (int t = 5; t <= 8; ++t) {
    std::vector<FrontierSummary> f = {gone, b};
    SelectionContext c;
    c.time_s = t;
    c.self = 1;
    c.frontiers = f;
    chosen.push_back(held.select(c).frontier->uid);
  }
  EXPECT_EQ(chosen, (std::vector<std::uint64_t>{1, 2, 1, 1, 1, 1, 1, 2, 2}));
  // Without hold: it alternates.
  UgvSelectionOptions no_hold;
  no_hold.progress.hold_s = 0.0;
  UgvSelector flipping(no_hold);
  chosen.clear();
  run(flipping, 0, 5, chosen);
  EXPECT_EQ(chosen, (std::vector<std::uint64_t>{1, 2, 1, 2, 1, 2}));
  UgvSelectionOptions bad;
  bad.progress.hold_s = -1.0;
  EXPECT_NE(validate(bad).error().message.find("hold_s"), std::string::npos);
}

// The baselines commit too: the nearest goal is kept until another is
// switch_ratio (1.5) times nearer; the largest until another is 1.5 times
// larger.
TEST(FrontierSelection, BaselinesKeepTheirGoalUnlessAnotherIsWorthMore) {
  std::vector<FrontierSummary> f = {frontier(1, 1, Vec3(4, 0, 0), 2.0, 2.0)};
  SelectionContext c;
  c.self = 1;
  c.frontiers = f;
  NearestSelector nearest;
  ASSERT_EQ(nearest.select(c).frontier->uid, 1u);
  EXPECT_NEAR(nearest.select(c).utility, 1.0 / 4.0, 1e-12);
  f.push_back(frontier(1, 2, Vec3(0, 3, 0), 2.0, 2.0));  // nearer, not 1.5 x
  c.frontiers = f;
  EXPECT_EQ(nearest.select(c).frontier->uid, 1u);
  NearestSelector fresh;
  EXPECT_EQ(fresh.select(c).frontier->uid, 2u);
  f.push_back(frontier(1, 3, Vec3(0, -2.5, 0), 2.0, 2.0));  // 1.6 x nearer
  c.frontiers = f;
  EXPECT_EQ(nearest.select(c).frontier->uid, 1u);  // just seen (confirm_s)
  c.time_s += 1.0;
  EXPECT_EQ(nearest.select(c).frontier->uid, 3u);

  std::vector<FrontierSummary> g = {frontier(1, 1, Vec3(4, 0, 0), 2.0, 2.0)};
  c.frontiers = g;
  LargestSelector largest;
  ASSERT_EQ(largest.select(c).frontier->uid, 1u);
  g.push_back(frontier(1, 2, Vec3(0, 3, 0), 2.0, 2.8));  // larger, not 1.5 x
  c.frontiers = g;
  EXPECT_EQ(largest.select(c).frontier->uid, 1u);
  g.push_back(frontier(1, 3, Vec3(0, -3, 0), 2.0, 3.2));  // 1.6 x larger
  c.frontiers = g;
  EXPECT_EQ(largest.select(c).frontier->uid, 1u);
  c.time_s += 1.0;
  EXPECT_EQ(largest.select(c).frontier->uid, 3u);
}

TEST(FrontierSelection, BaselinesSkipFailedFrontiersUntilUpdated) {
  ThreeFrontiers s;
  NearestSelector nearest;
  ASSERT_EQ(*nearest.select(s.context()).frontier, kA);
  EXPECT_EQ(nearest.fail_current().progress, GoalProgress::kFailed);
  EXPECT_EQ(*nearest.select(s.context()).frontier, kB);
  // Updated, its goal still where it failed: still skipped (the place
  // failed); updated with its observer elsewhere: chosen again.
  s.f[0].version = 2;
  NearestSelector nearest2;
  EXPECT_EQ(*nearest2.select(s.context()).frontier, kA);
  EXPECT_EQ(nearest2.fail_current().progress, GoalProgress::kFailed);
  EXPECT_EQ(*nearest2.select(s.context(1.0)).frontier, kB);
  s.f[0].version = 3;
  EXPECT_EQ(*nearest2.select(s.context(2.0)).frontier, kB);
  s.f[0].observer = Vec3(2, 1.5, 0);
  EXPECT_EQ(*nearest.select(s.context(3.0)).frontier, kA);
  LargestSelector largest;
  ASSERT_EQ(*largest.select(s.context()).frontier, kC);
  EXPECT_EQ(largest.track(15.0, Vec3::Zero()).progress, GoalProgress::kFailed);
  EXPECT_EQ(*largest.select(s.context()).frontier, kB);
}

// Several frontiers may share one observer (a robot that starts against a
// wall sees all of its first frontiers from the one traversable place it
// knows). When the goal there fails, the baselines skip every frontier whose
// goal is that place, not only the frontier that failed, until the failures
// are forgotten.
TEST(FrontierSelection, BaselinesSkipEveryFrontierAtAFailedGoal) {
  std::vector<FrontierSummary> f = {
      frontier(1, 1, Vec3(0.7, 0, 0.6), 2.0, 2.0),
      frontier(1, 2, Vec3(0.7, 0, 0.6), 2.0, 3.0),
      frontier(1, 3, Vec3(0.9, 0.3, 0.6), 2.0, 4.0),  // 0.36 m from it
      frontier(1, 4, Vec3(0, 4, 0), 2.0, 1.0),
  };
  SelectionContext c;
  c.self = 1;
  c.frontiers = f;
  NearestSelector nearest;
  ASSERT_EQ(nearest.select(c).frontier->uid, 2u);  // the larger of the two nearest
  EXPECT_EQ(nearest.fail_current().progress, GoalProgress::kFailed);
  EXPECT_TRUE(nearest.near_failed_goal(Vec3(0.7, 0.9, 0.6), 1.0));
  EXPECT_FALSE(nearest.near_failed_goal(Vec3(0.7, 1.1, 0.6), 1.0));
  c.time_s = 1.0;
  EXPECT_EQ(nearest.select(c).frontier->uid, 4u);
  nearest.forget_failures();
  c.time_s = 2.0;
  NearestSelector again;
  EXPECT_EQ(again.select(c).frontier->uid, 2u);

  // The largest: the same.
  LargestSelector largest;
  ASSERT_EQ(largest.select(c).frontier->uid, 3u);
  EXPECT_EQ(largest.fail_current().progress, GoalProgress::kFailed);
  c.time_s = 3.0;
  EXPECT_EQ(largest.select(c).frontier->uid, 4u);

  // A radius of 0 skips only the failed frontier (at its version).
  BaselineSelectionOptions only_frontier;
  only_frontier.failed_goal_radius_m = 0.0;
  NearestSelector plain(only_frontier);
  ASSERT_EQ(plain.select(c).frontier->uid, 2u);
  EXPECT_EQ(plain.fail_current().progress, GoalProgress::kFailed);
  c.time_s = 4.0;
  EXPECT_EQ(plain.select(c).frontier->uid, 1u);

  BaselineSelectionOptions bad;
  bad.failed_goal_radius_m = -1.0;
  EXPECT_NE(validate(bad).error().message.find("failed_goal_radius_m"), std::string::npos);
}

TEST(FrontierSelection, SelectorsSwapBehindTheInterface) {
  const ThreeFrontiers s;
  std::map<std::string, FrontierKey> chosen;
  for (const char* name : {"paper-ugv", "nearest", "largest"}) {
    std::unique_ptr<FrontierSelector> sel = std::move(make_selector(name).value());
    chosen[name] = *sel->select(s.context()).frontier;
  }
  EXPECT_EQ(chosen["paper-ugv"], kB);
  EXPECT_EQ(chosen["nearest"], kA);
  EXPECT_EQ(chosen["largest"], kC);
}

}  // namespace
}  // namespace sightline::core
