// Visibility (paper eq. 3-5; Katz et al. 2007) against independent references.
#include "sightline/core/visibility.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "scenes.h"

namespace sightline::core {
namespace {

// Independent reference: the spherical flip written out again here (not the
// library's), then hull vertices by brute force over every triple of points:
// a triple spans a hull facet when all other points lie on one side of its
// plane. In general position (random continuous coordinates) every hull
// vertex lies on such a facet and no point lies on a facet's plane, so the
// reference is exact. Points whose distance to the nearest separating plane
// is below `ambiguous_eps` (relative) are reported as ambiguous and left out
// of the comparison; for random clouds there are none.
struct Reference {
  std::set<int> visible;
  std::set<int> ambiguous;
};

Reference brute_force_flip(const std::vector<Vec3>& pts, const Vec3& view, double radius) {
  std::vector<Vec3> q;
  for (const Vec3& p : pts) {
    const Vec3 d = p - view;
    q.push_back(d + 2.0 * (radius - d.norm()) * d.normalized());
  }
  q.push_back(Vec3::Zero());  // the viewpoint is part of the hull (Katz et al.)
  const int n = static_cast<int>(q.size());
  double scale = 0.0;
  for (const Vec3& p : q) scale = std::max(scale, p.norm());
  const double eps = 1e-12 * scale;
  Reference ref;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Vec3 normal = (q[j] - q[i]).cross(q[k] - q[i]);
        const double len = normal.norm();
        if (len < 1e-300) continue;
        normal /= len;
        int above = 0, below = 0, near = 0;
        for (int m = 0; m < n; ++m) {
          if (m == i || m == j || m == k) continue;
          const double s = normal.dot(q[m] - q[i]);
          if (s > eps)
            ++above;
          else if (s < -eps)
            ++below;
          else
            ++near;
        }
        if (above == 0 || below == 0) {
          for (const int v : {i, j, k}) {
            if (v == n - 1) continue;
            (near > 0 ? ref.ambiguous : ref.visible).insert(v);
          }
        }
      }
    }
  }
  return ref;
}

TEST(Visibility, SphericalFlipAgreesWithBruteForceHullOnRandomClouds) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> r(0.5, 10.0);
  int total_visible = 0;
  int total_ambiguous = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 40 + 5 * trial;
    std::vector<Vec3> pts;
    for (int i = 0; i < n; ++i) {
      pts.push_back(Vec3(g(rng), g(rng), g(rng)).normalized() * r(rng) + Vec3(1, 2, 3));
    }
    const Vec3 view(1.2, 1.9, 3.1);
    VisibilityOptions o;
    o.kernel = VisibilityKernel::kSphericalFlip;
    o.flip_radius_m = 30.0;
    auto got = compute_visibility(pts, view, o);
    ASSERT_TRUE(got.ok()) << got.error().message;
    const Reference ref = brute_force_flip(pts, view, 30.0);
    std::set<int> lib(got->visible.begin(), got->visible.end());
    for (const int a : ref.ambiguous) lib.erase(a);
    std::set<int> expected = ref.visible;
    for (const int a : ref.ambiguous) expected.erase(a);
    // Measure: the visible sets must be identical outside the ambiguous band
    // (symmetric difference empty, i.e. Jaccard index exactly 1).
    EXPECT_EQ(lib, expected) << "trial " << trial;
    total_visible += static_cast<int>(expected.size());
    total_ambiguous += static_cast<int>(ref.ambiguous.size());
  }
  EXPECT_GT(total_visible, 100);  // the comparison is not vacuous
  EXPECT_EQ(total_ambiguous, 0);
}

TEST(Visibility, VisibleIndicesAreSortedAndTrianglesUseOnlyVisiblePoints) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 2000; ++i) pts.push_back(Vec3(g(rng), g(rng), g(rng)) * 3.0);
  auto got = compute_visibility(pts, Vec3(0.1, 0.2, 0.3), VisibilityOptions{});
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_TRUE(std::is_sorted(got->visible.begin(), got->visible.end()));
  const std::set<int> vis(got->visible.begin(), got->visible.end());
  EXPECT_EQ(vis.size(), got->visible.size());
  ASSERT_FALSE(got->triangles.empty());
  for (const Triangle& t : got->triangles) {
    for (const int v : t) EXPECT_TRUE(vis.contains(v));
  }
}

TEST(Visibility, OccluderShadowIsNotVisibleAgainstBruteForceRayCasting) {
  // A wall at x = 6 and a 1 x 1 x 1 m box at x in [2, 3] in front of it.
  using test::Box;
  using test::Rect;
  const test::Box occluder{Vec3(2, -0.5, 0.5), Vec3(3, 0.5, 1.5)};
  test::Scene wall;
  wall.add(Rect{0, 6.0, Vec3(0, -4, -1), Vec3(0, 4, 3), {}});
  test::Scene box;
  box.add_box(occluder);
  const Vec3 eye(0, 0, 1);
  const auto wall_pts = wall.sample(0.1);
  const auto box_pts = box.visible_from(box.sample(0.1), eye);
  std::vector<Vec3> pts;
  for (const auto& p : wall_pts) pts.push_back(p.cast<double>());
  const std::size_t n_wall = pts.size();
  for (const auto& p : box_pts) pts.push_back(p.cast<double>());
  auto got = compute_visibility(pts, eye, VisibilityOptions{});
  ASSERT_TRUE(got.ok()) << got.error().message;
  const std::set<int> vis(got->visible.begin(), got->visible.end());
  // Shadow: the ray eye -> wall point crosses the box. Points whose ray
  // passes within `margin` of the box's silhouette are left out: the kernel
  // is approximate right at the boundary.
  const double margin = 0.1;
  const Box inner{occluder.lo + Vec3(0, margin, margin), occluder.hi - Vec3(0, margin, margin)};
  const Box outer{occluder.lo - Vec3(0, margin, margin), occluder.hi + Vec3(0, margin, margin)};
  auto crosses = [&](const Box& b, const Vec3& p) {
    const Vec3 d = p - eye;
    const double t = (b.lo.x() - eye.x()) / d.x();
    const Vec3 x = eye + t * d;  // where the ray meets the box's front face
    return x.y() >= b.lo.y() && x.y() <= b.hi.y() && x.z() >= b.lo.z() && x.z() <= b.hi.z();
  };
  int shadowed = 0, lit = 0, lit_visible = 0;
  for (std::size_t i = 0; i < n_wall; ++i) {
    if (crosses(inner, pts[i])) {
      ++shadowed;
      EXPECT_FALSE(vis.contains(static_cast<int>(i)))
          << "shadowed point visible: " << pts[i].transpose();
    } else if (!crosses(outer, pts[i])) {
      ++lit;
      lit_visible += vis.contains(static_cast<int>(i)) ? 1 : 0;
    }
  }
  EXPECT_GT(shadowed, 500);
  // The lit wall is largely visible. HPR with gamma = -0.018 does not keep
  // every point of a flat wall 6 m away: the in-plane jitter changes the range
  // of neighbours by ~3 cm, which moves them radially in kernel space by about
  // as much as the wall's curvature there, so some fall inside the hull.
  EXPECT_GT(lit_visible, lit * 55 / 100) << lit_visible << " of " << lit;
}

TEST(Visibility, TrianglesFaceTheViewpoint) {
  test::Scene room;
  room.add_box(test::Box{Vec3(-3, -2, 0), Vec3(3, 2, 3)});
  const Vec3 eye(0.5, 0.3, 1.4);
  std::vector<Vec3> pts;
  for (const auto& p : room.sample(0.15)) pts.push_back(p.cast<double>());
  auto got = compute_visibility(pts, eye, VisibilityOptions{});
  ASSERT_TRUE(got.ok());
  std::size_t facing = 0;
  for (const Triangle& t : got->triangles) {
    const Vec3 n = (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]);
    facing += n.dot(eye - pts[t[0]]) > 0.0 ? 1 : 0;
  }
  EXPECT_GT(facing, got->triangles.size() * 99 / 100);
}

TEST(Visibility, PartialFieldOfViewDropsTheViewpointFacets) {
  // Points only in the half-space x > 0: the viewpoint closes the hull and
  // its facets must not appear in the mesh.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> pts;
  for (int i = 0; i < 500; ++i) pts.emplace_back(3.0 + u(rng), 3.0 * u(rng), 3.0 * u(rng));
  auto got = compute_visibility(pts, Vec3::Zero(), VisibilityOptions{});
  ASSERT_TRUE(got.ok()) << got.error().message;
  for (const Triangle& t : got->triangles) {
    for (const int v : t) EXPECT_LT(v, 500);
  }
  EXPECT_GT(got->visible.size(), 50u);
}

TEST(Visibility, DegenerateInputsAreErrorValues) {
  const VisibilityOptions o;
  const Vec3 view(0, 0, 0);
  // Fewer than four points.
  std::vector<Vec3> three = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  auto r = compute_visibility(three, view, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kDegenerateInput);
  // All coplanar with the viewpoint: the hull is flat.
  std::vector<Vec3> flat;
  for (int i = 0; i < 50; ++i) flat.emplace_back(1 + 0.1 * i, std::sin(i), 0.0);
  r = compute_visibility(flat, view, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kHullFailure);
  EXPECT_NE(r.error().message.find("qhull"), std::string::npos);
  // All collinear.
  std::vector<Vec3> line;
  for (int i = 0; i < 20; ++i) line.emplace_back(1 + i, 2 + 2 * i, 3 + 3 * i);
  r = compute_visibility(line, Vec3(0, 0, 0), o);
  ASSERT_FALSE(r.ok());
  // NaN and infinity.
  std::vector<Vec3> bad = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, 1, 1)};
  bad[2].y() = std::numeric_limits<double>::quiet_NaN();
  r = compute_visibility(bad, view, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kNonFinite);
  EXPECT_NE(r.error().message.find("point 2"), std::string::npos);
  bad[2].y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(compute_visibility(bad, view, o).error().code, ErrorCode::kNonFinite);
  // A point at the viewpoint.
  std::vector<Vec3> at_view = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(0, 0, 0)};
  r = compute_visibility(at_view, view, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kDegenerateInput);
  EXPECT_NE(r.error().message.find("point 3"), std::string::npos);
  // Non-finite viewpoint.
  EXPECT_EQ(compute_visibility(at_view, Vec3(0, std::nan(""), 0), o).error().code,
            ErrorCode::kNonFinite);
}

TEST(Visibility, InvalidOptionsAreRejected) {
  std::vector<Vec3> pts = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(-1, -1, -1)};
  VisibilityOptions o;
  o.gamma = 0.5;
  EXPECT_EQ(compute_visibility(pts, Vec3(0.1, 0.1, 0.1), o).error().code,
            ErrorCode::kInvalidArgument);
  o = {};
  o.qhull_options = "Qt d";  // Delaunay would change the meaning
  auto r = compute_visibility(pts, Vec3(0.1, 0.1, 0.1), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'d'"), std::string::npos);
  o = {};
  o.qhull_options = "Q3";  // no triangulated output
  EXPECT_FALSE(compute_visibility(pts, Vec3(0.1, 0.1, 0.1), o).ok());
  o = {};
  o.kernel = VisibilityKernel::kSphericalFlip;
  o.flip_radius_m = 0.5;  // smaller than the farthest point
  r = compute_visibility(pts, Vec3(0.1, 0.1, 0.1), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
}

TEST(Visibility, QhullOptionSetsGiveTheSameResult) {
  test::Scene room;
  room.add_box(test::Box{Vec3(-4, -3, 0), Vec3(4, 3, 3)},
               {test::Box{Vec3(3.9, 0, 0), Vec3(4.1, 1, 2)}});
  std::vector<Vec3> pts;
  for (const auto& p : room.sample(0.2)) pts.push_back(p.cast<double>());
  VisibilityOptions a;
  a.qhull_options = "Qt";
  VisibilityOptions b;  // the measured default
  auto ra = compute_visibility(pts, Vec3(0.3, 0.2, 1.1), a);
  auto rb = compute_visibility(pts, Vec3(0.3, 0.2, 1.1), b);
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ(ra->visible, rb->visible);
  EXPECT_EQ(ra->triangles.size(), rb->triangles.size());
}

}  // namespace
}  // namespace sightline::core
