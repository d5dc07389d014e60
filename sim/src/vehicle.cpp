#include "sightline/sim/vehicle.h"
#include "generator_common.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <utility>

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

constexpr int kSphereRays = 64;
constexpr double kInf = std::numeric_limits<double>::infinity();

core::Error bad_field(const std::string& field, const std::string& range, double value) {
  return core::make_error(core::ErrorCode::kInvalidArgument,
                          field + " must lie in " + range + ", got " + std::to_string(value));
}

bool in_open_closed(double v, double lo, double hi) { return v > lo && v <= hi; }  // false for NaN

// Unit directions of a Fibonacci lattice on the sphere: every direction lies
// within 20 degrees of one of them (19.5 measured, see vehicle_test.cpp).
const std::array<core::Vec3f, kSphereRays>& sphere_directions() {
  static const std::array<core::Vec3f, kSphereRays> dirs = [] {
    std::array<core::Vec3f, kSphereRays> d;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < kSphereRays; ++i) {
      const double z = 1.0 - 2.0 * (i + 0.5) / kSphereRays;
      const double r = std::sqrt(1.0 - z * z);
      d[static_cast<std::size_t>(i)] =
          core::Vec3f(static_cast<float>(r * std::cos(golden * i)),
                      static_cast<float>(r * std::sin(golden * i)), static_cast<float>(z));
    }
    return d;
  }();
  return dirs;
}

std::string format_point(const core::Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.2f, %.2f, %.2f)", p.x(), p.y(), p.z());
  return buf;
}

std::string format_m(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f m", v);
  return buf;
}

bool same_limits(const UgvLimits& a, const UgvLimits& b) {
  return a.width_m == b.width_m && a.length_m == b.length_m && a.height_m == b.height_m &&
         a.max_step_m == b.max_step_m && a.max_slope_deg == b.max_slope_deg &&
         a.speed_mps == b.speed_mps && a.sensor_height_m == b.sensor_height_m;
}

// Why a UGV on cell `from` cannot move its centre to q.
std::string ugv_block_reason(const WalkableSurface& surface, std::size_t from,
                             const core::Vec3& q) {
  const std::string where = " at " + format_point(q);
  const std::vector<std::size_t> column = surface.column_cells(q);
  if (column.empty()) {
    return surface.bounds().contains(core::Vec3(q.x(), q.y(), surface.bounds().min.z()))
               ? "no ground" + where + " (a hole, a shaft or a drop)"
               : "outside the walkable surface's bounds" + where;
  }
  const double z = surface.cells()[from].point.z();
  const double step = surface.limits().max_step_m;
  std::size_t nearest = column.front();
  for (const std::size_t c : column) {
    if (std::abs(surface.cells()[c].point.z() - z) <
        std::abs(surface.cells()[nearest].point.z() - z)) {
      nearest = c;
    }
  }
  const SurfaceCell& cell = surface.cells()[nearest];
  const double dz = cell.point.z() - z;
  if (std::abs(dz) <= step + 1e-6) {
    switch (cell.state) {
      case SurfaceState::kObstructed:
        return "footprint obstructed" + where +
               " (a wall, an obstacle or a gap narrower than the vehicle)";
      case SurfaceState::kTooSteep:
        return "slope steeper than max_slope_deg" + where;
      case SurfaceState::kUnsupported:
        return "not enough ground under the footprint" + where + " (an edge or a drop)";
      case SurfaceState::kTraversable:
        break;
    }
    return "no connected ground" + where;
  }
  if (dz > 0.0) return "step of " + format_m(dz) + " exceeds max_step_m" + where;
  return "drop of " + format_m(-dz) + where;
}

}  // namespace

core::Status validate(const UgvLimits& l) {
  if (!in_open_closed(l.width_m, 0.1, 3.0)) return bad_field("width_m", "(0.1, 3]", l.width_m);
  if (!in_open_closed(l.length_m, 0.1, 3.0)) return bad_field("length_m", "(0.1, 3]", l.length_m);
  if (!in_open_closed(l.height_m, 0.1, 3.0)) return bad_field("height_m", "(0.1, 3]", l.height_m);
  if (!in_closed(l.max_step_m, 0.0, 1.0)) return bad_field("max_step_m", "[0, 1]", l.max_step_m);
  if (!in_closed(l.max_slope_deg, 0.0, 60.0)) {
    return bad_field("max_slope_deg", "[0, 60]", l.max_slope_deg);
  }
  if (!in_open_closed(l.speed_mps, 0.0, 5.0)) return bad_field("speed_mps", "(0, 5]", l.speed_mps);
  if (!in_open_closed(l.sensor_height_m, 0.0, 3.0)) {
    return bad_field("sensor_height_m", "(0, 3]", l.sensor_height_m);
  }
  return core::Ok{};
}

core::Status validate(const UavLimits& l) {
  if (!in_open_closed(l.radius_m, 0.05, 3.0)) return bad_field("radius_m", "(0.05, 3]", l.radius_m);
  if (!in_open_closed(l.speed_mps, 0.0, 10.0)) {
    return bad_field("speed_mps", "(0, 10]", l.speed_mps);
  }
  if (!in_open_closed(l.max_flight_time_s, 0.0, 7200.0)) {
    return bad_field("max_flight_time_s", "(0, 7200]", l.max_flight_time_s);
  }
  return core::Ok{};
}

const char* to_string(MotionStatus status) {
  switch (status) {
    case MotionStatus::kIdle:
      return "idle";
    case MotionStatus::kMoving:
      return "moving";
    case MotionStatus::kArrived:
      return "arrived";
    case MotionStatus::kBlocked:
      return "blocked";
    case MotionStatus::kGrounded:
      return "grounded";
  }
  return "unknown";
}

core::Result<Vehicle> Vehicle::create_ugv(const UgvLimits& limits, const Pose& start,
                                          const RayCaster& world, const WalkableSurface& surface) {
  if (const core::Status s = validate(limits); !s.ok()) return s.error();
  if (!same_limits(limits, surface.limits())) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "the walkable surface was built for other UGV limits");
  }
  if (!start.position.allFinite() || !std::isfinite(start.yaw_rad)) {
    return core::make_error(core::ErrorCode::kNonFinite, "UGV start pose is not finite");
  }
  const std::optional<std::size_t> cell = surface.cell_below(start.position, surface.snap_drop_m());
  if (!cell) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "UGV start " + format_point(start.position) +
                                " has no traversable ground within " +
                                format_m(surface.snap_drop_m()) + " below it");
  }
  Vehicle v;
  v.kind_ = VehicleKind::kUgv;
  v.ugv_ = limits;
  v.world_ = &world;
  v.surface_ = &surface;
  v.cell_ = *cell;
  v.pose_.position = start.position;
  v.pose_.position.z() = surface.ground_height(*cell, start.position);
  v.pose_.yaw_rad = start.yaw_rad;
  v.flight_left_s_ = kInf;
  return v;
}

core::Result<Vehicle> Vehicle::create_uav(const UavLimits& limits, const Pose& start,
                                          const RayCaster& world) {
  if (const core::Status s = validate(limits); !s.ok()) return s.error();
  if (!start.position.allFinite() || !std::isfinite(start.yaw_rad)) {
    return core::make_error(core::ErrorCode::kNonFinite, "UAV start pose is not finite");
  }
  Vehicle v;
  v.kind_ = VehicleKind::kUav;
  v.uav_ = limits;
  v.world_ = &world;
  v.pose_ = start;
  v.flight_left_s_ = limits.max_flight_time_s;
  if (!v.uav_sphere_clear(start.position)) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "UAV start " + format_point(start.position) + " lies within " +
                                format_m(limits.radius_m) + " of geometry");
  }
  return v;
}

core::Status Vehicle::set_path(std::vector<core::Vec3> waypoints) {
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!waypoints[i].allFinite()) {
      return core::make_error(core::ErrorCode::kNonFinite,
                              "waypoint " + std::to_string(i) + " is not finite");
    }
  }
  if (status_ == MotionStatus::kGrounded) return core::Ok{};
  path_ = std::move(waypoints);
  next_ = 0;
  overrun_m_ = 0.0;
  blocked_reason_.clear();
  blocked_at_.reset();
  status_ = path_.empty() ? MotionStatus::kIdle : MotionStatus::kMoving;
  return core::Ok{};
}

void Vehicle::stop() {
  path_.clear();
  next_ = 0;
  overrun_m_ = 0.0;
  blocked_reason_.clear();
  blocked_at_.reset();
  if (status_ != MotionStatus::kGrounded) status_ = MotionStatus::kIdle;
}

std::vector<core::Vec3> Vehicle::remaining_waypoints() const {
  return {path_.begin() + static_cast<std::ptrdiff_t>(next_), path_.end()};
}

void Vehicle::block(std::string reason, const core::Vec3& at) {
  status_ = MotionStatus::kBlocked;
  blocked_reason_ = std::move(reason);
  blocked_at_ = at;
  path_.clear();
  next_ = 0;
}

MotionStatus Vehicle::step(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s) || status_ == MotionStatus::kGrounded) return status_;
  double dt = dt_s;
  if (kind_ == VehicleKind::kUav) dt = std::min(dt, flight_left_s_);
  if (status_ == MotionStatus::kMoving) {
    const double speed = kind_ == VehicleKind::kUgv ? ugv_.speed_mps : uav_.speed_mps;
    // A UGV's last sub-step of a step may overrun it (a riser is climbed at
    // once); the overrun is paid back from the next step.
    const double budget = speed * dt - overrun_m_;
    if (budget > 0.0) {
      const double used = kind_ == VehicleKind::kUgv ? advance_ugv(budget) : advance_uav(budget);
      overrun_m_ = std::max(0.0, used - budget);
      distance_m_ += used;
      moving_s_ += used / speed;
    } else {
      overrun_m_ = -budget;
    }
  }
  if (kind_ == VehicleKind::kUav) {
    flight_left_s_ -= dt;
    if (flight_left_s_ <= 0.0) {
      flight_left_s_ = 0.0;
      const std::optional<double> down = world_->cast(pose_.position, -core::Vec3::UnitZ(), 1e4);
      if (down && *down > uav_.radius_m) pose_.position.z() -= *down - uav_.radius_m;
      path_.clear();
      next_ = 0;
      blocked_reason_.clear();
      blocked_at_.reset();
      status_ = MotionStatus::kGrounded;
    }
  }
  return status_;
}

double Vehicle::advance_ugv(double budget_m) {
  const WalkableSurface& surface = *surface_;
  const double max_sub = 0.5 * surface.cell_size_m();
  double used = 0.0;
  while (next_ < path_.size()) {
    const core::Vec3& target = path_[next_];
    const Eigen::Vector2d to(target.x() - pose_.position.x(), target.y() - pose_.position.y());
    const double left = to.norm();
    if (left <= 1e-12) {
      ++next_;
      continue;
    }
    const double budget = budget_m - used;
    if (budget <= 1e-12) return used;
    const Eigen::Vector2d dir = to / left;
    double ds = std::min({left, max_sub, budget});
    for (int attempt = 0; attempt < 2; ++attempt) {
      core::Vec3 q = pose_.position;
      const bool reaches = ds >= left;
      if (reaches) {
        q.x() = target.x();
        q.y() = target.y();
      } else {
        q.x() += ds * dir.x();
        q.y() += ds * dir.y();
      }
      const std::optional<std::size_t> cell = surface.step_to(cell_, q);
      if (!cell) {
        block(ugv_block_reason(surface, cell_, q), q);
        return used;
      }
      q.z() = surface.ground_height(*cell, q);
      const double length = (q - pose_.position).norm();
      if (length > budget + 1e-12 && attempt == 0) {
        ds *= budget / length;  // a slope makes the 3-D move longer: shrink it once
        continue;
      }
      pose_.yaw_rad = std::atan2(dir.y(), dir.x());
      pose_.position = q;
      cell_ = *cell;
      used += length;
      if (reaches) ++next_;
      break;
    }
  }
  status_ = MotionStatus::kArrived;
  return used;
}

double Vehicle::advance_uav(double budget_m) {
  const double max_sub = 0.25 * uav_.radius_m;
  double used = 0.0;
  while (next_ < path_.size()) {
    const core::Vec3& target = path_[next_];
    const core::Vec3 to = target - pose_.position;
    const double left = to.norm();
    if (left <= 1e-12) {
      ++next_;
      continue;
    }
    const double budget = budget_m - used;
    if (budget <= 1e-12) return used;
    const core::Vec3 dir = to / left;
    const double ds = std::min({left, max_sub, budget});
    const bool reaches = ds >= left;
    const core::Vec3 q = reaches ? target : core::Vec3(pose_.position + ds * dir);
    if (!uav_clear(pose_.position, q)) {
      block("geometry within radius_m (" + format_m(uav_.radius_m) + ") of " + format_point(q), q);
      return used;
    }
    if (std::hypot(dir.x(), dir.y()) > 1e-6) pose_.yaw_rad = std::atan2(dir.y(), dir.x());
    used += (q - pose_.position).norm();
    pose_.position = q;
    if (reaches) ++next_;
  }
  status_ = MotionStatus::kArrived;
  return used;
}

bool Vehicle::uav_clear(const core::Vec3& from, const core::Vec3& to) const {
  const core::Vec3 d = to - from;
  const double length = d.norm();
  if (length > 0.0 && world_->cast(from, d / length, length + uav_.radius_m)) return false;
  return uav_sphere_clear(to);
}

bool Vehicle::uav_sphere_clear(const core::Vec3& centre) const {
  const std::array<core::Vec3f, kSphereRays>& dirs = sphere_directions();
  std::array<core::Vec3f, kSphereRays> origins;
  origins.fill(centre.cast<float>());
  std::array<float, kSphereRays> hits;
  world_->cast_batch(origins, dirs, static_cast<float>(uav_.radius_m), hits);
  return std::all_of(hits.begin(), hits.end(), [](float t) { return !std::isfinite(t); });
}

}  // namespace sightline::sim
