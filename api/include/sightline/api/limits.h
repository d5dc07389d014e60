#pragma once

// Limits and tolerances of the wire: what validate() (validate.h) accepts in
// a received sample and what Publication refuses to send. docs/api.md
// "Limits" and "Validation rules" explain each; the IDL's bounds
// (api/idl/*.idl) agree with these and a static_assert checks it.

#include <cstddef>
#include <cstdint>

namespace sightline::api {

/// A viewpoint mesh holds at most this many vertices (Viewpoint_::vertices
/// is bounded to 3 times this many floats). A viewpoint of the test corridor
/// has 4,400 triangles (about 2,200 vertices); 20,000 leaves room for a
/// large hall at 0.3 m voxels. Heavier meshes must be decimated or split.
inline constexpr std::uint32_t kMaxViewpointVertices = 20000;
/// A viewpoint mesh holds at most this many triangles (a closed mesh has
/// about twice as many triangles as vertices).
inline constexpr std::uint32_t kMaxViewpointTriangles = 40000;
/// A command acknowledgement's reason is at most this many bytes of UTF-8.
inline constexpr std::size_t kMaxAckReasonBytes = 256;

/// Positions, means, goals, observers and mesh vertices lie within
/// +-kMaxCoordinateM of the origin on every axis, metres. Finite alone is not
/// enough: core's hash grids turn coordinates into integer cells.
inline constexpr double kMaxCoordinateM = 1.0e6;
/// Non-negative quantities (areas, rewards, lengths, distances, variances
/// and covariance entries in absolute value) are at most this.
inline constexpr double kMaxMagnitude = 1.0e12;
/// Mission-clock stamps lie in [0, kMaxStampS], seconds (about 31 years).
inline constexpr double kMaxStampS = 1.0e9;
/// A heading (yaw) lies within +-kMaxAngleRad; it need not be wrapped.
inline constexpr double kMaxAngleRad = 1.0e3;
/// A simulated mission's coverage series holds at most this many samples
/// (index below it): a sample every 10 s for more than eleven days.
inline constexpr std::uint32_t kMaxCoverageSamples = 100000;
/// An explore-sync duration lies in (0, kMaxExploreSyncS], seconds (a day).
inline constexpr double kMaxExploreSyncS = 86400.0;

/// A covariance is symmetric when |c_ij - c_ji| <= tol * (1 + max |c_kl|)
/// for every pair: the sender computes it symmetric, and moving it to the
/// world frame (R C R^T) leaves differences of a few ulps, far below 1e-9.
inline constexpr double kCovarianceSymmetryTolerance = 1e-9;
/// A covariance is positive semi-definite when its smallest eigenvalue is at
/// least -tol * (1 + largest eigenvalue): a flat frontier patch has a zero
/// eigenvalue that round-off can make slightly negative.
inline constexpr double kCovariancePsdTolerance = 1e-9;
/// A quaternion is a rotation when | |q| - 1 | <= this; it is normalised on
/// conversion (core's Trajectory requires rigid poses to 1e-6).
inline constexpr double kQuaternionNormTolerance = 1e-3;

}  // namespace sightline::api
