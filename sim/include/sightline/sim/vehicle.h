#pragma once

// Motion models of the simulated robots (issue 3): a UGV that drives on the
// walkable surface and a UAV that flies in 3-D with a collision sphere and a
// flight-time limit. Both follow waypoint paths from their agent; the
// simulator stops a vehicle that would pass through geometry and reports it
// blocked, since the agent's planning never sees the world mesh (the paper's
// agents plan only from what they sensed, section III).
//
// UGV: moves its ground contact point in x-y towards each waypoint in turn (a
// waypoint's z is ignored: the vehicle's z follows the ground it drives on),
// in sub-steps of at most half a surface cell; each sub-step must land on a
// traversable cell that WalkableSurface::step_to connects to the current one,
// so it never leaves the surface and stops at a wall, an obstacle, a gap
// narrower than width_m, a step higher than max_step_m, a slope steeper than
// max_slope_deg, an edge or a drop. Speed is measured along the ground (3-D).
//
// UAV: moves its centre in 3-D in sub-steps of at most radius_m / 4. A
// sub-step from p to q is allowed when (a) a ray from p along the motion meets
// nothing within |q - p| + radius_m and (b) none of 64 rays from q, in
// directions spread evenly over the sphere (a Fibonacci lattice: every
// direction is within 20 degrees of one of them), meets geometry within
// radius_m. Guarantee: the centre never crosses a surface (however thin), and
// it never comes closer than 0.94 * radius_m - radius_m / 8 (0.82 * radius_m)
// to a surface that is flat over the sphere's size; features thinner than the
// gaps between those rays (about 0.34 * radius_m at the sphere's surface) may
// come nearer. Flight time runs while the UAV is airborne (hovering included,
// from the start); at zero it lands straight down onto the first surface
// below it (kGrounded) and stays there.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/pose.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/vehicle_limits.h"

namespace sightline::sim {

/// Checks every field of the limits against its documented range (see
/// vehicle_limits.h); the message names the field.
core::Status validate(const UgvLimits& limits);
core::Status validate(const UavLimits& limits);

enum class VehicleKind { kUgv, kUav };

enum class MotionStatus {
  kIdle,      ///< No path (initially, after stop() or an empty path).
  kMoving,    ///< Following its path.
  kArrived,   ///< Reached the last waypoint; stays so until the next path.
  kBlocked,   ///< Stopped before geometry; see blocked_reason(). Until the next path.
  kGrounded,  ///< A UAV out of flight time, landed. Final.
};

/// Short stable name, e.g. "blocked".
const char* to_string(MotionStatus status);

/// One simulated vehicle. It keeps pointers to the caster and the surface it
/// was created with: they must outlive it. Copyable.
class Vehicle {
 public:
  /// A UGV standing on the traversable ground under start.position (within
  /// surface.snap_drop_m()); its pose's z is that ground's height and its yaw
  /// start.yaw_rad. `surface` must have been built for `limits` (its limits
  /// are used for the motion). Errors: kInvalidArgument for limits that fail
  /// validate(), limits that differ from the surface's, or a start without
  /// traversable ground; kNonFinite for a non-finite start.
  static core::Result<Vehicle> create_ugv(const UgvLimits& limits, const Pose& start,
                                          const RayCaster& world, const WalkableSurface& surface);

  /// A UAV hovering at start.position. Errors: kInvalidArgument for limits
  /// that fail validate() or a start whose sphere touches geometry (by the
  /// 64-ray test above); kNonFinite for a non-finite start.
  static core::Result<Vehicle> create_uav(const UavLimits& limits, const Pose& start,
                                          const RayCaster& world);

  VehicleKind kind() const { return kind_; }

  /// Replaces the current path (waypoints in order; an empty path stops the
  /// vehicle) and sets kMoving. A grounded UAV ignores it. Errors: kNonFinite
  /// for a non-finite waypoint, in which case nothing changes.
  core::Status set_path(std::vector<core::Vec3> waypoints);

  /// Drops the path; the vehicle halts where it is (kIdle, unless grounded).
  void stop();

  /// Advances the simulation by dt_s seconds at the cruise speed and returns
  /// the status after it. Yaw follows the horizontal direction of motion (it
  /// keeps its value during vertical motion). A dt_s that is not positive and
  /// finite changes nothing.
  MotionStatus step(double dt_s);

  MotionStatus status() const { return status_; }
  /// Ground contact point (UGV) or centre (UAV), and heading.
  const Pose& pose() const { return pose_; }
  /// Length of the motion so far, metres, 3-D (a UAV's landing not included).
  double distance_travelled_m() const { return distance_m_; }
  /// Time spent moving at the cruise speed, seconds: distance_travelled_m()
  /// / speed_mps. A UGV climbs a riser in one sub-step, which may overrun a
  /// step's distance budget slightly; the overrun comes off the next step.
  double time_moving_s() const { return moving_s_; }
  /// A UAV's flight time left, seconds; +inf for a UGV.
  double flight_time_left_s() const { return flight_left_s_; }
  /// Why the vehicle is blocked (empty unless status() is kBlocked).
  const std::string& blocked_reason() const { return blocked_reason_; }
  /// Where the vehicle tried to move when it was blocked (its own intent,
  /// as a bumper would tell it; not where the obstacle is).
  const std::optional<core::Vec3>& blocked_at() const { return blocked_at_; }
  /// Waypoints not yet reached, next first.
  std::vector<core::Vec3> remaining_waypoints() const;

 private:
  Vehicle() = default;
  // Moves along the path for at most `budget_m` metres; returns the metres used.
  double advance_ugv(double budget_m);
  double advance_uav(double budget_m);
  bool uav_clear(const core::Vec3& from, const core::Vec3& to) const;
  bool uav_sphere_clear(const core::Vec3& centre) const;
  void block(std::string reason, const core::Vec3& at);

  VehicleKind kind_ = VehicleKind::kUgv;
  UgvLimits ugv_;
  UavLimits uav_;
  const RayCaster* world_ = nullptr;
  const WalkableSurface* surface_ = nullptr;
  Pose pose_;
  std::size_t cell_ = 0;  // UGV: the surface cell under it
  std::vector<core::Vec3> path_;
  std::size_t next_ = 0;  // index of the next waypoint in path_
  MotionStatus status_ = MotionStatus::kIdle;
  double distance_m_ = 0.0;
  double moving_s_ = 0.0;
  double overrun_m_ = 0.0;  // UGV: motion beyond the last step's budget, paid back next step
  double flight_left_s_ = 0.0;
  std::string blocked_reason_;
  std::optional<core::Vec3> blocked_at_;
};

}  // namespace sightline::sim
