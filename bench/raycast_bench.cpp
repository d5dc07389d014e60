// Ray casting throughput of the simulator (issue 3): rays per second on one
// core for VLP-16 scans in the parking garage (real mesh) and in the
// generated building. Prints a Markdown table.
//
//   sightline-bench-raycast [--garage FILE] [--scans N] [--seed S]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "sightline/sim/lidar.h"
#include "sightline/sim/mesh_io.h"
#include "sightline/sim/ray_caster.h"
#include "sightline/sim/world_registry.h"

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;

// Sensor positions in free space: random points of the bounds with ground
// within 2 m below and nothing within 0.5 m around.
std::vector<sim::Pose> free_positions(const sim::World& w, const sim::RayCaster& c, int n,
                                      std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<sim::Pose> out;
  for (int tries = 0; tries < 200000 && static_cast<int>(out.size()) < n; ++tries) {
    const core::Vec3 p =
        w.bounds.min + w.bounds.size().cwiseProduct(core::Vec3(u(rng), u(rng), u(rng)));
    const auto down = c.cast(p, -core::Vec3::UnitZ(), 2.0);
    if (!down || *down < 0.5) continue;
    bool clear = true;
    const core::Vec3 around[5] = {core::Vec3(1, 0, 0), core::Vec3(0, 1, 0), core::Vec3(0, 0, 1),
                                  core::Vec3(-1, 0, 0), core::Vec3(0, -1, 0)};
    for (const core::Vec3& d : around) {
      clear = clear && !c.cast(p, d, 0.5);
    }
    if (clear) out.push_back({p, 2.0 * 3.14159265 * u(rng)});
  }
  return out;
}

struct Row {
  std::string world;
  std::size_t triangles;
  double scan_rays_per_s;
  double batch_rays_per_s;
  double hit_fraction;
};

Row measure(const sim::World& w, int scans, std::uint64_t seed) {
  auto caster = sim::RayCaster::create(w.mesh);
  if (!caster) {
    std::fprintf(stderr, "%s: %s\n", w.name.c_str(), caster.error().message.c_str());
    std::exit(1);
  }
  const auto poses = free_positions(w, *caster, scans, seed);
  const sim::LidarOptions lidar;
  const std::size_t rays_per_scan =
      static_cast<std::size_t>(lidar.beams) * static_cast<std::size_t>(lidar.azimuth_steps);
  sim::Scan scan;
  sim::simulate_scan(*caster, lidar, poses[0], poses[0], 1, scan);  // warm up
  std::size_t hits = 0;
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    sim::simulate_scan(*caster, lidar, poses[i], poses[i], seed + i, scan);
    hits += scan.points.size();
  }
  const double scan_s = std::chrono::duration<double>(Clock::now() - t0).count();

  // The same rays through cast_batch alone.
  std::vector<core::Vec3f> origins(rays_per_scan), dirs(rays_per_scan);
  std::vector<float> range(rays_per_scan);
  double batch_s = 0.0;
  for (const sim::Pose& p : poses) {
    for (int b = 0; b < lidar.beams; ++b) {
      for (int a = 0; a < lidar.azimuth_steps; ++a) {
        const std::size_t k = static_cast<std::size_t>(a * lidar.beams + b);
        origins[k] = p.position.cast<float>();
        dirs[k] =
            sim::beam_direction(lidar, b, 2.0 * 3.14159265 * a / lidar.azimuth_steps + p.yaw_rad)
                .cast<float>();
      }
    }
    const auto b0 = Clock::now();
    caster->cast_batch(origins, dirs, static_cast<float>(lidar.max_range_m), range);
    batch_s += std::chrono::duration<double>(Clock::now() - b0).count();
  }
  const double total_rays = static_cast<double>(rays_per_scan * poses.size());
  return {w.name, w.mesh.triangles.size(), total_rays / scan_s, total_rays / batch_s,
          static_cast<double>(hits) / total_rays};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Simulator ray casting throughput, one core"};
  std::string garage = SIGHTLINE_GARAGE_DAE;
  int scans = 100;
  std::uint64_t seed = 1;
  app.add_option("--garage", garage, "The parking garage mesh");
  app.add_option("--scans", scans, "Scans per world");
  app.add_option("--seed", seed, "Seed of positions and noise");
  CLI11_PARSE(app, argc, argv);

  std::vector<Row> rows;
  sim::MeshLoadOptions garage_options;  // the file declares inches and Z up
  auto g = sim::load_world_mesh(garage, garage_options);
  if (g) {
    rows.push_back(measure(*g, scans, seed));
  } else {
    std::fprintf(stderr, "garage skipped: %s\n", g.error().message.c_str());
  }
  for (const char* name : {"building", "mine", "office"}) {
    auto w = sim::make_named_world(name, seed);
    if (!w) {
      std::fprintf(stderr, "%s: %s\n", name, w.error().message.c_str());
      return 1;
    }
    rows.push_back(measure(*w, scans, seed));
  }
  std::printf(
      "| world | triangles | simulate_scan Mrays/s | cast_batch Mrays/s | returns |\n"
      "|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("| %s | %zu | %.1f | %.1f | %.0f %% |\n", r.world.c_str(), r.triangles,
                r.scan_rays_per_s / 1e6, r.batch_rays_per_s / 1e6, 100.0 * r.hit_fraction);
  }
  return 0;
}
