#pragma once

// Physical limits of the simulated vehicles. Generated worlds are built to
// these (stairs a UGV can climb, doors it fits through, a shaft only a UAV
// can use) and the motion models enforce them.

namespace sightline::sim {

/// A tracked ground robot in the class of the paper's Superdroid LT2 / OzBot
/// Titan platforms.
struct UgvLimits {
  /// Footprint across and along the direction of travel, metres. It cannot
  /// pass a gap narrower than width_m. Range (0.1, 3].
  double width_m = 0.6;
  double length_m = 0.9;
  /// Height of the body; needs this much headroom, metres. Range (0.1, 3].
  double height_m = 0.7;
  /// Largest vertical step it climbs (a stair riser), metres. Range [0, 1].
  double max_step_m = 0.22;
  /// Steepest slope it drives, averaged over its length, degrees. Range [0, 60].
  double max_slope_deg = 38.0;
  /// Cruise speed, m/s. Range (0, 5].
  double speed_mps = 1.0;
  /// LiDAR height above the ground, metres. Range (0, 3].
  double sensor_height_m = 0.7;
};

/// A multirotor in the class of the paper's Emesent Hovermap.
struct UavLimits {
  /// Radius of the sphere it must keep free of geometry, metres. Range (0.05, 3].
  double radius_m = 0.4;
  /// Cruise speed, m/s. Range (0, 10].
  double speed_mps = 1.5;
  /// Flight time before it must land, seconds. Range (0, 7200].
  double max_flight_time_s = 900.0;
};

}  // namespace sightline::sim
