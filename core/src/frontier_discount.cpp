#include "sightline/core/frontier_discount.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sightline::core {
namespace {

constexpr std::int64_t kCellBias = std::int64_t{1} << 20;  // 21 bits per axis
constexpr std::uint64_t kCellMask = (std::uint64_t{1} << 21) - 1;

std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  auto part = [](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kCellBias, 0, 2 * kCellBias)) &
           kCellMask;
  };
  return part(x) | (part(y) << 21) | (part(z) << 42);
}

std::int64_t cell_coord(double v, double size) {
  const double c = std::floor(v / size);
  return static_cast<std::int64_t>(std::clamp(c, -1e9, 1e9));
}

}  // namespace

Status validate(const DiscountOptions& o) {
  if (!(o.rho >= 0.0 && o.rho <= 1.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "rho must be in [0, 1], got " + std::to_string(o.rho));
  }
  if (!(o.radius_m > 0.0 && o.radius_m <= 1000.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "radius_m must be in (0, 1000], got " + std::to_string(o.radius_m));
  }
  if (!(o.trajectory_interval_s > 0.0 && o.trajectory_interval_s <= 3600.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "trajectory_interval_s must be in (0, 3600], got " +
                          std::to_string(o.trajectory_interval_s));
  }
  if (!(o.vertical_weight >= 1.0 && o.vertical_weight <= 10.0)) {
    return make_error(ErrorCode::kInvalidArgument, "vertical_weight must be in [1, 10], got " +
                                                       std::to_string(o.vertical_weight));
  }
  return Ok{};
}

double discount_factor(double rho, double eta_m, double r_m) {
  const double r = std::max(r_m, 0.0);
  if (!(r < eta_m)) return 1.0;
  const double s = std::sin(std::numbers::pi * r / (2.0 * eta_m));
  return rho + (1.0 - rho) * s * s;
}

double discount_distance(const DiscountOptions& options, const Vec3& a, const Vec3& b) {
  Vec3 d = a - b;
  d.z() *= options.vertical_weight;
  return d.norm();
}

bool TrajectorySampler::offer(double time_s) {
  if (!std::isfinite(time_s)) return false;
  // A relative tolerance keeps 0, 5, 10, ... when samples come at 0.1 s steps.
  if (last_ && time_s < *last_ + interval_s_ * (1.0 - 1e-9)) return false;
  last_ = time_s;
  return true;
}

DiscountSet::DiscountSet(const DiscountOptions& options) : options_(options) {
  if (Status s = validate(options); !s.ok()) throw std::invalid_argument(s.error().message);
}

std::uint64_t DiscountSet::cell_of(const Vec3& p) const {
  const double s = options_.radius_m;
  return pack(cell_coord(p.x(), s), cell_coord(p.y(), s), cell_coord(p.z(), s));
}

void DiscountSet::insert_into_cell(Handle h, std::uint64_t cell) { cells_[cell].push_back(h); }

void DiscountSet::erase_from_cell(Handle h, std::uint64_t cell) {
  auto it = cells_.find(cell);
  if (it == cells_.end()) throw std::logic_error("DiscountSet: point missing from its cell");
  auto& v = it->second;
  const auto pos = std::find(v.begin(), v.end(), h);
  if (pos == v.end()) throw std::logic_error("DiscountSet: point missing from its cell");
  v.erase(pos);
  if (v.empty()) cells_.erase(it);
}

std::optional<DiscountSet::Handle> DiscountSet::offer_trajectory(AgentId agent, double time_s,
                                                                 const Vec3& p) {
  if (!is_finite(p)) return std::nullopt;
  auto it = samplers_.try_emplace(agent, options_.trajectory_interval_s).first;
  if (!it->second.offer(time_s)) return std::nullopt;
  return add(DiscountPointKind::kTrajectory, agent, p);
}

DiscountSet::Handle DiscountSet::add(DiscountPointKind kind, AgentId agent, const Vec3& p) {
  if (!is_finite(p)) throw std::invalid_argument("DiscountSet::add: point is not finite");
  const Handle h = next_++;
  const std::uint64_t cell = cell_of(p);
  points_.emplace(h, Point{kind, agent, p, cell});
  insert_into_cell(h, cell);
  return h;
}

void DiscountSet::set_current_goal(AgentId agent, const std::optional<Vec3>& goal) {
  auto it = current_goals_.find(agent);
  if (it != current_goals_.end()) {
    if (goal && move(it->second, *goal)) return;
    remove(it->second);
    current_goals_.erase(it);
  }
  if (goal) current_goals_[agent] = add(DiscountPointKind::kCurrentGoal, agent, *goal);
}

bool DiscountSet::move(Handle handle, const Vec3& p) {
  if (!is_finite(p)) return false;
  auto it = points_.find(handle);
  if (it == points_.end()) return false;
  const std::uint64_t cell = cell_of(p);
  if (cell != it->second.cell) {
    erase_from_cell(handle, it->second.cell);
    insert_into_cell(handle, cell);
    it->second.cell = cell;
  }
  it->second.p = p;
  return true;
}

bool DiscountSet::remove(Handle handle) {
  auto it = points_.find(handle);
  if (it == points_.end()) return false;
  erase_from_cell(handle, it->second.cell);
  points_.erase(it);
  return true;
}

double DiscountSet::factor(const Vec3& observer, std::optional<AgentId> self,
                           std::optional<AgentId> owner) const {
  return factor_where(observer, self, owner, std::nullopt);
}

double DiscountSet::factor_of(DiscountPointKind kind, const Vec3& observer,
                              std::optional<AgentId> self, std::optional<AgentId> owner) const {
  return factor_where(observer, self, owner, kind);
}

double DiscountSet::factor_where(const Vec3& observer, std::optional<AgentId> self,
                                 std::optional<AgentId> owner,
                                 std::optional<DiscountPointKind> only) const {
  if (options_.owner_trajectory) owner.reset();
  if (!is_finite(observer)) return 1.0;
  const double s = options_.radius_m;
  const std::int64_t cx = cell_coord(observer.x(), s);
  const std::int64_t cy = cell_coord(observer.y(), s);
  const std::int64_t cz = cell_coord(observer.z(), s);
  double product = 1.0;
  for (std::int64_t dz = -1; dz <= 1; ++dz) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(pack(cx + dx, cy + dy, cz + dz));
        if (it == cells_.end()) continue;
        for (const Handle h : it->second) {
          const Point& pt = points_.at(h);
          if (self && pt.kind == DiscountPointKind::kCurrentGoal && pt.agent == *self) continue;
          if (owner && pt.kind == DiscountPointKind::kTrajectory && pt.agent == *owner) continue;
          if (only && pt.kind != *only) continue;
          const double r = discount_distance(options_, pt.p, observer);
          if (r < s) product *= discount_factor(options_.rho, s, r);
        }
      }
    }
  }
  return product;
}

std::size_t DiscountSet::count(DiscountPointKind kind) const {
  return static_cast<std::size_t>(std::count_if(
      points_.begin(), points_.end(), [kind](const auto& kv) { return kv.second.kind == kind; }));
}

}  // namespace sightline::core
