#pragma once

// Range sphere S(a, d_max) (paper III-A.1): points on the sphere of radius
// d_max around the agent, limited to the directions the sensor can see. Those
// that survive the visibility test are maximum-range points no closer surface
// hides: they are frontier points (eq. 6).
//
// Sampling: rings of constant elevation spaced `angular_spacing_deg` apart, the
// first and last ring exactly on the band edges, each ring holding
// ceil(360 cos(elevation) / spacing) points, alternate rings offset by half a
// step so that no four samples are coplanar. The default spacing was chosen by
// measurement (docs/benchmarks.md, "Range sphere density").

#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

struct RangeSphereOptions {
  /// Angle between neighbouring samples, degrees. Range [0.5, 30].
  double angular_spacing_deg = 4.0;
  /// Elevation band of the sensor, degrees above the horizontal plane. A fixed
  /// VLP-16 sees [-15, 15]; the simulator's rotating mount (head tilted 45
  /// degrees) [-60, 60] (sim::swept_elevation_band). Sample no wider than the
  /// sensor sees: sphere points in its blind directions stay visible from
  /// every viewpoint, frontiers no scan can remove. Range [-90, 90].
  double min_elevation_deg = -90.0;
  double max_elevation_deg = 90.0;
  /// Azimuth band, degrees counter-clockwise from the +x axis of the frame the
  /// points are given in, after rotating by the heading passed to
  /// sample_range_sphere(). [-180, 180] is all round. Range [-180, 180].
  double min_azimuth_deg = -180.0;
  double max_azimuth_deg = 180.0;
};

Status validate(const RangeSphereOptions& options);

/// Samples the sphere of radius `radius_m` around `center`. `heading_rad`
/// rotates the azimuth band (the sensor's yaw). Throws std::invalid_argument
/// on options that fail validate().
std::vector<Vec3> sample_range_sphere(const Vec3& center, double radius_m,
                                      const RangeSphereOptions& options, double heading_rad = 0.0);

/// True when the direction `d` (need not be unit) lies in the band.
bool in_sensor_band(const Vec3& d, const RangeSphereOptions& options, double heading_rad = 0.0);

}  // namespace sightline::core
