#pragma once

// Ray casting from a viewpoint against its own visible mesh (paper III-B,
// the NotVis test of eq. 9). The visible mesh of a viewpoint is star-shaped
// about the viewpoint: every ray from it meets the mesh at most once (the mesh
// is the hull of a star-shaped set, mapped back through the kernel). So the
// triangles are binned by direction on a cube map, and a query only tests the
// few triangles of its own direction cell: O(1) per frontier point.

#include <cstdint>
#include <optional>
#include <vector>

#include "sightline/core/geometry.h"

namespace sightline::core {

class StarMeshIndex {
 public:
  StarMeshIndex() = default;
  /// Indexes `triangles` over `vertices` (world frame, as floats) as seen
  /// from `origin`; they are stored relative to it. Degenerate
  /// triangles and triangles through the origin are skipped.
  StarMeshIndex(const Vec3& origin, std::vector<Vec3f> vertices,
                const std::vector<Triangle>& triangles);

  /// Distance from the origin along the ray towards `target` to the first
  /// triangle, or nullopt when the ray misses the mesh (outside a partial field
  /// of view).
  std::optional<double> first_hit(const Vec3& target) const;

  /// NotVis's visibility (eq. 9): `p` was observed from this viewpoint when
  /// the mesh lies at least `margin_m` (eta_vis) beyond it along the ray from
  /// the origin, and p is within `max_range_m` of the origin.
  bool observes(const Vec3& p, double margin_m, double max_range_m) const;

  const Vec3& origin() const { return origin_; }
  std::size_t triangle_count() const { return tris_.size(); }
  /// The indexed mesh: vertices relative to origin(), and the triangles kept
  /// (degenerate ones and those through the origin are not).
  const std::vector<Vec3f>& relative_vertices() const { return vertices_; }
  const std::vector<Triangle>& triangles() const { return tris_; }
  /// Bytes held, for memory accounting.
  std::size_t memory_bytes() const;

  static constexpr int kCells = 32;  ///< per cube-face side (about 2.8 degrees)

 private:
  static int cell_of(const Vec3& d);
  Vec3 origin_ = Vec3::Zero();
  std::vector<Vec3f> vertices_;  // relative to origin_
  std::vector<Triangle> tris_;
  std::vector<std::uint32_t> cell_start_;  // CSR over 6 * kCells^2 cells
  std::vector<std::uint32_t> cell_tris_;
};

}  // namespace sightline::core
