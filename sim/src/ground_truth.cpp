#include "sightline/sim/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "sightline/core/floor.h"

namespace sightline::sim {

namespace {

constexpr std::uint8_t kReachable = 1;
constexpr std::uint8_t kObserved = 2;
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

GroundTruth::GroundTruth(VoxelMask reachable, double sensor_range_m, bool skip_observed_blocks)
    : reachable_(std::move(reachable)),
      range_m_(sensor_range_m),
      skip_blocks_(skip_observed_blocks) {
  if (!std::isfinite(sensor_range_m) || !(sensor_range_m > 0.0) || sensor_range_m > 1e4) {
    throw std::invalid_argument("GroundTruth: sensor_range_m must be in (0, 1e4]");
  }
  if (reachable_.cell_count() == 0) {
    throw std::invalid_argument("GroundTruth: the reachable mask has no cells");
  }
  state_.resize(reachable_.cell_count(), 0);
  const Cell& dims = reachable_.dims();
  block_dims_ = (dims.array() + ((1 << kBlockBits) - 1)) / (1 << kBlockBits);
  unobserved_in_block_.assign(static_cast<std::size_t>(block_dims_.prod()), 0);
  std::size_t i = 0;
  for (int z = 0; z < dims.z(); ++z) {
    for (int y = 0; y < dims.y(); ++y) {
      for (int x = 0; x < dims.x(); ++x, ++i) {
        if (!reachable_.get_index(i)) continue;
        state_[i] = kReachable;
        ++reachable_cells_;
        ++unobserved_in_block_[block_of(Cell(x, y, z))];
      }
    }
  }
  cmu_ = VoxelMask(reachable_.bounds(), kCmuCellM);
  cmu_state_.assign(cmu_.cell_count(), 0);
}

std::size_t GroundTruth::block_of(const Cell& c) const {
  return (static_cast<std::size_t>(c.z() >> kBlockBits) *
              static_cast<std::size_t>(block_dims_.y()) +
          static_cast<std::size_t>(c.y() >> kBlockBits)) *
             static_cast<std::size_t>(block_dims_.x()) +
         static_cast<std::size_t>(c.x() >> kBlockBits);
}

bool GroundTruth::mark(std::vector<std::uint8_t>& cells, std::size_t i, std::uint8_t bit) {
  // A plain (relaxed) look first: most cells a ray crosses are marked already.
  std::atomic_ref<std::uint8_t> cell(cells[i]);
  if ((cell.load(std::memory_order_relaxed) & bit) != 0) return false;
  return (cell.fetch_or(bit, std::memory_order_relaxed) & bit) == 0;
}

void GroundTruth::add_scan(const Scan& scan) { add_rays(scan, 0, scan.points.size()); }

void GroundTruth::add_rays(const Scan& scan, std::size_t first, std::size_t last) {
  if (scan.points.size() != scan.origins.size()) {
    throw std::invalid_argument("GroundTruth::add_rays: " + std::to_string(scan.points.size()) +
                                " points but " + std::to_string(scan.origins.size()) + " origins");
  }
  last = std::min(last, scan.points.size());
  for (std::size_t i = first; i < last; ++i) {
    add_ray(scan.origins[i].cast<double>(), scan.points[i].cast<double>());
  }
}

void GroundTruth::add_ray(const core::Vec3& origin, const core::Vec3& point) {
  if (!origin.allFinite() || !point.allFinite()) return;
  const core::Vec3 d = point - origin;
  const double length = d.norm();
  if (!(length > 0.0)) return;
  if (length > range_m_) {
    if (const std::size_t n = trace(origin, origin + d * (range_m_ / length), false)) {
      observed_cells_.fetch_add(n, std::memory_order_relaxed);
    }
    return;
  }
  if (const std::size_t n = trace(origin, point, true)) {
    observed_cells_.fetch_add(n, std::memory_order_relaxed);
  }
  const Bounds& b = cmu_.bounds();
  if (b.contains(point)) {
    // A return on the bounds' max face belongs to the last cell.
    const Cell c = cmu_.cell_of(point).cwiseMin(cmu_.dims() - Cell::Ones()).cwiseMax(0);
    if (mark(cmu_state_, cmu_.index(c), 1)) cmu_cells_.fetch_add(1, std::memory_order_relaxed);
  }
}

// Amanatides-Woo traversal of the segment origin + t (end - origin), t in
// [0, 1], clipped to the grid. Each visited cell is marked, except the last one
// when the segment ends at a surface inside the grid.
std::size_t GroundTruth::trace(const core::Vec3& origin, const core::Vec3& end,
                               bool ends_at_surface) {
  const core::Vec3 d = end - origin;
  const double cell = reachable_.cell_size();
  const Cell& dims = reachable_.dims();
  const core::Vec3 grid_min = reachable_.bounds().min;
  const core::Vec3 grid_max = grid_min + dims.cast<double>() * cell;

  double t0 = 0.0;
  double t1 = 1.0;
  // A segment inside the grid needs no clipping, and most rays are such:
  // rounding is monotonic, so with min <= origin, end <= max the divisions
  // below give ta <= 0 and tb >= 1 on every axis (fl(max - o) >= fl(end - o)
  // = d), leaving t0 = 0 and t1 = 1 exactly. (An origin on the max face
  // takes the loop, which drops it on an axis the segment does not move
  // along.)
  const bool inside =
      (origin.array() >= grid_min.array()).all() && (origin.array() < grid_max.array()).all() &&
      (end.array() >= grid_min.array()).all() && (end.array() <= grid_max.array()).all();
  for (int a = 0; a < 3 && !inside; ++a) {
    if (d[a] == 0.0) {
      if (origin[a] < grid_min[a] || origin[a] >= grid_max[a]) return 0;
      continue;
    }
    double ta = (grid_min[a] - origin[a]) / d[a];
    double tb = (grid_max[a] - origin[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 < t1)) return 0;
  // The surface cell is only excluded when the surface lies inside the grid.
  const bool skip_last = ends_at_surface && t1 == 1.0;

  const core::Vec3 start = origin + t0 * d;
  Cell c;
  int step[3];
  double t_max[3];
  double t_delta[3];
  std::ptrdiff_t stride[3];
  const std::ptrdiff_t strides[3] = {1, dims.x(), static_cast<std::ptrdiff_t>(dims.x()) * dims.y()};
  for (int a = 0; a < 3; ++a) {
    c[a] = static_cast<int>(std::clamp<std::int64_t>(
        core::floor_to_int((start[a] - grid_min[a]) / cell), 0, dims[a] - 1));
    if (d[a] > 0.0) {
      step[a] = 1;
      t_max[a] = (grid_min[a] + (c[a] + 1) * cell - origin[a]) / d[a];
      t_delta[a] = cell / d[a];
    } else if (d[a] < 0.0) {
      step[a] = -1;
      t_max[a] = (grid_min[a] + c[a] * cell - origin[a]) / d[a];
      t_delta[a] = -cell / d[a];
    } else {
      step[a] = 0;
      t_max[a] = kInf;
      t_delta[a] = kInf;
    }
    stride[a] = step[a] * strides[a];
  }

  auto index = static_cast<std::ptrdiff_t>(reachable_.index(c));
  std::size_t marked = 0;
  constexpr int kSide = 1 << kBlockBits;
  constexpr int kLow = kSide - 1;
  auto pick = [](const double* t) {  // the axis crossed next (ties as below)
    return t[0] < t[1] ? (t[0] < t[2] ? 0 : 2) : (t[1] < t[2] ? 1 : 2);
  };
  bool new_block = skip_blocks_;
  for (;;) {
    if (new_block) {
      new_block = false;
      if (std::atomic_ref<std::uint32_t>(unobserved_in_block_[block_of(c)])
              .load(std::memory_order_relaxed) == 0) {
        // Nothing left to observe in this block: go straight to the crossing
        // that leaves it. Each axis's crossing times are summed exactly as
        // the cell-by-cell walk sums them, so the walk resumes where it would
        // have been.
        int steps_out[3];
        double t_out[3];
        for (int a = 0; a < 3; ++a) {
          if (step[a] == 0) {
            steps_out[a] = 0;
            t_out[a] = kInf;
            continue;
          }
          // (A block at the grid's far face may be cut short by it.)
          steps_out[a] =
              step[a] > 0 ? std::min(kSide - (c[a] & kLow), dims[a] - c[a]) : (c[a] & kLow) + 1;
          t_out[a] = t_max[a];
          for (int k = 1; k < steps_out[a]; ++k) t_out[a] += t_delta[a];
        }
        const int out = pick(t_out);
        if (t_out[out] >= t1) return marked;  // the ray ends inside the block
        for (int a = 0; a < 3; ++a) {
          if (a == out) continue;
          while (t_max[a] < t_out[out]) {
            c[a] += step[a];
            index += stride[a];
            t_max[a] += t_delta[a];
          }
        }
        c[out] += step[out] * steps_out[out];
        if (c[out] < 0 || c[out] >= dims[out]) return marked;  // left the grid
        index += stride[out] * steps_out[out];
        t_max[out] = t_out[out] + t_delta[out];
        new_block = true;
        continue;
      }
    }
    const int axis = pick(t_max);
    const bool last = t_max[axis] >= t1;
    if (!(last && skip_last)) {
      // Only reachable cells count; the reachable bit is never written after
      // construction, so reading it needs no ordering.
      const auto i = static_cast<std::size_t>(index);
      if ((std::atomic_ref<std::uint8_t>(state_[i]).load(std::memory_order_relaxed) & kReachable) !=
              0 &&
          mark(state_, i, kObserved)) {
        ++marked;
        std::atomic_ref<std::uint32_t>(unobserved_in_block_[block_of(c)])
            .fetch_sub(1, std::memory_order_relaxed);
      }
    }
    if (last) return marked;
    c[axis] += step[axis];
    if (c[axis] < 0 || c[axis] >= dims[axis]) return marked;  // rounding at the grid's face
    index += stride[axis];
    t_max[axis] += t_delta[axis];
    new_block = skip_blocks_ && (c[axis] & kLow) == (step[axis] > 0 ? 0 : kLow);
  }
}

double GroundTruth::observed_free_m3() const {
  return static_cast<double>(observed_cells_.load()) * reachable_.cell_volume_m3();
}

double GroundTruth::observed_fraction() const {
  return reachable_cells_ == 0
             ? 0.0
             : static_cast<double>(observed_cells_.load()) / static_cast<double>(reachable_cells_);
}

double GroundTruth::cmu_volume_m3() const {
  return static_cast<double>(cmu_cells_.load()) * kCmuCellM * kCmuCellM * kCmuCellM;
}

double GroundTruth::reachable_m3() const {
  return static_cast<double>(reachable_cells_) * reachable_.cell_volume_m3();
}

bool GroundTruth::observed(const Cell& c) const {
  return reachable_.in_bounds(c) && (state_[reachable_.index(c)] & kObserved) != 0;
}

VoxelMask GroundTruth::observed_mask() const {
  VoxelMask out(reachable_.bounds(), reachable_.cell_size());
  for (std::size_t i = 0; i < state_.size(); ++i) {
    if ((state_[i] & kObserved) != 0) out.set_index(i);
  }
  return out;
}

bool GroundTruth::has_return_near(const core::Vec3& p) const {
  if (!p.allFinite() || !cmu_.bounds().contains(p)) return false;
  return cmu_state_[cmu_.index(cmu_.cell_of(p).cwiseMin(cmu_.dims() - Cell::Ones()).cwiseMax(0))] !=
         0;
}

void GroundTruth::add_distance(std::size_t agent, double metres) {
  if (!std::isfinite(metres) || metres < 0.0) {
    throw std::invalid_argument("GroundTruth::add_distance: distance must be finite and >= 0");
  }
  if (agent >= kMaxAgents) {
    throw std::invalid_argument("GroundTruth::add_distance: agent index " + std::to_string(agent) +
                                " out of range");
  }
  if (agent >= distance_m_.size()) distance_m_.resize(agent + 1, 0.0);
  distance_m_[agent] += metres;
}

double GroundTruth::distance_m(std::size_t agent) const {
  return agent < distance_m_.size() ? distance_m_[agent] : 0.0;
}

double GroundTruth::total_distance_m() const {
  double total = 0.0;
  for (const double d : distance_m_) total += d;
  return total;
}

GroundTruthSample GroundTruth::sample(double time_s) {
  if (!std::isfinite(time_s)) throw std::invalid_argument("GroundTruth::sample: time not finite");
  if (!timeline_.empty() && time_s < timeline_.back().time_s) {
    throw std::invalid_argument("GroundTruth::sample: time " + std::to_string(time_s) +
                                " s is earlier than the previous sample's");
  }
  const GroundTruthSample s{time_s, observed_free_m3(), observed_fraction(), cmu_volume_m3(),
                            total_distance_m()};
  timeline_.push_back(s);
  return s;
}

}  // namespace sightline::sim
