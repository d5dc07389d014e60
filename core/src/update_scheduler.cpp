#include "sightline/core/update_scheduler.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sightline::core {

namespace {

Status check_range(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    return make_error(ErrorCode::kInvalidArgument,
                      std::string(name) + " must be in [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "], got " + std::to_string(value));
  }
  return Ok{};
}

}  // namespace

Status validate(const UpdateScheduleOptions& o) {
  if (Status s = check_range("min_distance_m", o.min_distance_m, 0.0, 1000.0); !s.ok()) return s;
  if (Status s = check_range("min_interval_s", o.min_interval_s, 0.0, 3600.0); !s.ok()) return s;
  return check_range("viewpoint_spacing_m", o.viewpoint_spacing_m, 0.0, 1000.0);
}

UpdateScheduler::UpdateScheduler(const UpdateScheduleOptions& options) : options_(options) {
  if (Status s = validate(options); !s.ok()) {
    throw std::invalid_argument("UpdateScheduleOptions: " + s.error().message);
  }
}

ScheduleDecision UpdateScheduler::decide(const Vec3& position, double time_s) const {
  ScheduleDecision d;
  if (!position.allFinite() || !std::isfinite(time_s)) return d;
  if (!has_processed_) {
    d.process = true;
  } else {
    const bool moved = (position - last_processed_position_).norm() >= options_.min_distance_m;
    const bool waited = time_s - last_processed_time_s_ >= options_.min_interval_s;
    d.process = moved && waited;
  }
  if (d.process) {
    d.store_viewpoint =
        !has_stored_ || (position - last_stored_position_).norm() >= options_.viewpoint_spacing_m;
  }
  return d;
}

void UpdateScheduler::record(const Vec3& position, double time_s, bool stored_viewpoint) {
  has_processed_ = true;
  last_processed_position_ = position;
  last_processed_time_s_ = time_s;
  if (stored_viewpoint) {
    has_stored_ = true;
    last_stored_position_ = position;
  }
}

ScheduleDecision UpdateScheduler::offer(const Vec3& position, double time_s) {
  const ScheduleDecision d = decide(position, time_s);
  if (d.process) record(position, time_s, d.store_viewpoint);
  return d;
}

void UpdateScheduler::reset() {
  has_processed_ = false;
  has_stored_ = false;
}

}  // namespace sightline::core
