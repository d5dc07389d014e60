#pragma once

// Odometry drift for the simulated vehicles: turns the true poses of a
// vehicle into the drifting estimate its onboard odometry would report, and
// emits periodic correction events, a stand-in for the SLAM loop closures
// that move the paper's trajectory-anchored frontiers and viewpoints (section
// III-B, "SLAM anchoring"), so that anchoring can be tested.
//
// Model: dead reckoning with a random-walk error. Between two updates the
// true pose moves by dp (world frame) and turns by dyaw. The estimate moves
// by R(e_yaw) * dp + n_p and turns by dyaw + n_yaw, where e_yaw is the
// current heading error and
//   n_p   ~ N(0, translation_sigma_per_sqrt_m^2 * |dp|) on each of x, y, z,
//   n_yaw ~ N(0, yaw_sigma_per_sqrt_rad^2 * |dyaw| + yaw_sigma_per_sqrt_m^2 * |dp|).
// So the errors grow with the square root of the distance travelled and the
// angle turned, and a heading error bends the estimated track. No motion, no
// drift. With every sigma zero the estimate equals the true pose exactly.

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "sightline/core/result.h"
#include "sightline/sim/pose.h"
#include "sightline/sim/random.h"

namespace sightline::sim {

/// Parameters of the drift model. The defaults are a lidar-inertial odometry
/// of the paper's kind (about 1 % of distance, 0.5 degree per 10 m).
struct OdometryOptions {
  /// Standard deviation of the position error per axis after 1 m travelled,
  /// metres (it grows as sqrt(distance)). Range [0, 10].
  double translation_sigma_per_sqrt_m = 0.01;
  /// Standard deviation of the heading error after turning 1 rad, radians
  /// (grows as sqrt(angle turned)). Range [0, 10].
  double yaw_sigma_per_sqrt_rad = 0.005;
  /// Standard deviation of the heading error after 1 m travelled, radians
  /// (grows as sqrt(distance)). Range [0, 10].
  double yaw_sigma_per_sqrt_m = 0.0005;
  /// Time between correction events, seconds; 0 = never. Range [0, 1e6].
  double correction_period_s = 0.0;
  /// Seed of the noise: the same seed and the same true poses give the same
  /// estimates.
  std::uint64_t seed = 0;
};

/// Checks every field against its documented range; the message names the field.
core::Status validate(const OdometryOptions& options);

/// A correction event: at time_s the estimate jumped from estimated_before to
/// estimated_after (the true pose at that time: a perfect loop closure).
struct PoseCorrection {
  double time_s = 0.0;
  Pose estimated_before;
  Pose estimated_after;
};

/// What one update gives: the estimated pose after it and a correction, if
/// one fell due at this update (then estimated == correction->estimated_after).
struct OdometryUpdate {
  Pose estimated;
  std::optional<PoseCorrection> correction;
};

/// The odometry of one vehicle. Feed it the vehicle's true pose at each
/// simulation step, in time order.
class Odometry {
 public:
  /// Starts at the true pose `start` at time start_time_s with no error. The
  /// first correction falls due at start_time_s + correction_period_s.
  /// Errors: kInvalidArgument for options that fail validate(); kNonFinite for
  /// a non-finite start or time.
  static core::Result<Odometry> create(const OdometryOptions& options, const Pose& start,
                                       double start_time_s = 0.0);

  /// The true pose at time_s. Adds the drift of the motion since the last
  /// update; then, if a correction is due (time_s has reached the next period
  /// boundary), resets the estimate to the true pose and reports it (one event
  /// per update, however many periods were skipped; the next boundary is the
  /// first one after time_s). Errors: kNonFinite for a non-finite pose or time,
  /// kInvalidArgument for a time before the previous update's.
  core::Result<OdometryUpdate> update(double time_s, const Pose& true_pose);

  /// The current estimate.
  Pose estimated() const;
  /// Estimated minus true position, and estimated minus true heading, now.
  const core::Vec3& position_error() const { return error_position_; }
  double yaw_error_rad() const { return error_yaw_; }
  /// Every correction so far, in time order.
  const std::vector<PoseCorrection>& corrections() const { return corrections_; }

 private:
  Odometry() = default;

  OdometryOptions options_;
  std::mt19937_64 rng_;
  NormalSampler normal_;
  Pose true_pose_;
  double time_s_ = 0.0;
  double next_correction_s_ = 0.0;
  core::Vec3 error_position_ = core::Vec3::Zero();
  double error_yaw_ = 0.0;
  std::vector<PoseCorrection> corrections_;
};

}  // namespace sightline::sim
