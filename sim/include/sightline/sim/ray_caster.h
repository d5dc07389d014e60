#pragma once

// Ray casting against a static triangle mesh: the simulator's stand-in for the
// physics of a LiDAR (which surface does each beam hit first, and how far away).
// Backed by Embree 3; no Embree type crosses this header.
//
// The mesh is stored in single precision, so distances are accurate to about
// 1e-6 of the coordinates' magnitude (a few micrometres in a 100 m world).
// Triangles are two-sided: a ray hits a triangle from either side.

#include <cstddef>
#include <memory>
#include <optional>
#include <span>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::sim {

/// First-hit queries against a triangle mesh, built once. Move-only.
///
/// The const query methods may be called from several threads at once. Each
/// caster owns an Embree device configured for one build thread ("threads=1"),
/// so creating many casters starts no thread pool at all. With Debian's Embree
/// (TBB tasking) that setting is a process-wide TBB limit of one worker while
/// any caster exists: code that relies on TBB parallelism should not share a
/// process with the simulator. A moved-from caster may only be destroyed or
/// assigned to.
class RayCaster {
 public:
  /// Builds the acceleration structure over a copy of `mesh`.
  /// Errors: kDegenerateInput for a mesh without vertices or triangles,
  /// kInvalidArgument for a triangle index outside [0, vertices.size()) or a
  /// coordinate beyond +-1e30 m, kNonFinite for a NaN or infinite coordinate,
  /// kLimitExceeded when Embree runs out of memory. Degenerate triangles (zero
  /// area) are accepted and never hit.
  static core::Result<RayCaster> create(const core::TriangleMesh& mesh);

  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Distance in metres from `origin` to the first surface along `unit_dir`
  /// within (0, max_range], or nullopt when nothing is hit. `unit_dir` is
  /// normalised here; a zero or non-finite direction or origin, or a
  /// max_range that is not positive, gives nullopt.
  std::optional<double> cast(const core::Vec3& origin, const core::Vec3& unit_dir,
                             double max_range) const;

  /// Casts origins[i] + t * dirs[i] for every i and writes the first-hit
  /// parameter t in [0, max_range] to out_distance[i], or +inf for no hit. The
  /// parameter is a distance in metres when dirs[i] is a unit vector (the caller
  /// normalises: this is the fast path). Rays with a non-finite origin or
  /// direction give +inf. Uses 16-wide packets on one thread; consecutive rays
  /// that point in similar directions from nearby origins run fastest.
  /// Throws std::invalid_argument if the three spans differ in size.
  void cast_batch(std::span<const core::Vec3f> origins, std::span<const core::Vec3f> dirs,
                  float max_range, std::span<float> out_distance) const;

  /// True when the segment from `a` to `b` crosses a surface, not counting the
  /// first and last `end_margin_m` metres of it (so a point lying on a surface
  /// can be tested for visibility from a sensor with a small margin). A segment
  /// no longer than 2 * end_margin_m is never occluded.
  bool occluded(const core::Vec3& a, const core::Vec3& b, double end_margin_m = 0.0) const;

  /// Number of triangles in the mesh, degenerate ones included.
  std::size_t triangle_count() const;

 private:
  struct Impl;
  explicit RayCaster(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::sim
