// Cost of the single-viewpoint frontier pipeline (paper III-A) on simulated
// VLP-16 scans moving through a generated office floor, side by side with a
// dense OctoMap baseline on the very same scans. Prints a Markdown report.
//
//   sightline-bench-frontiers [--scans N] [--seed S] [--sweep-sphere] [--sweep-qhull]
//
// Scans: 16 beams over -15..+15 degrees, 1800 azimuth steps per turn (0.2
// degrees), 10 Hz, 100 m range, 1 cm range noise, sensor 1.0 m above the
// floor, mount level and fixed; the platform moves at 1 m/s (0.1 m per scan)
// down the corridor and into rooms. Updates follow the paper's cadence: after
// d_min = 1 m of motion and at least T_min = 0.5 s, i.e. every 10 scans here.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "bench_stats.h"
#include "sightline/agent/octomap_frontiers.h"
#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/options_json.h"
#include "sightline/core/voxel_cache.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/worlds.h"

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;

double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

using bench::Stats;
using bench::stats;

// A path through the floor: down the corridor, into every other room through
// its door and back, sampled every `step_m`.
std::vector<sim::Pose> make_trajectory(const sim::OfficeFloor& floor, const sim::RayCaster& caster,
                                       double height, double step_m) {
  std::vector<core::Vec3> way;
  const double y = 0.5 * (floor.corridor_min.y() + floor.corridor_max.y());
  const double z = floor.corridor_min.z() + height;
  way.emplace_back(floor.corridor_min.x() + 1.0, y, z);
  std::vector<const sim::OfficeDoor*> doors;
  for (const auto& d : floor.doors) doors.push_back(&d);
  std::sort(doors.begin(), doors.end(),
            [](const auto* a, const auto* b) { return a->center.x() < b->center.x(); });
  for (std::size_t i = 0; i < doors.size(); i += 2) {
    const sim::OfficeDoor& d = *doors[i];
    const core::Vec3 front(d.center.x(), y, z);
    const core::Vec3 door(d.center.x(), d.center.y(), z);
    const core::Vec3 inside = door + 1.8 * d.into_room;
    if (caster.occluded(front, inside)) continue;  // clutter right behind the door
    way.push_back(front);
    way.push_back(door);
    way.push_back(inside);
    way.push_back(door);
    way.push_back(front);
  }
  way.emplace_back(floor.corridor_max.x() - 1.0, y, z);
  std::vector<sim::Pose> poses;
  for (std::size_t i = 0; i + 1 < way.size(); ++i) {
    const core::Vec3 d = way[i + 1] - way[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const double yaw = std::atan2(d.y(), d.x());
    for (double s = 0; s < len; s += step_m) poses.push_back({way[i] + d * (s / len), yaw});
  }
  return poses;
}

struct Recorded {
  std::vector<sim::Scan> scans;
  std::vector<core::Vec3> origins;  // sensor position mid-scan
  std::vector<double> yaws;
};

// Stage timings for one update.
class StageTimer : public core::StageObserver {
 public:
  void start() { last_ = Clock::now(); }
  void stage_done(core::PipelineStage s) override {
    const auto now = Clock::now();
    times[static_cast<int>(s)].push_back(ms(last_, now));
    last_ = now;
  }
  std::map<int, std::vector<double>> times;

 private:
  Clock::time_point last_;
};

struct PipelineRun {
  std::vector<double> insert_ms;  // per scan
  std::vector<double> update_ms;  // per update
  StageTimer stages;
  std::vector<double> frontiers;
  std::vector<double> frontier_area;
  std::vector<double> point_set_size;
  std::vector<double> visible;
  std::array<std::vector<double>, 3> visible_by_kind;
  std::array<std::vector<double>, 3> p_by_kind;
  double total_ms = 0;
  bool identical_to_reference = true;
  std::vector<std::vector<std::int32_t>> visible_per_update;
};

PipelineRun run_pipeline(const Recorded& rec, const core::FrontierPipelineOptions& o,
                         std::size_t update_every, bool keep_visible, int repeat = 1) {
  PipelineRun run;
  core::VoxelCache cache(o.voxel_cache);
  for (std::size_t i = 0; i < rec.scans.size(); ++i) {
    const auto t0 = Clock::now();
    (void)cache.insert(rec.scans[i].points, rec.scans[i].origins);
    const auto t1 = Clock::now();
    run.insert_ms.push_back(ms(t0, t1));
    run.total_ms += ms(t0, t1);
    if ((i + 1) % update_every != 0) continue;
    const core::Vec3 a = rec.scans[i].origins.back().cast<double>();
    for (int k = 1; k < repeat; ++k) {  // profiling only
      (void)core::compute_viewpoint_frontiers(cache, a, o, rec.yaws[i], 1, nullptr);
    }
    run.stages.start();
    const auto u0 = Clock::now();
    auto r = core::compute_viewpoint_frontiers(cache, a, o, rec.yaws[i], 1, &run.stages);
    (void)cache.evict_outside(a, 2.0 * o.point_set.max_range_m);
    const auto u1 = Clock::now();
    if (!r) {
      std::fprintf(stderr, "update %zu failed: %s\n", i, r.error().message.c_str());
      continue;
    }
    run.update_ms.push_back(ms(u0, u1));
    run.total_ms += ms(u0, u1);
    run.frontiers.push_back(static_cast<double>(r->frontiers.size()));
    double area = 0;
    for (const auto& f : r->frontiers) area += f.area_m2;
    run.frontier_area.push_back(area);
    run.point_set_size.push_back(static_cast<double>(r->point_set.size()));
    run.visible.push_back(static_cast<double>(r->visible_points));
    std::array<double, 4> by_kind{};
    std::array<double, 4> in_p{};
    for (std::size_t v = 0; v < r->visible_points; ++v)
      by_kind[static_cast<int>(r->mesh.kinds[v])] += 1;
    for (const auto k : r->point_set.kinds) in_p[static_cast<int>(k)] += 1;
    for (int k = 0; k < 3; ++k) {
      run.visible_by_kind[k].push_back(by_kind[k]);
      run.p_by_kind[k].push_back(in_p[k]);
    }
    if (keep_visible) {
      std::vector<std::int32_t> v(r->mesh.source.begin(),
                                  r->mesh.source.begin() + static_cast<long>(r->visible_points));
      v.push_back(static_cast<std::int32_t>(r->mesh.triangles.size()));
      run.visible_per_update.push_back(std::move(v));
    }
  }
  return run;
}

struct OctomapRun {
  std::vector<double> insert_ms;
  std::vector<double> extract_ms;
  std::vector<double> frontier_voxels;
  double total_ms = 0;
};

OctomapRun run_octomap(const Recorded& rec, double resolution, double range,
                       std::size_t update_every) {
  OctomapRun run;
  agent::OctomapFrontierOptions options;
  options.resolution_m = resolution;
  options.max_range_m = range;
  agent::OctomapFrontierMap map(options);
  for (std::size_t i = 0; i < rec.scans.size(); ++i) {
    const auto t0 = Clock::now();
    map.insert(rec.scans[i].points, rec.origins[i]);
    const auto t1 = Clock::now();
    run.insert_ms.push_back(ms(t0, t1));
    run.total_ms += ms(t0, t1);
    if ((i + 1) % update_every != 0) continue;
    const auto e0 = Clock::now();
    const std::size_t n = map.extract(rec.origins[i], range);
    const auto e1 = Clock::now();
    run.extract_ms.push_back(ms(e0, e1));
    run.total_ms += ms(e0, e1);
    run.frontier_voxels.push_back(static_cast<double>(n));
  }
  return run;
}

void row(const char* name, const Stats& s) {
  std::printf("| %s | %.3f | %.3f | %.3f | %zu |\n", name, s.median, s.p95, s.max, s.n);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Frontier pipeline benchmark: sightline vs a dense OctoMap baseline"};
  std::size_t max_scans = 0;
  std::uint64_t seed = 1;
  bool sweep_sphere = false;
  bool sweep_qhull = false;
  bool glibc_default_malloc = false;
  int repeat_updates = 1;
  app.add_option("--scans", max_scans, "Use at most this many scans (0 = the whole trajectory)");
  app.add_option("--seed", seed, "World and noise seed");
  app.add_flag("--sweep-sphere", sweep_sphere, "Also sweep the range sphere density");
  app.add_flag("--sweep-qhull", sweep_qhull, "Also compare qhull option sets");
  app.add_flag("--default-malloc", glibc_default_malloc,
               "Keep glibc's default heap trimming (see docs/benchmarks.md)");
  app.add_option("--repeat", repeat_updates,
                 "Profiling aid: run only sightline, each update this many times");
  CLI11_PARSE(app, argc, argv);
  if (!glibc_default_malloc) {
    // The agent process keeps freed memory instead of returning it to the
    // kernel after every update (docs/benchmarks.md, "Allocator").
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
  }

  const sim::OfficeFloor floor = sim::make_office_floor(sim::OfficeFloorOptions{}, seed);
  auto caster = sim::RayCaster::create(floor.mesh);
  if (!caster) {
    std::fprintf(stderr, "ray caster: %s\n", caster.error().message.c_str());
    return 1;
  }
  sim::LidarOptions lidar;  // VLP-16-like defaults
  const std::vector<sim::Pose> poses = make_trajectory(floor, *caster, 1.0, 0.1);
  Recorded rec;
  const auto s0 = Clock::now();
  for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
    if (max_scans != 0 && rec.scans.size() >= max_scans) break;
    rec.scans.push_back(
        sim::simulate_scan(*caster, lidar, poses[i], poses[i + 1], seed * 7919 + i));
    rec.origins.push_back(0.5 * (poses[i].position + poses[i + 1].position));
    rec.yaws.push_back(poses[i].yaw_rad);
  }
  const auto s1 = Clock::now();
  std::size_t points = 0;
  for (const auto& s : rec.scans) points += s.points.size();
  std::printf("# Frontier pipeline benchmark\n\n");
  std::printf(
      "World: office floor seed %llu (%zu triangles, %zu rooms). Trajectory %.1f m, %zu scans, "
      "%.0f points per scan on average (simulated in %.1f s).\n\n",
      static_cast<unsigned long long>(seed), floor.mesh.triangles.size(), floor.rooms.size(),
      0.1 * static_cast<double>(rec.scans.size()), rec.scans.size(),
      static_cast<double>(points) / static_cast<double>(rec.scans.size()),
      std::chrono::duration<double>(s1 - s0).count());

  core::FrontierPipelineOptions o;  // the paper's parameters
  o.range_sphere.min_elevation_deg = lidar.min_elevation_deg;
  o.range_sphere.max_elevation_deg = lidar.max_elevation_deg;
  const std::size_t every = 10;  // d_min = 1 m at 1 m/s, T_min = 0.5 s

  if (repeat_updates > 1) {
    const PipelineRun r = run_pipeline(rec, o, every, false, repeat_updates);
    std::printf("update median %.3f ms\n", stats(r.update_ms).median);
    return 0;
  }
  PipelineRun ours = run_pipeline(rec, o, every, false);
  OctomapRun dense = run_octomap(rec, 0.3, o.point_set.max_range_m, every);

  std::printf(
      "## Sightline (paper III-A), ms\n\n| stage | median | p95 | max | n "
      "|\n|---|---|---|---|---|\n");
  row("scan insertion (voxel cache)", stats(ours.insert_ms));
  row("**frontier update (all stages)**", stats(ours.update_ms));
  for (const auto& [stage, t] : ours.stages.times) {
    const std::string name =
        std::string("- ") + core::to_string(static_cast<core::PipelineStage>(stage));
    row(name.c_str(), stats(t));
  }
  std::printf(
      "\nPer update (medians): %.0f points in P (%.0f voxel means, %.0f subsamples, %.0f "
      "sphere), %.0f visible (%.0f, %.0f, %.0f), %.1f frontiers.\n\n",
      stats(ours.point_set_size).median, stats(ours.p_by_kind[0]).median,
      stats(ours.p_by_kind[1]).median, stats(ours.p_by_kind[2]).median, stats(ours.visible).median,
      stats(ours.visible_by_kind[0]).median, stats(ours.visible_by_kind[1]).median,
      stats(ours.visible_by_kind[2]).median, stats(ours.frontiers).median);
  std::printf(
      "## OctoMap baseline (0.3 m, insertPointCloud with 9 m range), ms\n\n"
      "| stage | median | p95 | max | n |\n|---|---|---|---|---|\n");
  row("scan insertion (insertPointCloud)", stats(dense.insert_ms));
  row("frontier voxel extraction within 9 m", stats(dense.extract_ms));
  std::printf("\nPer update: %.0f frontier voxels (median).\n\n",
              stats(dense.frontier_voxels).median);
  const double ours_cycle = stats(ours.insert_ms).mean * every + stats(ours.update_ms).mean;
  const double dense_cycle = stats(dense.insert_ms).mean * every + stats(dense.extract_ms).mean;
  std::printf("## Side by side\n\n| | sightline | OctoMap | ratio |\n|---|---|---|---|\n");
  std::printf("| insertion per scan, median ms | %.3f | %.3f | %.1fx |\n",
              stats(ours.insert_ms).median, stats(dense.insert_ms).median,
              stats(dense.insert_ms).median / stats(ours.insert_ms).median);
  std::printf("| frontiers per update, median ms | %.3f | %.3f | %.1fx |\n",
              stats(ours.update_ms).median, stats(dense.extract_ms).median,
              stats(dense.extract_ms).median / stats(ours.update_ms).median);
  std::printf("| one update cycle (%zu insertions + 1 update), mean ms | %.2f | %.2f | %.1fx |\n",
              every, ours_cycle, dense_cycle, dense_cycle / ours_cycle);
  std::printf("| whole run (all insertions and updates), s | %.2f | %.2f | %.1fx |\n\n",
              ours.total_ms / 1e3, dense.total_ms / 1e3, dense.total_ms / ours.total_ms);

  if (sweep_sphere) {
    std::printf(
        "## Range sphere density\n\n| spacing deg | sphere points | update median ms | "
        "visibility median ms | frontiers (mean) | frontier area m^2 (mean) |\n"
        "|---|---|---|---|---|---|\n");
    for (const double spacing : {2.0, 3.0, 4.0, 6.0, 8.0}) {
      core::FrontierPipelineOptions s = o;
      s.range_sphere.angular_spacing_deg = spacing;
      const PipelineRun r = run_pipeline(rec, s, every, false);
      const std::size_t n =
          core::sample_range_sphere(core::Vec3::Zero(), 9.0, s.range_sphere).size();
      std::printf(
          "| %.0f | %zu | %.3f | %.3f | %.2f | %.2f |\n", spacing, n, stats(r.update_ms).median,
          stats(r.stages.times.at(static_cast<int>(core::PipelineStage::kVisibility))).median,
          stats(r.frontiers).mean, stats(r.frontier_area).mean);
    }
    std::printf("\n");
  }
  if (sweep_qhull) {
    std::printf(
        "## qhull options\n\n| options | visibility median ms | p95 | same result as `Qt` |\n"
        "|---|---|---|---|\n");
    core::FrontierPipelineOptions ref_o = o;
    ref_o.visibility.qhull_options = "Qt";
    const PipelineRun ref = run_pipeline(rec, ref_o, every, true);
    for (const char* q : {"Qt", "Qt Q3 Q5 Q8", "Qt Q0", "Qt Q0 Q3 Q5 Q8", "QJ", "Qt Q11"}) {
      core::FrontierPipelineOptions s = o;
      s.visibility.qhull_options = q;
      const PipelineRun r = run_pipeline(rec, s, every, true);
      const auto& t = r.stages.times.at(static_cast<int>(core::PipelineStage::kVisibility));
      std::printf("| `%s` | %.3f | %.3f | %s |\n", q, stats(t).median, stats(t).p95,
                  r.visible_per_update == ref.visible_per_update ? "yes" : "no");
    }
    std::printf("\n");
  }
  return 0;
}
