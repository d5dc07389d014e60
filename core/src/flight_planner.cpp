#include "sightline/core/flight_planner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace sightline::core {

Status validate(const FlightPlannerOptions& o) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::kInvalidArgument, m); };
  if (!(o.cell_m >= 0.1 && o.cell_m <= 5.0)) return bad("cell_m must be in [0.1, 5]");
  if (!(o.clearance_m >= 0.0 && o.clearance_m <= 10.0))
    return bad("clearance_m must be in [0, 10]");
  if (!(o.search_margin_m >= 0.0 && o.search_margin_m <= 1000.0)) {
    return bad("search_margin_m must be in [0, 1000]");
  }
  if (o.max_expansions < 1 || o.max_expansions > 100'000'000) {
    return bad("max_expansions must be in [1, 1e8]");
  }
  if (!(o.goal_tolerance_m >= 0.0 && o.goal_tolerance_m <= 5.0)) {
    return bad("goal_tolerance_m must be in [0, 5]");
  }
  return Ok{};
}

namespace {

using Key = std::uint64_t;
constexpr std::int64_t kHalf = std::int64_t{1} << 20;

Key pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<Key>(x + kHalf) << 42) | (static_cast<Key>(y + kHalf) << 21) |
         static_cast<Key>(z + kHalf);
}

// Sensed surfaces near a region, bucketed for distance queries.
class Obstacles {
 public:
  Obstacles(const VoxelCache& cache, const Vec3& lo, const Vec3& hi, double clearance)
      : bucket_(std::max(clearance, 0.25)), clearance2_(clearance * clearance) {
    const Vec3 centre = 0.5 * (lo + hi);
    const double radius = 0.5 * (hi - lo).norm() + clearance;
    std::vector<VoxelStats> voxels;
    cache.collect_in_range(centre, radius, voxels);
    for (const VoxelStats& v : voxels) {
      if (!v.mean.allFinite()) continue;
      buckets_[key_of(v.mean)].push_back(v.mean);
    }
  }
  bool near(const Vec3& p) const {
    const auto c = cell(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = buckets_.find(pack(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == buckets_.end()) continue;
          for (const Vec3& q : it->second) {
            if ((q - p).squaredNorm() < clearance2_) return true;
          }
        }
      }
    }
    return false;
  }

 private:
  std::array<std::int64_t, 3> cell(const Vec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x() / bucket_)),
            static_cast<std::int64_t>(std::floor(p.y() / bucket_)),
            static_cast<std::int64_t>(std::floor(p.z() / bucket_))};
  }
  Key key_of(const Vec3& p) const {
    const auto c = cell(p);
    return pack(c[0], c[1], c[2]);
  }
  double bucket_;
  double clearance2_;
  std::unordered_map<Key, std::vector<Vec3>> buckets_;
};

bool clear_between(const Obstacles& obs, const Vec3& a, const Vec3& b, double step) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int i = 0; i <= n; ++i) {
    if (obs.near(a + (b - a) * (static_cast<double>(i) / n))) return false;
  }
  return true;
}

}  // namespace

bool segment_clear(const VoxelCache& cache, const Vec3& a, const Vec3& b, double clearance_m) {
  if (!a.allFinite() || !b.allFinite()) return false;
  const Obstacles obs(cache, a.cwiseMin(b), a.cwiseMax(b), clearance_m);
  return clear_between(obs, a, b, std::max(0.05, 0.25 * clearance_m));
}

std::optional<std::vector<Vec3>> plan_flight(const VoxelCache& cache, const Vec3& from,
                                             const Vec3& goal_in, const FlightPlannerOptions& o) {
  if (auto st = validate(o); !st) throw std::invalid_argument(st.error().message);
  if (!from.allFinite() || !goal_in.allFinite()) return std::nullopt;
  const double c = o.cell_m;
  auto cell_of = [&](const Vec3& p) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(p.x() / c)),
                                       static_cast<std::int64_t>(std::floor(p.y() / c)),
                                       static_cast<std::int64_t>(std::floor(p.z() / c))};
  };
  auto centre = [&](const std::array<std::int64_t, 3>& k) {
    return Vec3((static_cast<double>(k[0]) + 0.5) * c, (static_cast<double>(k[1]) + 0.5) * c,
                (static_cast<double>(k[2]) + 0.5) * c);
  };
  Vec3 to = goal_in;
  if (o.goal_tolerance_m > 0.0) {
    const Vec3 reach = Vec3::Constant(o.goal_tolerance_m + c);
    const Obstacles around(cache, goal_in - reach, goal_in + reach, o.clearance_m);
    if (around.near(goal_in)) {
      // The free cell centre nearest the goal within the tolerance; of
      // about equally near ones, the one nearer `from` (a goal on a wall
      // has free cells on both sides, and the far side's may be sealed).
      const auto g = cell_of(goal_in);
      const auto r = static_cast<std::int64_t>(std::ceil(o.goal_tolerance_m / c));
      double best = std::numeric_limits<double>::infinity();
      std::optional<Vec3> free;
      for (std::int64_t dx = -r; dx <= r; ++dx) {
        for (std::int64_t dy = -r; dy <= r; ++dy) {
          for (std::int64_t dz = -r; dz <= r; ++dz) {
            const Vec3 p = centre({g[0] + dx, g[1] + dy, g[2] + dz});
            const double d = (p - goal_in).norm();
            const double score = d + 0.1 * (p - from).norm();
            if (d <= o.goal_tolerance_m && score < best && !around.near(p)) {
              best = score;
              free = p;
            }
          }
        }
      }
      if (!free) return std::nullopt;
      to = *free;
    }
  }
  // The search box: start and (moved) goal, search_margin_m round them.
  const Vec3 lo = from.cwiseMin(to) - Vec3::Constant(o.search_margin_m);
  const Vec3 hi = from.cwiseMax(to) + Vec3::Constant(o.search_margin_m);
  const Obstacles obs(cache, lo, hi, o.clearance_m);
  const double check_step = std::max(0.05, 0.25 * std::min(o.clearance_m, o.cell_m));
  if (obs.near(to)) return std::nullopt;  // (goal_tolerance_m = 0: the old rule)
  if (clear_between(obs, from, to, check_step)) return std::vector<Vec3>{from, to};
  const auto start = cell_of(from);
  const auto goal = cell_of(to);
  const Key goal_key = pack(goal[0], goal[1], goal[2]);
  struct Node {
    double f, g;
    std::array<std::int64_t, 3> cell;
    bool operator>(const Node& n) const { return f > n.f; }
  };
  std::priority_queue<Node, std::vector<Node>, std::greater<>> open;
  std::unordered_map<Key, double> best;
  std::unordered_map<Key, std::array<std::int64_t, 3>> parent;
  std::unordered_map<Key, bool> blocked_cache;
  auto blocked = [&](const std::array<std::int64_t, 3>& k) {
    const Key id = pack(k[0], k[1], k[2]);
    auto [it, fresh] = blocked_cache.try_emplace(id, false);
    if (fresh) {
      const Vec3 p = centre(k);
      it->second = (p.array() < lo.array()).any() || (p.array() > hi.array()).any() || obs.near(p);
    }
    return it->second;
  };
  const Key start_key = pack(start[0], start[1], start[2]);
  best[start_key] = 0.0;
  open.push({(centre(start) - to).norm(), 0.0, start});
  std::size_t expansions = 0;
  while (!open.empty()) {
    const Node n = open.top();
    open.pop();
    const Key nk = pack(n.cell[0], n.cell[1], n.cell[2]);
    if (n.g > best[nk] + 1e-12) continue;
    if (nk == goal_key) {
      std::vector<Vec3> cells;
      auto cur = n.cell;
      while (pack(cur[0], cur[1], cur[2]) != start_key) {
        cells.push_back(centre(cur));
        cur = parent.at(pack(cur[0], cur[1], cur[2]));
      }
      std::reverse(cells.begin(), cells.end());
      // String-pulling: keep a corner only when the straight line past it is blocked.
      std::vector<Vec3> path{from};
      std::vector<Vec3> rest = cells;
      rest.push_back(to);
      std::size_t i = 0;
      while (i < rest.size()) {
        std::size_t j = rest.size() - 1;
        while (j > i && !clear_between(obs, path.back(), rest[j], check_step)) --j;
        path.push_back(rest[j]);
        i = j + 1;
      }
      return path;
    }
    if (++expansions > o.max_expansions) return std::nullopt;
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const std::array<std::int64_t, 3> m{n.cell[0] + dx, n.cell[1] + dy, n.cell[2] + dz};
          if (blocked(m)) continue;
          const Key mk = pack(m[0], m[1], m[2]);
          const double g = n.g + c * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          auto [it, fresh] = best.try_emplace(mk, g);
          if (!fresh && g >= it->second) continue;
          it->second = g;
          parent[mk] = n.cell;
          open.push({g + (centre(m) - to).norm(), g, m});
        }
      }
    }
  }
  return std::nullopt;
}

}  // namespace sightline::core
