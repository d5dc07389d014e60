// Multirotor paths from sensed voxels: around walls, through openings.
#include "sightline/core/flight_planner.h"

#include <gtest/gtest.h>

#include "scenes.h"

namespace sightline::core {
namespace {

using test::Box;
using test::Rect;
using test::Scene;

// A wall at x = 5 (y in [-10, 20], z in [0, 6]) with a 1.5 m square window,
// standing on a floor.
VoxelCache wall_with_window(bool window) {
  Scene s;
  std::vector<Box> holes;
  if (window) holes.push_back(Box{Vec3(4.9, 4.25, 2.25), Vec3(5.1, 5.75, 3.75)});
  s.add(Rect{0, 5.0, Vec3(0, -10, 0), Vec3(0, 20, 6), holes});
  s.add(Rect{2, 0.0, Vec3(-2, -10, 0), Vec3(12, 20, 0), {}});  // the floor
  VoxelCache cache;
  (void)cache.insert(s.sample(0.1), Vec3f(2, 5, 3));
  return cache;
}

// Distance from p to the nearest voxel mean of the cache.
double clearance(const VoxelCache& cache, const Vec3& p) {
  std::vector<VoxelStats> v;
  cache.collect_in_range(p, 5.0, v);
  double best = 1e9;
  for (const auto& s : v) best = std::min(best, (s.mean - p).norm());
  return best;
}

TEST(FlightPlanner, StraightWhenClearAndAroundThroughTheWindowOtherwise) {
  const VoxelCache cache = wall_with_window(true);
  const FlightPlannerOptions o;
  // Open space on one side: straight.
  auto p = plan_flight(cache, Vec3(1, 2, 3), Vec3(3, 8, 3), o);  // open space: straight
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->size(), 2u);
  // Across the wall: through the window, keeping the clearance.
  EXPECT_FALSE(segment_clear(cache, Vec3(2, 2, 1), Vec3(8, 2, 1), o.clearance_m));
  p = plan_flight(cache, Vec3(2, 2, 1), Vec3(8, 2, 1), o);
  ASSERT_TRUE(p.has_value());
  EXPECT_GT(p->size(), 2u);
  EXPECT_EQ(p->front(), Vec3(2, 2, 1));
  EXPECT_EQ(p->back(), Vec3(8, 2, 1));
  bool through_window = false;
  for (std::size_t i = 1; i < p->size(); ++i) {
    EXPECT_TRUE(segment_clear(cache, (*p)[i - 1], (*p)[i], o.clearance_m - 0.05));
    for (double t = 0; t <= 1.0; t += 0.05) {
      const Vec3 q = (*p)[i - 1] + t * ((*p)[i] - (*p)[i - 1]);
      EXPECT_GT(clearance(cache, q), o.clearance_m - 0.05) << q.transpose();
      if (std::abs(q.x() - 5.0) < 0.1) {
        through_window = q.y() > 4.25 && q.y() < 5.75 && q.z() > 2.25 && q.z() < 3.75;
      }
    }
  }
  EXPECT_TRUE(through_window);
}

TEST(FlightPlanner, NoPathThroughASolidWallWithinTheSearchBox) {
  const VoxelCache cache = wall_with_window(false);
  FlightPlannerOptions o;
  o.search_margin_m = 2.0;  // the wall's ends (y = -10, 20) are beyond the box
  EXPECT_FALSE(plan_flight(cache, Vec3(2, 5, 3), Vec3(8, 5, 3), o).has_value());
  // A goal on the wall itself: unreachable by the old rule (no tolerance);
  // by default the path ends at the free place nearest it, on the near side
  // (the far side's is as near; of equally near places the one nearer the
  // start wins).
  FlightPlannerOptions exact;
  exact.goal_tolerance_m = 0.0;
  EXPECT_FALSE(plan_flight(cache, Vec3(2, 5, 3), Vec3(5.0, 5, 3), exact).has_value());
  const FlightPlannerOptions tolerant;
  const auto near_wall = plan_flight(cache, Vec3(2, 5, 3), Vec3(5.0, 5, 3), tolerant);
  ASSERT_TRUE(near_wall.has_value());
  EXPECT_LE((near_wall->back() - Vec3(5.0, 5, 3)).norm(), tolerant.goal_tolerance_m);
  EXPECT_GE(clearance(cache, near_wall->back()), tolerant.clearance_m);
  EXPECT_LT(near_wall->back().x(), 5.0);
  // Nothing free within the tolerance: no path.
  FlightPlannerOptions tight;
  tight.goal_tolerance_m = 0.3;
  EXPECT_FALSE(plan_flight(cache, Vec3(2, 5, 3), Vec3(5.0, 5, 3), tight).has_value());
  // Given room to fly round the end of the wall (or over it), it does.
  o.search_margin_m = 16.0;
  EXPECT_TRUE(plan_flight(cache, Vec3(2, 5, 3), Vec3(8, 5, 3), o).has_value());
}

// A door 0.9 m wide (y 4.5 to 5.4, on voxel boundaries; the surfaces' voxel
// means sit half a voxel back, so the gap between means is 1.2 m): a 0.4 m
// lattice with 0.6 m of clearance has no cell line through it (the rooms of
// the simulator's building were sealed to the UAV); a 0.25 m lattice with
// 0.45 m (the simulated UAV's radius and 5 cm, as sightline-sim sets) does.
TEST(FlightPlanner, ThroughADoorWithAFineEnoughLattice) {
  Scene s;
  s.add(Rect{
      0, 5.0, Vec3(0, -10, 0), Vec3(0, 20, 6), {Box{Vec3(4.9, 4.5, -0.1), Vec3(5.1, 5.4, 2.2)}}});
  s.add(Rect{2, 0.0, Vec3(-2, -10, 0), Vec3(12, 20, 0), {}});
  VoxelCache cache;
  (void)cache.insert(s.sample(0.05), Vec3f(3, 5, 1.2));
  FlightPlannerOptions coarse;
  coarse.search_margin_m = 2.0;  // no way round or over the wall
  EXPECT_FALSE(plan_flight(cache, Vec3(3, 3.5, 1.2), Vec3(7, 6.5, 1.2), coarse).has_value());
  FlightPlannerOptions fine = coarse;
  fine.cell_m = 0.25;
  fine.clearance_m = 0.45;
  const auto p = plan_flight(cache, Vec3(3, 3.5, 1.2), Vec3(7, 6.5, 1.2), fine);
  ASSERT_TRUE(p.has_value());
  for (std::size_t i = 1; i < p->size(); ++i) {
    EXPECT_TRUE(segment_clear(cache, (*p)[i - 1], (*p)[i], fine.clearance_m - 0.05));
  }
}

TEST(FlightPlanner, RejectsBadInput) {
  const VoxelCache cache;
  FlightPlannerOptions o;
  EXPECT_FALSE(plan_flight(cache, Vec3(0, 0, std::nan("")), Vec3(1, 1, 1), o).has_value());
  o.cell_m = 0;
  EXPECT_FALSE(validate(o).ok());
  EXPECT_THROW((void)plan_flight(cache, Vec3::Zero(), Vec3::Ones(), o), std::invalid_argument);
  o = FlightPlannerOptions{};
  o.goal_tolerance_m = 6.0;
  EXPECT_NE(validate(o).error().message.find("goal_tolerance_m"), std::string::npos);
}

}  // namespace
}  // namespace sightline::core
