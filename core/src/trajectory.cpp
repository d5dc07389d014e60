#include "sightline/core/trajectory.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sightline::core {

bool is_rigid(const Eigen::Isometry3d& pose, double tolerance) {
  const Eigen::Matrix4d& m = pose.matrix();
  if (!m.allFinite()) return false;
  if (!(m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).isZero(tolerance)) return false;
  const Mat3 r = m.topLeftCorner<3, 3>();
  if (!(r.transpose() * r - Mat3::Identity()).isZero(tolerance)) return false;
  return std::abs(r.determinant() - 1.0) <= tolerance;
}

namespace {

Status check_pose(const Eigen::Isometry3d& pose, PoseId id) {
  if (!pose.matrix().allFinite()) {
    return make_error(ErrorCode::kNonFinite, "pose " + std::to_string(id) + " is not finite");
  }
  if (!is_rigid(pose)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "pose " + std::to_string(id) + " is not a rigid transform");
  }
  return Ok{};
}

}  // namespace

TrajectoryPose Trajectory::to_pose(const Entry& e) {
  TrajectoryPose p;
  p.id = e.id;
  p.time_s = e.time_s;
  const Eigen::Quaterniond q(e.rotation[0], e.rotation[1], e.rotation[2], e.rotation[3]);
  p.pose = Eigen::Isometry3d::Identity();
  p.pose.linear() = q.toRotationMatrix();
  p.pose.translation() = Vec3(e.translation[0], e.translation[1], e.translation[2]);
  return p;
}

namespace {

void store(const Eigen::Isometry3d& pose, std::array<double, 4>& rotation,
           std::array<double, 3>& translation) {
  // Quaternion of the orthonormalised rotation: tolerated drift (<= 1e-6)
  // does not accumulate.
  const Eigen::Quaterniond q = Eigen::Quaterniond(Mat3(pose.linear())).normalized();
  rotation = {q.w(), q.x(), q.y(), q.z()};
  const Vec3 t = pose.translation();
  translation = {t.x(), t.y(), t.z()};
}

}  // namespace

Status Trajectory::add(PoseId id, double time_s, const Eigen::Isometry3d& pose) {
  if (!std::isfinite(time_s)) {
    return make_error(ErrorCode::kNonFinite,
                      "time of pose " + std::to_string(id) + " is not finite");
  }
  if (!entries_.empty()) {
    const Entry& last = entries_.back();
    if (id <= last.id) {
      return make_error(
          ErrorCode::kInvalidArgument,
          "pose id " + std::to_string(id) + " does not increase over " + std::to_string(last.id));
    }
    if (!(time_s > last.time_s)) {
      return make_error(ErrorCode::kInvalidArgument,
                        "time " + std::to_string(time_s) + " of pose " + std::to_string(id) +
                            " does not increase over " + std::to_string(last.time_s));
    }
  }
  if (Status s = check_pose(pose, id); !s.ok()) return s;
  Entry e{id, time_s, {}, {}};
  store(pose, e.rotation, e.translation);
  entries_.push_back(e);
  return Ok{};
}

const Trajectory::Entry* Trajectory::find_entry(PoseId id) const {
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), id,
                                   [](const Entry& e, PoseId v) { return e.id < v; });
  if (it == entries_.end() || it->id != id) return nullptr;
  return &*it;
}

std::optional<Eigen::Isometry3d> Trajectory::pose(PoseId id) const {
  const Entry* e = find_entry(id);
  if (e == nullptr) return std::nullopt;
  return to_pose(*e).pose;
}

std::optional<TrajectoryPose> Trajectory::find(PoseId id) const {
  const Entry* e = find_entry(id);
  if (e == nullptr) return std::nullopt;
  return to_pose(*e);
}

bool Trajectory::contains(PoseId id) const { return find_entry(id) != nullptr; }

std::optional<TrajectoryPose> Trajectory::latest() const {
  if (entries_.empty()) return std::nullopt;
  return to_pose(entries_.back());
}

std::optional<TrajectoryPose> Trajectory::closest_in_time(double time_s) const {
  if (entries_.empty() || !std::isfinite(time_s)) return std::nullopt;
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), time_s,
                                   [](const Entry& e, double t) { return e.time_s < t; });
  if (it == entries_.end()) return to_pose(entries_.back());
  if (it == entries_.begin()) return to_pose(*it);
  const auto prev = it - 1;
  return to_pose(time_s - prev->time_s <= it->time_s - time_s ? *prev : *it);
}

Status Trajectory::correct(PoseId id, const Eigen::Isometry3d& corrected_pose) {
  const PoseCorrection c{id, corrected_pose};
  return correct_many(std::span<const PoseCorrection>(&c, 1));
}

Status Trajectory::correct_many(std::span<const PoseCorrection> corrections) {
  std::vector<std::size_t> where;
  where.reserve(corrections.size());
  for (const PoseCorrection& c : corrections) {
    const Entry* e = find_entry(c.id);
    if (e == nullptr) {
      return make_error(ErrorCode::kInvalidArgument,
                        "correction of unknown pose " + std::to_string(c.id));
    }
    if (Status s = check_pose(c.pose, c.id); !s.ok()) return s;
    where.push_back(static_cast<std::size_t>(e - entries_.data()));
  }
  if (corrections.empty()) return Ok{};
  for (std::size_t k = 0; k < corrections.size(); ++k) {
    Entry& e = entries_[where[k]];
    store(corrections[k].pose, e.rotation, e.translation);
  }
  ++revision_;
  return Ok{};
}

std::size_t Trajectory::memory_bytes() const { return entries_.capacity() * sizeof(Entry); }

}  // namespace sightline::core
