// The dense OctoMap baseline: frontier voxels, grouping, stable uids.
#include "sightline/agent/octomap_frontiers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "../core/scenes.h"

namespace sightline::agent {
namespace {

using core::Vec3;
using test::Box;
using test::Scene;

// A 6 x 6 x 3 m room; with a doorway 1 m wide and 2 m tall in the x = 6 wall
// (centred at y = 3) when `door`. The walls lie mid-voxel (0.15 m off the
// 0.3 m grid): a wall exactly on a voxel boundary aliases, its points falling
// either side, and leaves spurious frontier voxels behind it.
Scene room(bool door) {
  Scene s;
  std::vector<Box> holes;
  if (door) holes.push_back(Box{Vec3(6.05, 2.65, 0.0), Vec3(6.25, 3.65, 2.15)});
  s.add_box(Box{Vec3(0.15, 0.15, 0.15), Vec3(6.15, 6.15, 3.15)}, holes);
  return s;
}

OctomapFrontierMap observe(const Scene& scene, const Vec3& eye) {
  OctomapFrontierMap map;
  const auto pts = scene.visible_from(scene.sample(0.04), eye);
  map.insert(pts, eye);
  (void)map.update(eye, 1.0);
  return map;
}

TEST(OctomapFrontiers, ClosedRoomHasNoFrontier) {
  const OctomapFrontierMap map = observe(room(false), Vec3(3, 3, 1.5));
  EXPECT_EQ(map.frontier_count(), 0u);
}

TEST(OctomapFrontiers, DoorwayGivesOneFrontierTowardsTheDoor) {
  const Vec3 eye(3, 3, 1.5);
  const OctomapFrontierMap map = observe(room(true), eye);
  ASSERT_EQ(map.frontier_count(), 1u);
  const OctomapFrontier f = map.frontiers().front();
  // Rays through the doorway return nothing, and OctoMap inserts no ray
  // without a return: the cone from the sensor to the opening stays unknown,
  // and its boundary is the frontier. So its mean lies between the sensor
  // and the door, in the door's direction, not in the doorway itself (the
  // visibility frontier is in the doorway: frontier_scenes_test.cpp).
  const Vec3 door(6.15, 3.15, 1.15);
  const double cos_angle = (f.gaussian.mean - eye).normalized().dot((door - eye).normalized());
  EXPECT_GT(cos_angle, std::cos(15.0 * M_PI / 180.0));
  EXPECT_GT(f.gaussian.mean.x(), eye.x() + 1.0);
  EXPECT_LT(f.gaussian.mean.x(), door.x() + 0.3);
  EXPECT_GT(f.area_m2, 1.0);
  // Positive definite covariance (a voxel is a cube).
  EXPECT_GT(f.gaussian.covariance.determinant(), 0.0);
}

TEST(OctomapFrontiers, UidsAreStableAndClosingTheDoorRemovesTheFrontier) {
  OctomapFrontierMap map = observe(room(true), Vec3(3, 3, 1.5));
  ASSERT_EQ(map.frontier_count(), 1u);
  const std::uint64_t uid = map.frontiers().front().uid;
  const std::uint32_t version = map.frontiers().front().version;

  // Nothing new: nothing changes.
  const OctomapUpdateReport same = map.update(Vec3(3, 3, 1.5), 2.0);
  EXPECT_TRUE(same.added.empty());
  EXPECT_TRUE(same.updated.empty());
  EXPECT_TRUE(same.removed.empty());
  ASSERT_EQ(map.frontier_count(), 1u);
  EXPECT_EQ(map.frontiers().front().uid, uid);
  EXPECT_EQ(map.frontiers().front().version, version);

  // The door is shut (a panel appears in the opening): the frontier goes.
  Scene shut = room(false);
  const Vec3 eye(3, 3, 1.5);
  map.insert(shut.visible_from(shut.sample(0.04), eye), eye);
  const OctomapUpdateReport gone = map.update(eye, 3.0);
  ASSERT_EQ(gone.removed.size(), 1u);
  EXPECT_EQ(gone.removed.front(), uid);
  EXPECT_EQ(map.frontier_count(), 0u);
}

TEST(OctomapFrontiers, FarGroupsAreKeptWhenTheSensorMovesOn) {
  // The doorway frontier seen from the room stays when the sensor is 30 m
  // away (outside the refreshed radius), with its uid.
  OctomapFrontierMap map = observe(room(true), Vec3(3, 3, 1.5));
  ASSERT_EQ(map.frontier_count(), 1u);
  const std::uint64_t uid = map.frontiers().front().uid;
  const OctomapUpdateReport far = map.update(Vec3(40, 3, 1.5), 5.0);
  EXPECT_TRUE(far.removed.empty());
  ASSERT_EQ(map.frontier_count(), 1u);
  EXPECT_EQ(map.frontiers().front().uid, uid);
}

TEST(OctomapFrontiers, OptionsAreValidatedAndBadPointsSkipped) {
  OctomapFrontierOptions o;
  EXPECT_TRUE(validate(o).ok());
  o.resolution_m = 0.0;
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW(OctomapFrontierMap{o}, std::invalid_argument);
  o = {};
  o.max_diameter_m = -1.0;
  EXPECT_FALSE(validate(o).ok());

  OctomapFrontierMap map;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<core::Vec3f> pts{core::Vec3f(nan, 0, 0), core::Vec3f(1, 0, 0)};
  map.insert(pts, Vec3(0, 0, 0));
  map.insert(pts, Vec3(std::numeric_limits<double>::infinity(), 0, 0));  // ignored
  EXPECT_GT(map.tree_nodes(), 0u);
  const OctomapUpdateReport r = map.update(Vec3(nan, 0, 0), 0.0);
  EXPECT_TRUE(r.added.empty());
  EXPECT_EQ(map.extract(Vec3(0, 0, 0), -1.0), 0u);
}

}  // namespace
}  // namespace sightline::agent
