#pragma once

// When to run the sequential frontier update (paper III-B): "repeated after
// moving a distance d_min = 1 m, at a minimum interval of T_min = 0.5 s", and
// "a viewpoint is stored permanently after each d_vp = 5 m of vehicle motion".

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

struct UpdateScheduleOptions {
  /// d_min, metres: an update runs only after the agent moved at least this
  /// far (straight-line) from where the last update ran. Range [0, 1000].
  double min_distance_m = 1.0;
  /// T_min, seconds: and only when at least this long has passed since the
  /// last update. Range [0, 3600].
  double min_interval_s = 0.5;
  /// d_vp, metres: an update stores its viewpoint when the agent moved at
  /// least this far from the last stored viewpoint. Range [0, 1000].
  double viewpoint_spacing_m = 5.0;
};

/// Names the offending field, e.g. "min_distance_m must be in [0, 1000], got -1".
Status validate(const UpdateScheduleOptions& options);

struct ScheduleDecision {
  bool process = false;          ///< run the sequential update for this pose
  bool store_viewpoint = false;  ///< and keep its viewpoint (implies process)
};

/// Decides, pose by pose, whether to run an update and whether to store its
/// viewpoint. The first pose offered always processes and stores. A viewpoint
/// is only stored by an update (its mesh comes from the update), so
/// store_viewpoint implies process; a pose d_vp past the last stored
/// viewpoint that is too close to the last update (in distance or time)
/// waits for the next pose that processes.
class UpdateScheduler {
 public:
  /// Throws std::invalid_argument when `options` fail validate(); callers
  /// that take options from outside validate them first.
  explicit UpdateScheduler(const UpdateScheduleOptions& options = {});

  /// The decision for a pose at `position` (world, metres) and `time_s`,
  /// without recording it. A non-finite position or time never processes.
  ScheduleDecision decide(const Vec3& position, double time_s) const;
  /// Records that an update ran at (position, time_s), storing its viewpoint
  /// when `stored_viewpoint`. Call it after the update succeeded.
  void record(const Vec3& position, double time_s, bool stored_viewpoint);
  /// decide() and, when it processes, record(): the usual call.
  ScheduleDecision offer(const Vec3& position, double time_s);

  /// Forgets everything: the next pose processes and stores.
  void reset();

  const UpdateScheduleOptions& options() const { return options_; }
  bool has_processed() const { return has_processed_; }
  const Vec3& last_processed_position() const { return last_processed_position_; }
  double last_processed_time_s() const { return last_processed_time_s_; }

 private:
  UpdateScheduleOptions options_;
  bool has_processed_ = false;
  bool has_stored_ = false;
  Vec3 last_processed_position_ = Vec3::Zero();
  double last_processed_time_s_ = 0.0;
  Vec3 last_stored_position_ = Vec3::Zero();
};

}  // namespace sightline::core
