// Whole single-viewpoint pipeline on analytic scenes (paper III-A).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "scenes.h"
#include "sightline/core/frontier_pipeline.h"

namespace sightline::test {
namespace {

using core::FrontierPipelineOptions;
using core::ViewpointFrontiers;

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

ViewpointFrontiers run(const Scene& scene, const Vec3& eye,
                       const FrontierPipelineOptions& options = {}) {
  const core::VoxelCache cache = cache_from(scene, eye);
  auto r = core::compute_viewpoint_frontiers(cache, eye, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

// A 6 x 5 x 3 m room.
const Box kRoom{Vec3(-3, -2.5, 0), Vec3(3, 2.5, 3)};
const Vec3 kEye(0.4, -0.3, 1.2);

TEST(FrontierScenes, ClosedRoomHasNoFrontier) {
  Scene scene;
  scene.add_box(kRoom);
  const ViewpointFrontiers r = run(scene, kEye);
  EXPECT_EQ(r.frontiers.size(), 0u);
  // Every sphere point is hidden behind the walls (d_max = 9 m > room).
  EXPECT_GT(r.point_set_counts.sphere_points, 100u);
  for (std::size_t v = 0; v < r.visible_points; ++v) {
    EXPECT_NE(r.mesh.kinds[v], core::PointKind::kSphere) << "sphere point visible through a wall";
  }
}

TEST(FrontierScenes, DoorwayGivesExactlyOneFrontierTowardsIt) {
  // 1 m wide, 2 m tall doorway in the +x wall.
  const Box door{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)};
  Scene scene;
  scene.add_box(kRoom, {door});
  const ViewpointFrontiers r = run(scene, kEye);
  ASSERT_EQ(r.frontiers.size(), 1u);
  const Vec3 door_centre(3.0, 0.7, 1.0);
  const Vec3 mean = r.frontiers[0].gaussian.mean;
  EXPECT_LT(angle_deg(mean - kEye, door_centre - kEye), 15.0)
      << "frontier mean " << mean.transpose();
  EXPECT_GT(mean.x(), 3.0);  // beyond the doorway
  // Every frontier point is seen through the doorway.
  for (const auto idx : r.frontiers[0].frontier_points) {
    const Vec3 p = r.frontiers[0].vertices[idx];
    EXPECT_GT(p.x(), 2.5) << p.transpose();
  }
}

TEST(FrontierScenes, CorridorHasFrontiersAtBothEndsOnly) {
  // 40 m long, 2 m wide, 2.5 m tall corridor along x; ends far beyond d_max.
  Scene scene;
  scene.add_box(Box{Vec3(-20, -1, 0), Vec3(20, 1, 2.5)});
  const Vec3 eye(0.3, 0.1, 1.0);
  const ViewpointFrontiers r = run(scene, eye);
  ASSERT_GE(r.frontiers.size(), 2u);
  bool plus = false;
  bool minus = false;
  for (const core::Frontier& f : r.frontiers) {
    const double dx = f.gaussian.mean.x() - eye.x();
    plus = plus || dx > 6.0;
    minus = minus || dx < -6.0;
    EXPECT_GT(std::abs(dx), 6.0) << "frontier along the walls at " << f.gaussian.mean.transpose();
    for (const auto idx : f.frontier_points) {
      EXPECT_GT(std::abs(f.vertices[idx].x() - eye.x()), 5.0);
    }
  }
  EXPECT_TRUE(plus);
  EXPECT_TRUE(minus);
}

TEST(FrontierScenes, SideDoorOffACorridorGetsItsOwnFrontier) {
  // A 1 m door in the +y wall of the corridor, 4 m ahead, into a room.
  const Box door{Vec3(3.5, 0.9, -0.1), Vec3(4.5, 1.1, 2.0)};
  Scene scene;
  scene.add_box(Box{Vec3(-20, -1, 0), Vec3(20, 1, 2.5)}, {door});
  scene.add_box(Box{Vec3(1, 1, 0), Vec3(8, 6, 2.5)}, {door});
  const Vec3 eye(0.3, 0.1, 1.0);
  const ViewpointFrontiers r = run(scene, eye);
  int ends = 0;
  int at_door = 0;
  for (const core::Frontier& f : r.frontiers) {
    const Vec3& m = f.gaussian.mean;
    if (std::abs(m.x() - eye.x()) > 6.0) {
      ++ends;
    } else {
      EXPECT_NEAR(m.x(), 4.0, 0.8) << "frontier away from the door: " << m.transpose();
      EXPECT_GT(m.y(), 0.5) << m.transpose();
      ++at_door;
    }
  }
  EXPECT_EQ(at_door, 1);
  EXPECT_GE(ends, 2);
}

TEST(FrontierScenes, PaperCriterionAloneMarksGrazingFloors) {
  // With the surface check off (the paper's pure long-edge rule), the floor
  // seen at a grazing angle yields frontiers along the corridor; this is why
  // the check exists. If this stops failing, the default should be revisited.
  Scene scene;
  scene.add_box(Box{Vec3(-20, -1, 0), Vec3(20, 1, 2.5)});
  const Vec3 eye(0.3, 0.1, 1.0);
  FrontierPipelineOptions o;
  o.discontinuity.surface_check_radius_m = 0.0;
  const ViewpointFrontiers r = run(scene, eye, o);
  int along_walls = 0;
  for (const core::Frontier& f : r.frontiers) {
    if (std::abs(f.gaussian.mean.x() - eye.x()) < 6.0) ++along_walls;
  }
  EXPECT_GT(along_walls, 0);
  EXPECT_GT(r.discontinuity_counts.long_edges, 0u);
  EXPECT_EQ(r.discontinuity_counts.on_surface, 0u);
}

TEST(FrontierScenes, RoomMeshIsWatertightAndFacesTheViewpoint) {
  const Box door{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)};
  Scene scene;
  scene.add_box(kRoom, {door});
  const ViewpointFrontiers r = run(scene, kEye);
  // A full range sphere surrounds the viewpoint: the mesh is closed, every
  // edge shared by exactly two triangles, before and after splitting.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : r.mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& [e, n] : edges) ASSERT_EQ(n, 2) << e.first << "-" << e.second;
  // Orientation: (b - a) x (c - a) points at the viewpoint.
  std::size_t facing = 0;
  for (const auto& t : r.mesh.triangles) {
    const Vec3& a = r.mesh.vertices[t[0]];
    const Vec3 n = (r.mesh.vertices[t[1]] - a).cross(r.mesh.vertices[t[2]] - a);
    if (n.dot(kEye - a) > 0.0) ++facing;
  }
  EXPECT_GT(facing, r.mesh.triangles.size() * 99 / 100);
}

TEST(FrontierScenes, UidsAreSequentialFromFirstUid) {
  Scene scene;
  scene.add_box(Box{Vec3(-20, -1, 0), Vec3(20, 1, 2.5)});
  const Vec3 eye(0.3, 0.1, 1.0);
  const core::VoxelCache cache = cache_from(scene, eye);
  auto r = core::compute_viewpoint_frontiers(cache, eye, {}, 0.0, 100);
  ASSERT_TRUE(r.ok());
  for (std::size_t i = 0; i < r->frontiers.size(); ++i) EXPECT_EQ(r->frontiers[i].uid, 100 + i);
}

TEST(FrontierScenes, StageObserverSeesEveryStageInOrder) {
  struct Recorder : core::StageObserver {
    std::vector<core::PipelineStage> stages;
    void stage_done(core::PipelineStage s) override { stages.push_back(s); }
  } rec;
  Scene scene;
  scene.add_box(kRoom);
  const core::VoxelCache cache = cache_from(scene, kEye);
  auto r = core::compute_viewpoint_frontiers(cache, kEye, {}, 0.0, 1, &rec);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(rec.stages.size(), static_cast<std::size_t>(core::kPipelineStageCount));
  EXPECT_EQ(rec.stages.front(), core::PipelineStage::kGather);
  EXPECT_EQ(rec.stages.back(), core::PipelineStage::kSegmentation);
}

TEST(FrontierScenes, ElevationBandLimitsTheSphere) {
  // In open space (no points at all) every sphere sample in the band is a
  // frontier point; nothing outside the band is sampled.
  FrontierPipelineOptions o;
  o.range_sphere.min_elevation_deg = -15;
  o.range_sphere.max_elevation_deg = 15;
  core::VoxelCache empty;
  auto r = core::compute_viewpoint_frontiers(empty, Vec3(1, 2, 3), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_GT(r->mesh.frontier_point_count(), 0u);
  for (std::size_t v = 0; v < r->visible_points; ++v) {
    const Vec3 d = r->mesh.vertices[v] - Vec3(1, 2, 3);
    EXPECT_LE(std::abs(std::asin(d.z() / d.norm())) * 180 / std::numbers::pi, 15.0 + 1e-9);
  }
  EXPECT_FALSE(r->frontiers.empty());
}

TEST(FrontierScenes, TheFrontierRegionKeepsTheSkyOverAnOpenTopOut) {
  // The corridor without its ceiling, as the mine's drifts (walls only): the
  // sky's cap joins the caps down the corridor.
  Scene scene;
  scene.add_box(Box{Vec3(-20, -1, 0), Vec3(20, 1, 2.5)},
                {Box{Vec3(-21, -1.1, 2.4), Vec3(21, 1.1, 2.6)}});
  const Vec3 eye(0.3, 0.1, 1.0);
  const ViewpointFrontiers open = run(scene, eye);
  std::size_t above = 0;
  for (const core::Frontier& f : open.frontiers) {
    for (const auto idx : f.frontier_points) above += f.vertices[idx].z() > 2.5 ? 1 : 0;
  }
  EXPECT_GT(above, 0u) << "the scene should show the sky";

  FrontierPipelineOptions o;
  o.frontier_region = core::Box3{Vec3(-30, -30, -0.5), Vec3(30, 30, 2.5)};
  const ViewpointFrontiers r = run(scene, eye, o);
  EXPECT_GT(r.discontinuity_counts.outside_region, 0u);
  bool plus = false;
  bool minus = false;
  for (const core::Frontier& f : r.frontiers) {
    for (const auto idx : f.frontier_points) {
      EXPECT_LE(f.vertices[idx].z(), 2.5) << "frontier point outside the region";
    }
    const Vec3& m = f.gaussian.mean;
    if (m.x() - eye.x() > 6.0 && m.z() < 2.5) plus = true;
    if (m.x() - eye.x() < -6.0 && m.z() < 2.5) minus = true;
  }
  EXPECT_TRUE(plus) << "no frontier down the corridor (+x) inside the region";
  EXPECT_TRUE(minus) << "no frontier down the corridor (-x) inside the region";

  o.frontier_region = core::Box3{Vec3(0, 0, 0), Vec3(1, 0, 1)};
  core::VoxelCache empty;
  auto bad = core::compute_viewpoint_frontiers(empty, eye, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("frontier_region"), std::string::npos);
}

}  // namespace
}  // namespace sightline::test
