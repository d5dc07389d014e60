// Discontinuity splitting (eq. 7-8) and segmentation (Algorithm 1) on
// hand-built meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sightline/core/frontier_mesh.h"
#include "sightline/core/segmentation.h"

namespace sightline::core {
namespace {

FrontierMesh mesh_of(const std::vector<Vec3>& v, const std::vector<Triangle>& t,
                     const std::vector<int>& frontier = {}) {
  FrontierMesh m;
  m.vertices = v;
  m.triangles = t;
  m.kinds.assign(v.size(), PointKind::kVoxelMean);
  m.is_frontier.assign(v.size(), 0);
  for (const int f : frontier) m.is_frontier[f] = 1;
  m.source.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) m.source[i] = static_cast<std::int32_t>(i);
  m.normals.assign(v.size(), Vec3f::Zero());
  return m;
}

double total_area(const FrontierMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles)
    a += triangle_area(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
  return a;
}

Vec3 normal_of(const FrontierMesh& m, const Triangle& t) {
  return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
}

// Every split keeps orientation (all normals along +z for triangles in z = 0),
// keeps the area, marks midpoints as frontier and places them at edge middles.
void expect_consistent(const FrontierMesh& before, const FrontierMesh& after) {
  EXPECT_NEAR(total_area(before), total_area(after), 1e-12);
  for (const auto& t : after.triangles) EXPECT_GT(normal_of(after, t).z(), 0.0);
  for (std::size_t v = before.vertices.size(); v < after.vertices.size(); ++v) {
    EXPECT_EQ(after.kinds[v], PointKind::kSplit);
    EXPECT_EQ(after.is_frontier[v], 1);
    EXPECT_EQ(after.source[v], -1);
  }
}

TEST(SplitLongEdges, OneLongEdgeGivesTwoTrianglesThroughItsMidpoint) {
  // Edge (0, 1) is 2 m long; the others are about 1.0 m... make them short.
  const FrontierMesh before = mesh_of({Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.3, 0)}, {{0, 1, 2}});
  DiscontinuityOptions o;
  o.long_edge_m = 1.5;
  FrontierMesh m = before;
  const DiscontinuityCounts c = split_long_edges(m, o);
  EXPECT_EQ(c.long_edges, 1u);
  EXPECT_EQ(c.triangles_one_long, 1u);
  ASSERT_EQ(m.vertices.size(), 4u);
  EXPECT_LT((m.vertices[3] - Vec3(1, 0, 0)).norm(), 1e-12);
  ASSERT_EQ(m.triangles.size(), 2u);
  for (const auto& t : m.triangles) {
    EXPECT_TRUE(t[0] == 3 || t[1] == 3 || t[2] == 3);  // both use the midpoint x
    EXPECT_TRUE(t[0] == 2 || t[1] == 2 || t[2] == 2);  // and the opposite vertex y
  }
  expect_consistent(before, m);
}

TEST(SplitLongEdges, TwoLongEdgesGiveThreeTriangles) {
  // Apex far from a short base: the two sides are long.
  const FrontierMesh before =
      mesh_of({Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(0.25, 3, 0)}, {{0, 1, 2}});
  FrontierMesh m = before;
  const DiscontinuityCounts c = split_long_edges(m, DiscontinuityOptions{});
  EXPECT_EQ(c.long_edges, 2u);
  EXPECT_EQ(c.triangles_two_long, 1u);
  EXPECT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.triangles.size(), 3u);
  expect_consistent(before, m);
}

TEST(SplitLongEdges, ThreeLongEdgesGiveFourTriangles) {
  const FrontierMesh before =
      mesh_of({Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(1.5, 2.5, 0)}, {{0, 1, 2}});
  FrontierMesh m = before;
  const DiscontinuityCounts c = split_long_edges(m, DiscontinuityOptions{});
  EXPECT_EQ(c.long_edges, 3u);
  EXPECT_EQ(c.triangles_three_long, 1u);
  EXPECT_EQ(m.vertices.size(), 6u);
  EXPECT_EQ(m.triangles.size(), 4u);
  expect_consistent(before, m);
}

TEST(SplitLongEdges, SharedEdgeGetsOneMidpointAndTheMeshStaysWatertight) {
  // Two triangles sharing the long diagonal (0, 2) of a 0.6 x 3 m strip.
  const FrontierMesh before = mesh_of(
      {Vec3(0, 0, 0), Vec3(0.6, 0, 0), Vec3(0.6, 3, 0), Vec3(0, 3, 0)}, {{0, 1, 2}, {0, 2, 3}});
  FrontierMesh m = before;
  (void)split_long_edges(m, DiscontinuityOptions{});
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  // Interior edges are shared by exactly two triangles: no T-junctions.
  int interior = 0;
  for (const auto& [e, n] : edges) {
    EXPECT_LE(n, 2);
    interior += n == 2 ? 1 : 0;
  }
  EXPECT_GT(interior, 0);
  // The long diagonal's midpoint exists once.
  int at_diag_mid = 0;
  for (const auto& v : m.vertices) at_diag_mid += (v - Vec3(0.3, 1.5, 0)).norm() < 1e-12 ? 1 : 0;
  EXPECT_EQ(at_diag_mid, 1);
  expect_consistent(before, m);
}

TEST(SplitLongEdges, MoreLevelsSplitUntilEdgesAreShort) {
  const FrontierMesh before = mesh_of({Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(2, 3, 0)}, {{0, 1, 2}});
  DiscontinuityOptions o;
  o.max_levels = 8;
  FrontierMesh m = before;
  (void)split_long_edges(m, o);
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE((m.vertices[t[k]] - m.vertices[t[(k + 1) % 3]]).norm(), o.long_edge_m + 1e-9);
    }
  }
  expect_consistent(before, m);
}

TEST(SplitLongEdges, EdgesAlongAnObservedSurfaceAreNotSplit) {
  const FrontierMesh before = mesh_of({Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.3, 0)}, {{0, 1, 2}});
  DiscontinuityOptions o;
  o.long_edge_m = 1.5;
  // An observed surface point at the long edge's middle.
  const std::vector<Vec3> surface = {Vec3(1.1, 0.05, 0.0)};
  const SurfaceIndex index(surface, o.surface_check_radius_m);
  FrontierMesh m = before;
  const DiscontinuityCounts c = split_long_edges(m, o, &index);
  EXPECT_EQ(c.long_edges, 0u);
  EXPECT_EQ(c.on_surface, 1u);
  EXPECT_EQ(m.triangles.size(), 1u);
  // A surface point farther than the radius does not suppress the split.
  const std::vector<Vec3> far = {Vec3(1.0, 0.0, 0.6)};
  const SurfaceIndex far_index(far, o.surface_check_radius_m);
  m = before;
  EXPECT_EQ(split_long_edges(m, o, &far_index).long_edges, 1u);
}

// A strip of unit squares along x, each two triangles, frontier on one side.
FrontierMesh strip(int squares, double width = 1.0) {
  std::vector<Vec3> v;
  std::vector<Triangle> t;
  for (int i = 0; i <= squares; ++i) {
    v.emplace_back(i, 0, 0);
    v.emplace_back(i, width, 0);
  }
  std::vector<int> frontier;
  for (int i = 0; i < squares; ++i) {
    const int a = 2 * i, b = 2 * i + 2, c = 2 * i + 3, d = 2 * i + 1;
    t.push_back({a, b, c});
    t.push_back({a, c, d});
  }
  for (int i = 0; i <= squares; ++i) frontier.push_back(2 * i + 1);  // the y = width side
  return mesh_of(v, t, frontier);
}

TEST(Segmentation, ConnectedFrontierTrianglesFormOneFrontier) {
  const FrontierMesh m = strip(3);
  SegmentationCounts c;
  const auto f = segment_frontiers(m, SegmentationOptions{}, 7, &c);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].uid, 7u);
  EXPECT_EQ(c.frontier_triangles, 6u);
  EXPECT_NEAR(f[0].area_m2, 3.0, 1e-12);
  EXPECT_EQ(f[0].triangles.size(), 6u);
  EXPECT_EQ(f[0].vertices.size(), 8u);
  EXPECT_EQ(f[0].frontier_points.size(), 4u);
  for (const auto idx : f[0].frontier_points) EXPECT_DOUBLE_EQ(f[0].vertices[idx].y(), 1.0);
  // Mean and covariance of the vertices.
  EXPECT_LT((f[0].gaussian.mean - Vec3(1.5, 0.5, 0)).norm(), 1e-12);
  EXPECT_NEAR(f[0].gaussian.covariance(0, 0), 1.25, 1e-12);  // var of {0,1,2,3}
  EXPECT_NEAR(f[0].gaussian.covariance(1, 1), 0.25, 1e-12);
  // Local triangles index the frontier's own vertices, at the same places.
  for (std::size_t k = 0; k < f[0].triangles.size(); ++k) {
    const Triangle& lt = f[0].triangles[k];
    const Triangle& mt = m.triangles[f[0].mesh_triangles[k]];
    for (int c3 = 0; c3 < 3; ++c3) EXPECT_EQ(f[0].vertices[lt[c3]], m.vertices[mt[c3]]);
  }
}

TEST(Segmentation, DiameterLimitSplitsLongFrontiers) {
  const FrontierMesh m = strip(20);
  SegmentationOptions o;
  o.diameter_limit_m = 4.0;
  const auto f = segment_frontiers(m, o);
  ASSERT_GT(f.size(), 2u);
  double area = 0;
  for (const Frontier& fr : f) {
    area += fr.area_m2;
    // Every triangle within eta_dia of the anchor (the first triangle taken):
    // extent along the strip at most 2 eta_dia plus a triangle.
    double lo = 1e9, hi = -1e9;
    for (const auto& v : fr.vertices) {
      lo = std::min(lo, v.x());
      hi = std::max(hi, v.x());
    }
    EXPECT_LE(hi - lo, 2.0 * o.diameter_limit_m + 1.0);
  }
  EXPECT_NEAR(area, 20.0, 1e-9);  // nothing lost, nothing counted twice
}

TEST(Segmentation, AreaFilterDiscardsSmallFrontiers) {
  // Two separate patches: one 1 m^2, one 0.1 x 1 m = 0.1 m^2.
  FrontierMesh big = strip(1);
  FrontierMesh small = strip(1, 0.1);
  FrontierMesh m = big;
  const auto offset = static_cast<std::int32_t>(m.vertices.size());
  for (std::size_t i = 0; i < small.vertices.size(); ++i) {
    m.vertices.push_back(small.vertices[i] + Vec3(10, 0, 0));
    m.kinds.push_back(small.kinds[i]);
    m.is_frontier.push_back(small.is_frontier[i]);
    m.source.push_back(-1);
    m.normals.push_back(Vec3f::Zero());
  }
  for (const auto& t : small.triangles)
    m.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  SegmentationCounts c;
  const auto f = segment_frontiers(m, SegmentationOptions{}, 1, &c);  // eta_area 0.2 m^2
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NEAR(f[0].area_m2, 1.0, 1e-12);
  EXPECT_EQ(c.groups, 2u);
  EXPECT_EQ(c.discarded_small, 1u);
}

TEST(Segmentation, TrianglesWithoutFrontierPointsAreNotFrontier) {
  FrontierMesh m = strip(3);
  std::fill(m.is_frontier.begin(), m.is_frontier.end(), 0);
  EXPECT_TRUE(segment_frontiers(m, SegmentationOptions{}).empty());
}

TEST(Segmentation, EdgeAdjacencyDoesNotJoinAtASingleVertex) {
  // Two triangles touching only at vertex 0.
  const FrontierMesh m =
      mesh_of({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(0, -1, 0)},
              {{0, 1, 2}, {0, 3, 4}}, {0});
  SegmentationOptions o;
  o.min_area_m2 = 0.0;
  EXPECT_EQ(segment_frontiers(m, o).size(), 1u);  // Algorithm 1: shared vertex suffices
  o.grow_through_shared_vertex = false;
  EXPECT_EQ(segment_frontiers(m, o).size(), 2u);  // the paper's text: shared edge
}

}  // namespace
}  // namespace sightline::core
