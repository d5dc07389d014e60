// Cost of the UGV's traversability map update (TraversabilityMap::update, the
// agent's "ground" stage) along a route through the generated building's
// three storeys, with the incremental classification and with the full one
// (every column of the disc rebuilt, every level of the region tested
// again) side by side, on the very same scans and voxels. Both maps must
// hold the same traversable cells after every update; a difference is an
// error (exit 1). Prints a Markdown report.
//
//   sightline-bench-ground [--seed S] [--max-scans N]
//
// Scans: the simulator's rotating VLP-16 (45-degree head, 0.5 Hz mount), 10
// Hz, the sensor 0.7 m over the base; the base moves 0.1 m per scan along the
// ground-truth path from the ground floor's corridor to the top floor's,
// down to the middle floor's and back to the ground floor's. As in the agent:
// a 0.15 m voxel cache of every scan, a footprint per scan, and every 10
// scans (1 m) an update from the voxels within d_max + 2 m, d_max = 9 m.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_stats.h"
#include "sightline/core/point_set.h"
#include "sightline/core/traversability_map.h"
#include "sightline/core/voxel_cache.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/terrain.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/world_registry.h"

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;
using core::Vec3;

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

using bench::Stats;
using bench::stats;

int fail(const std::string& m) {
  std::fprintf(stderr, "sightline-bench-ground: %s\n", m.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Traversability map update: incremental against full classification"};
  std::uint64_t seed = 1;
  std::size_t max_scans = 0;
  app.add_option("--seed", seed, "Building and noise seed");
  app.add_option("--max-scans", max_scans, "Stop after this many scans (0 = the whole route)");
  CLI11_PARSE(app, argc, argv);

  auto world = sim::make_named_world("building", seed);
  if (!world) return fail(world.error().message);
  auto caster = sim::RayCaster::create(world->mesh);
  if (!caster) return fail(caster.error().message);
  const sim::UgvLimits limits;
  auto surface = sim::WalkableSurface::build(*caster, world->bounds, limits);
  if (!surface) return fail(surface.error().message);

  // The route: along each storey's corridor ("floor" landmarks at its middle,
  // +-15 m along x) on storeys 0, 2, 1 and 0 again, by ground-truth paths.
  std::vector<Vec3> floors(3, Vec3::Constant(std::nan("")));
  for (const auto& l : world->landmarks) {
    if (l.kind == "floor" && l.level >= 0 && l.level < 3) floors[l.level] = l.position;
  }
  const Vec3 lift(0, 0, 0.05);
  std::vector<std::pair<Vec3, int>> stops;  // a place and its part of the route
  const int storeys[] = {0, 2, 1, 0};
  for (int part = 0; part < 4; ++part) {
    const Vec3 f = floors[storeys[part]] + lift;
    const double side = part % 2 == 0 ? 1.0 : -1.0;
    stops.emplace_back(f, part);
    stops.emplace_back(f + Vec3(15.0 * side, 0, 0), part);
    stops.emplace_back(f - Vec3(15.0 * side, 0, 0), part);
  }
  std::vector<std::pair<Vec3, int>> route{stops.front()};
  for (std::size_t i = 1; i < stops.size(); ++i) {
    const auto leg = surface->path(route.back().first + lift, stops[i].first);
    if (!leg) return fail("no ground path to stop " + std::to_string(i));
    for (const Vec3& p : *leg) route.emplace_back(p, stops[i].second);
  }
  // Resampled every 0.1 m.
  std::vector<Vec3> bases{route.front().first};
  std::vector<int> parts{0};
  for (std::size_t i = 1; i < route.size(); ++i) {
    const Vec3 a = route[i - 1].first, b = route[i].first;
    const double d = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(d / 0.1)));
    for (int k = 1; k <= n; ++k) {
      bases.push_back(a + (b - a) * (static_cast<double>(k) / n));
      parts.push_back(route[i].second);
    }
  }
  if (max_scans > 0 && bases.size() > max_scans + 1) bases.resize(max_scans + 1);

  sim::LidarOptions lidar;
  lidar.mount_tilt_deg = 45.0;
  lidar.mount_spin_rate_hz = 0.5;
  core::TraversabilityOptions terrain;
  terrain.footprint_radius_m = 0.5 * limits.width_m + 0.08;
  terrain.max_step_m = limits.max_step_m;
  terrain.body_height_m = limits.height_m;
  core::TraversabilityOptions full_terrain = terrain;
  full_terrain.incremental_classify = false;
  core::TraversabilityMap incremental(terrain);
  core::TraversabilityMap full(full_terrain);
  core::VoxelCacheOptions co;
  co.voxel_size_m = terrain.cell_m;
  core::VoxelCache cache(co);
  const double d_max = core::PointSetOptions{}.max_range_m;

  std::vector<double> t_inc, t_full, t_query, n_query;
  std::size_t tested_inc = 0, tested_full = 0;
  std::size_t rebuilt_inc = 0, rebuilt_full = 0;  // columns
  std::vector<std::vector<double>> part_inc(4), part_full(4);
  std::vector<Vec3> voxels;
  std::vector<std::uint8_t> above;
  sim::Scan scan;
  double travelled = 0.0;
  const Vec3 up(0, 0, limits.sensor_height_m);
  for (std::size_t i = 1; i < bases.size(); ++i) {
    travelled += (bases[i] - bases[i - 1]).norm();
    const Vec3 dir = bases[i] - bases[i - 1];
    const double yaw = std::atan2(dir.y(), dir.x());
    sim::simulate_scan(*caster, lidar, sim::Pose{bases[i - 1] + up, yaw},
                       sim::Pose{bases[i] + up, yaw}, seed * 1000003 + i, scan,
                       0.1 * static_cast<double>(i));
    (void)cache.insert(scan.points, scan.origins);
    incremental.add_footprint(bases[i]);
    full.add_footprint(bases[i]);
    if (i % 10 != 0) continue;
    voxels.clear();
    above.clear();
    const auto tq = Clock::now();
    cache.collect_means_in_range(bases[i], d_max + 2.0, voxels, above);
    auto t0 = Clock::now();
    t_query.push_back(ms(tq, t0));
    n_query.push_back(static_cast<double>(voxels.size()));
    incremental.update(voxels, bases[i], d_max, above);
    auto t1 = Clock::now();
    full.update(voxels, bases[i], d_max, above);
    auto t2 = Clock::now();
    tested_inc += incremental.tested_last_update();
    tested_full += full.tested_last_update();
    rebuilt_inc += incremental.rebuilt_last_update();
    rebuilt_full += full.rebuilt_last_update();
    t_inc.push_back(ms(t0, t1));
    t_full.push_back(ms(t1, t2));
    part_inc[static_cast<std::size_t>(parts[i])].push_back(t_inc.back());
    part_full[static_cast<std::size_t>(parts[i])].push_back(t_full.back());
    std::vector<Vec3> a, b;
    incremental.traversable_within(bases[i], d_max + 1.0, -100.0, 100.0, a);
    full.traversable_within(bases[i], d_max + 1.0, -100.0, 100.0, b);
    auto lex = [](const Vec3& p, const Vec3& q) {
      return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
    };
    std::sort(a.begin(), a.end(), lex);
    std::sort(b.begin(), b.end(), lex);
    if (a != b) {
      return fail("the incremental and the full classification differ after update " +
                  std::to_string(t_inc.size()));
    }
    (void)cache.evict_outside(bases[i] + up, 30.0);
  }

  std::printf("## Traversability map update: incremental against full classification\n\n");
  std::printf(
      "Building seed %llu, %zu scans, %.0f m travelled, %zu updates; both maps held the "
      "same traversable cells after every update.\n\n",
      static_cast<unsigned long long>(seed), bases.size() - 1, travelled, t_inc.size());
  std::printf("| classification | part of the route | updates | median ms | p95 ms | max ms |\n");
  std::printf("|---|---|---:|---:|---:|---:|\n");
  auto row = [](const char* mode, const char* part, const std::vector<double>& v) {
    const Stats s = stats(v);
    std::printf("| %s | %s | %zu | %.2f | %.2f | %.2f |\n", mode, part, s.n, s.median, s.p95,
                s.max);
  };
  row("incremental", "all", t_inc);
  row("full", "all", t_full);
  const char* names[] = {"1: ground floor, first visit", "2: up to the top floor",
                         "3: down to the middle floor", "4: ground floor again"};
  for (std::size_t p = 0; p < 4; ++p) {
    row("incremental", names[p], part_inc[p]);
    row("full", names[p], part_full[p]);
  }
  const Stats sq = stats(t_query), nq = stats(n_query);
  std::printf(
      "\nThe voxel query before each update (collect_means_in_range with flags, d_max + 2 m): "
      "median %.2f ms, p95 %.2f ms, max %.2f ms; median %.0f voxels, max %.0f\n",
      sq.median, sq.p95, sq.max, nq.median, nq.max);
  const Stats si = stats(t_inc), sf = stats(t_full);
  if (si.median > 0.0) std::printf("\nMedian speed-up: %.2fx\n", sf.median / si.median);
  std::printf("Levels tested: %zu incremental, %zu full (%.0f %%)\n", tested_inc, tested_full,
              tested_full > 0 ? 100.0 * static_cast<double>(tested_inc) / tested_full : 0.0);
  std::printf("Columns rebuilt: %zu incremental, %zu full (%.0f %%)\n", rebuilt_inc, rebuilt_full,
              rebuilt_full > 0 ? 100.0 * static_cast<double>(rebuilt_inc) / rebuilt_full : 0.0);
  return 0;
}
