#pragma once

// Analytic test scenes: points sampled densely on axis-aligned rectangles
// (walls, floors, boxes) with openings cut out, as a LiDAR at `viewpoint`
// would return them, plus brute-force ray casting against the same geometry.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::test {

using core::Vec3;
using core::Vec3f;

/// Axis-aligned box, used for holes in walls and for solid occluders.
struct Box {
  Vec3 lo, hi;
  bool contains(const Vec3& p, double eps = 0.0) const {
    return (p.array() >= lo.array() - eps).all() && (p.array() <= hi.array() + eps).all();
  }
};

/// A rectangle perpendicular to `axis` at coordinate `at`, spanning [lo, hi]
/// in the other two axes; `holes` (boxes) are cut out of it.
struct Rect {
  int axis;
  double at;
  Vec3 lo, hi;  // only the two in-plane coordinates matter
  std::vector<Box> holes;
};

class Scene {
 public:
  void add(const Rect& r) { rects_.push_back(r); }

  /// Six faces of a closed box (a room seen from inside, or an occluder).
  void add_box(const Box& b, const std::vector<Box>& holes = {}) {
    for (int axis = 0; axis < 3; ++axis) {
      add(Rect{axis, b.lo[axis], b.lo, b.hi, holes});
      add(Rect{axis, b.hi[axis], b.lo, b.hi, holes});
    }
  }

  /// Samples every rectangle on a grid of `spacing` metres with a small
  /// seeded jitter in the plane, so voxels get a well-defined covariance.
  std::vector<Vec3f> sample(double spacing, std::uint32_t seed = 7) const {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.3 * spacing, 0.3 * spacing);
    std::vector<Vec3f> pts;
    for (const Rect& r : rects_) {
      const int u = (r.axis + 1) % 3;
      const int v = (r.axis + 2) % 3;
      const int nu = static_cast<int>(std::ceil((r.hi[u] - r.lo[u]) / spacing));
      const int nv = static_cast<int>(std::ceil((r.hi[v] - r.lo[v]) / spacing));
      for (int i = 0; i <= nu; ++i) {
        for (int j = 0; j <= nv; ++j) {
          Vec3 p;
          p[r.axis] = r.at;
          p[u] = std::clamp(r.lo[u] + i * spacing + jitter(rng), r.lo[u], r.hi[u]);
          p[v] = std::clamp(r.lo[v] + j * spacing + jitter(rng), r.lo[v], r.hi[v]);
          bool in_hole = false;
          for (const Box& h : r.holes) in_hole = in_hole || h.contains(p);
          if (!in_hole) pts.push_back(p.cast<float>());
        }
      }
    }
    return pts;
  }

  /// Keeps only the points a sensor at `eye` would see: the first surface
  /// along each ray (brute force over all rectangles).
  std::vector<Vec3f> visible_from(const std::vector<Vec3f>& pts, const Vec3& eye) const {
    std::vector<Vec3f> out;
    for (const Vec3f& pf : pts) {
      const Vec3 p = pf.cast<double>();
      if (!occluded(eye, p, 1e-6)) out.push_back(pf);
    }
    return out;
  }

  /// True when the open segment eye -> p crosses a rectangle before p.
  bool occluded(const Vec3& eye, const Vec3& p, double eps) const {
    const Vec3 d = p - eye;
    for (const Rect& r : rects_) {
      if (std::abs(d[r.axis]) < 1e-12) continue;
      const double t = (r.at - eye[r.axis]) / d[r.axis];
      if (t <= eps || t >= 1.0 - eps) continue;
      const Vec3 x = eye + t * d;
      const int u = (r.axis + 1) % 3;
      const int v = (r.axis + 2) % 3;
      if (x[u] < r.lo[u] || x[u] > r.hi[u] || x[v] < r.lo[v] || x[v] > r.hi[v]) continue;
      bool in_hole = false;
      for (const Box& h : r.holes) in_hole = in_hole || h.contains(x);
      if (!in_hole) return true;
    }
    return false;
  }

 private:
  std::vector<Rect> rects_;
};

/// A voxel cache filled with the points of `scene` visible from `eye`.
inline core::VoxelCache cache_from(const Scene& scene, const Vec3& eye, double spacing = 0.1) {
  core::VoxelCache cache;
  const auto pts = scene.visible_from(scene.sample(spacing), eye);
  (void)cache.insert(pts, eye.cast<float>());
  return cache;
}

}  // namespace sightline::test
