// Direction-binned ray casting against a viewpoint's own mesh (NotVis).
#include "sightline/core/star_mesh_index.h"

#include <gtest/gtest.h>

#include <random>

#include "scenes.h"
#include "sightline/core/frontier_pipeline.h"

namespace sightline::core {
namespace {

std::optional<double> brute_force_hit(const Vec3& o, const Vec3& target, const FrontierMesh& m) {
  const Vec3 d = (target - o).normalized();
  std::optional<double> best;
  for (const Triangle& t : m.triangles) {
    const Vec3 a = m.vertices[t[0]] - o, b = m.vertices[t[1]] - o, c = m.vertices[t[2]] - o;
    const Vec3 e1 = b - a, e2 = c - a, p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) continue;
    const Vec3 s = -a;
    const double u = s.dot(p) / det;
    if (u < -1e-9 || u > 1 + 1e-9) continue;
    const Vec3 q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < -1e-9 || u + v > 1 + 1e-9) continue;
    const double tt = e2.dot(q) / det;
    if (tt > 0 && (!best || tt < *best)) best = tt;
  }
  return best;
}

ViewpointFrontiers room_viewpoint(const Vec3& eye) {
  test::Scene scene;
  scene.add_box(test::Box{Vec3(-3, -2.5, 0), Vec3(3, 2.5, 3)},
                {test::Box{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)}});
  const VoxelCache cache = test::cache_from(scene, eye);
  return compute_viewpoint_frontiers(cache, eye, FrontierPipelineOptions{}).value();
}

std::vector<Vec3f> as_float(const std::vector<Vec3>& v) {
  std::vector<Vec3f> out;
  for (const Vec3& p : v) out.push_back(p.cast<float>());
  return out;
}

TEST(StarMeshIndex, FirstHitMatchesBruteForceOverTheWholeMesh) {
  const Vec3 eye(0.4, -0.3, 1.2);
  const ViewpointFrontiers vf = room_viewpoint(eye);
  const StarMeshIndex index(eye, as_float(vf.mesh.vertices), vf.mesh.triangles);
  EXPECT_EQ(index.triangle_count(), vf.mesh.triangles.size());
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 1);
  int compared = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 target = eye + Vec3(g(rng), g(rng), g(rng)).normalized() * 5.0;
    const auto fast = index.first_hit(target);
    const auto slow = brute_force_hit(eye, target, vf.mesh);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << target.transpose();
    if (slow) {
      // Float vertices in the index: agree to well under a millimetre.
      EXPECT_NEAR(*fast, *slow, 1e-4);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 3000);  // the full range sphere closes the mesh: every ray hits
}

TEST(StarMeshIndex, ObservesPointsInFrontOfTheMeshOnly) {
  const Vec3 eye(0.4, -0.3, 1.2);
  const ViewpointFrontiers vf = room_viewpoint(eye);
  const StarMeshIndex index(eye, as_float(vf.mesh.vertices), vf.mesh.triangles);
  const double eta = 0.005;
  EXPECT_TRUE(index.observes(Vec3(1.0, 0.5, 1.5), eta, 9.0));    // inside the room
  EXPECT_FALSE(index.observes(Vec3(-4.0, 0.0, 1.5), eta, 9.0));  // behind the -x wall
  EXPECT_FALSE(index.observes(Vec3(0.4, -0.3, 3.5), eta, 9.0));  // above the ceiling
  // Through the doorway (the range sphere closes the mesh at 9 m).
  const Vec3 beyond_door(4.5, 0.8, 1.0);
  EXPECT_TRUE(index.observes(beyond_door, eta, 9.0));
  EXPECT_FALSE(index.observes(beyond_door, eta, 3.0));  // out of range
  // A point exactly on a wall is not at least eta in front of it.
  const auto wall = index.first_hit(Vec3(-3.0, -0.3, 1.2));
  ASSERT_TRUE(wall.has_value());
  const Vec3 on_wall = eye + Vec3(-1, 0, 0) * *wall;
  EXPECT_FALSE(index.observes(on_wall, eta, 9.0));
  EXPECT_TRUE(index.observes(eye + Vec3(-1, 0, 0) * (*wall - 0.01), eta, 9.0));
}

TEST(StarMeshIndex, PartialFieldOfViewMissesOutsideIt) {
  // Points only ahead (x > 0): rays backwards hit nothing.
  std::vector<Vec3f> v = {Vec3f(2, -1, -1), Vec3f(2, 1, -1), Vec3f(2, 0, 1)};
  const StarMeshIndex index(Vec3::Zero(), v, {{0, 1, 2}});
  EXPECT_TRUE(index.first_hit(Vec3(5, 0, 0)).has_value());
  EXPECT_NEAR(*index.first_hit(Vec3(5, 0, 0)), 2.0, 1e-6);
  EXPECT_FALSE(index.first_hit(Vec3(-5, 0, 0)).has_value());
  EXPECT_FALSE(index.observes(Vec3(-1, 0, 0), 0.005, 9.0));
  EXPECT_TRUE(index.observes(Vec3(1, 0, 0), 0.005, 9.0));
  EXPECT_FALSE(StarMeshIndex().first_hit(Vec3(1, 0, 0)).has_value());
}

}  // namespace
}  // namespace sightline::core
