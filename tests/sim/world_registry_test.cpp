// Worlds by name: the registry's names, its errors, and the office floor
// wrapped into a World.

#include "sightline/sim/world_registry.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sightline/sim/ray_caster.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {
namespace {

using core::Vec3;

TEST(WorldRegistry, NamesAndUnknownName) {
  EXPECT_EQ(world_names(), (std::vector<std::string>{"building", "mine", "office"}));
  const core::Result<World> w = make_named_world("castle", 1);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(w.error().message.find("castle"), std::string::npos);
  for (const std::string& name : world_names()) {
    EXPECT_NE(w.error().message.find(name), std::string::npos) << w.error().message;
  }
  EXPECT_FALSE(make_named_world("", 1).ok());
  EXPECT_FALSE(make_named_world("Building", 1).ok());  // names are exact
}

TEST(WorldRegistry, EveryNameGivesItsWorld) {
  for (const std::string& name : world_names()) {
    const core::Result<World> w = make_named_world(name, 3);
    ASSERT_TRUE(w.ok()) << name;
    EXPECT_EQ(w->name, name);
    EXPECT_FALSE(w->mesh.triangles.empty());
    EXPECT_GE(w->ugv_starts.size(), 5u) << name;
    EXPECT_GE(w->uav_starts.size(), 2u) << name;
    EXPECT_FALSE(w->landmarks_of("floor").empty()) << name;
    for (const Vec3& v : w->mesh.vertices) ASSERT_TRUE(w->bounds.contains(v)) << name;
  }
}

TEST(WorldRegistry, OfficeWorldFromTheOfficeFloor) {
  const World a = make_named_world("office", 7).value();
  const World b = make_named_world("office", 7).value();
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  const OfficeFloor f = make_office_floor({}, 7);
  EXPECT_EQ(a.mesh.triangles, f.mesh.triangles);
  EXPECT_EQ(a.landmarks_of("door").size(), f.doors.size());
  const RayCaster caster = RayCaster::create(a.mesh).value();
  for (std::size_t i = 0; i < a.ugv_starts.size(); ++i) {
    const Pose& s = a.ugv_starts[i];
    EXPECT_NEAR(caster.cast(s.position + Vec3(0, 0, 0.05), -Vec3::UnitZ(), 1.0).value(), 0.05,
                1e-4);
    EXPECT_GT(caster.cast(s.position + Vec3(0, 0, 0.5), Vec3::UnitX(), 100.0).value(), 5.0);
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((s.position - a.ugv_starts[j].position).norm(), 1.5);
    }
  }
  for (const Pose& s : a.uav_starts) {
    EXPECT_NEAR(caster.cast(s.position, -Vec3::UnitZ(), 5.0).value(), 1.0, 1e-4);
  }
  for (const Landmark& d : a.landmarks_of("door")) {
    // 1 m above the floor, in the opening: the jambs within 1.6 m either way.
    EXPECT_NEAR(caster.cast(d.position, -Vec3::UnitZ(), 5.0).value(), 1.0, 1e-4);
    EXPECT_LE(caster.cast(d.position, Vec3::UnitX(), 5.0).value() +
                  caster.cast(d.position, -Vec3::UnitX(), 5.0).value(),
              1.6 + 1e-4);
  }
}

}  // namespace
}  // namespace sightline::sim
