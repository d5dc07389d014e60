#include "sightline/sim/odometry.h"
#include "generator_common.h"

#include <cmath>
#include <string>

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

core::Error bad_field(const std::string& field, const std::string& range) {
  return core::make_error(core::ErrorCode::kInvalidArgument, field + " must lie in " + range);
}

bool finite_pose(const Pose& p) { return p.position.allFinite() && std::isfinite(p.yaw_rad); }

}  // namespace

core::Status validate(const OdometryOptions& o) {
  if (!in_closed(o.translation_sigma_per_sqrt_m, 0.0, 10.0)) {
    return bad_field("translation_sigma_per_sqrt_m", "[0, 10]");
  }
  if (!in_closed(o.yaw_sigma_per_sqrt_rad, 0.0, 10.0)) {
    return bad_field("yaw_sigma_per_sqrt_rad", "[0, 10]");
  }
  if (!in_closed(o.yaw_sigma_per_sqrt_m, 0.0, 10.0)) {
    return bad_field("yaw_sigma_per_sqrt_m", "[0, 10]");
  }
  if (!in_closed(o.correction_period_s, 0.0, 1e6)) {
    return bad_field("correction_period_s", "[0, 1e6]");
  }
  return core::Ok{};
}

core::Result<Odometry> Odometry::create(const OdometryOptions& options, const Pose& start,
                                        double start_time_s) {
  if (const core::Status s = validate(options); !s.ok()) return s.error();
  if (!finite_pose(start) || !std::isfinite(start_time_s)) {
    return core::make_error(core::ErrorCode::kNonFinite, "odometry start pose or time not finite");
  }
  Odometry o;
  o.options_ = options;
  o.rng_.seed(options.seed);
  o.true_pose_ = start;
  o.time_s_ = start_time_s;
  o.next_correction_s_ = start_time_s + options.correction_period_s;
  return o;
}

Pose Odometry::estimated() const {
  Pose p;
  p.position = true_pose_.position + error_position_;
  p.yaw_rad = true_pose_.yaw_rad + error_yaw_;
  return p;
}

core::Result<OdometryUpdate> Odometry::update(double time_s, const Pose& true_pose) {
  if (!finite_pose(true_pose) || !std::isfinite(time_s)) {
    return core::make_error(core::ErrorCode::kNonFinite, "odometry update pose or time not finite");
  }
  if (time_s < time_s_) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "odometry update at " + std::to_string(time_s) +
                                " s is before the previous one at " + std::to_string(time_s_) +
                                " s");
  }
  const core::Vec3 dp = true_pose.position - true_pose_.position;
  const double distance = dp.norm();
  const double turned = std::abs(wrap_angle(true_pose.yaw_rad - true_pose_.yaw_rad));
  if (distance > 0.0 || turned > 0.0) {
    // The estimate moves by R(e_yaw) * dp: its error grows by (R - I) * dp.
    const double c = std::cos(error_yaw_) - 1.0;
    const double s = std::sin(error_yaw_);
    error_position_.x() += c * dp.x() - s * dp.y();
    error_position_.y() += s * dp.x() + c * dp.y();
    const double sigma_p = options_.translation_sigma_per_sqrt_m * std::sqrt(distance);
    const double sigma_yaw =
        std::sqrt(options_.yaw_sigma_per_sqrt_rad * options_.yaw_sigma_per_sqrt_rad * turned +
                  options_.yaw_sigma_per_sqrt_m * options_.yaw_sigma_per_sqrt_m * distance);
    // Always four draws per moving update, so the stream does not depend on the sigmas.
    const double nx = normal_(rng_);
    const double ny = normal_(rng_);
    const double nz = normal_(rng_);
    const double nyaw = normal_(rng_);
    error_position_ += sigma_p * core::Vec3(nx, ny, nz);
    error_yaw_ += sigma_yaw * nyaw;
  }
  true_pose_ = true_pose;
  time_s_ = time_s;

  OdometryUpdate out;
  if (options_.correction_period_s > 0.0 && time_s >= next_correction_s_) {
    PoseCorrection correction;
    correction.time_s = time_s;
    correction.estimated_before = estimated();
    error_position_.setZero();
    error_yaw_ = 0.0;
    correction.estimated_after = estimated();
    const double periods = std::floor((time_s - next_correction_s_) / options_.correction_period_s);
    next_correction_s_ += (periods + 1.0) * options_.correction_period_s;
    corrections_.push_back(correction);
    out.correction = correction;
  }
  out.estimated = estimated();
  return out;
}

}  // namespace sightline::sim
