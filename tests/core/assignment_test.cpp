// Rectangular assignment (Jonker-Volgenant) against brute force.
#include "sightline/core/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace sightline::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Best (most pairs when `optional` is infinite, then least cost) over every
// partial injective map rows -> cols, by exhaustive search.
struct Best {
  int pairs = -1;
  double cost = kInf;
};

Best brute_force(const CostMatrix& c, double unassigned) {
  Best best;
  std::vector<char> used(c.cols, 0);
  std::function<void(std::size_t, int, double, double)> go = [&](std::size_t r, int pairs,
                                                                 double cost, double objective) {
    if (r == c.rows) {
      const bool better =
          std::isfinite(unassigned)
              ? objective < best.cost - 1e-9
              : (pairs > best.pairs || (pairs == best.pairs && cost < best.cost - 1e-9));
      if (better) best = {pairs, std::isfinite(unassigned) ? objective : cost};
      return;
    }
    go(r + 1, pairs, cost, objective + (std::isfinite(unassigned) ? unassigned : 0.0));
    for (std::size_t j = 0; j < c.cols; ++j) {
      if (used[j] || !std::isfinite(c.at(r, j))) continue;
      used[j] = 1;
      go(r + 1, pairs + 1, cost + c.at(r, j), objective + c.at(r, j));
      used[j] = 0;
    }
  };
  go(0, 0, 0.0, 0.0);
  return best;
}

void expect_valid(const CostMatrix& c, const Assignment& a) {
  ASSERT_EQ(a.row_to_col.size(), c.rows);
  ASSERT_EQ(a.col_to_row.size(), c.cols);
  double total = 0;
  for (std::size_t r = 0; r < c.rows; ++r) {
    const int j = a.row_to_col[r];
    if (j < 0) continue;
    EXPECT_EQ(a.col_to_row[j], static_cast<int>(r));
    EXPECT_TRUE(std::isfinite(c.at(r, j)));
    total += c.at(r, j);
  }
  EXPECT_NEAR(total, a.total_cost, 1e-9);
}

TEST(Assignment, MatchesBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::uniform_int_distribution<int> dim(1, 6);
  int cases = 0;
  for (int trial = 0; trial < 400; ++trial) {
    CostMatrix c(dim(rng), dim(rng));
    for (double& x : c.cost) x = (rng() % 6 == 0) ? kInf : std::round(u(rng) * 10.0) / 10.0;
    for (const double unassigned : {kInf, 4.0}) {
      auto a = solve_assignment(c, unassigned);
      ASSERT_TRUE(a.ok()) << a.error().message;
      expect_valid(c, *a);
      const Best b = brute_force(c, unassigned);
      int pairs = 0;
      for (const int j : a->row_to_col) pairs += j >= 0 ? 1 : 0;
      if (std::isfinite(unassigned)) {
        const double objective =
            a->total_cost +
            unassigned * static_cast<double>(c.rows - static_cast<std::size_t>(pairs));
        EXPECT_NEAR(objective, b.cost, 1e-9) << "trial " << trial;
      } else {
        EXPECT_EQ(pairs, b.pairs) << "trial " << trial;
        EXPECT_NEAR(a->total_cost, b.cost, 1e-9) << "trial " << trial;
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 800);
}

TEST(Assignment, BeatsGreedyWhereGreedyIsWrong) {
  // Greedy takes (0, 0) = 1 and is then forced into (1, 1) = 10: total 11.
  // Optimal: (0, 1) = 2 and (1, 0) = 2: total 4.
  CostMatrix c(2, 2);
  c.at(0, 0) = 1;
  c.at(0, 1) = 2;
  c.at(1, 0) = 2;
  c.at(1, 1) = 10;
  auto a = solve_assignment(c);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->row_to_col, (std::vector<std::int32_t>{1, 0}));
  EXPECT_DOUBLE_EQ(a->total_cost, 4.0);
}

TEST(Assignment, UnassignedCostLeavesExpensivePairsOut) {
  CostMatrix c(2, 2, 9.0);
  c.at(0, 0) = 1.0;
  auto a = solve_assignment(c, 5.0);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->row_to_col[0], 0);
  EXPECT_EQ(a->row_to_col[1], -1);  // 9 > 5: better unassigned
  EXPECT_DOUBLE_EQ(a->total_cost, 1.0);
}

TEST(Assignment, LargeProblemIsValidAndNoWorseThanGreedy) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  CostMatrix c(150, 220);
  for (double& x : c.cost) x = u(rng);
  auto a = solve_assignment(c);
  ASSERT_TRUE(a.ok());
  expect_valid(c, *a);
  for (const int j : a->row_to_col) EXPECT_GE(j, 0);
  // Greedy row by row.
  std::vector<char> used(c.cols, 0);
  double greedy = 0;
  for (std::size_t r = 0; r < c.rows; ++r) {
    std::size_t best = 0;
    double bc = kInf;
    for (std::size_t j = 0; j < c.cols; ++j) {
      if (!used[j] && c.at(r, j) < bc) bc = c.at(r, j), best = j;
    }
    used[best] = 1;
    greedy += bc;
  }
  EXPECT_LE(a->total_cost, greedy + 1e-9);
}

TEST(Assignment, BadInputIsAnError) {
  CostMatrix c(2, 2, 1.0);
  c.at(1, 1) = std::nan("");
  EXPECT_FALSE(solve_assignment(c).ok());
  c.at(1, 1) = -kInf;
  EXPECT_FALSE(solve_assignment(c).ok());
  CostMatrix wrong(2, 2);
  wrong.cost.pop_back();
  EXPECT_FALSE(solve_assignment(wrong).ok());
  EXPECT_FALSE(solve_assignment(CostMatrix(1, 1), std::nan("")).ok());
  // Empty is fine.
  auto e = solve_assignment(CostMatrix(0, 3));
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->col_to_row.size(), 3u);
}

}  // namespace
}  // namespace sightline::core
