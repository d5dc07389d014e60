#include "sightline/core/assignment.h"

#include <cmath>
#include <string>

namespace sightline::core {

namespace {

// Shortest augmenting paths (Jonker and Volgenant 1987) on an n x m matrix
// with n <= m, all entries finite. Returns the column of every row.
std::vector<std::int32_t> augmenting_paths(const std::vector<double>& a, std::size_t n,
                                           std::size_t m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // 1-based with a virtual column 0, as in the classic formulation.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<std::size_t> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::fill(minv.begin(), minv.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = p[j0];
      double delta = kInf;
      std::size_t j1 = 0;
      const double* row = &a[(i0 - 1) * m];
      for (std::size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = row[j - 1] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<std::int32_t> row_to_col(n, -1);
  for (std::size_t j = 1; j <= m; ++j) {
    if (p[j] != 0) row_to_col[p[j] - 1] = static_cast<std::int32_t>(j - 1);
  }
  return row_to_col;
}

}  // namespace

Result<Assignment> solve_assignment(const CostMatrix& c, double unassigned_cost) {
  if (c.cost.size() != c.rows * c.cols) {
    return make_error(ErrorCode::kInvalidArgument, "cost matrix size does not match rows x cols");
  }
  if (c.cost.size() > 100'000'000) {
    return make_error(ErrorCode::kLimitExceeded, "cost matrix larger than 1e8 entries");
  }
  if (std::isnan(unassigned_cost) || unassigned_cost == -std::numeric_limits<double>::infinity()) {
    return make_error(ErrorCode::kInvalidArgument, "unassigned cost must be a number or +inf");
  }
  double largest = 0.0;
  for (const double x : c.cost) {
    if (std::isnan(x) || x == -std::numeric_limits<double>::infinity()) {
      return make_error(ErrorCode::kInvalidArgument, "cost matrix holds NaN or -infinity");
    }
    if (std::isfinite(x)) largest = std::max(largest, std::abs(x));
  }
  Assignment out;
  out.row_to_col.assign(c.rows, -1);
  out.col_to_row.assign(c.cols, -1);
  if (c.rows == 0 || c.cols == 0) return out;

  // Forbidden pairs and "stay unassigned" become finite stand-ins larger than
  // any sum of real costs, so the solver never prefers them to a real pair.
  const double big = (largest + 1.0) * static_cast<double>(c.rows + c.cols + 1) * 4.0;
  const bool optional_rows = std::isfinite(unassigned_cost);
  const bool transpose = !optional_rows && c.rows > c.cols;
  // Rows of the solved matrix: n <= m. With optional rows, one private dummy
  // column per row carries the unassigned cost.
  const std::size_t n = transpose ? c.cols : c.rows;
  const std::size_t real_m = transpose ? c.rows : c.cols;
  const std::size_t m = optional_rows ? real_m + n : real_m;
  std::vector<double> a(n * m, big);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < real_m; ++j) {
      const double x = transpose ? c.at(j, i) : c.at(i, j);
      a[i * m + j] = std::isfinite(x) ? x : big;
    }
    if (optional_rows) a[i * m + real_m + i] = unassigned_cost;
  }
  const std::vector<std::int32_t> r2c = augmenting_paths(a, n, m);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t j = r2c[i];
    if (j < 0 || static_cast<std::size_t>(j) >= real_m) continue;  // unassigned
    const std::size_t row = transpose ? static_cast<std::size_t>(j) : i;
    const std::size_t col = transpose ? i : static_cast<std::size_t>(j);
    if (!std::isfinite(c.at(row, col))) continue;  // only a forbidden pair was left
    out.row_to_col[row] = static_cast<std::int32_t>(col);
    out.col_to_row[col] = static_cast<std::int32_t>(row);
    out.total_cost += c.at(row, col);
  }
  return out;
}

}  // namespace sightline::core
