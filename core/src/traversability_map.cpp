#include "sightline/core/traversability_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_set>

#include "sightline/core/hash.h"

namespace sightline::core {

Status validate(const TraversabilityOptions& o) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::kInvalidArgument, m); };
  if (!(o.cell_m >= 0.05 && o.cell_m <= 2.0)) return bad("cell_m must be in [0.05, 2]");
  if (!(o.max_step_m >= 0.0 && o.max_step_m <= 1.0)) return bad("max_step_m must be in [0, 1]");
  if (!(o.max_slope_deg >= 0.0 && o.max_slope_deg <= 80.0)) {
    return bad("max_slope_deg must be in [0, 80]");
  }
  if (!(o.body_height_m > 0.0 && o.body_height_m <= 5.0)) {
    return bad("body_height_m must be in (0, 5]");
  }
  if (!(o.footprint_radius_m >= 0.0 && o.footprint_radius_m <= 3.0)) {
    return bad("footprint_radius_m must be in [0, 3]");
  }
  if (!(o.body_slope_deg >= 0.0 && o.body_slope_deg <= 80.0)) {
    return bad("body_slope_deg must be in [0, 80]");
  }
  if (!(o.inflation_m >= 0.0 && o.inflation_m <= 3.0)) return bad("inflation_m must be in [0, 3]");
  {
    // The clearance test sees the columns within ceil(r / cell) + 1 of a
    // cell; an obstacle within r + inflation_m of any of its 3 x 3 positions
    // (a third of a cell off the centre) must lie in one of them.
    const double c = o.cell_m;
    const double reach = std::ceil(o.footprint_radius_m / c) + 1.0;
    const double seen_m = (reach + 0.5 - 1.0 / 3.0) * c - o.footprint_radius_m;
    if (o.inflation_m > seen_m + 1e-9) {
      return bad("inflation_m must be at most " + std::to_string(std::max(0.0, seen_m)) +
                 " for this cell_m and footprint_radius_m (the clearance test's reach)");
    }
  }
  if (!(o.inflation_cost >= 0.0 && o.inflation_cost <= 100.0)) {
    return bad("inflation_cost must be in [0, 100]");
  }
  if (o.max_expansions < 1 || o.max_expansions > 100'000'000) {
    return bad("max_expansions must be in [1, 1e8]");
  }
  return Ok{};
}

namespace {

constexpr std::uint8_t kKnownFlags = voxel_flags::kSeenFromAbove | voxel_flags::kVertical |
                                     voxel_flags::kSparse | voxel_flags::kThin;

// A sample's voxel_flags (held in w as a small whole number).
bool has(const Eigen::Vector4f& sample, std::uint8_t flag) {
  return (static_cast<std::uint8_t>(sample.w()) & flag) != 0;
}

constexpr std::int64_t kHalf = std::int64_t{1} << 26;  // columns within +-2^26 cells
constexpr int kShift = 27;
constexpr std::uint64_t kLowMask = (std::uint64_t{1} << kShift) - 1;
constexpr std::size_t kMaxLevels = 64;
constexpr double kRadPerDeg = 3.14159265358979 / 180.0;

// A column's input, whatever order the cache lists its voxels in: the sum of
// each sample's hash (bits of its mean and flags), and their count.
std::uint64_t column_input_hash(std::span<const Eigen::Vector4f> samples) {
  std::uint64_t h = splitmix64(samples.size());
  for (const Eigen::Vector4f& q : samples) {
    std::uint32_t b[4];
    std::memcpy(b, q.data(), sizeof b);
    h += splitmix64((std::uint64_t{b[0]} << 32 | b[1]) ^
                    splitmix64(std::uint64_t{b[2]} << 32 | b[3]));
  }
  return h;
}
}  // namespace

TraversabilityMap::TraversabilityMap(const TraversabilityOptions& options) : options_(options) {
  if (auto st = validate(options); !st) throw std::invalid_argument(st.error().message);
  const double c = options_.cell_m;
  ramp_reach_ = static_cast<std::int64_t>(std::ceil(options_.footprint_radius_m / c)) + 1;
  const double rise_per_m = std::tan(options_.body_slope_deg * kRadPerDeg);
  const std::int64_t side = 2 * ramp_reach_ + 1;
  ramp_bound_.resize(static_cast<std::size_t>(side * side));
  for (std::int64_t dx = -ramp_reach_; dx <= ramp_reach_; ++dx) {
    for (std::int64_t dy = -ramp_reach_; dy <= ramp_reach_; ++dy) {
      const double d = std::hypot(static_cast<double>(dx), static_cast<double>(dy)) * c;
      ramp_bound_[static_cast<std::size_t>((dx + ramp_reach_) * side + dy + ramp_reach_)] =
          options_.max_step_m + d * rise_per_m;
    }
  }
}

TraversabilityMap::ColumnKey TraversabilityMap::key(std::int64_t ix, std::int64_t iy) const {
  return (static_cast<ColumnKey>(ix + kHalf) << kShift) | static_cast<ColumnKey>(iy + kHalf);
}

std::int64_t TraversabilityMap::column_index(double v) const {
  return static_cast<std::int64_t>(std::floor(v / options_.cell_m));
}

void TraversabilityMap::update(std::span<const Vec3> voxel_means, const Vec3& center,
                               double radius_m, std::span<const std::uint8_t> flags) {
  rebuilt_last_update_ = 0;
  if (!center.allFinite() || !(radius_m >= 0.0 && radius_m <= kMaxQueryRadiusM) ||
      center.head<2>().cwiseAbs().maxCoeff() > kMaxCoordinateM) {
    return;
  }
  if (!flags.empty() && flags.size() != voxel_means.size()) return;
  ++revision_;
  const double c = options_.cell_m;
  const std::int64_t x0 = column_index(center.x() - radius_m);
  const std::int64_t x1 = column_index(center.x() + radius_m);
  const std::int64_t y0 = column_index(center.y() - radius_m);
  const std::int64_t y1 = column_index(center.y() + radius_m);
  // The columns of the disc, on a dense local grid (hashing a column more
  // often than needed was a large part of an update).
  const std::int64_t w = x1 - x0 + 1;
  const std::int64_t h = y1 - y0 + 1;
  const auto columns = static_cast<std::size_t>(w * h);
  auto local = [&](std::int64_t ix, std::int64_t iy) {
    return static_cast<std::size_t>((ix - x0) * h + (iy - y0));
  };
  std::vector<std::uint8_t> in_disc(columns, 0);
  for (std::int64_t ix = x0; ix <= x1; ++ix) {
    for (std::int64_t iy = y0; iy <= y1; ++iy) {
      const double dx = (static_cast<double>(ix) + 0.5) * c - center.x();
      const double dy = (static_cast<double>(iy) + 0.5) * c - center.y();
      in_disc[local(ix, iy)] = dx * dx + dy * dy <= radius_m * radius_m ? 1 : 0;
    }
  }
  // Voxel heights per column (a stable counting sort: each column keeps the
  // voxels in their input order). The w component holds the voxel_flags.
  constexpr auto kOutside = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> column_of(voxel_means.size(), kOutside);
  std::vector<std::uint32_t> offset(columns + 1, 0);
  for (std::size_t n = 0; n < voxel_means.size(); ++n) {
    const Vec3& mean = voxel_means[n];
    if (!mean.allFinite()) continue;
    const std::int64_t ix = column_index(mean.x());
    const std::int64_t iy = column_index(mean.y());
    if (ix < x0 || ix > x1 || iy < y0 || iy > y1) continue;
    const std::size_t col = local(ix, iy);
    if (in_disc[col] == 0) continue;
    column_of[n] = static_cast<std::uint32_t>(col);
    ++offset[col + 1];
  }
  for (std::size_t col = 0; col < columns; ++col) offset[col + 1] += offset[col];
  std::vector<Eigen::Vector4f> samples(offset[columns]);
  {
    std::vector<std::uint32_t> next(offset.begin(), offset.end() - 1);
    for (std::size_t n = 0; n < voxel_means.size(); ++n) {
      if (column_of[n] == kOutside) continue;
      const std::uint8_t f = flags.empty() ? voxel_flags::kSeenFromAbove
                                           : static_cast<std::uint8_t>(flags[n] & kKnownFlags);
      const Vec3f m = voxel_means[n].cast<float>();
      samples[next[column_of[n]]++] = Eigen::Vector4f(m.x(), m.y(), m.z(), static_cast<float>(f));
    }
  }
  // The classification region (the disc's box and the footprint's reach)
  // and, per column, the heights at which something changed.
  const auto margin = static_cast<std::int64_t>(std::ceil(options_.footprint_radius_m / c)) + 1;
  const bool incremental = options_.incremental_classify;
  ChangedHeights changed;
  changed.x0 = x0 - margin;
  changed.y0 = y0 - margin;
  changed.w = w + 2 * margin;
  changed.h = h + 2 * margin;
  if (incremental) {
    const auto n = static_cast<std::size_t>(changed.w * changed.h);
    changed.lo.assign(n, std::numeric_limits<float>::infinity());
    changed.hi.assign(n, -std::numeric_limits<float>::infinity());
  }
  auto by_height = [](const Vec3f& a, const Vec3f& b) {
    return std::tie(a.z(), a.x(), a.y()) < std::tie(b.z(), b.x(), b.y());
  };
  // A rebuild is idempotent (so skipping one is exact) when a footprint
  // cannot merge two sensed levels: they lie more than body_height_m apart.
  const bool skip_unchanged = incremental && options_.max_step_m < options_.body_height_m;
  std::vector<Level> old_levels;
  std::vector<Vec3f> old_obstacles;
  std::vector<Vec3f> new_obstacles;
  std::vector<Vec3f> obstacle_diff;
  std::vector<std::uint8_t> matched;
  for (std::int64_t ix = x0; ix <= x1; ++ix) {
    for (std::int64_t iy = y0; iy <= y1; ++iy) {
      const std::size_t col = local(ix, iy);
      if (in_disc[col] == 0) continue;
      const ColumnKey k = key(ix, iy);
      const auto first = samples.begin() + offset[col];
      const auto last_sample = samples.begin() + offset[col + 1];
      if (skip_unchanged && first != last_sample) {
        // The same voxels as at this column's last rebuild, and no footprint
        // laid since (add_footprint() forgets the hash): rebuilding it would
        // give the very levels and obstacles it holds.
        const std::uint64_t input =
            column_input_hash(std::span<const Eigen::Vector4f>(first, last_sample));
        auto [hit, inserted] = input_hash_.try_emplace(k, input);
        if (!inserted && hit->second == input) continue;
        hit->second = input;
      } else if (skip_unchanged) {
        // Rebuilt from nothing: what it was last rebuilt from is gone, and
        // the same voxels coming back must rebuild it.
        input_hash_.erase(k);
      }
      if (first != last_sample) ++rebuilt_last_update_;
      auto git = ground_.find(k);
      auto oit = obstacles_.find(k);
      old_levels.clear();
      old_obstacles.clear();
      if (git != ground_.end()) old_levels = git->second;
      if (oit != obstacles_.end()) old_obstacles = oit->second;
      if (first == last_sample && old_levels.empty() && old_obstacles.empty()) {
        if (git != ground_.end()) ground_.erase(git);
        if (oit != obstacles_.end()) obstacles_.erase(oit);
        continue;
      }
      // Forget what was sensed here (footprints stay: they were driven on).
      if (git != ground_.end()) {
        auto& old = git->second;
        old.erase(
            std::remove_if(old.begin(), old.end(), [](const Level& l) { return !l.footprint; }),
            old.end());
      }
      new_obstacles.clear();
      const bool sensed = first != last_sample;
      if (!sensed) {
        if (git != ground_.end() && git->second.empty()) {
          ground_.erase(git);
          git = ground_.end();
        }
      } else {
        // Levels split by gaps above the body height. (A total order: the
        // same voxels give the same column whatever order the cache lists
        // them in.)
        std::sort(first, last_sample, [](const Eigen::Vector4f& a, const Eigen::Vector4f& b) {
          return std::tie(a.z(), a.x(), a.y(), a.w()) < std::tie(b.z(), b.x(), b.y(), b.w());
        });
        const std::span<const Eigen::Vector4f> pts(first, last_sample);
        if (git == ground_.end()) git = ground_.try_emplace(k).first;
        auto& levels = git->second;  // kept even when empty: the column was sensed
        auto& obstacles = new_obstacles;
        std::size_t start = 0;
        for (std::size_t i = 0; i < pts.size(); ++i) {
          const bool top =
              i + 1 == pts.size() || pts[i + 1].z() - pts[i].z() > options_.body_height_m;
          if (!top) continue;
          // The level's ground: its highest voxel seen from above that is
          // not a wall; what lies over it is obstacle, and a level seen only
          // from below (or only as a wall) has none. (A wall's voxels below
          // the sensor are seen from above: its top was a ledge, and the
          // columns along a wall a stair up it.)
          // (Sorted by height: the first wall voxel is the stack's lowest.)
          float wall_foot = std::numeric_limits<float>::infinity();
          for (std::size_t j = start; j <= i; ++j) {
            if (has(pts[j], voxel_flags::kVertical)) {
              wall_foot = pts[j].z();
              break;
            }
          }
          std::size_t g = i + 1;
          for (std::size_t j = i + 1; j-- > start;) {
            if (!has(pts[j], voxel_flags::kSeenFromAbove) || has(pts[j], voxel_flags::kVertical)) {
              continue;
            }
            // A voxel without a shape of its own (sparse, thin) over a wall
            // rising more than a step to it is the wall's top, no ground;
            // over a riser (a step) it is a tread seen at a grazing angle.
            const bool shapeless =
                has(pts[j], voxel_flags::kSparse) || has(pts[j], voxel_flags::kThin);
            if (shapeless && pts[j].z() - wall_foot > options_.max_step_m) continue;
            g = j;
            break;
          }
          if (g > i) {
            for (std::size_t j = start; j <= i; ++j) obstacles.push_back(pts[j].head<3>());
            start = i + 1;
            continue;
          }
          for (std::size_t j = g + 1; j <= i; ++j) obstacles.push_back(pts[j].head<3>());
          const float ground_z = pts[g].z();
          if (levels.size() < kMaxLevels) {
            bool merged = false;
            for (Level& l : levels) {  // a footprint at this height becomes this level
              if (l.footprint && std::abs(l.z - ground_z) <= options_.max_step_m) {
                l.z = ground_z;
                merged = true;
              }
            }
            if (!merged) levels.push_back(Level{ground_z, 0.0f, 0.0f, false, false, false, true});
          }
          for (std::size_t j = start; j < g; ++j) {
            if (pts[j].z() < ground_z - options_.max_step_m) obstacles.push_back(pts[j].head<3>());
          }
          start = i + 1;
        }
        std::sort(levels.begin(), levels.end(),
                  [](const Level& a, const Level& b) { return a.z > b.z; });
      }
      // Obstacles by height: classify() reads only its body's band.
      std::sort(new_obstacles.begin(), new_obstacles.end(), by_height);
      // What changed: a level kept (same height and kind) keeps its
      // classification; the heights of levels and obstacles that came or
      // went are recorded for their neighbours.
      std::vector<Level>* now_levels = git != ground_.end() ? &git->second : nullptr;
      matched.assign(old_levels.size(), 0);
      if (now_levels != nullptr) {
        for (Level& l : *now_levels) {
          bool kept = false;
          for (std::size_t o = 0; o < old_levels.size(); ++o) {
            const Level& ol = old_levels[o];
            if (matched[o] == 0 && ol.z == l.z && ol.footprint == l.footprint &&
                ol.center == l.center) {
              matched[o] = 1;
              l.x = ol.x;
              l.y = ol.y;
              l.traversable = ol.traversable;
              l.fresh = ol.fresh;
              l.clearance = ol.clearance;
              kept = true;
              break;
            }
          }
          if (!kept) {
            l.fresh = true;
            if (incremental) changed.add(ix, iy, l.z);
          }
        }
      }
      if (incremental) {
        for (std::size_t o = 0; o < old_levels.size(); ++o) {
          if (matched[o] == 0) changed.add(ix, iy, old_levels[o].z);
        }
        // Obstacles that came or went (stored ones are sorted by height, so
        // old_obstacles is too).
        obstacle_diff.clear();
        std::set_symmetric_difference(old_obstacles.begin(), old_obstacles.end(),
                                      new_obstacles.begin(), new_obstacles.end(),
                                      std::back_inserter(obstacle_diff), by_height);
        for (const Vec3f& q : obstacle_diff) changed.add(ix, iy, q.z());
      }
      if (new_obstacles.empty()) {
        if (oit != obstacles_.end()) obstacles_.erase(oit);
      } else if (oit != obstacles_.end()) {
        oit->second.swap(new_obstacles);
      } else {
        obstacles_.emplace(k, std::move(new_obstacles));
        new_obstacles = {};
      }
    }
  }
  if (incremental) changed.grow(margin);
  tested_last_update_ = classify(x0 - margin, y0 - margin, x1 + margin, y1 + margin,
                                 incremental ? &changed : nullptr);
}

void TraversabilityMap::ChangedHeights::add(std::int64_t ix, std::int64_t iy, float z) {
  const std::int64_t u = ix - x0, v = iy - y0;
  if (u < 0 || v < 0 || u >= w || v >= h) return;
  const auto i = static_cast<std::size_t>(u * h + v);
  lo[i] = std::min(lo[i], z);
  hi[i] = std::max(hi[i], z);
}

// Each column takes the least and greatest height of the columns within
// `reach` (a square, as classify() reaches), one axis at a time.
void TraversabilityMap::ChangedHeights::grow(std::int64_t reach) {
  if (w <= 0 || h <= 0 || reach <= 0) return;
  // One pass: the window along u (along_u) or along v, from (slo, shi).
  auto pass = [&](bool along_u, const std::vector<float>& slo, const std::vector<float>& shi,
                  std::vector<float>& dlo, std::vector<float>& dhi) {
    const std::int64_t n = along_u ? w : h;
    for (std::int64_t u = 0; u < w; ++u) {
      for (std::int64_t v = 0; v < h; ++v) {
        const std::int64_t at = along_u ? u : v;
        float a = std::numeric_limits<float>::infinity(), b = -a;
        for (std::int64_t d = std::max<std::int64_t>(0, at - reach);
             d <= std::min<std::int64_t>(n - 1, at + reach); ++d) {
          const auto i = static_cast<std::size_t>(along_u ? d * h + v : u * h + d);
          a = std::min(a, slo[i]);
          b = std::max(b, shi[i]);
        }
        dlo[static_cast<std::size_t>(u * h + v)] = a;
        dhi[static_cast<std::size_t>(u * h + v)] = b;
      }
    }
  };
  std::vector<float> lo2(lo.size()), hi2(hi.size());
  pass(true, lo, hi, lo2, hi2);
  pass(false, lo2, hi2, lo, hi);
}

void TraversabilityMap::add_footprint(const Vec3& base) {
  if (!base.allFinite()) return;
  ++revision_;
  const double c = options_.cell_m;
  const double r = std::max(options_.footprint_radius_m, 0.5 * c);
  const std::int64_t x0 = column_index(base.x() - r), x1 = column_index(base.x() + r);
  const std::int64_t y0 = column_index(base.y() - r), y1 = column_index(base.y() + r);
  bool added = false;  // a level where none was
  for (std::int64_t ix = x0; ix <= x1; ++ix) {
    for (std::int64_t iy = y0; iy <= y1; ++iy) {
      const double cx = (static_cast<double>(ix) + 0.5) * c;
      const double cy = (static_cast<double>(iy) + 0.5) * c;
      if (std::hypot(cx - base.x(), cy - base.y()) > r + 0.5 * c) continue;
      const ColumnKey k = key(ix, iy);
      input_hash_.erase(k);  // update() rebuilds it next time (a footprint merges)
      auto& levels = ground_[k];
      bool found = false;
      const bool own = ix == column_index(base.x()) && iy == column_index(base.y());
      for (Level& l : levels) {
        if (std::abs(l.z - base.z()) <= options_.max_step_m) {
          l.footprint = true;
          l.center = l.center || own;
          if (own) l.traversable = true;
          found = true;
        }
      }
      if (!found && levels.size() < kMaxLevels) {
        levels.push_back(Level{static_cast<float>(base.z()), static_cast<float>(cx),
                               static_cast<float>(cy), true, own, own});
        std::sort(levels.begin(), levels.end(),
                  [](const Level& a, const Level& b) { return a.z > b.z; });
        added = true;
      }
    }
  }
  if (added) {
    // A new level is in the clearance tests of the levels within the
    // footprint's reach whose body's band holds it: they are tested again
    // at the next classification (incremental_classify).
    const auto reach = static_cast<std::int64_t>(std::ceil(options_.footprint_radius_m / c)) + 1;
    const auto z = static_cast<float>(base.z());
    for (std::int64_t ix = x0 - reach; ix <= x1 + reach; ++ix) {
      for (std::int64_t iy = y0 - reach; iy <= y1 + reach; ++iy) {
        auto it = ground_.find(key(ix, iy));
        if (it == ground_.end()) continue;
        for (Level& l : it->second) {
          if (z >= l.z && z <= l.z + options_.body_height_m) l.fresh = true;
        }
      }
    }
  }
  classify(x0, y0, x1, y1);  // the cells under the body get their clearance test
}

bool TraversabilityMap::is_forbidden(ColumnKey k, float z) const {
  const auto it = forbidden_.find(k);
  if (it == forbidden_.end()) return false;
  return std::any_of(it->second.begin(), it->second.end(),
                     [&](float f) { return std::abs(f - z) <= options_.max_step_m; });
}

void TraversabilityMap::forbid(const Vec3& p, const Vec3& base) {
  if (!p.allFinite() || !base.allFinite()) return;
  const ColumnKey k = key(column_index(p.x()), column_index(p.y()));
  if (k == key(column_index(base.x()), column_index(base.y()))) return;
  const auto z = static_cast<float>(p.z());
  if (is_forbidden(k, z)) return;
  ++revision_;
  forbidden_[k].push_back(z);
  forbidden_order_.emplace_back(k, z);
  while (forbidden_order_.size() > kMaxForbidden) {
    const auto [old_key, old_z] = forbidden_order_.front();
    forbidden_order_.pop_front();
    auto it = forbidden_.find(old_key);
    if (it == forbidden_.end()) continue;
    auto& v = it->second;
    if (auto f = std::find(v.begin(), v.end(), old_z); f != v.end()) v.erase(f);
    if (v.empty()) forbidden_.erase(it);
    // Its levels are tested again at the next classification there.
    if (auto g = ground_.find(old_key); g != ground_.end()) {
      for (Level& l : g->second) {
        if (std::abs(l.z - old_z) <= options_.max_step_m) l.fresh = true;
      }
    }
  }
  if (auto g = ground_.find(k); g != ground_.end()) {
    for (Level& l : g->second) {
      if (std::abs(l.z - z) <= options_.max_step_m) l.traversable = false;
    }
  }
}

// Higher ground (dx, dy) cells from a cell at height z, rising from z to
// `up`, lies on a ramp when the rise is within max_step_m plus body_slope_deg
// over the distance and the cell halfway holds ground between the two, each
// half within the same bound (a stair's middle tread; a box's top has the
// floor or itself halfway).
template <typename Obstacles, typename Levels>
void TraversabilityMap::band_obstacles(std::int64_t ix, std::int64_t iy, float z,
                                       Obstacles&& obstacles_at, Levels&& levels_at,
                                       std::vector<Vec3f>& near) const {
  const double c = options_.cell_m;
  const std::int64_t reach = ramp_reach_;
  const std::int64_t side = 2 * reach + 1;
  auto bound = [&](std::int64_t dx, std::int64_t dy) {
    return ramp_bound_[static_cast<std::size_t>((dx + reach) * side + dy + reach)];
  };
  auto on_ramp = [&](std::int64_t dx, std::int64_t dy, float up) {
    if (up - z > bound(dx, dy)) return false;
    const std::int64_t mx = dx / 2, my = dy / 2;
    if (mx == 0 && my == 0) return false;
    const std::vector<Level>* mid = levels_at(ix + mx, iy + my);
    if (mid == nullptr) return false;
    const double first_half = bound(mx, my);
    const double second_half = bound(dx - mx, dy - my);
    return std::any_of(mid->begin(), mid->end(), [&](const Level& m) {
      return m.z > z && m.z < up && m.z - z <= first_half && up - m.z <= second_half;
    });
  };
  const double lo = z + options_.max_step_m;
  const double hi = z + options_.body_height_m;
  for (std::int64_t dx = -reach; dx <= reach; ++dx) {
    for (std::int64_t dy = -reach; dy <= reach; ++dy) {
      if (const std::vector<Vec3f>* o = obstacles_at(ix + dx, iy + dy)) {
        // Sorted by height: the band (lo, hi] only.
        auto q = std::upper_bound(o->begin(), o->end(), lo, [](double h, const Vec3f& v) {
          return h < static_cast<double>(v.z());
        });
        for (; q != o->end() && q->z() <= hi; ++q) near.push_back(*q);
      }
      if (const std::vector<Level>* g = levels_at(ix + dx, iy + dy)) {
        const auto gx = static_cast<float>((static_cast<double>(ix + dx) + 0.5) * c);
        const auto gy = static_cast<float>((static_cast<double>(iy + dy) + 0.5) * c);
        for (const Level& other : *g) {
          if (!(other.z > lo && other.z <= hi)) continue;
          if (on_ramp(dx, dy, other.z)) continue;
          near.emplace_back(gx, gy, other.z);
        }
      }
    }
  }
}

std::optional<double> TraversabilityMap::clearance_at(const Vec3& p) const {
  const Level* l = traversable_level_at(p);
  if (l == nullptr) return std::nullopt;
  return static_cast<double>(l->clearance);
}

bool TraversabilityMap::fits_at(const Vec3& p) const {
  const Level* l = traversable_level_at(p);
  if (l == nullptr) return false;
  if (l->center) return true;  // the base stood here
  const std::int64_t ix = column_index(p.x()), iy = column_index(p.y());
  auto obstacles_at = [&](std::int64_t x, std::int64_t y) -> const std::vector<Vec3f>* {
    const auto o = obstacles_.find(key(x, y));
    return o == obstacles_.end() ? nullptr : &o->second;
  };
  auto levels_at = [&](std::int64_t x, std::int64_t y) -> const std::vector<Level>* {
    const auto g = ground_.find(key(x, y));
    return g == ground_.end() ? nullptr : &g->second;
  };
  std::vector<Vec3f> near;
  band_obstacles(ix, iy, l->z, obstacles_at, levels_at, near);
  const double r2 = options_.footprint_radius_m * options_.footprint_radius_m;
  return std::none_of(near.begin(), near.end(), [&](const Vec3f& q) {
    const double dx = q.x() - p.x(), dy = q.y() - p.y();
    return dx * dx + dy * dy < r2;
  });
}

std::size_t TraversabilityMap::classify(std::int64_t ix0, std::int64_t iy0, std::int64_t ix1,
                                        std::int64_t iy1, const ChangedHeights* changed) {
  std::size_t tested = 0;
  const double c = options_.cell_m;
  const double r = options_.footprint_radius_m;
  const auto reach = static_cast<std::int64_t>(std::ceil(r / c)) + 1;
  // The columns of the region and its margin, looked up once each (a cell's
  // neighbourhood spans (2 reach + 1)^2 columns: hashing each for every cell
  // was most of an update's cost).
  const std::int64_t gx0 = ix0 - reach, gy0 = iy0 - reach;
  const std::int64_t gw = ix1 - ix0 + 1 + 2 * reach, gh = iy1 - iy0 + 1 + 2 * reach;
  if (gw <= 0 || gh <= 0) return 0;
  std::vector<const std::vector<Vec3f>*> obstacle_grid(static_cast<std::size_t>(gw * gh), nullptr);
  std::vector<std::vector<Level>*> ground_grid(static_cast<std::size_t>(gw * gh), nullptr);
  auto at = [&](std::int64_t ix, std::int64_t iy) {
    return static_cast<std::size_t>((ix - gx0) * gh + (iy - gy0));
  };
  for (std::int64_t ix = gx0; ix < gx0 + gw; ++ix) {
    for (std::int64_t iy = gy0; iy < gy0 + gh; ++iy) {
      const ColumnKey k = key(ix, iy);
      if (auto o = obstacles_.find(k); o != obstacles_.end())
        obstacle_grid[at(ix, iy)] = &o->second;
      if (auto g = ground_.find(k); g != ground_.end()) ground_grid[at(ix, iy)] = &g->second;
    }
  }
  auto obstacles_at = [&](std::int64_t x, std::int64_t y) { return obstacle_grid[at(x, y)]; };
  auto levels_at = [&](std::int64_t x, std::int64_t y) -> const std::vector<Level>* {
    return ground_grid[at(x, y)];
  };
  std::vector<Vec3f> near;  // obstacles (and higher ground) around one cell
  for (std::int64_t ix = ix0; ix <= ix1; ++ix) {
    for (std::int64_t iy = iy0; iy <= iy1; ++iy) {
      std::vector<Level>* column = ground_grid[at(ix, iy)];
      if (column == nullptr) continue;
      const double cx = (static_cast<double>(ix) + 0.5) * c;
      const double cy = (static_cast<double>(iy) + 0.5) * c;
      for (Level& l : *column) {
        if (changed != nullptr && !l.fresh && !l.center) {
          // Nothing changed within the footprint's reach and the body's
          // height band over this level: its test would give what it gave.
          const std::int64_t u = ix - changed->x0, v = iy - changed->y0;
          if (u >= 0 && v >= 0 && u < changed->w && v < changed->h) {
            const auto i = static_cast<std::size_t>(u * changed->h + v);
            if (!(changed->lo[i] <= l.z + options_.body_height_m && changed->hi[i] >= l.z)) {
              continue;
            }
          }
        }
        l.fresh = false;
        ++tested;
        l.x = static_cast<float>(cx);
        l.y = static_cast<float>(cy);
        if (l.center) {
          // The base stood here: it fits, whatever the sensed obstacles say.
          l.traversable = !is_forbidden(key(ix, iy), l.z);
          l.clearance = kNoObstacle;
          continue;
        }
        // Ground under the body only (l.footprint) proves the floor, not room
        // for the base: the clearance test below still applies.

        near.clear();
        band_obstacles(ix, iy, l.z, obstacles_at, levels_at, near);
        // The clearest of 3 x 3 positions in the cell, centre first (the
        // squared clearance of all nine in one pass over the obstacles).
        l.traversable = false;
        static constexpr double kOffsets[3] = {0.0, -1.0 / 3.0, 1.0 / 3.0};
        double px[9];
        double py[9];
        double clearance[9];
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            px[3 * a + b] = cx + kOffsets[a] * c;
            py[3 * a + b] = cy + kOffsets[b] * c;
            clearance[3 * a + b] = 1e18;
          }
        }
        for (const Vec3f& q : near) {
          const double qx = q.x();
          const double qy = q.y();
          for (int p = 0; p < 9; ++p) {
            const double dx = qx - px[p], dy = qy - py[p];
            clearance[p] = std::min(clearance[p], dx * dx + dy * dy);
          }
        }
        double best = -1.0;
        for (int p = 0; p < 9; ++p) {
          if (clearance[p] > best + 1e-9) {
            best = clearance[p];
            l.x = static_cast<float>(px[p]);
            l.y = static_cast<float>(py[p]);
          }
        }
        l.clearance = best >= 1e17 ? kNoObstacle : static_cast<float>(std::sqrt(best));
        l.traversable = best >= r * r && !is_forbidden(key(ix, iy), l.z);
      }
    }
  }
  return tested;
}

std::optional<TraversabilityMap::CellRef> TraversabilityMap::snap(const Vec3& p,
                                                                  double max_distance_m,
                                                                  double z_weight) const {
  if (!p.allFinite() || !(max_distance_m >= 0.0)) return std::nullopt;
  const double c = options_.cell_m;
  const auto reach = static_cast<std::int64_t>(std::ceil(max_distance_m / c));
  const std::int64_t cx = column_index(p.x());
  const std::int64_t cy = column_index(p.y());
  std::optional<CellRef> best;
  double best_d2 = max_distance_m * max_distance_m;
  for (std::int64_t dx = -reach; dx <= reach; ++dx) {
    for (std::int64_t dy = -reach; dy <= reach; ++dy) {
      const ColumnKey k = key(cx + dx, cy + dy);
      auto it = ground_.find(k);
      if (it == ground_.end()) continue;
      for (std::uint32_t i = 0; i < it->second.size(); ++i) {
        const Level& l = it->second[i];
        if (!l.traversable) continue;
        Vec3 d(l.x - p.x(), l.y - p.y(), z_weight * (l.z - p.z()));
        const double d2 = d.squaredNorm();
        if (d2 <= best_d2) {
          best_d2 = d2;
          best = CellRef{k, i};
        }
      }
    }
  }
  return best;
}

void TraversabilityMap::traversable_within(const Vec3& p, double radius_m, double min_z,
                                           double max_z, std::vector<Vec3>& out) const {
  if (!p.allFinite() || !(radius_m >= 0.0 && radius_m <= kMaxQueryRadiusM) ||
      p.head<2>().cwiseAbs().maxCoeff() > kMaxCoordinateM) {
    return;
  }
  const double c = options_.cell_m;
  const std::int64_t x0 = column_index(p.x() - radius_m), x1 = column_index(p.x() + radius_m);
  const std::int64_t y0 = column_index(p.y() - radius_m), y1 = column_index(p.y() + radius_m);
  for (std::int64_t ix = x0; ix <= x1; ++ix) {
    for (std::int64_t iy = y0; iy <= y1; ++iy) {
      const double dx = (static_cast<double>(ix) + 0.5) * c - p.x();
      const double dy = (static_cast<double>(iy) + 0.5) * c - p.y();
      if (dx * dx + dy * dy > radius_m * radius_m) continue;
      const auto it = ground_.find(key(ix, iy));
      if (it == ground_.end()) continue;
      for (const Level& l : it->second) {
        if (l.traversable && l.z >= min_z && l.z <= max_z) out.emplace_back(l.x, l.y, l.z);
      }
    }
  }
}

const TraversabilityMap::Level* TraversabilityMap::traversable_level_at(const Vec3& p) const {
  if (!p.allFinite() || p.head<2>().cwiseAbs().maxCoeff() > kMaxCoordinateM) return nullptr;
  const auto it = ground_.find(key(column_index(p.x()), column_index(p.y())));
  if (it == ground_.end()) return nullptr;
  for (const Level& l : it->second) {
    if (l.traversable && std::abs(static_cast<double>(l.z) - p.z()) <= options_.max_step_m) {
      return &l;
    }
  }
  return nullptr;
}

bool TraversabilityMap::traversable_at(const Vec3& p) const {
  return traversable_level_at(p) != nullptr;
}

std::optional<Vec3> TraversabilityMap::clear_position_at(const Vec3& p) const {
  const Level* l = traversable_level_at(p);
  if (l == nullptr) return std::nullopt;
  return Vec3(l->x, l->y, l->z);
}

std::optional<Vec3> TraversabilityMap::nearest_traversable(const Vec3& p, double max_distance_m,
                                                           double z_weight) const {
  if (!(z_weight >= 1.0) || !std::isfinite(z_weight)) return std::nullopt;
  const auto s = snap(p, max_distance_m, z_weight);
  if (!s) return std::nullopt;
  const Level& l = ground_.at(s->column)[s->level];
  return Vec3(l.x, l.y, l.z);
}

template <typename F>
void TraversabilityMap::for_each_step(const CellRef& cell, F&& visit) const {
  const double max_rise_per_m = std::tan(options_.max_slope_deg * kRadPerDeg);
  const Level& from = ground_.at(cell.column)[cell.level];
  const Vec3 p(from.x, from.y, from.z);
  const auto ix = static_cast<std::int64_t>(cell.column >> kShift) - kHalf;
  const auto iy = static_cast<std::int64_t>(cell.column & kLowMask) - kHalf;
  for (std::int64_t dx = -1; dx <= 1; ++dx) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      if (dx == 0 && dy == 0) continue;
      ColumnKey k = key(ix + dx, iy + dy);
      double max_rise = options_.max_step_m;
      auto it = ground_.find(k);
      if (it == ground_.end()) {
        // A column nothing was sensed in (no ground, no obstacle: a tread
        // seen at a grazing angle between two that were) is stepped over
        // to the next one in line, with twice the step; the vehicle's own
        // checks catch a real hole (it is blocked, and the cell forbidden).
        if (obstacles_.count(k) != 0 || is_forbidden(k, static_cast<float>(p.z()))) continue;
        k = key(ix + 2 * dx, iy + 2 * dy);
        it = ground_.find(k);
        if (it == ground_.end()) continue;
        max_rise = 2.0 * options_.max_step_m;
      }
      for (std::uint32_t i = 0; i < it->second.size(); ++i) {
        const Level& l = it->second[i];
        if (!l.traversable) continue;
        const double horizontal = std::max(std::hypot(l.x - p.x(), l.y - p.y()), 1e-6);
        const double rise = std::abs(l.z - p.z());
        if (rise > max_rise || rise > max_rise_per_m * horizontal + 1e-9) continue;
        visit(CellRef{k, i}, Vec3(l.x, l.y, l.z), std::sqrt(horizontal * horizontal + rise * rise));
      }
    }
  }
}

namespace {

std::uint64_t cell_id(std::uint64_t column, std::uint32_t level) { return (column << 6) | level; }

}  // namespace

std::optional<std::vector<Vec3>> TraversabilityMap::path(const Vec3& from, const Vec3& to,
                                                         double snap_m, double max_length_m) const {
  const auto a = snap(from, snap_m);
  const auto b = snap(to, snap_m);
  if (!a || !b || !(max_length_m >= 0.0)) return std::nullopt;
  double weight = options_.inflation_m > 0.0 ? options_.inflation_cost : 0.0;
  // Only the cheapest way to a cell is kept, and it may be longer than
  // another: a bounded query that finds nothing with inflation tries again
  // without, where cost and length are one.
  if (weight > 0.0 && std::isfinite(max_length_m)) {
    if (auto p = path_search(*a, *b, max_length_m, weight)) return p;
    weight = 0.0;
  }
  return path_search(*a, *b, max_length_m, weight);
}

std::optional<std::vector<Vec3>> TraversabilityMap::path_search(const CellRef& a_cell,
                                                                const CellRef& b_cell,
                                                                double max_length_m,
                                                                double weight) const {
  const CellRef* a = &a_cell;
  const CellRef* b = &b_cell;
  auto decode = [&](const CellRef& c) {
    const Level& l = ground_.at(c.column)[c.level];
    return Vec3(l.x, l.y, l.z);
  };
  auto id = [](const CellRef& c) { return cell_id(c.column, c.level); };
  const Vec3 goal = decode(*b);
  // g is the cost (length, inflated near obstacles), len the length.
  struct Node {
    double f;
    double g;
    double len;
    CellRef cell;
    bool operator>(const Node& o) const { return f > o.f; }
  };
  const double r = options_.footprint_radius_m;
  const double band = options_.inflation_m;
  auto cost_factor = [&](const CellRef& c) {
    if (weight == 0.0) return 1.0;
    const Level& l = ground_.at(c.column)[c.level];
    const double short_by = r + band - static_cast<double>(l.clearance);
    return short_by <= 0.0 ? 1.0 : 1.0 + weight * std::min(1.0, short_by / band);
  };
  std::priority_queue<Node, std::vector<Node>, std::greater<>> open;
  std::unordered_map<std::uint64_t, double> best_g;
  std::unordered_map<std::uint64_t, CellRef> parent;
  open.push({(decode(*a) - goal).norm(), 0.0, 0.0, *a});
  best_g[id(*a)] = 0.0;
  std::size_t expansions = 0;
  while (!open.empty()) {
    const Node n = open.top();
    open.pop();
    const std::uint64_t nid = id(n.cell);
    if (n.g > best_g[nid] + 1e-12) continue;
    if (n.cell.column == b->column && n.cell.level == b->level) {
      std::vector<Vec3> out;
      CellRef cur = n.cell;
      out.push_back(decode(cur));
      while (!(cur.column == a->column && cur.level == a->level)) {
        cur = parent.at(id(cur));
        out.push_back(decode(cur));
      }
      std::reverse(out.begin(), out.end());
      return out;
    }
    if (++expansions > options_.max_expansions) return std::nullopt;
    for_each_step(n.cell, [&](const CellRef& next, const Vec3& q, double step) {
      const double len = n.len + step;
      const double to_goal = (q - goal).norm();
      if (len + to_goal > max_length_m + 1e-9) return;
      const std::uint64_t mid = id(next);
      const double g = n.g + step * cost_factor(next);
      auto [bit, fresh] = best_g.try_emplace(mid, g);
      if (!fresh && g >= bit->second) return;
      bit->second = g;
      parent[mid] = n.cell;
      open.push({g + to_goal, g, len, next});
    });
  }
  return std::nullopt;
}

void TraversabilityMap::reachable(const Vec3& from, double snap_m, double max_length_m,
                                  std::vector<Vec3>& out) const {
  const auto a = snap(from, snap_m);
  if (!a || !(max_length_m >= 0.0)) return;
  struct Node {
    double g;
    CellRef cell;
    bool operator>(const Node& o) const { return g > o.g; }
  };
  std::priority_queue<Node, std::vector<Node>, std::greater<>> open;
  std::unordered_map<std::uint64_t, double> best_g;
  open.push({0.0, *a});
  best_g[cell_id(a->column, a->level)] = 0.0;
  std::size_t expansions = 0;
  while (!open.empty()) {
    const Node n = open.top();
    open.pop();
    if (n.g > best_g[cell_id(n.cell.column, n.cell.level)] + 1e-12) continue;
    const Level& l = ground_.at(n.cell.column)[n.cell.level];
    out.emplace_back(l.x, l.y, l.z);
    if (++expansions > options_.max_expansions) return;
    for_each_step(n.cell, [&](const CellRef& next, const Vec3&, double step) {
      const double g = n.g + step;
      if (g > max_length_m + 1e-9) return;
      auto [bit, fresh] = best_g.try_emplace(cell_id(next.column, next.level), g);
      if (!fresh && g >= bit->second) return;
      bit->second = g;
      open.push({g, next});
    });
  }
}

TraversabilityMap::Component TraversabilityMap::component_of(const Vec3& from,
                                                             double snap_m) const {
  Component out;
  out.revision = revision_;
  const auto a = snap(from, snap_m);
  if (!a) return out;
  // The same steps as path(), in any order: only membership is asked.
  std::vector<CellRef> stack{*a};
  out.cells.insert(cell_id(a->column, a->level));
  std::size_t expansions = 0;
  while (!stack.empty()) {
    const CellRef cur = stack.back();
    stack.pop_back();
    if (++expansions > options_.max_expansions) break;
    for_each_step(cur, [&](const CellRef& next, const Vec3&, double) {
      if (out.cells.insert(cell_id(next.column, next.level)).second) stack.push_back(next);
    });
  }
  return out;
}

bool TraversabilityMap::reaches(const Component& component, const Vec3& to, double snap_m) const {
  if (component.revision != revision_) return false;
  const auto b = snap(to, snap_m);
  return b && component.cells.count(cell_id(b->column, b->level)) != 0;
}

std::optional<double> TraversabilityMap::path_length(const Vec3& from, const Vec3& to,
                                                     double snap_m, double max_length_m) const {
  const auto p = path(from, to, snap_m, max_length_m);
  if (!p) return std::nullopt;
  double len = 0.0;
  for (std::size_t i = 1; i < p->size(); ++i) len += ((*p)[i] - (*p)[i - 1]).norm();
  return len;
}

std::optional<double> TraversabilityMap::ceiling_over(const Vec3& p, double up_to_m) const {
  if (!p.allFinite() || p.head<2>().cwiseAbs().maxCoeff() > kMaxCoordinateM) return std::nullopt;
  const double lo = p.z() + options_.body_height_m;
  const double hi = p.z() + up_to_m;
  std::optional<double> lowest;
  const std::int64_t cx = column_index(p.x()), cy = column_index(p.y());
  for (std::int64_t dx = -1; dx <= 1; ++dx) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      const auto it = obstacles_.find(key(cx + dx, cy + dy));
      if (it == obstacles_.end()) continue;
      for (const Vec3f& q : it->second) {
        const double z = q.z();
        if (z > lo && z <= hi && (!lowest || z < *lowest)) lowest = z;
      }
    }
  }
  return lowest;
}

std::size_t TraversabilityMap::cell_count() const {
  std::size_t n = 0;
  for (const auto& [k, levels] : ground_) n += levels.size();
  return n;
}

std::size_t TraversabilityMap::traversable_count() const {
  std::size_t n = 0;
  for (const auto& [k, levels] : ground_) {
    for (const Level& l : levels) n += l.traversable ? 1 : 0;
  }
  return n;
}

}  // namespace sightline::core
