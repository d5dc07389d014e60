// RayCaster against an independent brute-force oracle (Moller-Trumbore in
// double precision over every triangle), plus its error handling.

#include "sightline/sim/ray_caster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "sightline/sim/random.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;
using core::Vec3f;

constexpr double kGrazeM = 1e-6;  // rays this close to an edge may go either way
constexpr double kDistanceTolM = 1e-4;

struct OracleHit {
  std::optional<double> distance;
  bool grazing = false;  // the answer depends on which side of an edge a ray passes
};

// Nearest hit along origin + t * dir, t in (0, max_range], dir a unit vector.
// Also reports whether any triangle no farther than that is passed within
// kGrazeM of its boundary (in its plane), where float and double may disagree.
OracleHit brute_force(const core::TriangleMesh& mesh, const Vec3& origin, const Vec3& dir,
                      double max_range) {
  struct Candidate {
    double t;
    double edge_distance;  // signed: > 0 inside the triangle
  };
  std::vector<Candidate> candidates;
  for (const core::Triangle& tri : mesh.triangles) {
    const Vec3& a = mesh.vertices[tri[0]];
    const Vec3& b = mesh.vertices[tri[1]];
    const Vec3& c = mesh.vertices[tri[2]];
    const Vec3 e1 = b - a;
    const Vec3 e2 = c - a;
    const Vec3 p = dir.cross(e2);
    const double det = e1.dot(p);
    const double twice_area = e1.cross(e2).norm();
    if (twice_area < 1e-12 || std::abs(det) < 1e-14) continue;  // degenerate or parallel
    const double inv = 1.0 / det;
    const Vec3 s = origin - a;
    const double u = s.dot(p) * inv;
    const Vec3 q = s.cross(e1);
    const double v = dir.dot(q) * inv;
    const double t = e2.dot(q) * inv;
    if (t <= 0.0 || t > max_range) continue;
    const double w = 1.0 - u - v;
    // Barycentric coordinate times the matching altitude = distance to that edge.
    const double d_w = w * twice_area / (c - b).norm();
    const double d_u = u * twice_area / (c - a).norm();
    const double d_v = v * twice_area / (b - a).norm();
    const double edge = std::min({d_u, d_v, d_w});
    if (edge > -kGrazeM) candidates.push_back({t, edge});
  }
  OracleHit hit;
  for (const Candidate& c : candidates) {
    if (c.edge_distance >= 0.0 && (!hit.distance || c.t < *hit.distance)) hit.distance = c.t;
  }
  const double horizon = hit.distance ? *hit.distance + kDistanceTolM : max_range;
  for (const Candidate& c : candidates) {
    if (c.t <= horizon && c.edge_distance < kGrazeM) hit.grazing = true;
  }
  // Hits right at the range limit are also a coin toss in float.
  if (hit.distance && *hit.distance > max_range - 1e-5) hit.grazing = true;
  return hit;
}

Vec3 random_unit(std::mt19937_64& rng) {
  NormalSampler normal;
  Vec3 v;
  do {
    v = Vec3(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

Vec3 random_in_box(std::mt19937_64& rng, const Vec3& lo, const Vec3& hi) {
  return Vec3(uniform(rng, lo.x(), hi.x()), uniform(rng, lo.y(), hi.y()),
              uniform(rng, lo.z(), hi.z()));
}

core::TriangleMesh triangle_soup(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  core::TriangleMesh mesh;
  for (int i = 0; i < 400; ++i) {
    const Vec3 centre = random_in_box(rng, Vec3::Constant(-5.0), Vec3::Constant(5.0));
    const auto base = static_cast<std::int32_t>(mesh.vertices.size());
    for (int k = 0; k < 3; ++k) {
      mesh.vertices.push_back(centre +
                              random_in_box(rng, Vec3::Constant(-1.5), Vec3::Constant(1.5)));
    }
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  // Degenerate triangles are accepted and never hit: a repeated vertex, and
  // three collinear points.
  const auto base = static_cast<std::int32_t>(mesh.vertices.size());
  mesh.vertices.push_back(Vec3(0.0, 0.0, 0.0));
  mesh.vertices.push_back(Vec3(1.0, 1.0, 1.0));
  mesh.vertices.push_back(Vec3(2.0, 2.0, 2.0));
  mesh.triangles.push_back({base, base, base + 1});
  mesh.triangles.push_back({base, base + 1, base + 2});
  return mesh;
}

struct Agreement {
  int rays = 0;
  int hits = 0;
  int grazing_skipped = 0;
  int disagreements = 0;
};

Agreement compare_with_oracle(const core::TriangleMesh& mesh, const Vec3& lo, const Vec3& hi,
                              int rays, double max_range, std::uint64_t seed) {
  auto caster = RayCaster::create(mesh);
  EXPECT_TRUE(caster.ok()) << (caster.ok() ? "" : caster.error().message);
  Agreement a;
  if (!caster.ok()) return a;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < rays; ++i) {
    const Vec3 origin = random_in_box(rng, lo, hi);
    const Vec3 dir = random_unit(rng);
    const OracleHit expected = brute_force(mesh, origin, dir, max_range);
    const std::optional<double> got = caster->cast(origin, dir, max_range);
    ++a.rays;
    if (expected.grazing) {
      ++a.grazing_skipped;
      continue;
    }
    if (got.has_value() != expected.distance.has_value()) {
      ++a.disagreements;
      ADD_FAILURE() << "ray " << i << " origin " << origin.transpose() << " dir " << dir.transpose()
                    << (got ? ": hit, oracle misses" : ": miss, oracle hits");
      continue;
    }
    if (got) {
      ++a.hits;
      EXPECT_NEAR(*got, *expected.distance, kDistanceTolM) << "ray " << i;
    }
  }
  return a;
}

TEST(RayCaster, MatchesBruteForceOnTriangleSoup) {
  const core::TriangleMesh mesh = triangle_soup(7);
  const Agreement a =
      compare_with_oracle(mesh, Vec3::Constant(-7.0), Vec3::Constant(7.0), 3000, 20.0, 11);
  EXPECT_EQ(a.rays, 3000);
  EXPECT_EQ(a.disagreements, 0);
  EXPECT_GT(a.hits, 1000);  // the comparison is about hits, not only misses
  EXPECT_LT(a.grazing_skipped, 5);
}

TEST(RayCaster, MatchesBruteForceOnOfficeFloor) {
  const OfficeFloor floor = make_office_floor({}, 3);
  const Agreement a =
      compare_with_oracle(floor.mesh, floor.bounds_min, floor.bounds_max, 2000, 30.0, 12);
  EXPECT_EQ(a.rays, 2000);
  EXPECT_EQ(a.disagreements, 0);
  EXPECT_GT(a.hits, 1800);  // a closed building: nearly every ray hits
  EXPECT_LT(a.grazing_skipped, 5);
}

TEST(RayCaster, RespectsMaxRange) {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(-1, -1, -1), Vec3(1, 1, 1), Facing::kInward);
  auto caster = RayCaster::create(mesh);
  ASSERT_TRUE(caster.ok());
  EXPECT_NEAR(caster->cast(Vec3::Zero(), Vec3::UnitX(), 5.0).value(), 1.0, 1e-6);
  EXPECT_FALSE(caster->cast(Vec3::Zero(), Vec3::UnitX(), 0.99).has_value());
  // Directions are normalised by cast().
  EXPECT_NEAR(caster->cast(Vec3::Zero(), Vec3(0, 0, -3), 5.0).value(), 1.0, 1e-6);
  // Garbage in gives no hit rather than a crash.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(caster->cast(Vec3(nan, 0, 0), Vec3::UnitX(), 5.0).has_value());
  EXPECT_FALSE(caster->cast(Vec3::Zero(), Vec3::Zero(), 5.0).has_value());
  EXPECT_FALSE(caster->cast(Vec3::Zero(), Vec3::UnitX(), -1.0).has_value());
  EXPECT_FALSE(caster->cast(Vec3::Zero(), Vec3::UnitX(), nan).has_value());
}

TEST(RayCaster, BatchEqualsSingleCasts) {
  const OfficeFloor floor = make_office_floor({}, 5);
  auto caster = RayCaster::create(floor.mesh);
  ASSERT_TRUE(caster.ok());
  std::mt19937_64 rng(21);
  const std::size_t n = 2003;  // not a multiple of the packet width
  std::vector<Vec3f> origins(n);
  std::vector<Vec3f> dirs(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Half the rays from one point (like a LiDAR), half from anywhere.
    origins[i] = (i % 2 == 0 ? floor.corridor_path[5]
                             : random_in_box(rng, floor.bounds_min, floor.bounds_max))
                     .cast<float>();
    dirs[i] = random_unit(rng).cast<float>();
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  origins[7] = Vec3f(nan, 0.0f, 0.0f);  // invalid rays give no hit
  dirs[8] = Vec3f(0.0f, nan, 1.0f);
  std::vector<float> out(n, -1.0f);
  caster->cast_batch(origins, dirs, 25.0f, out);
  int hits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 7 || i == 8) {
      EXPECT_EQ(out[i], std::numeric_limits<float>::infinity());
      continue;
    }
    const std::optional<double> single =
        caster->cast(origins[i].cast<double>(), dirs[i].cast<double>(), 25.0);
    ASSERT_EQ(single.has_value(), std::isfinite(out[i])) << "ray " << i;
    if (single) {
      ++hits;
      EXPECT_NEAR(out[i], *single, 1e-5) << "ray " << i;
      EXPECT_GE(out[i], 0.0f);
      EXPECT_LE(out[i], 25.0f);
    }
  }
  EXPECT_GT(hits, 1900);

  // Empty batches are fine; mismatched spans are a caller bug.
  caster->cast_batch({}, {}, 10.0f, {});
  std::vector<float> short_out(n - 1);
  EXPECT_THROW(caster->cast_batch(origins, dirs, 10.0f, short_out), std::invalid_argument);
  // A non-positive range hits nothing.
  caster->cast_batch(origins, dirs, 0.0f, out);
  for (float d : out) EXPECT_EQ(d, std::numeric_limits<float>::infinity());
}

TEST(RayCaster, OccludedTestsTheSegment) {
  core::TriangleMesh mesh;
  WallSpec wall;
  wall.axis = WallAxis::kX;
  wall.offset_m = 2.0;
  wall.u_min_m = -5.0;
  wall.u_max_m = 5.0;
  wall.z_min_m = 0.0;
  wall.z_max_m = 3.0;
  wall.openings.push_back({-0.5, 0.5, 0.0, 2.0});  // a door
  append_thick_wall(mesh, wall, 0.2);
  auto caster = RayCaster::create(mesh);
  ASSERT_TRUE(caster.ok());
  EXPECT_TRUE(caster->occluded(Vec3(2, 0, 1), Vec3(2, 4, 1)));      // through the wall
  EXPECT_FALSE(caster->occluded(Vec3(0, 0, 1), Vec3(0, 4, 1)));     // through the door
  EXPECT_FALSE(caster->occluded(Vec3(2, 0, 1), Vec3(2, 1.85, 1)));  // stops short
  EXPECT_TRUE(caster->occluded(Vec3(2, 0, 1), Vec3(2, 1.95, 1)));   // reaches into it
  // A point on the wall's face is visible with a small end margin.
  EXPECT_FALSE(caster->occluded(Vec3(2, 0, 1), Vec3(2, 1.9, 1), 1e-3));
  EXPECT_FALSE(caster->occluded(Vec3(2, 0, 1), Vec3(2, 0, 1)));  // empty segment
  EXPECT_THROW((void)caster->occluded(Vec3(2, 0, 1), Vec3(2, 4, 1), -1.0), std::invalid_argument);
}

TEST(RayCaster, RejectsBadMeshesWithErrorValues) {
  core::TriangleMesh empty;
  auto r = RayCaster::create(empty);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kDegenerateInput);

  core::TriangleMesh no_triangles;
  no_triangles.vertices = {Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()};
  r = RayCaster::create(no_triangles);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kDegenerateInput);

  core::TriangleMesh good = no_triangles;
  good.triangles = {{0, 1, 2}};
  ASSERT_TRUE(RayCaster::create(good).ok());

  for (const core::Triangle bad : {core::Triangle{0, 1, 3}, core::Triangle{-1, 1, 2}}) {
    core::TriangleMesh m = good;
    m.triangles.push_back(bad);
    r = RayCaster::create(m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, core::ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("triangle 1"), std::string::npos) << r.error().message;
  }
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    core::TriangleMesh m = good;
    m.vertices[1].y() = bad;
    r = RayCaster::create(m);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, core::ErrorCode::kNonFinite);
  }
  core::TriangleMesh huge = good;
  huge.vertices[2].x() = 1e31;  // beyond float range once squared
  r = RayCaster::create(huge);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kInvalidArgument);
}

TEST(RayCaster, IsMovable) {
  core::TriangleMesh mesh;
  append_box(mesh, Vec3(-1, -1, -1), Vec3(1, 1, 1), Facing::kInward);
  auto created = RayCaster::create(mesh);
  ASSERT_TRUE(created.ok());
  RayCaster a = std::move(created).value();
  RayCaster b = std::move(a);
  EXPECT_EQ(b.triangle_count(), 12u);
  EXPECT_NEAR(b.cast(Vec3::Zero(), Vec3::UnitY(), 5.0).value(), 1.0, 1e-6);

  core::TriangleMesh other;
  append_box(other, Vec3(-2, -2, -2), Vec3(2, 2, 2), Facing::kInward);
  auto second = RayCaster::create(other);
  ASSERT_TRUE(second.ok());
  b = std::move(second).value();
  EXPECT_NEAR(b.cast(Vec3::Zero(), Vec3::UnitY(), 5.0).value(), 2.0, 1e-6);
}

}  // namespace
}  // namespace sightline::sim
