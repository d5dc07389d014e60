#pragma once

// Planar pose of a simulated sensor or vehicle: a position and a heading. The
// simulated robots drive on floors, so roll and pitch are left out; a tilted
// sensor mount is a LiDAR option, not part of the pose.

#include <cmath>
#include <numbers>

#include "sightline/core/geometry.h"

namespace sightline::sim {

/// Position in metres (world frame, z up) and heading in radians,
/// counter-clockwise about +z from the world +x axis.
struct Pose {
  core::Vec3 position = core::Vec3::Zero();
  double yaw_rad = 0.0;
};

/// `angle_rad` wrapped to [-pi, pi).
inline double wrap_angle(double angle_rad) {
  const double two_pi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad + std::numbers::pi, two_pi);
  if (a < 0.0) a += two_pi;
  return a - std::numbers::pi;
}

/// The pose a fraction of the way from `a` to `b`: position linearly, heading
/// along the shorter arc. fraction 0 gives `a` exactly, 1 gives `b`'s position
/// and `b`'s heading up to a multiple of 2 pi.
inline Pose interpolate(const Pose& a, const Pose& b, double fraction) {
  Pose p;
  p.position = a.position + fraction * (b.position - a.position);
  p.yaw_rad = a.yaw_rad + fraction * wrap_angle(b.yaw_rad - a.yaw_rad);
  return p;
}

}  // namespace sightline::sim
