#pragma once

// Direct point-cloud visibility (paper III-A.2, eq. 3-5; Katz, Tal and Basri,
// "Direct visibility of point sets", 2007): transform the points about the
// viewpoint with an inversion kernel, take the convex hull of the transformed
// points together with the viewpoint itself, and call visible the input points
// that are hull vertices. The hull's facets not incident to the viewpoint,
// mapped back through the point indices, form a watertight mesh of the visible
// surface.
//
// The viewpoint is always part of the hull input (as Katz et al. do). When the
// points surround the viewpoint (a full range sphere) it is interior and
// changes nothing; when the field of view is partial it closes the hull, and
// its incident facets, which span the unobserved directions, are dropped.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

enum class VisibilityKernel {
  kExponential,    ///< eq. 3: p -> (p - a)/|p - a| * |p - a|^gamma
  kSphericalFlip,  ///< Katz 2007: p -> p + 2 (R - |p|) p/|p|, about a
};

const char* to_string(VisibilityKernel kernel);

struct VisibilityOptions {
  VisibilityKernel kernel = VisibilityKernel::kExponential;
  /// Exponent of the exponential inversion kernel (paper gamma). Range [-1, 0).
  double gamma = -0.018;
  /// Radius R of the spherical flip, metres; must exceed the largest distance
  /// from the viewpoint. 0 selects R = flip_radius_factor * that distance.
  double flip_radius_m = 0.0;
  /// Used when flip_radius_m is 0. Katz et al. take R = 10^k max|p| with k
  /// around 2 to 3 for clean data. Range (1, 1e6].
  double flip_radius_factor = 100.0;
  /// qhull options after "qhull". Only tokens known to keep a 3-D hull with
  /// triangulated output are accepted: Qt Q0 Q3 Q5 Q8 Q11 Q12 QJ Pp Qs.
  /// The default was chosen by measurement (docs/benchmarks.md, "qhull options").
  /// When qhull fails with these (precision trouble without merging), the hull
  /// is retried once with "Qt" alone.
  std::string qhull_options = "Qt Q0 Q3 Q5 Q8";
  /// Input points closer than this to the viewpoint are an error, metres.
  double min_point_distance_m = 1e-6;
  /// Largest accepted input. Range [4, 5e7].
  std::size_t max_points = 5'000'000;
};

Status validate(const VisibilityOptions& options);

struct VisibilityResult {
  /// Indices of the visible input points, ascending.
  std::vector<std::int32_t> visible;
  /// Triangles over visible points (indices into the input), ordered so that
  /// (b - a) x (c - a) faces the viewpoint.
  std::vector<Triangle> triangles;
  /// Options qhull ran with in the end (differs from the requested ones after
  /// a fallback).
  std::string qhull_options_used;
};

/// Applies the configured kernel to `points` about `viewpoint` (eq. 3-4).
/// Exposed for tests and tools; compute_visibility() does this internally.
Result<std::vector<Vec3>> transform_points(std::span<const Vec3> points, const Vec3& viewpoint,
                                           const VisibilityOptions& options);

/// Visible points and the visible mesh of `points` seen from `viewpoint`.
/// Errors: fewer than 4 points, non-finite coordinates, points at the
/// viewpoint, an invalid option, or a hull qhull cannot build (all points
/// coplanar, for instance); the message names the cause.
Result<VisibilityResult> compute_visibility(std::span<const Vec3> points, const Vec3& viewpoint,
                                            const VisibilityOptions& options);

}  // namespace sightline::core
