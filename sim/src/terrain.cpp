#include "sightline/sim/terrain.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <queue>
#include <string>
#include <utility>

#include "sightline/sim/vehicle.h"

namespace sightline::sim {

namespace {

// Rays restart this far past each hit: coincident faces (a box standing on a
// floor) count once, and every restart makes progress.
constexpr double kHitSkipM = 1e-3;
// Rays start this far outside the bounds so faces on the bounds are hit, and
// hits this far outside still count (single-precision rounding).
constexpr double kRayMarginM = 0.01;
constexpr double kBoundsSlackM = 1e-4;
// Share of the footprint's columns that must have ground (see terrain.h).
constexpr double kSupportFraction = 0.75;
constexpr double kStepEpsilonM = 1e-6;
constexpr std::size_t kMaxColumns = std::size_t{1} << 26;

// A geometry sample in a column: where a ray met a surface.
struct GeometryPoint {
  float x;
  float y;
  float z;
};

core::Error bad_argument(const std::string& message) {
  return core::make_error(core::ErrorCode::kInvalidArgument, message);
}

// Casts a ray from every origin along `dir` over `length` metres, again just
// past every hit, and calls on_hit(ray index, distance from its origin) for
// each hit in order along the ray. Rays go in 16-wide packets, round by round.
template <typename OnHit>
void cast_through(const RayCaster& caster, const std::vector<core::Vec3>& origins,
                  const core::Vec3& dir, double length, OnHit&& on_hit) {
  std::vector<std::size_t> active(origins.size());
  std::iota(active.begin(), active.end(), std::size_t{0});
  std::vector<double> start(origins.size(), 0.0);
  std::vector<core::Vec3f> from;
  std::vector<core::Vec3f> dirs;
  std::vector<float> hit;
  const core::Vec3f dir_f = dir.cast<float>();
  while (!active.empty()) {
    from.resize(active.size());
    dirs.assign(active.size(), dir_f);
    hit.resize(active.size());
    for (std::size_t k = 0; k < active.size(); ++k) {
      from[k] = (origins[active[k]] + start[active[k]] * dir).cast<float>();
    }
    caster.cast_batch(from, dirs, static_cast<float>(length + 1.0), hit);
    std::size_t kept = 0;
    for (std::size_t k = 0; k < active.size(); ++k) {
      const std::size_t ray = active[k];
      if (!std::isfinite(hit[k])) continue;
      const double t = start[ray] + static_cast<double>(hit[k]);
      if (t > length) continue;
      on_hit(ray, t);
      start[ray] = t + kHitSkipM;
      active[kept++] = ray;
    }
    active.resize(kept);
  }
}

}  // namespace

const char* to_string(SurfaceState state) {
  switch (state) {
    case SurfaceState::kTraversable:
      return "traversable";
    case SurfaceState::kTooSteep:
      return "too_steep";
    case SurfaceState::kUnsupported:
      return "unsupported";
    case SurfaceState::kObstructed:
      return "obstructed";
  }
  return "unknown";
}

core::Result<WalkableSurface> WalkableSurface::build(const RayCaster& world, const Bounds& bounds,
                                                     const UgvLimits& limits, double cell_m) {
  if (const core::Status s = validate(limits); !s.ok()) return s.error();
  if (!bounds.min.allFinite() || !bounds.max.allFinite() ||
      !(bounds.max.array() > bounds.min.array()).all()) {
    return bad_argument("bounds must be finite with min < max on every axis");
  }
  if (!(cell_m >= 0.02 && cell_m <= 1.0)) {
    return bad_argument("cell_m must lie in [0.02, 1], got " + std::to_string(cell_m));
  }
  if (cell_m > 0.5 * limits.width_m) {
    return bad_argument("cell_m must not exceed width_m / 2");
  }
  const core::Vec3 size = bounds.size();
  const double nx_d = std::ceil(size.x() / cell_m);
  const double ny_d = std::ceil(size.y() / cell_m);
  const double nz_d = std::ceil(size.z() / cell_m);
  const double limit = static_cast<double>(kMaxColumns);
  if (nx_d * ny_d > limit || nx_d * nz_d > limit || ny_d * nz_d > limit) {
    return core::make_error(core::ErrorCode::kLimitExceeded,
                            "walkable surface: more than 2^26 columns or rays at this cell size");
  }

  WalkableSurface s;
  s.bounds_ = bounds;
  s.limits_ = limits;
  s.cell_ = cell_m;
  s.nx_ = static_cast<int>(nx_d);
  s.ny_ = static_cast<int>(ny_d);
  const int nx = s.nx_;
  const int ny = s.ny_;
  const int nz = static_cast<int>(nz_d);
  const auto columns = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  auto centre_x = [&](int i) { return bounds.min.x() + (i + 0.5) * cell_m; };
  auto centre_y = [&](int j) { return bounds.min.y() + (j + 0.5) * cell_m; };
  auto level_z = [&](int k) { return bounds.min.z() + (k + 0.5) * cell_m; };
  auto column = [&](int i, int j) {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i);
  };
  auto index_along = [&](double v, double lo, int n) {
    return std::clamp(static_cast<int>(std::floor((v - lo) / cell_m)), 0, n - 1);
  };

  // 1. Down every column: all surfaces over it, highest first.
  std::vector<std::pair<std::uint32_t, double>> column_hits;  // (column, z)
  std::vector<std::pair<std::uint32_t, GeometryPoint>> geometry;
  {
    std::vector<core::Vec3> origins;
    origins.reserve(columns);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        origins.emplace_back(centre_x(i), centre_y(j), bounds.max.z() + kRayMarginM);
      }
    }
    const double top = bounds.max.z() + kRayMarginM;
    cast_through(world, origins, -core::Vec3::UnitZ(), size.z() + 2.0 * kRayMarginM,
                 [&](std::size_t ray, double t) {
                   const double z = top - t;
                   if (z < bounds.min.z() - kBoundsSlackM || z > bounds.max.z() + kBoundsSlackM)
                     return;
                   const auto c = static_cast<std::uint32_t>(ray);
                   column_hits.emplace_back(c, z);
                   geometry.emplace_back(c, GeometryPoint{static_cast<float>(origins[ray].x()),
                                                          static_cast<float>(origins[ray].y()),
                                                          static_cast<float>(z)});
                 });
  }
  // 2. Horizontal rays along x (one per row and level) and along y (one per
  // column of the grid and level): the sides of walls, jambs and obstacles.
  {
    std::vector<core::Vec3> origins;
    origins.reserve(static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz));
    std::vector<int> row;
    for (int k = 0; k < nz; ++k) {
      for (int j = 0; j < ny; ++j) {
        origins.emplace_back(bounds.min.x() - kRayMarginM, centre_y(j), level_z(k));
        row.push_back(j);
      }
    }
    cast_through(world, origins, core::Vec3::UnitX(), size.x() + 2.0 * kRayMarginM,
                 [&](std::size_t ray, double t) {
                   const double x = origins[ray].x() + t;
                   if (x < bounds.min.x() - kBoundsSlackM || x > bounds.max.x() + kBoundsSlackM)
                     return;
                   const int i = index_along(x, bounds.min.x(), nx);
                   geometry.emplace_back(
                       static_cast<std::uint32_t>(column(i, row[ray])),
                       GeometryPoint{static_cast<float>(x), static_cast<float>(origins[ray].y()),
                                     static_cast<float>(origins[ray].z())});
                 });
    origins.clear();
    row.clear();
    for (int k = 0; k < nz; ++k) {
      for (int i = 0; i < nx; ++i) {
        origins.emplace_back(centre_x(i), bounds.min.y() - kRayMarginM, level_z(k));
        row.push_back(i);
      }
    }
    cast_through(world, origins, core::Vec3::UnitY(), size.y() + 2.0 * kRayMarginM,
                 [&](std::size_t ray, double t) {
                   const double y = origins[ray].y() + t;
                   if (y < bounds.min.y() - kBoundsSlackM || y > bounds.max.y() + kBoundsSlackM)
                     return;
                   const int j = index_along(y, bounds.min.y(), ny);
                   geometry.emplace_back(
                       static_cast<std::uint32_t>(column(row[ray], j)),
                       GeometryPoint{static_cast<float>(origins[ray].x()), static_cast<float>(y),
                                     static_cast<float>(origins[ray].z())});
                 });
  }
  // Stable: a column's hits stay highest first.
  std::stable_sort(column_hits.begin(), column_hits.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::sort(geometry.begin(), geometry.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : a.second.z < b.second.z;
  });
  std::vector<std::uint32_t> geometry_begin(columns + 1, 0);
  for (const auto& g : geometry) ++geometry_begin[g.first + 1];
  std::partial_sum(geometry_begin.begin(), geometry_begin.end(), geometry_begin.begin());

  // 3. Candidate ground: a hit with height_m of free column above it.
  s.column_begin_.assign(columns + 1, 0);
  for (std::size_t h = 0; h < column_hits.size(); ++h) {
    const auto [c, z] = column_hits[h];
    const bool first_in_column = h == 0 || column_hits[h - 1].first != c;
    const double above = first_in_column ? std::max(bounds.max.z(), z) : column_hits[h - 1].second;
    if (above - z < limits.height_m) continue;
    SurfaceCell cell;
    const int i = static_cast<int>(c % static_cast<std::uint32_t>(nx));
    const int j = static_cast<int>(c / static_cast<std::uint32_t>(nx));
    cell.point = core::Vec3(centre_x(i), centre_y(j), z);
    cell.headroom_m = above - z;
    s.cells_.push_back(cell);
    s.column_index_.push_back(c);
    ++s.column_begin_[c + 1];
  }
  std::partial_sum(s.column_begin_.begin(), s.column_begin_.end(), s.column_begin_.begin());

  // 4. Slope, support and footprint of every candidate.
  const double fit_radius = 0.5 * limits.length_m;
  const double foot_radius = 0.5 * limits.width_m;
  const int fit_cells = static_cast<int>(std::ceil(fit_radius / cell_m));
  const int foot_cells = static_cast<int>(std::ceil(foot_radius / cell_m)) + 1;
  const int side = 2 * fit_cells + 1;
  constexpr double kUnvisited = std::numeric_limits<double>::infinity();
  std::vector<double> window(static_cast<std::size_t>(side * side));  // grown height per column
  std::vector<std::pair<int, int>> grow;
  std::vector<char> in_fit(window.size());  // window offsets within fit_radius / foot_radius
  std::vector<char> in_foot(window.size());
  for (int wj = -fit_cells; wj <= fit_cells; ++wj) {
    for (int wi = -fit_cells; wi <= fit_cells; ++wi) {
      const double d = std::hypot(wi * cell_m, wj * cell_m);
      const auto w = static_cast<std::size_t>((wj + fit_cells) * side + wi + fit_cells);
      in_fit[w] = d <= fit_radius + 1e-9 ? 1 : 0;
      in_foot[w] = d <= foot_radius + 1e-9 ? 1 : 0;
    }
  }
  for (std::size_t n = 0; n < s.cells_.size(); ++n) {
    SurfaceCell& cell = s.cells_[n];
    const std::uint32_t c = s.column_index_[n];
    const int ci = static_cast<int>(c % static_cast<std::uint32_t>(nx));
    const int cj = static_cast<int>(c / static_cast<std::uint32_t>(nx));
    const double g = cell.point.z();

    // Grow the cell's surface over the window: from column to neighbouring
    // column through candidates at most max_step_m apart, so that only ground
    // joined to this cell counts (not a floor beyond a high step, nor the
    // hollow inside a solid standing next to it).
    std::fill(window.begin(), window.end(), kUnvisited);
    window[static_cast<std::size_t>(fit_cells * side + fit_cells)] = 0.0;
    grow.assign(1, {0, 0});
    for (std::size_t q = 0; q < grow.size(); ++q) {
      const auto [qi, qj] = grow[q];
      const double qz = window[static_cast<std::size_t>((qj + fit_cells) * side + qi + fit_cells)];
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int wi = qi + di;
          const int wj = qj + dj;
          if (std::abs(wi) > fit_cells || std::abs(wj) > fit_cells) continue;
          const auto w = static_cast<std::size_t>((wj + fit_cells) * side + wi + fit_cells);
          if (in_fit[w] == 0) continue;
          double& slot = window[w];
          if (slot != kUnvisited) continue;
          const int i = ci + wi;
          const int j = cj + wj;
          if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
          const std::size_t col = column(i, j);
          double best = kUnvisited;
          for (std::uint32_t m = s.column_begin_[col]; m < s.column_begin_[col + 1]; ++m) {
            const double dz = s.cells_[m].point.z() - g;
            if (std::abs(dz - qz) <= limits.max_step_m + kStepEpsilonM &&
                std::abs(dz - qz) < std::abs(best - qz)) {
              best = dz;
            }
          }
          if (best == kUnvisited) continue;
          slot = best;
          grow.push_back({wi, wj});
        }
      }
    }
    int foot_total = 0;
    int foot_found = 0;
    for (std::size_t w = 0; w < window.size(); ++w) {
      if (in_foot[w] == 0) continue;
      ++foot_total;
      if (window[w] != kUnvisited) ++foot_found;
    }
    // Least squares z = a + b dx + c dy over the grown samples.
    double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0, sz = 0.0, szx = 0.0, szy = 0.0;
    for (const auto& [wi, wj] : grow) {
      const double z = window[static_cast<std::size_t>((wj + fit_cells) * side + wi + fit_cells)];
      const double x = wi * cell_m;
      const double y = wj * cell_m;
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      syy += y * y;
      sz += z;
      szx += z * x;
      szy += z * y;
    }
    Eigen::Matrix3d normal;
    normal << static_cast<double>(grow.size()), sx, sy, sx, sxx, sxy, sy, sxy, syy;
    const Eigen::Vector3d rhs(sz, szx, szy);
    if (static_cast<double>(foot_found) < kSupportFraction * static_cast<double>(foot_total)) {
      cell.state = SurfaceState::kUnsupported;
      continue;
    }
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
    if (lu.rank() < 3) {
      cell.state = SurfaceState::kUnsupported;
      continue;
    }
    const Eigen::Vector3d plane = lu.solve(rhs);  // offset at the centre, dz/dx, dz/dy
    cell.gradient_x = plane.y();
    cell.gradient_y = plane.z();
    cell.slope_deg = std::atan(std::hypot(plane.y(), plane.z())) * 180.0 / std::numbers::pi;
    if (cell.slope_deg > limits.max_slope_deg) {
      cell.state = SurfaceState::kTooSteep;
      continue;
    }
    cell.state = SurfaceState::kTraversable;
    const double r2 = foot_radius * foot_radius;
    const double tilt = std::hypot(plane.y(), plane.z()) * (foot_radius + cell_m);
    const double band_lo = g + plane.x() + limits.max_step_m - tilt;
    const double band_hi = g + plane.x() + limits.height_m + tilt;
    for (int dj = -foot_cells; dj <= foot_cells && cell.state == SurfaceState::kTraversable; ++dj) {
      for (int di = -foot_cells; di <= foot_cells; ++di) {
        const int i = ci + di;
        const int j = cj + dj;
        if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
        const std::size_t col = column(i, j);
        bool hit = false;
        // Points sorted by z: only those in the band the plane can reach.
        const auto first = std::lower_bound(
            geometry.begin() + geometry_begin[col], geometry.begin() + geometry_begin[col + 1],
            band_lo, [](const auto& e, double z) { return static_cast<double>(e.second.z) < z; });
        const auto first_index = static_cast<std::uint32_t>(first - geometry.begin());
        for (std::uint32_t m = first_index; m < geometry_begin[col + 1]; ++m) {
          const GeometryPoint& p = geometry[m].second;
          if (static_cast<double>(p.z) > band_hi) break;
          const double dx = static_cast<double>(p.x) - cell.point.x();
          const double dy = static_cast<double>(p.y) - cell.point.y();
          if (dx * dx + dy * dy >= r2) continue;
          const double rel =
              static_cast<double>(p.z) - (g + plane.x() + plane.y() * dx + plane.z() * dy);
          if (rel > limits.max_step_m && rel <= limits.height_m) {
            hit = true;
            break;
          }
        }
        if (hit) {
          cell.state = SurfaceState::kObstructed;
          break;
        }
      }
    }
  }

  // 5. Connected components of traversable cells.
  std::vector<std::size_t> queue;
  for (std::size_t seed = 0; seed < s.cells_.size(); ++seed) {
    if (s.cells_[seed].state != SurfaceState::kTraversable || s.cells_[seed].component >= 0) {
      continue;
    }
    const auto label = static_cast<std::int32_t>(s.component_sizes_.size());
    s.component_sizes_.push_back(0);
    queue.assign(1, seed);
    s.cells_[seed].component = label;
    while (!queue.empty()) {
      const std::size_t n = queue.back();
      queue.pop_back();
      ++s.component_sizes_.back();
      const std::uint32_t c = s.column_index_[n];
      const int ci = static_cast<int>(c % static_cast<std::uint32_t>(nx));
      const int cj = static_cast<int>(c / static_cast<std::uint32_t>(nx));
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int i = ci + di;
          const int j = cj + dj;
          if ((di == 0 && dj == 0) || i < 0 || j < 0 || i >= nx || j >= ny) continue;
          const std::size_t col = column(i, j);
          for (std::uint32_t m = s.column_begin_[col]; m < s.column_begin_[col + 1]; ++m) {
            SurfaceCell& other = s.cells_[m];
            if (other.state != SurfaceState::kTraversable || other.component >= 0) continue;
            if (std::abs(other.point.z() - s.cells_[n].point.z()) >
                limits.max_step_m + kStepEpsilonM) {
              continue;
            }
            other.component = label;
            queue.push_back(m);
          }
        }
      }
    }
  }
  s.traversable_ =
      std::accumulate(s.component_sizes_.begin(), s.component_sizes_.end(), std::size_t{0});
  return s;
}

std::optional<std::size_t> WalkableSurface::column_of(const core::Vec3& p) const {
  if (!p.allFinite()) return std::nullopt;
  const double fx = std::floor((p.x() - bounds_.min.x()) / cell_);
  const double fy = std::floor((p.y() - bounds_.min.y()) / cell_);
  if (fx < 0.0 || fy < 0.0 || fx >= nx_ || fy >= ny_) return std::nullopt;
  return static_cast<std::size_t>(fy) * static_cast<std::size_t>(nx_) +
         static_cast<std::size_t>(fx);
}

std::vector<std::size_t> WalkableSurface::column_cells(const core::Vec3& p) const {
  std::vector<std::size_t> out;
  const std::optional<std::size_t> col = column_of(p);
  if (!col) return out;
  for (std::uint32_t m = column_begin_[*col]; m < column_begin_[*col + 1]; ++m) out.push_back(m);
  return out;
}

std::optional<std::size_t> WalkableSurface::cell_below(const core::Vec3& p,
                                                       double max_drop_m) const {
  const std::optional<std::size_t> col = column_of(p);
  if (!col || !(max_drop_m >= 0.0)) return std::nullopt;
  const double up = cell_ * std::tan(limits_.max_slope_deg * std::numbers::pi / 180.0) + 0.01;
  for (std::uint32_t m = column_begin_[*col]; m < column_begin_[*col + 1]; ++m) {
    const SurfaceCell& c = cells_[m];
    if (c.state != SurfaceState::kTraversable) continue;
    const double below = p.z() - c.point.z();
    if (below < -up) continue;
    if (below <= max_drop_m) return m;
    return std::nullopt;  // the highest surface under p is too far down
  }
  return std::nullopt;
}

double WalkableSurface::ground_height(std::size_t cell, const core::Vec3& p) const {
  const SurfaceCell& c = cells_.at(cell);
  return c.point.z() + c.gradient_x * (p.x() - c.point.x()) + c.gradient_y * (p.y() - c.point.y());
}

std::optional<core::Vec3> WalkableSurface::ground_below(const core::Vec3& p,
                                                        double max_drop_m) const {
  const std::optional<std::size_t> cell = cell_below(p, max_drop_m);
  if (!cell) return std::nullopt;
  return core::Vec3(p.x(), p.y(), ground_height(*cell, p));
}

double WalkableSurface::snap_drop_m() const {
  return std::max(limits_.height_m, limits_.sensor_height_m) + limits_.max_step_m;
}

std::optional<std::size_t> WalkableSurface::snap(const core::Vec3& p) const {
  return cell_below(p, snap_drop_m());
}

bool WalkableSurface::connected(const core::Vec3& a, const core::Vec3& b) const {
  const std::optional<std::size_t> ca = snap(a);
  const std::optional<std::size_t> cb = snap(b);
  return ca && cb && cells_[*ca].component == cells_[*cb].component;
}

std::vector<std::size_t> WalkableSurface::reachable_cells(const core::Vec3& start) const {
  std::vector<std::size_t> out;
  const std::optional<std::size_t> c = snap(start);
  if (!c) return out;
  const std::int32_t label = cells_[*c].component;
  out.reserve(component_sizes_[static_cast<std::size_t>(label)]);
  for (std::size_t n = 0; n < cells_.size(); ++n) {
    if (cells_[n].component == label) out.push_back(n);
  }
  return out;
}

std::optional<std::size_t> WalkableSurface::step_to(std::size_t from, const core::Vec3& p) const {
  const std::optional<std::size_t> col = column_of(p);
  if (!col || from >= cells_.size()) return std::nullopt;
  const std::uint32_t here = column_index_[from];
  if (*col == here) {
    if (cells_[from].state != SurfaceState::kTraversable) return std::nullopt;
    return from;
  }
  const auto nx = static_cast<std::int64_t>(nx_);
  const auto di = static_cast<std::int64_t>(*col % static_cast<std::size_t>(nx_)) -
                  static_cast<std::int64_t>(here % static_cast<std::uint32_t>(nx_));
  const auto dj = static_cast<std::int64_t>(*col) / nx - static_cast<std::int64_t>(here) / nx;
  if (std::abs(di) > 1 || std::abs(dj) > 1) return std::nullopt;
  std::optional<std::size_t> best;
  double best_dz = std::numeric_limits<double>::infinity();
  for (std::uint32_t m = column_begin_[*col]; m < column_begin_[*col + 1]; ++m) {
    if (cells_[m].state != SurfaceState::kTraversable) continue;
    const double dz = std::abs(cells_[m].point.z() - cells_[from].point.z());
    if (dz <= limits_.max_step_m + kStepEpsilonM && dz < best_dz) {
      best = m;
      best_dz = dz;
    }
  }
  return best;
}

std::optional<std::vector<core::Vec3>> WalkableSurface::path(const core::Vec3& a,
                                                             const core::Vec3& b) const {
  const std::optional<std::size_t> start = snap(a);
  const std::optional<std::size_t> goal = snap(b);
  if (!start || !goal || cells_[*start].component != cells_[*goal].component) {
    return std::nullopt;
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<double> cost(cells_.size(), kInf);
  std::vector<std::size_t> parent(cells_.size(), kNone);
  using Entry = std::pair<double, std::size_t>;  // (cost + heuristic, cell)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const core::Vec3& target = cells_[*goal].point;
  cost[*start] = 0.0;
  open.emplace((cells_[*start].point - target).norm(), *start);
  while (!open.empty()) {
    const auto [f, n] = open.top();
    open.pop();
    if (n == *goal) break;
    const core::Vec3& pn = cells_[n].point;
    if (f > cost[n] + (pn - target).norm() + 1e-9) continue;  // stale entry
    const std::uint32_t c = column_index_[n];
    const int ci = static_cast<int>(c % static_cast<std::uint32_t>(nx_));
    const int cj = static_cast<int>(c / static_cast<std::uint32_t>(nx_));
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const int i = ci + di;
        const int j = cj + dj;
        if ((di == 0 && dj == 0) || i < 0 || j < 0 || i >= nx_ || j >= ny_) continue;
        const std::size_t col = static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) +
                                static_cast<std::size_t>(i);
        for (std::uint32_t m = column_begin_[col]; m < column_begin_[col + 1]; ++m) {
          const SurfaceCell& other = cells_[m];
          if (other.state != SurfaceState::kTraversable) continue;
          if (std::abs(other.point.z() - pn.z()) > limits_.max_step_m + kStepEpsilonM) continue;
          const double g = cost[n] + (other.point - pn).norm();
          if (g < cost[m]) {
            cost[m] = g;
            parent[m] = n;
            open.emplace(g + (other.point - target).norm(), m);
          }
        }
      }
    }
  }
  if (parent[*goal] == kNone && *goal != *start) return std::nullopt;  // not reached: a bug

  std::vector<core::Vec3> cells_on_path;
  for (std::size_t n = *goal; n != kNone; n = parent[n]) cells_on_path.push_back(cells_[n].point);
  std::reverse(cells_on_path.begin(), cells_on_path.end());
  std::vector<core::Vec3> points;
  points.push_back(core::Vec3(a.x(), a.y(), ground_height(*start, a)));
  for (const core::Vec3& p : cells_on_path) points.push_back(p);
  points.push_back(core::Vec3(b.x(), b.y(), ground_height(*goal, b)));

  // Merge collinear runs (straight stretches of cells).
  std::vector<core::Vec3> out;
  for (const core::Vec3& p : points) {
    if (!out.empty() && (p - out.back()).norm() < 1e-9) continue;
    if (out.size() >= 2) {
      const core::Vec3 u = out.back() - out[out.size() - 2];
      const core::Vec3 v = p - out.back();
      if (u.cross(v).norm() <= 1e-9 * u.norm() * v.norm() && u.dot(v) > 0.0)
        out.back() = p;
      else
        out.push_back(p);
    } else {
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace sightline::sim
