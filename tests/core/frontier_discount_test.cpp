// Multi-agent reward discount (paper III-D, eq. 14).
#include "sightline/core/frontier_discount.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace sightline::core {
namespace {

TEST(FrontierDiscount, FactorValues) {
  const double rho = 0.2;
  const double eta = 6.0;
  EXPECT_DOUBLE_EQ(discount_factor(rho, eta, 0.0), rho);
  EXPECT_DOUBLE_EQ(discount_factor(rho, eta, -1.0), rho);
  EXPECT_DOUBLE_EQ(discount_factor(rho, eta, eta), 1.0);
  EXPECT_DOUBLE_EQ(discount_factor(rho, eta, 100.0), 1.0);
  // sin^2(pi / 4) = 1 / 2 at eta / 2.
  EXPECT_NEAR(discount_factor(rho, eta, eta / 2), rho + (1 - rho) * 0.5, 1e-12);
  // sin^2(pi / 6) = 1 / 4 at eta / 3.
  EXPECT_NEAR(discount_factor(rho, eta, eta / 3), rho + (1 - rho) * 0.25, 1e-12);
  // Rises monotonically from rho to 1, continuous at eta.
  double prev = 0.0;
  for (double r = 0.0; r < eta; r += 0.05) {
    const double d = discount_factor(rho, eta, r);
    EXPECT_GE(d, prev);
    EXPECT_GE(d, rho);
    EXPECT_LE(d, 1.0);
    prev = d;
  }
  EXPECT_NEAR(discount_factor(rho, eta, eta - 1e-9), 1.0, 1e-12);
  // rho = 1: no discount anywhere.
  EXPECT_DOUBLE_EQ(discount_factor(1.0, eta, 0.5), 1.0);
}

TEST(FrontierDiscount, OptionsValidate) {
  EXPECT_TRUE(validate(DiscountOptions{}).ok());
  DiscountOptions o;
  o.rho = 1.5;
  auto s = validate(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("rho"), std::string::npos);
  o = {};
  o.radius_m = 0;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.trajectory_interval_s = -5;
  EXPECT_NE(validate(o).error().message.find("trajectory_interval_s"), std::string::npos);
  EXPECT_THROW(DiscountSet{o}, std::invalid_argument);
}

TEST(FrontierDiscount, SetFactorIsTheProductOverPointsWithinEta) {
  DiscountSet set;
  const Vec3 o(1, 2, 0);
  EXPECT_DOUBLE_EQ(set.factor(o), 1.0);
  set.add(DiscountPointKind::kTrajectory, 1, o + Vec3(3, 0, 0));
  set.add(DiscountPointKind::kTrajectory, 1, o + Vec3(0, 0, 1));    // 1 m up counts as 3 m
  set.add(DiscountPointKind::kTrajectory, 2, o + Vec3(0, 7, 0));    // beyond eta_d
  set.add(DiscountPointKind::kTrajectory, 2, o + Vec3(0, 0, 2.1));  // 6.3 m: beyond eta_d
  set.add_failed_goal(1, o);
  const double expected =
      discount_factor(0.2, 6, 3) * discount_factor(0.2, 6, 3) * discount_factor(0.2, 6, 0);
  EXPECT_NEAR(set.factor(o), expected, 1e-12);
  EXPECT_NEAR(set.discounted(10.0, o), 10.0 * expected, 1e-12);
  EXPECT_EQ(set.size(), 5u);
  EXPECT_EQ(set.count(DiscountPointKind::kTrajectory), 4u);
  EXPECT_EQ(set.count(DiscountPointKind::kFailedGoal), 1u);
}

TEST(FrontierDiscount, SetMatchesBruteForceOnRandomPoints) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-30, 30);
  DiscountSet set;
  std::vector<Vec3> pts;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p(u(rng), u(rng), 0.2 * u(rng));
    pts.push_back(p);
    set.add(DiscountPointKind::kTrajectory, static_cast<AgentId>(i % 3), p);
  }
  for (int q = 0; q < 300; ++q) {
    const Vec3 o(u(rng), u(rng), 0.2 * u(rng));
    double brute = 1.0;
    for (const Vec3& p : pts) {
      const Vec3 d = p - o;
      brute *= discount_factor(0.2, 6.0, Vec3(d.x(), d.y(), 3.0 * d.z()).norm());
    }
    const double fast = set.factor(o);
    EXPECT_NEAR(fast, brute, 1e-12 + 1e-9 * brute) << o.transpose();
  }
}

// A trajectory one storey below an observer (a slab between) did not explore
// where it stands: vertical distance counts vertical_weight times over.
TEST(FrontierDiscount, AStoreyBelowCountsForNothing) {
  const Vec3 o(0, 0, 3.5);
  DiscountSet set;
  set.add(DiscountPointKind::kTrajectory, 1, Vec3(0, 0, 0));    // right below: 10.5 m
  set.add(DiscountPointKind::kTrajectory, 1, Vec3(2, 0, 2.5));  // a stair below: |(2, 3)|
  set.add(DiscountPointKind::kTrajectory, 2, Vec3(0, 1, 3.5));  // the same floor: 1 m
  set.add_failed_goal(2, Vec3(0, 0, 6.3));                      // the storey above: 8.4 m
  const double stair = discount_factor(0.2, 6, std::sqrt(13.0));
  const double same = discount_factor(0.2, 6, 1.0);
  EXPECT_NEAR(set.factor(o), stair * same, 1e-12);
  // The paper's plain distance: the storeys below and above discount too.
  DiscountOptions plain;
  plain.vertical_weight = 1.0;
  DiscountSet paper(plain);
  paper.add(DiscountPointKind::kTrajectory, 1, Vec3(0, 0, 0));
  paper.add(DiscountPointKind::kTrajectory, 1, Vec3(2, 0, 2.5));
  paper.add(DiscountPointKind::kTrajectory, 2, Vec3(0, 1, 3.5));
  paper.add_failed_goal(2, Vec3(0, 0, 6.3));
  EXPECT_NEAR(paper.factor(o),
              discount_factor(0.2, 6, 3.5) * discount_factor(0.2, 6, std::sqrt(5.0)) * same *
                  discount_factor(0.2, 6, 2.8),
              1e-12);
  EXPECT_LT(paper.factor(o), 0.5 * set.factor(o));
  // Out of range: below 1 (vertical cheaper than across) or above 10.
  for (const double w : {0.5, 10.5, std::nan("")}) {
    DiscountOptions bad;
    bad.vertical_weight = w;
    ASSERT_FALSE(validate(bad).ok()) << w;
    EXPECT_NE(validate(bad).error().message.find("vertical_weight"), std::string::npos);
  }
}

TEST(FrontierDiscount, OwnCurrentGoalDoesNotDiscountButOthersDo) {
  DiscountSet set;
  const Vec3 o(0, 0, 0);
  set.set_current_goal(1, Vec3(0.5, 0, 0));
  set.set_current_goal(2, Vec3(20, 0, 0));
  const double d05 = discount_factor(0.2, 6, 0.5);
  EXPECT_NEAR(set.factor(o), d05, 1e-12);
  EXPECT_DOUBLE_EQ(set.factor(o, AgentId{1}), 1.0);
  EXPECT_NEAR(set.factor(o, AgentId{2}), d05, 1e-12);
  // Moving a goal replaces it; clearing removes it.
  set.set_current_goal(2, Vec3(1, 0, 0));
  EXPECT_EQ(set.count(DiscountPointKind::kCurrentGoal), 2u);
  EXPECT_NEAR(set.factor(o, AgentId{1}), discount_factor(0.2, 6, 1), 1e-12);
  set.set_current_goal(2, std::nullopt);
  set.set_current_goal(1, std::nullopt);
  EXPECT_EQ(set.count(DiscountPointKind::kCurrentGoal), 0u);
  EXPECT_DOUBLE_EQ(set.factor(o), 1.0);
}

// The trajectory of a frontier's owner does not discount it (its own
// viewpoints say what it has seen); other agents' trajectories, and the
// owner's failed goals, do. DiscountOptions::owner_trajectory counts it.
TEST(FrontierDiscount, TheOwnersTrajectoryLeavesItsFrontiersAlone) {
  const Vec3 o(0, 0, 0);
  const double d1 = discount_factor(0.2, 6, 1.0);
  const double d2 = discount_factor(0.2, 6, 2.0);
  const double d3 = discount_factor(0.2, 6, 3.0);
  for (const bool counted : {false, true}) {
    DiscountOptions opts;
    opts.owner_trajectory = counted;
    DiscountSet set(opts);
    set.add(DiscountPointKind::kTrajectory, 1, Vec3(1, 0, 0));
    set.add(DiscountPointKind::kTrajectory, 2, Vec3(0, 2, 0));
    set.add_failed_goal(1, Vec3(0, -3, 0));
    EXPECT_NEAR(set.factor(o), d1 * d2 * d3, 1e-12);
    EXPECT_NEAR(set.factor(o, AgentId{1}, AgentId{1}), (counted ? d1 : 1.0) * d2 * d3, 1e-12);
    EXPECT_NEAR(set.factor(o, AgentId{1}, AgentId{2}), d1 * (counted ? d2 : 1.0) * d3, 1e-12);
    EXPECT_NEAR(set.factor_of(DiscountPointKind::kTrajectory, o, AgentId{2}, AgentId{1}),
                counted ? d1 * d2 : d2, 1e-12);
    EXPECT_NEAR(set.discounted(10.0, o, std::nullopt, AgentId{3}), 10.0 * d1 * d2 * d3, 1e-12);
  }
}

TEST(FrontierDiscount, FactorOfOneKindCountsOnlyThatKind) {
  DiscountSet L;
  const Vec3 o(1, 1, 0);
  L.add(DiscountPointKind::kTrajectory, 1, Vec3(1, 1, 0));
  L.add_failed_goal(2, Vec3(2, 1, 0));
  const double trajectory = discount_factor(0.2, 6.0, 0.0);
  const double failed = discount_factor(0.2, 6.0, 1.0);
  EXPECT_NEAR(L.factor(o), trajectory * failed, 1e-12);
  EXPECT_NEAR(L.factor_of(DiscountPointKind::kTrajectory, o), trajectory, 1e-12);
  EXPECT_NEAR(L.factor_of(DiscountPointKind::kFailedGoal, o), failed, 1e-12);
  EXPECT_NEAR(L.factor_of(DiscountPointKind::kCurrentGoal, o), 1.0, 1e-12);
}

TEST(FrontierDiscount, PointsMoveWithPoseCorrections) {
  DiscountSet set;
  const auto h = set.add(DiscountPointKind::kTrajectory, 1, Vec3(0, 0, 0));
  EXPECT_NEAR(set.factor(Vec3(0, 0, 0)), 0.2, 1e-12);
  // Across several grid cells.
  ASSERT_TRUE(set.move(h, Vec3(40, 0, 0)));
  EXPECT_DOUBLE_EQ(set.factor(Vec3(0, 0, 0)), 1.0);
  EXPECT_NEAR(set.factor(Vec3(40, 0, 0)), 0.2, 1e-12);
  EXPECT_FALSE(set.move(h + 100, Vec3(0, 0, 0)));
  EXPECT_TRUE(set.remove(h));
  EXPECT_FALSE(set.remove(h));
  EXPECT_DOUBLE_EQ(set.factor(Vec3(40, 0, 0)), 1.0);
}

TEST(FrontierDiscount, SamplerKeepsOnePointPerFiveSeconds) {
  TrajectorySampler s(5.0);
  std::vector<double> kept;
  for (int i = 0; i <= 230; ++i) {
    const double t = 0.1 * i;  // 10 Hz poses for 23 s
    if (s.offer(t)) kept.push_back(t);
  }
  ASSERT_EQ(kept.size(), 5u);
  for (std::size_t i = 0; i < kept.size(); ++i) EXPECT_NEAR(kept[i], 5.0 * i, 1e-9);
  // Irregular times: the first at least 5 s after the last kept one.
  TrajectorySampler irregular(5.0);
  EXPECT_TRUE(irregular.offer(1.0));
  EXPECT_FALSE(irregular.offer(5.9));
  EXPECT_TRUE(irregular.offer(6.3));
  EXPECT_FALSE(irregular.offer(2.0));  // earlier: not kept
  EXPECT_FALSE(irregular.offer(NAN));
  EXPECT_DOUBLE_EQ(irregular.last_kept_s().value(), 6.3);
}

TEST(FrontierDiscount, OfferTrajectorySamplesEachAgentOnItsOwn) {
  DiscountSet set;
  int kept = 0;
  for (int i = 0; i < 100; ++i) {
    const double t = 0.5 * i;  // 50 s
    for (AgentId a : {AgentId{1}, AgentId{2}}) {
      if (set.offer_trajectory(a, t, Vec3(t, 10.0 * a, 0))) ++kept;
    }
  }
  EXPECT_EQ(kept, 2 * 10);  // t = 0, 5, ..., 45 for each
  EXPECT_EQ(set.count(DiscountPointKind::kTrajectory), 20u);
  // A frontier observed where agent 1 drove is discounted by its points only.
  const double f = set.factor(Vec3(20, 10, 0));
  double expected = 1.0;
  for (int k = 0; k < 10; ++k) expected *= discount_factor(0.2, 6, std::abs(5.0 * k - 20.0));
  EXPECT_NEAR(f, expected, 1e-12);
}

}  // namespace
}  // namespace sightline::core
