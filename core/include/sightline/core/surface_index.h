#pragma once

// A hash grid over surface points answering "is any observed surface point
// within r of q?". Used to tell a long mesh edge that runs along an observed
// surface (a floor seen at a grazing angle) from one that spans free space
// (a depth discontinuity), see DiscontinuityOptions::surface_check_radius_m.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sightline/core/geometry.h"

namespace sightline::core {

class SurfaceIndex {
 public:
  SurfaceIndex() = default;
  /// Indexes `points` in cubic cells of `cell_size_m` (> 0).
  SurfaceIndex(std::span<const Vec3> points, double cell_size_m);

  /// True when some indexed point lies within `radius_m` of `q`; radius_m
  /// must not exceed the cell size.
  bool any_within(const Vec3& q, double radius_m) const;

  std::size_t size() const { return points_.size(); }
  double cell_size() const { return cell_; }

 private:
  std::uint64_t cell_key(const Vec3& p) const;
  double cell_ = 1.0;
  std::vector<Vec3> points_;  // sorted by cell
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;
};

}  // namespace sightline::core
