#pragma once

// A dense boolean grid over a box: free space, reachable space, observed
// space of the simulator's ground truth. Cells are cubes of cell_m; cell
// (0, 0, 0) has its minimum corner at bounds.min.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "sightline/core/floor.h"
#include "sightline/core/geometry.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

using Cell = Eigen::Vector3i;

class VoxelMask {
 public:
  VoxelMask() = default;
  /// All cells false. Throws std::invalid_argument for a non-positive cell,
  /// an empty box or more than 2^31 cells.
  VoxelMask(const Bounds& bounds, double cell_m) : bounds_(bounds), cell_(cell_m) {
    if (!(cell_m > 0.0) || !(bounds.max.array() > bounds.min.array()).all()) {
      throw std::invalid_argument("VoxelMask: cell must be > 0 and the box non-empty");
    }
    const core::Vec3 n = (bounds.size() / cell_m).array().ceil();
    if (n.prod() > 2147483647.0) throw std::invalid_argument("VoxelMask: too many cells");
    dims_ = n.cast<int>();
    bits_.assign(static_cast<std::size_t>(dims_.prod()), 0);
  }

  const Bounds& bounds() const { return bounds_; }
  double cell_size() const { return cell_; }
  const Cell& dims() const { return dims_; }
  std::size_t cell_count() const { return bits_.size(); }

  bool in_bounds(const Cell& c) const {
    return (c.array() >= 0).all() && (c.array() < dims_.array()).all();
  }
  /// The cell containing p (may be out of bounds).
  Cell cell_of(const core::Vec3& p) const {
    // floor() without a libm call; a coordinate beyond int's range saturates.
    auto axis = [&](int a) {
      return static_cast<int>(std::clamp<std::int64_t>(
          core::floor_to_int((p[a] - bounds_.min[a]) / cell_), std::numeric_limits<int>::min(),
          std::numeric_limits<int>::max()));
    };
    return Cell(axis(0), axis(1), axis(2));
  }
  core::Vec3 center_of(const Cell& c) const {
    return bounds_.min + (c.cast<double>().array() + 0.5).matrix() * cell_;
  }
  std::size_t index(const Cell& c) const {
    return (static_cast<std::size_t>(c.z()) * static_cast<std::size_t>(dims_.y()) +
            static_cast<std::size_t>(c.y())) *
               static_cast<std::size_t>(dims_.x()) +
           static_cast<std::size_t>(c.x());
  }
  bool get(const Cell& c) const { return in_bounds(c) && bits_[index(c)] != 0; }
  void set(const Cell& c, bool value = true) {
    if (in_bounds(c)) bits_[index(c)] = value ? 1 : 0;
  }
  bool get_index(std::size_t i) const { return bits_[i] != 0; }
  void set_index(std::size_t i, bool value = true) { bits_[i] = value ? 1 : 0; }

  std::size_t count() const {
    std::size_t n = 0;
    for (const std::uint8_t b : bits_) n += b;
    return n;
  }
  double cell_volume_m3() const { return cell_ * cell_ * cell_; }
  double volume_m3() const { return static_cast<double>(count()) * cell_volume_m3(); }

 private:
  Bounds bounds_;
  double cell_ = 1.0;
  Cell dims_ = Cell::Zero();
  std::vector<std::uint8_t> bits_;
};

}  // namespace sightline::sim
