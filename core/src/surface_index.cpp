#include "sightline/core/surface_index.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sightline::core {

namespace {
std::uint64_t pack_cell(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t half = std::int64_t{1} << 20;
  constexpr std::uint64_t mask = (std::uint64_t{1} << 21) - 1;
  return ((static_cast<std::uint64_t>(x + half) & mask) << 42) |
         ((static_cast<std::uint64_t>(y + half) & mask) << 21) |
         (static_cast<std::uint64_t>(z + half) & mask);
}
}  // namespace

std::uint64_t SurfaceIndex::cell_key(const Vec3& p) const {
  return pack_cell(static_cast<std::int64_t>(std::floor(p.x() / cell_)),
                   static_cast<std::int64_t>(std::floor(p.y() / cell_)),
                   static_cast<std::int64_t>(std::floor(p.z() / cell_)));
}

SurfaceIndex::SurfaceIndex(std::span<const Vec3> points, double cell_size_m) : cell_(cell_size_m) {
  if (!(cell_size_m > 0.0)) throw std::invalid_argument("SurfaceIndex: cell size must be > 0");
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    if (points[i].allFinite()) keyed.emplace_back(cell_key(points[i]), i);
  }
  std::sort(keyed.begin(), keyed.end());
  points_.reserve(keyed.size());
  cells_.reserve(keyed.size());
  for (std::size_t i = 0; i < keyed.size();) {
    std::size_t j = i;
    while (j < keyed.size() && keyed[j].first == keyed[i].first) {
      points_.push_back(points[keyed[j].second]);
      ++j;
    }
    cells_.emplace(keyed[i].first,
                   std::make_pair(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)));
    i = j;
  }
}

bool SurfaceIndex::any_within(const Vec3& q, double radius_m) const {
  if (points_.empty() || !q.allFinite()) return false;
  const double r2 = radius_m * radius_m;
  const auto cx = static_cast<std::int64_t>(std::floor(q.x() / cell_));
  const auto cy = static_cast<std::int64_t>(std::floor(q.y() / cell_));
  const auto cz = static_cast<std::int64_t>(std::floor(q.z() / cell_));
  auto probe = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    auto it = cells_.find(pack_cell(x, y, z));
    if (it == cells_.end()) return false;
    for (std::uint32_t k = it->second.first; k < it->second.second; ++k) {
      if ((points_[k] - q).squaredNorm() <= r2) return true;
    }
    return false;
  };
  if (probe(cx, cy, cz)) return true;  // the common case: q on a surface
  for (std::int64_t dx = -1; dx <= 1; ++dx) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        if ((dx || dy || dz) && probe(cx + dx, cy + dy, cz + dz)) return true;
      }
    }
  }
  return false;
}

}  // namespace sightline::core
