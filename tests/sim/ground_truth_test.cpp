// Ground truth on scenes with known answers: single rays through rows of
// cells, a closed room scanned densely from its centre, the reachable mask,
// range clipping, the CMU return-cell metric, distances and the timeline.

#include "sightline/sim/ground_truth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <vector>

#include "sightline/sim/lidar.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;
using core::Vec3f;

VoxelMask full_mask(const Vec3& min, const Vec3& max, double cell = 0.5) {
  VoxelMask m(Bounds{min, max}, cell);
  for (std::size_t i = 0; i < m.cell_count(); ++i) m.set_index(i);
  return m;
}

std::set<std::tuple<int, int, int>> observed_cells(const GroundTruth& gt) {
  std::set<std::tuple<int, int, int>> out;
  const Cell& d = gt.reachable().dims();
  for (int z = 0; z < d.z(); ++z) {
    for (int y = 0; y < d.y(); ++y) {
      for (int x = 0; x < d.x(); ++x) {
        if (gt.observed(Cell(x, y, z))) out.emplace(x, y, z);
      }
    }
  }
  return out;
}

TEST(GroundTruth, RayAlongAnAxisMarksExactlyTheCellsBeforeTheHit) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(10, 2, 2)), 100.0);
  gt.add_ray(Vec3(0.25, 0.75, 0.75), Vec3(3.1, 0.75, 0.75));  // return in cell x = 6
  std::set<std::tuple<int, int, int>> expected;
  for (int x = 0; x <= 5; ++x) expected.emplace(x, 1, 1);
  EXPECT_EQ(observed_cells(gt), expected);
  EXPECT_EQ(gt.observed_cell_count(), 6u);
  EXPECT_DOUBLE_EQ(gt.observed_free_m3(), 6 * 0.125);
  EXPECT_DOUBLE_EQ(gt.observed_fraction(), 6.0 / (20 * 4 * 4));
  EXPECT_EQ(gt.cmu_cell_count(), 1u);
  EXPECT_TRUE(gt.has_return_near(Vec3(3.2, 0.6, 0.9)));
  EXPECT_FALSE(gt.has_return_near(Vec3(2.9, 0.75, 0.75)));

  // The same backwards along -y from the far side, and again (no double count).
  GroundTruth back(full_mask(Vec3(0, 0, 0), Vec3(2, 10, 2)), 100.0);
  for (int i = 0; i < 2; ++i) back.add_ray(Vec3(1.2, 9.9, 0.1), Vec3(1.2, 7.4, 0.1));
  expected.clear();
  for (int y = 15; y <= 19; ++y) expected.emplace(2, y, 0);  // 7.4 is in cell 14
  EXPECT_EQ(observed_cells(back), expected);
}

TEST(GroundTruth, DiagonalRayVisitsAConnectedRunOfCells) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(8, 8, 8)), 100.0);
  const Vec3 o(0.3, 0.2, 0.1);
  const Vec3 p(7.7, 5.3, 3.9);
  gt.add_ray(o, p);
  const auto cells = observed_cells(gt);
  // Every point sampled finely along the ray, short of the hit cell, lies in
  // an observed cell; the count matches the number of faces crossed.
  const Cell hit = gt.reachable().cell_of(p);
  for (int k = 0; k <= 10000; ++k) {
    const Vec3 q = o + (p - o) * (k / 10000.0);
    const Cell c = gt.reachable().cell_of(q);
    if (c == hit) continue;
    EXPECT_TRUE(gt.observed(c)) << q.transpose();
  }
  const Cell start = gt.reachable().cell_of(o);
  const int crossings = (hit - start).cwiseAbs().sum();
  EXPECT_EQ(cells.size(), static_cast<std::size_t>(crossings));  // start..hit minus the hit
  EXPECT_FALSE(gt.observed(hit));
}

// Inward faces of the cube [0, 8]^3, sampled every 0.05 m away from cell
// boundaries, seen from near its centre.
Scan dense_room_scan(const Vec3& origin) {
  Scan scan;
  const int n = 160;
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double value = (face % 2) * 8.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        Vec3 p;
        p[axis] = value;
        p[(axis + 1) % 3] = 0.025 + 0.05 * i;
        p[(axis + 2) % 3] = 0.025 + 0.05 * j;
        scan.points.push_back(p.cast<float>());
        scan.origins.push_back(origin.cast<float>());
      }
    }
  }
  return scan;
}

TEST(GroundTruth, ClosedRoomScannedFromItsCentreIsObservedUpToTheBoundaryLayer) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(8, 8, 8)), 100.0);
  gt.add_scan(dense_room_scan(Vec3(4.01, 3.98, 4.03)));
  int interior = 0;
  for (int z = 1; z < 15; ++z) {
    for (int y = 1; y < 15; ++y) {
      for (int x = 1; x < 15; ++x) {
        EXPECT_TRUE(gt.observed(Cell(x, y, z))) << x << " " << y << " " << z;
        ++interior;
      }
    }
  }
  ASSERT_EQ(interior, 14 * 14 * 14);
  EXPECT_GE(gt.observed_cell_count(), static_cast<std::size_t>(interior));
  EXPECT_GE(gt.observed_fraction(), 2744.0 / 4096.0);
  EXPECT_LE(gt.observed_fraction(), 1.0);
  // Every return lies in a boundary cell: the CMU metric counts exactly the
  // 16^3 - 14^3 cells of the boundary layer.
  EXPECT_EQ(gt.cmu_cell_count(), 4096u - 2744u);
  EXPECT_DOUBLE_EQ(gt.cmu_volume_m3(), (4096 - 2744) * 0.125);
}

TEST(GroundTruth, CellsOutsideTheReachableMaskNeverCount) {
  VoxelMask mask(Bounds{Vec3(0, 0, 0), Vec3(10, 1, 1)}, 0.5);
  for (int x = 0; x < 10; ++x) mask.set(Cell(x, 0, 0));  // only x < 5 m, one row
  GroundTruth gt(mask, 100.0);
  EXPECT_EQ(gt.reachable_cell_count(), 10u);
  gt.add_ray(Vec3(0.1, 0.1, 0.1), Vec3(9.9, 0.1, 0.1));
  gt.add_ray(Vec3(0.1, 0.7, 0.7), Vec3(9.9, 0.7, 0.7));  // a row outside the mask
  EXPECT_EQ(gt.observed_cell_count(), 10u);
  EXPECT_DOUBLE_EQ(gt.observed_fraction(), 1.0);
  EXPECT_DOUBLE_EQ(gt.reachable_m3(), 10 * 0.125);
  EXPECT_FALSE(gt.observed(Cell(12, 0, 0)));
  EXPECT_FALSE(gt.observed(Cell(3, 1, 1)));
  EXPECT_FALSE(gt.observed(Cell(-1, 0, 0)));
  // The observed mask has the same grid and cells.
  const VoxelMask seen = gt.observed_mask();
  EXPECT_EQ(seen.count(), 10u);
  EXPECT_TRUE(seen.get(Cell(9, 0, 0)));
}

TEST(GroundTruth, RaysAreClippedToTheSensorRange) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(10, 2, 2)), 2.0);
  gt.add_ray(Vec3(0.25, 0.75, 0.75), Vec3(5.1, 0.75, 0.75));  // cut at x = 2.25
  std::set<std::tuple<int, int, int>> expected;
  for (int x = 0; x <= 4; ++x) expected.emplace(x, 1, 1);  // the cut's cell counts
  EXPECT_EQ(observed_cells(gt), expected);
  EXPECT_EQ(gt.cmu_cell_count(), 0u);                         // the return is out of range
  gt.add_ray(Vec3(0.25, 1.25, 0.75), Vec3(2.2, 1.25, 0.75));  // 1.95 m: within range
  EXPECT_EQ(gt.cmu_cell_count(), 1u);
  EXPECT_EQ(gt.observed_cell_count(), 5u + 4u);  // cells 0..3 of the second row
  EXPECT_DOUBLE_EQ(gt.sensor_range_m(), 2.0);
}

TEST(GroundTruth, RaysFromOutsideTheGridCountInside) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 1, 1)), 100.0);
  gt.add_ray(Vec3(-3, 0.25, 0.25), Vec3(1.2, 0.25, 0.25));
  EXPECT_EQ(gt.observed_cell_count(), 2u);                // cells 0 and 1; 1.2 is in cell 2
  gt.add_ray(Vec3(-3, 0.75, 0.75), Vec3(9, 0.75, 0.75));  // through the whole grid
  EXPECT_EQ(gt.observed_cell_count(), 2u + 8u);
  gt.add_ray(Vec3(-3, 5, 5), Vec3(9, 5, 5));  // misses the grid
  EXPECT_EQ(gt.observed_cell_count(), 10u);
  EXPECT_EQ(gt.cmu_cell_count(), 1u);  // only the return inside the bounds
}

TEST(GroundTruth, CmuMetricCountsDistinctReturnCells) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 4, 4)), 100.0);
  const Vec3 o(0.1, 0.1, 0.1);
  gt.add_ray(o, Vec3(2.1, 2.1, 2.1));
  gt.add_ray(o, Vec3(2.4, 2.2, 2.3));  // the same 0.5 m cell
  EXPECT_EQ(gt.cmu_cell_count(), 1u);
  EXPECT_DOUBLE_EQ(gt.cmu_volume_m3(), 0.125);
  gt.add_ray(o, Vec3(2.6, 2.1, 2.1));
  EXPECT_DOUBLE_EQ(gt.cmu_volume_m3(), 0.25);
  gt.add_ray(o, Vec3(4.0, 4.0, 4.0));  // on the bounds' max corner: the last cell
  EXPECT_DOUBLE_EQ(gt.cmu_volume_m3(), 0.375);
  EXPECT_TRUE(gt.has_return_near(Vec3(3.9, 3.9, 3.9)));
}

TEST(GroundTruth, CmuGridIsHalfMetreWhateverTheMaskCell) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 4, 4), 0.25), 100.0);
  gt.add_ray(Vec3(0.1, 0.1, 0.1), Vec3(2.1, 2.1, 2.1));
  gt.add_ray(Vec3(0.1, 0.1, 0.1), Vec3(2.4, 2.4, 2.4));  // two 0.25 m cells, one 0.5 m cell
  EXPECT_EQ(gt.cmu_cell_count(), 1u);
  EXPECT_DOUBLE_EQ(gt.reachable_m3(), 64.0);
}

TEST(GroundTruth, BadRaysAreSkippedAndBadScansRejected) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 4, 4)), 100.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  gt.add_ray(Vec3(nan, 0, 0), Vec3(1, 1, 1));
  gt.add_ray(Vec3(1, 1, 1), Vec3(1, 1, 1));
  EXPECT_EQ(gt.observed_cell_count(), 0u);
  EXPECT_EQ(gt.cmu_cell_count(), 0u);
  Scan bad;
  bad.points.push_back(Vec3f(1, 1, 1));
  EXPECT_THROW(gt.add_scan(bad), std::invalid_argument);
  EXPECT_THROW(gt.add_rays(bad, 0, 1), std::invalid_argument);
  Scan one_ray;
  one_ray.origins.push_back(Vec3f(0.5F, 0.5F, 0.5F));
  one_ray.points.push_back(Vec3f(3.5F, 0.5F, 0.5F));
  gt.add_rays(one_ray, 1, 5);  // past the end: nothing
  gt.add_rays(one_ray, 0, 0);
  EXPECT_EQ(gt.observed_cell_count(), 0u);
  gt.add_rays(one_ray, 0, 99);  // the end clamped
  EXPECT_GT(gt.observed_cell_count(), 0u);
  EXPECT_THROW(GroundTruth(full_mask(Vec3(0, 0, 0), Vec3(1, 1, 1)), 0.0), std::invalid_argument);
  EXPECT_THROW(GroundTruth(VoxelMask(), 10.0), std::invalid_argument);
}

TEST(GroundTruth, DistancesAndTimeline) {
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 4, 4)), 100.0);
  gt.add_distance(0, 1.5);
  gt.add_distance(2, 4.0);
  gt.add_distance(0, 0.5);
  EXPECT_DOUBLE_EQ(gt.distance_m(0), 2.0);
  EXPECT_DOUBLE_EQ(gt.distance_m(1), 0.0);
  EXPECT_DOUBLE_EQ(gt.distance_m(2), 4.0);
  EXPECT_DOUBLE_EQ(gt.distance_m(99), 0.0);
  EXPECT_DOUBLE_EQ(gt.total_distance_m(), 6.0);
  EXPECT_THROW(gt.add_distance(0, -1.0), std::invalid_argument);
  EXPECT_THROW(gt.add_distance(GroundTruth::kMaxAgents, 1.0), std::invalid_argument);

  const GroundTruthSample s0 = gt.sample(0.0);
  EXPECT_EQ(s0.observed_free_m3, 0.0);
  gt.add_ray(Vec3(0.25, 0.25, 0.25), Vec3(1.6, 0.25, 0.25));  // cells 0..2
  const GroundTruthSample s1 = gt.sample(1.5);
  EXPECT_DOUBLE_EQ(s1.observed_free_m3, 3 * 0.125);
  EXPECT_DOUBLE_EQ(s1.fraction, 3.0 / 512.0);
  EXPECT_DOUBLE_EQ(s1.cmu_m3, 0.125);
  EXPECT_DOUBLE_EQ(s1.distance_m, 6.0);
  ASSERT_EQ(gt.timeline().size(), 2u);
  EXPECT_EQ(gt.timeline()[1].time_s, 1.5);
  EXPECT_THROW(gt.sample(1.0), std::invalid_argument);
}

TEST(GroundTruth, SimulatedScanInARoomObservesItsInterior) {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(0, 0, 0), Vec3(12, 10, 4), Facing::kInward);
  const RayCaster world = RayCaster::create(mesh).value();
  LidarOptions lidar;
  lidar.range_noise_sigma_m = 0.0;
  const Pose pose{Vec3(6.1, 5.1, 1.6), 0.0};
  const Scan scan = simulate_scan(world, lidar, pose, pose, 1);
  ASSERT_EQ(scan.points.size(), 28800u);
  GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(12, 10, 4)), 100.0);
  gt.add_scan(scan);
  // The beams span +-15 degrees: near the sensor everything at its height is
  // seen; the cells it stands in certainly are.
  EXPECT_TRUE(gt.observed(gt.reachable().cell_of(pose.position)));
  EXPECT_TRUE(gt.observed(gt.reachable().cell_of(Vec3(10.5, 5.1, 1.6))));
  EXPECT_GT(gt.observed_fraction(), 0.1);
  EXPECT_LT(gt.observed_fraction(), 1.0);
  EXPECT_GT(gt.cmu_cell_count(), 100u);
}

TEST(GroundTruth, ScansAddedFromSeveralThreadsCountAsAddedInTurn) {
  // Random rays, many crossing the same cells: four threads adding a quarter
  // each must observe exactly the cells (and count them as often) as one.
  const Vec3 lo(0, 0, 0);
  const Vec3 hi(12, 10, 4);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> x(-1.0F, 13.0F);
  std::vector<Scan> scans(8);
  for (Scan& scan : scans) {
    for (int r = 0; r < 150; ++r) {
      scan.origins.emplace_back(x(rng), x(rng) * 0.8F, x(rng) * 0.3F);
      scan.points.emplace_back(x(rng), x(rng) * 0.8F, x(rng) * 0.3F);
    }
  }
  GroundTruth one(full_mask(lo, hi), 3.0);
  for (const Scan& scan : scans) one.add_scan(scan);
  GroundTruth many(full_mask(lo, hi), 3.0);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (std::size_t k = t; k < scans.size(); k += 4) many.add_scan(scans[k]);
    });
  }
  // Pieces of scans, latest scan first, split between threads as the
  // simulator splits them: the same again.
  GroundTruth pieces(full_mask(lo, hi), 3.0);
  for (std::size_t t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      std::size_t piece = 0;
      for (std::size_t k = scans.size(); k-- > 0;) {
        for (std::size_t first = 0; first < scans[k].points.size(); first += 40, ++piece) {
          if (piece % 3 == t) pieces.add_rays(scans[k], first, first + 40);
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(observed_cells(pieces), observed_cells(one));
  EXPECT_EQ(pieces.observed_cell_count(), one.observed_cell_count());
  EXPECT_EQ(pieces.cmu_cell_count(), one.cmu_cell_count());
  EXPECT_GT(one.observed_cell_count(), 1000u);
  EXPECT_LT(one.observed_cell_count(), one.reachable_cell_count());  // not all: it can fail
  EXPECT_EQ(many.observed_cell_count(), one.observed_cell_count());
  EXPECT_EQ(observed_cells(many), observed_cells(one));
  EXPECT_EQ(many.cmu_cell_count(), one.cmu_cell_count());
  EXPECT_GT(one.cmu_cell_count(), 100u);
}

TEST(GroundTruth, RaysOnTheGridsFacesObserveTheCellsTheirWalkCrosses) {
  // 8 cells of 0.5 m along each axis. Rays inside the grid skip the
  // clipping; those touching its faces must observe what the clipped walk
  // does.
  auto cells = [](const Vec3& from, const Vec3& to) {
    GroundTruth gt(full_mask(Vec3(0, 0, 0), Vec3(4, 4, 4)), 100.0);
    gt.add_ray(from, to);
    return gt.observed_cell_count();
  };
  // Ending on the grid's faces: a return on a face between two cells lies
  // in the one beyond it (the walk reaches the face first), here outside
  // the grid, so every cell on the way counts (as with the clipping).
  EXPECT_EQ(cells(Vec3(0.25, 0.25, 0.25), Vec3(4.0, 0.25, 0.25)), 8u);
  EXPECT_EQ(cells(Vec3(3.75, 0.25, 0.25), Vec3(0.0, 0.25, 0.25)), 8u);
  EXPECT_EQ(cells(Vec3(0.25, 0.25, 0.25), Vec3(0.25, 0.25, 4.0)), 8u);
  // Ending inside: every cell but the return's.
  EXPECT_EQ(cells(Vec3(0.25, 0.25, 0.25), Vec3(3.9, 0.25, 0.25)), 7u);
  // Starting on the grid's min face, and on its max face going back in.
  EXPECT_EQ(cells(Vec3(0.0, 1.25, 1.25), Vec3(2.25, 1.25, 1.25)), 4u);
  EXPECT_EQ(cells(Vec3(4.0, 0.25, 0.25), Vec3(2.25, 0.25, 0.25)), 3u);
  // Along the max face itself (not inside the grid): nothing.
  EXPECT_EQ(cells(Vec3(0.25, 4.0, 0.25), Vec3(3.25, 4.0, 0.25)), 0u);
  // A diagonal from corner to corner: the cells on the diagonal and, at
  // each of its crossings, no more (ties take the x, then y crossing).
  const std::size_t diagonal = cells(Vec3(0, 0, 0), Vec3(4, 4, 4));
  EXPECT_GE(diagonal, 7u);
  EXPECT_LE(diagonal, 22u);
}

TEST(GroundTruth, SkippingObservedBlocksObservesTheSameCells) {
  // A grid whose sides are not multiples of the 8-cell blocks, a fifth of it
  // unreachable, random rays (long and short, from inside and outside) and
  // rays along the axes and through cell corners; scan after scan, so the
  // blocks fill up and rays start to jump through them.
  const Bounds box{Vec3(0, 0, 0), Vec3(9.7, 6.3, 3.1)};
  std::mt19937 rng(11);
  VoxelMask mask(box, 0.5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (std::size_t i = 0; i < mask.cell_count(); ++i) mask.set_index(i, u01(rng) > 0.2);
  GroundTruth walk(mask, 6.0, false);
  GroundTruth skip(mask, 6.0, true);
  auto random_point = [&] {
    // (x below 8: the cells beyond are never observed.)
    return Vec3f(static_cast<float>(-1.0 + 9.0 * u01(rng)),
                 static_cast<float>(-1.0 + 8.3 * u01(rng)),
                 static_cast<float>(-0.5 + 4.1 * u01(rng)));
  };
  for (int k = 0; k < 60; ++k) {
    Scan scan;
    for (int r = 0; r < 400; ++r) {
      scan.origins.push_back(random_point());
      scan.points.push_back(random_point());
    }
    for (int r = 0; r < 40; ++r) {  // on the grid's lines and corners
      const auto g = [&](int n) {
        return static_cast<float>(0.5 * static_cast<double>(rng() % n));
      };
      const Vec3f o(g(16), g(13), g(7));
      Vec3f e = o;
      const int axis = static_cast<int>(rng() % 3);
      e[axis] = std::min(e[axis] + g(12) - 3.0F, 7.5F);
      if (r % 2 == 0) e = (e + Vec3f(g(4), g(4), g(4))).cwiseMin(7.5F);
      scan.origins.push_back(o);
      scan.points.push_back(e);
    }
    walk.add_scan(scan);
    skip.add_scan(scan);
    ASSERT_EQ(skip.observed_cell_count(), walk.observed_cell_count()) << "scan " << k;
    ASSERT_EQ(skip.cmu_cell_count(), walk.cmu_cell_count()) << "scan " << k;
  }
  EXPECT_EQ(observed_cells(skip), observed_cells(walk));
  // Most of the grid was observed, so rays did jump, but not all of it.
  EXPECT_GT(walk.observed_fraction(), 0.7);
  EXPECT_LT(walk.observed_fraction(), 0.95);
  EXPECT_FALSE(walk.observed(walk.reachable().cell_of(Vec3(9.4, 3.0, 1.0))));
}

}  // namespace
}  // namespace sightline::sim
