// Voxel cache (paper III-A.1): recursive statistics, range queries, limits.
#include "sightline/core/voxel_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>

namespace sightline::core {
namespace {

TEST(VoxelCache, RecursiveStatisticsEqualBatchMeanAndCovariance) {
  VoxelCache cache;  // 0.3 m voxels
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.01, 0.29);
  std::vector<Vec3> pts;
  for (int i = 0; i < 500; ++i) pts.emplace_back(3.0 + u(rng), -6.0 + u(rng), 0.6 + u(rng));
  // Points arrive one by one, each from its own sensor origin.
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const InsertCounts c = cache.insert(pts[i], Vec3(0.1 * static_cast<double>(i), 0, 1));
    ASSERT_EQ(c.inserted, 1u);
  }
  ASSERT_EQ(cache.voxel_count(), 1u);
  const VoxelStats v = cache.find(cache.key_of(pts[0]));
  ASSERT_EQ(v.count, 500u);
  const Gaussian3 batch = fit_gaussian(pts);
  EXPECT_LT((v.mean - batch.mean).norm(), 1e-12);
  EXPECT_LT((v.covariance - batch.covariance).norm(), 1e-12);
  // The latest ray is the last point minus its own origin.
  EXPECT_LT((v.last_ray - (pts.back() - Vec3(49.9, 0, 1))).norm(), 1e-5);
}

TEST(VoxelCache, PointsGoToTheVoxelThatContainsThem) {
  VoxelCache cache;
  const std::vector<Vec3f> pts = {
      {0.05f, 0.05f, 0.05f}, {0.25f, 0.1f, 0.2f}, {-0.05f, 0.05f, 0.05f}, {0.35f, 0.05f, 0.05f}};
  const InsertCounts c = cache.insert(pts, Vec3f(5, 5, 5));
  EXPECT_EQ(c.inserted, 4u);
  EXPECT_EQ(cache.voxel_count(), 3u);  // first two share voxel (0,0,0)
  EXPECT_EQ(cache.find(cache.key_of(Vec3(0.1, 0.1, 0.1))).count, 2u);
  EXPECT_EQ(cache.find(cache.key_of(Vec3(-0.1, 0.1, 0.1))).count, 1u);
  EXPECT_EQ(cache.find(cache.key_of(Vec3(0.4, 0.1, 0.1))).count, 1u);
  EXPECT_EQ(cache.find(cache.key_of(Vec3(0.7, 0.1, 0.1))).count, 0u);
}

TEST(VoxelCache, RejectsNonFiniteAndDegeneratePointsAndCountsThem) {
  VoxelCache cache;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<Vec3f> pts = {{nan, 0, 0}, {0, inf, 0}, {1, 2, 3}, {1e9f, 0, 0}};
  const std::vector<Vec3f> origins = {{0, 0, 0}, {0, 0, 0}, {1, 2, 3}, {0, 0, 0}};
  const InsertCounts c = cache.insert(pts, origins);
  EXPECT_EQ(c.rejected_non_finite, 2u);
  EXPECT_EQ(c.rejected_at_origin, 1u);
  EXPECT_EQ(c.rejected_out_of_grid, 1u);
  EXPECT_EQ(c.inserted, 0u);
  EXPECT_EQ(cache.voxel_count(), 0u);
  EXPECT_THROW((void)cache.insert(pts, std::span<const Vec3f>(origins).first(2)),
               std::invalid_argument);
}

TEST(VoxelCache, VoxelLimitIsEnforced) {
  VoxelCacheOptions o;
  o.max_voxels = 10;
  VoxelCache cache(o);
  InsertCounts total;
  for (int i = 0; i < 30; ++i) total += cache.insert(Vec3(0.3 * i + 0.1, 0.1, 0.1), Vec3(0, 0, 5));
  EXPECT_EQ(cache.voxel_count(), 10u);
  EXPECT_EQ(total.inserted, 10u);
  EXPECT_EQ(total.rejected_voxel_limit, 20u);
  // Existing voxels still accept points.
  EXPECT_EQ(cache.insert(Vec3(0.11, 0.1, 0.1), Vec3(0, 0, 5)).inserted, 1u);
}

TEST(VoxelCache, InvalidOptionsThrowAndValidateNamesTheField) {
  VoxelCacheOptions o;
  o.voxel_size_m = -1;
  EXPECT_THROW(VoxelCache{o}, std::invalid_argument);
  const Status st = validate(o);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("voxel_size_m"), std::string::npos);
}

TEST(VoxelCache, RangeQueryMatchesBruteForce) {
  VoxelCache cache;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-30, 30);
  std::vector<Vec3f> pts(20000);
  for (auto& p : pts) p = Vec3f(u(rng), u(rng), 0.2f * u(rng));
  (void)cache.insert(pts, Vec3f(0, 0, 50));
  for (const Vec3& centre : {Vec3(0, 0, 0), Vec3(12.3, -7.1, 2.0), Vec3(29, 29, 0)}) {
    for (const double radius : {0.5, 9.0, 25.0}) {
      std::vector<VoxelStats> got;
      cache.collect_in_range(centre, radius, got);
      // Every voxel mean within the radius, exactly once.
      std::vector<VoxelStats> all;
      cache.collect_in_range(Vec3::Zero(), 1e6, all);
      std::size_t expected = 0;
      for (const auto& v : all) expected += (v.mean - centre).norm() <= radius ? 1 : 0;
      EXPECT_EQ(got.size(), expected) << "radius " << radius;
      std::set<VoxelKey> keys;
      for (const auto& v : got) {
        EXPECT_LE((v.mean - centre).norm(), radius + 1e-9);
        keys.insert(v.key);
      }
      EXPECT_EQ(keys.size(), got.size());
    }
  }
}

// collect_means_near(): the voxels of the sphere query that lie within the
// horizontal radius of the centre's vertical, with the same flags.
TEST(VoxelCache, ANearQueryIsTheSpheresCylinder) {
  VoxelCache cache;
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-12, 12);
  std::vector<Vec3f> pts(30000);
  for (auto& p : pts) p = Vec3f(u(rng), u(rng), 0.3f * u(rng));
  (void)cache.insert(pts, Vec3f(0, 0, 2));
  for (const Vec3& centre : {Vec3(0, 0, 0), Vec3(3.3, -2.1, 1.0)}) {
    for (const double horizontal : {0.0, 0.7, 2.5, 20.0}) {
      std::vector<Vec3> near;
      std::vector<std::uint8_t> near_flags;
      cache.collect_means_near(centre, 9.0, horizontal, near, near_flags);
      // The flags from each voxel's statistics, by the public shape tests.
      std::vector<VoxelStats> all;
      cache.collect_in_range(centre, 9.0, all);
      std::vector<Vec3> expected;
      std::vector<std::uint8_t> expected_flags;
      for (const VoxelStats& v : all) {
        if ((v.mean - centre).head<2>().norm() > horizontal) continue;
        std::uint8_t f = v.seen_from_above ? voxel_flags::kSeenFromAbove : 0;
        if (v.count < kMinShapePoints) f |= voxel_flags::kSparse;
        if (is_vertical_surface(v.count, v.covariance, 0.3)) f |= voxel_flags::kVertical;
        if (is_thin(v.count, v.covariance, 0.3)) f |= voxel_flags::kThin;
        expected.push_back(v.mean);
        expected_flags.push_back(f);
      }
      ASSERT_EQ(near.size(), expected.size()) << "horizontal " << horizontal;
      EXPECT_TRUE(horizontal < 0.5 || !near.empty());
      std::vector<std::tuple<float, float, float, int>> a, b;
      for (std::size_t i = 0; i < near.size(); ++i) {
        // (Means as the cache holds them, in single precision.)
        a.emplace_back(static_cast<float>(near[i].x()), static_cast<float>(near[i].y()),
                       static_cast<float>(near[i].z()), near_flags[i]);
        b.emplace_back(static_cast<float>(expected[i].x()), static_cast<float>(expected[i].y()),
                       static_cast<float>(expected[i].z()), expected_flags[i]);
      }
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      EXPECT_EQ(a, b);
    }
  }
  std::vector<Vec3> out;
  std::vector<std::uint8_t> flags;
  cache.collect_means_near(Vec3::Zero(), 9.0, -1.0, out, flags);  // a bad radius: nothing
  EXPECT_TRUE(out.empty());
}

// The flags a query works out are kept in the voxel until a point comes
// (collect_means_near): after more points, from other directions and with
// other shapes, every query still gives the flags of the voxels' current
// statistics, the first query as the ones after it.
TEST(VoxelCache, FlagsKeptBetweenQueriesFollowNewPoints) {
  VoxelCache cache;
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> u(-4, 4);
  auto flags_now = [&]() {
    std::vector<Vec3> means;
    std::vector<std::uint8_t> flags;
    cache.collect_means_in_range(Vec3::Zero(), 9.0, means, flags);
    std::vector<std::tuple<float, float, float, int>> got;
    for (std::size_t i = 0; i < means.size(); ++i) {
      got.emplace_back(static_cast<float>(means[i].x()), static_cast<float>(means[i].y()),
                       static_cast<float>(means[i].z()), flags[i]);
    }
    std::vector<VoxelStats> all;
    cache.collect_in_range(Vec3::Zero(), 9.0, all);
    std::vector<std::tuple<float, float, float, int>> expected;
    for (const VoxelStats& v : all) {
      std::uint8_t f = v.seen_from_above ? voxel_flags::kSeenFromAbove : 0;
      if (v.count < kMinShapePoints) f |= voxel_flags::kSparse;
      if (is_vertical_surface(v.count, v.covariance, 0.3)) f |= voxel_flags::kVertical;
      if (is_thin(v.count, v.covariance, 0.3)) f |= voxel_flags::kThin;
      expected.emplace_back(static_cast<float>(v.mean.x()), static_cast<float>(v.mean.y()),
                            static_cast<float>(v.mean.z()), f);
    }
    std::sort(got.begin(), got.end());
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(got, expected);
    std::size_t vertical = 0;
    for (const auto& g : got) vertical += (std::get<3>(g) & voxel_flags::kVertical) != 0 ? 1 : 0;
    return vertical;
  };
  // Posts: a vertical line of points in each voxel of one layer, few
  // points per voxel at first, then more; their voxels are walls.
  std::vector<Vec3f> posts(20000);
  for (auto& p : posts) {
    const float x = 0.3f * std::floor(u(rng) / 0.3f) + 0.15f;
    const float y = 0.3f * std::floor(u(rng) / 0.3f) + 0.15f;
    p = Vec3f(x + 0.001f * u(rng), y + 0.001f * u(rng), 0.15f + 0.03f * u(rng));
  }
  (void)cache.insert(std::span<const Vec3f>(posts.data(), 3000), Vec3f(0, 0, 2));
  (void)flags_now();
  (void)flags_now();  // the kept flags
  (void)cache.insert(posts, Vec3f(0, 0, 2));
  const std::size_t walls = flags_now();
  EXPECT_GT(walls, 100u);
  // Then a floor through the same voxels, seen from below: spread across,
  // they are no longer walls.
  std::vector<Vec3f> floor(60000);
  for (auto& p : floor) p = Vec3f(u(rng), u(rng), 0.15f + 0.001f * u(rng));
  (void)cache.insert(floor, Vec3f(0, 0, -2));
  EXPECT_LT(flags_now(), walls / 2);  // the new points changed the kept flags
  (void)flags_now();
}

TEST(VoxelCache, EvictionDropsOnlyFarBlocks) {
  VoxelCache cache;
  for (int i = 0; i < 100; ++i) (void)cache.insert(Vec3(0.3 * i + 0.05, 0.05, 0.05), Vec3(0, 5, 0));
  const std::size_t before = cache.voxel_count();
  const std::size_t removed = cache.evict_outside(Vec3::Zero(), 10.0);
  EXPECT_GT(removed, 0u);
  EXPECT_EQ(cache.voxel_count(), before - removed);
  std::vector<VoxelStats> near;
  cache.collect_in_range(Vec3::Zero(), 10.0, near);
  EXPECT_EQ(near.size(), 34u);  // x in [0.05, 9.95]: 34 voxels, none lost
  std::vector<VoxelStats> all;
  cache.collect_in_range(Vec3::Zero(), 1e6, all);
  for (const auto& v : all) EXPECT_LT(v.mean.x(), 10.0 + 2.5);  // within a block of the radius
  // Reinsertion after eviction works.
  EXPECT_EQ(cache.insert(Vec3(25.05, 0.05, 0.05), Vec3(0, 5, 0)).inserted, 1u);
}

// Planes through a 0.15 m voxel, sampled with 1 cm of noise across them: a
// wall and surfaces steeper than about 66 degrees are vertical, floors and
// 38 and 60 degree ramps are not; fewer than three points or too little
// spread in height say nothing. The flags reach collect_means_in_range.
TEST(VoxelCache, VerticalSurfacesAreFlaggedAndGroundIsNot) {
  constexpr double kVoxel = 0.15;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, kVoxel);
  std::normal_distribution<double> noise(0.0, 0.01);
  // The points of a plane of slope `deg` rising along x, in voxel (0, 0, 0).
  auto plane = [&](double deg) {
    const double t = std::tan(deg * std::acos(-1.0) / 180.0);
    std::vector<Vec3> pts;
    while (pts.size() < 60) {
      const double a = u(rng);
      const double y = u(rng);
      // Along the slope: x = a, z = a * t (steep planes: z = a, x = a / t).
      Vec3 p = t <= 1.0 ? Vec3(a, y, a * t) : Vec3(a / t, y, a);
      const Vec3 n = Vec3(-std::sin(std::atan(t)), 0.0, std::cos(std::atan(t)));
      p += noise(rng) * n;
      if ((p.array() >= 0.0).all() && (p.array() < kVoxel).all()) pts.push_back(p);
    }
    return pts;
  };
  auto vertical = [&](const std::vector<Vec3>& pts) {
    const Gaussian3 g = fit_gaussian(pts);
    return is_vertical_surface(static_cast<std::uint32_t>(pts.size()), g.covariance, kVoxel);
  };
  EXPECT_FALSE(vertical(plane(0.0)));
  EXPECT_FALSE(vertical(plane(38.0)));
  EXPECT_FALSE(vertical(plane(60.0)));
  EXPECT_TRUE(vertical(plane(80.0)));
  EXPECT_TRUE(vertical(plane(90.0)));
  const std::vector<Vec3> wall = plane(90.0);
  EXPECT_FALSE(is_vertical_surface(2, fit_gaussian(wall).covariance, kVoxel));
  // A wall's strip 1 cm tall: too little spread in height to tell.
  Mat3 thin = fit_gaussian(wall).covariance;
  thin(2, 2) = 1e-4;
  thin(0, 2) = thin(2, 0) = thin(1, 2) = thin(2, 1) = 0.0;
  EXPECT_FALSE(is_vertical_surface(60, thin, kVoxel));
  EXPECT_FALSE(is_vertical_surface(60, Mat3::Constant(std::nan("")), kVoxel));
  // One scan line rising across a 38 degree ramp: thin, but no wall (its
  // height follows its run); a tread's edge with its riser (an L) neither.
  std::vector<Vec3> line;
  std::vector<Vec3> edge;
  for (int i = 0; i < 40; ++i) {
    const double a = kVoxel * (i + 0.5) / 40.0;
    line.emplace_back(a * std::cos(0.66), 0.07 + noise(rng), a * std::sin(0.66));
    edge.emplace_back(i % 2 == 0 ? a : 0.0, u(rng), i % 2 == 0 ? kVoxel : kVoxel - a);
  }
  EXPECT_FALSE(vertical(line));
  EXPECT_TRUE(is_thin(40, fit_gaussian(line).covariance, kVoxel));
  EXPECT_FALSE(vertical(edge));
  EXPECT_FALSE(is_thin(40, fit_gaussian(edge).covariance, kVoxel));
  EXPECT_FALSE(is_thin(60, fit_gaussian(plane(0.0)).covariance, kVoxel));
  EXPECT_TRUE(is_thin(60, fit_gaussian(wall).covariance, kVoxel));

  VoxelCacheOptions o;
  o.voxel_size_m = kVoxel;
  VoxelCache cache(o);
  for (const Vec3& p : wall) (void)cache.insert(p, Vec3(1.0, 0.05, 1.0));  // from above
  (void)cache.insert(Vec3(1.05, 0.05, 0.05), Vec3(1.0, 0.05, 1.0));        // one point
  for (const Vec3& p : plane(0.0)) (void)cache.insert(p + Vec3(0.3, 0, 0), Vec3(0.3, 0, -1));
  std::vector<Vec3> means;
  std::vector<std::uint8_t> flags;
  cache.collect_means_in_range(Vec3(0.5, 0, 0), 2.0, means, flags);
  ASSERT_EQ(means.size(), 3u);
  ASSERT_EQ(flags.size(), 3u);
  for (std::size_t i = 0; i < means.size(); ++i) {
    if (means[i].x() < 0.15) {
      EXPECT_EQ(flags[i],
                voxel_flags::kSeenFromAbove | voxel_flags::kVertical | voxel_flags::kThin);
    } else if (means[i].x() > 1.0) {
      EXPECT_EQ(flags[i], voxel_flags::kSeenFromAbove | voxel_flags::kSparse);
    } else {
      EXPECT_EQ(flags[i], 0);  // a floor seen only from below
    }
  }
}

}  // namespace
}  // namespace sightline::core
