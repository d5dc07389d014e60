#pragma once

// One agent's trajectory: the poses that frontiers and viewpoints are anchored
// to (paper III-B, "stored relative to the SLAM trajectory at the time of
// observation"). Each pose has a PoseId, a time and its current estimate in
// the world frame. correct() and correct_many() stand in for SLAM loop
// closures: they replace estimates, and everything anchored to a pose follows
// it when mapped to the world through the trajectory.
//
// Kept for the whole mission, so a pose costs a fixed 72 bytes (id, time,
// unit quaternion, translation), whatever the mission length.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

/// A pose of the trajectory as returned by queries.
struct TrajectoryPose {
  PoseId id = 0;
  double time_s = 0.0;                                     ///< mission clock, seconds
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< body to world, current estimate
};

/// A replacement estimate for one pose (one entry of a loop closure).
struct PoseCorrection {
  PoseId id = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< corrected body to world
};

class Trajectory {
 public:
  /// Appends a pose. Errors (kInvalidArgument / kNonFinite) when `id` or
  /// `time_s` does not increase strictly over the latest pose, the time is not
  /// finite, or the pose is not finite or not rigid (rotation part orthonormal
  /// with determinant +1 within 1e-6, last row 0 0 0 1).
  Status add(PoseId id, double time_s, const Eigen::Isometry3d& pose);

  /// The current estimate of pose `id`, or nullopt when there is none.
  std::optional<Eigen::Isometry3d> pose(PoseId id) const;
  /// The full entry of pose `id`, or nullopt.
  std::optional<TrajectoryPose> find(PoseId id) const;
  bool contains(PoseId id) const;
  /// The most recent pose, or nullopt when the trajectory is empty.
  std::optional<TrajectoryPose> latest() const;
  /// The pose whose time is closest to `time_s` (the earlier one on a tie),
  /// or nullopt when empty or `time_s` is not finite.
  std::optional<TrajectoryPose> closest_in_time(double time_s) const;

  /// Replaces the estimate of pose `id`. Errors when the id is unknown or the
  /// pose is not finite or not rigid; then nothing changes.
  Status correct(PoseId id, const Eigen::Isometry3d& corrected_pose);
  /// Replaces several estimates at once (a loop closure), all or none: any
  /// invalid entry (unknown id, bad pose) leaves the trajectory unchanged. A
  /// later entry for the same id wins. The revision changes once.
  Status correct_many(std::span<const PoseCorrection> corrections);

  /// Changes (increases) on every successful correction, never on add():
  /// adding a pose moves nothing already anchored. Dependants cache world
  /// coordinates against it.
  std::uint64_t revision() const { return revision_; }

  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  /// Bytes held by the pose storage (capacity included).
  std::size_t memory_bytes() const;

 private:
  // Plain arrays, not Eigen types: 72 bytes without alignment padding.
  struct Entry {
    PoseId id;
    double time_s;
    std::array<double, 4> rotation;  // unit quaternion w, x, y, z
    std::array<double, 3> translation;
  };
  static TrajectoryPose to_pose(const Entry& e);
  const Entry* find_entry(PoseId id) const;
  std::vector<Entry> entries_;  // sorted by id and by time
  std::uint64_t revision_ = 0;
};

/// True when `pose` is finite and rigid (see Trajectory::add).
bool is_rigid(const Eigen::Isometry3d& pose, double tolerance = 1e-6);

}  // namespace sightline::core
