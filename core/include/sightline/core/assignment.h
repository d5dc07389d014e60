#pragma once

// Optimal 2-D assignment for rectangular cost matrices (the Jonker-Volgenant
// shortest-augmenting-path method), used for old/new frontier correspondence
// (paper III-B) and, later, for multi-agent task assignment at the server.

#include <cstdint>
#include <limits>
#include <vector>

#include "sightline/core/result.h"

namespace sightline::core {

/// A dense rows x cols cost matrix, row-major.
struct CostMatrix {
  std::size_t rows = 0;
  std::size_t cols = 0;
  std::vector<double> cost;  ///< rows * cols entries; +infinity forbids a pair

  CostMatrix() = default;
  CostMatrix(std::size_t r, std::size_t c, double fill = 0.0)
      : rows(r), cols(c), cost(r * c, fill) {}
  double& at(std::size_t r, std::size_t c) { return cost[r * cols + c]; }
  double at(std::size_t r, std::size_t c) const { return cost[r * cols + c]; }
};

struct Assignment {
  /// Column assigned to each row, or -1 when the row is left unassigned.
  std::vector<std::int32_t> row_to_col;
  /// Row assigned to each column, or -1.
  std::vector<std::int32_t> col_to_row;
  /// Sum of the costs of the assigned pairs.
  double total_cost = 0.0;
};

/// Minimum-cost assignment of rows to columns, each used at most once.
/// With `unassigned_cost` finite, any row may instead stay unassigned at that
/// cost (so pairs dearer than it are never chosen); with it infinite, as many
/// pairs as possible are assigned (min(rows, cols)), forbidden pairs
/// (+infinity) excepted. Errors: NaN or -infinity costs, a size mismatch, or
/// more than 10^8 entries.
Result<Assignment> solve_assignment(
    const CostMatrix& costs, double unassigned_cost = std::numeric_limits<double>::infinity());

}  // namespace sightline::core
