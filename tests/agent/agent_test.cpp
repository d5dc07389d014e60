// The agent object on hand-built scans: options, frontier sources, commands.
#include "sightline/agent/agent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "../core/scenes.h"

namespace sightline::agent {
namespace {

using core::Vec3;
using core::Vec3f;
using test::Box;
using test::Scene;

// A 6 x 6 x 3 m room (mid-voxel walls) with a 1 m x 2 m doorway at x = 6.15.
Scene room() {
  Scene s;
  s.add_box(Box{Vec3(0.15, 0.15, 0.15), Vec3(6.15, 6.15, 3.15)},
            {Box{Vec3(6.05, 2.65, 0.0), Vec3(6.25, 3.65, 2.15)}});
  return s;
}

// Feeds the agent `n` scans of the room from a sensor standing still at `eye`.
void feed(Agent& a, const Scene& scene, const Vec3& eye, int n, double t0 = 0.0) {
  const std::vector<Vec3f> pts = scene.visible_from(scene.sample(0.04), eye);
  const std::vector<Vec3f> origins(pts.size(), eye.cast<float>());
  for (int i = 0; i < n; ++i) (void)a.on_scan(t0 + 0.1 * (i + 1), pts, origins, eye, 0.0);
}

// Feeds one scan of `scene` (pre-sampled) every 0.1 m along y = 3 from x0,
// steps + 1 in all, the base on the floor at z = 0.15; returns the last base.
Vec3 drive_along_x(Agent& a, const Scene& scene, const std::vector<Vec3f>& samples,
                   double sensor_height_m, double& t, double x0, int steps) {
  Vec3 base;
  for (int i = 0; i <= steps; ++i) {
    base = Vec3(x0 + 0.1 * i, 3, 0.15);
    const Vec3 eye = base + Vec3(0, 0, sensor_height_m);
    const std::vector<Vec3f> pts = scene.visible_from(samples, eye);
    (void)a.on_scan(t += 0.1, pts, std::vector<Vec3f>(pts.size(), eye.cast<float>()), eye, 0.0);
  }
  return base;
}

TEST(AgentOptions, EveryFieldIsValidated) {
  AgentOptions o;
  EXPECT_TRUE(validate(o).ok());
  o.frontier_source = "lidar";
  EXPECT_NE(validate(o).error().message.find("frontier_source"), std::string::npos);
  o = {};
  o.selector = "random";
  EXPECT_NE(validate(o).error().message.find("selector"), std::string::npos);
  o = {};
  o.retry_failed_s = 0.0;
  EXPECT_NE(validate(o).error().message.find("retry_failed_s"), std::string::npos);
  o = {};
  o.look_again_s = -1.0;
  EXPECT_NE(validate(o).error().message.find("look_again_s"), std::string::npos);
  o = {};
  o.observer_fallback_radius_m = -1.0;
  EXPECT_FALSE(validate(o).ok());
  o = {};
  o.octomap.resolution_m = 5.0;
  EXPECT_NE(validate(o).error().message.find("octomap.resolution_m"), std::string::npos);
  o = {};
  o.cache_radius_m = 1.0;  // below the pipeline's d_max
  EXPECT_FALSE(validate(o).ok());
  o.cache_radius_m = 30.0;
  o.goal_tolerance_m = std::nan("");
  EXPECT_THROW(Agent(1, o, Vec3::Zero()), std::invalid_argument);
  EXPECT_THROW(Agent(1, AgentOptions{}, Vec3(std::nan(""), 0, 0)), std::invalid_argument);
}

class BothSources : public ::testing::TestWithParam<const char*> {};

// Either frontier source finds the doorway's frontier, owned by the agent,
// with a finite Gaussian and an observer inside the room.
TEST_P(BothSources, FindTheDoorwayFrontier) {
  AgentOptions o;
  o.frontier_source = GetParam();
  Agent a(7, o, Vec3(3, 3, 0.15));
  const Vec3 eye(3, 3, 0.15 + o.sensor_height_m);
  feed(a, room(), eye, 3);
  const AgentStats s = a.stats();
  EXPECT_GE(s.updates, 1u);
  ASSERT_GE(s.frontiers, 1u);
  const std::vector<core::FrontierSummary> fs = a.frontiers();
  ASSERT_EQ(fs.size(), s.frontiers);
  bool towards_door = false;
  for (const auto& f : fs) {
    EXPECT_EQ(f.owner, 7u);
    EXPECT_TRUE(f.gaussian.mean.allFinite());
    EXPECT_GT(f.area_m2, 0.0);
    if (f.gaussian.mean.x() > eye.x() + 1.0 && std::abs(f.gaussian.mean.y() - 3.15) < 1.0)
      towards_door = true;
  }
  EXPECT_TRUE(towards_door);
}

// A teammate outside the doorway saw through it what the agent inside could
// not: its shared viewpoint removes the agent's doorway frontiers (they
// stay the teammate's own). Applied once per viewpoint; an agent with
// shared_viewpoints = 0 neither sends nor applies them.
TEST(Agent, ATeammatesViewpointRemovesTheFrontiersItSaw) {
  AgentOptions o;
  EXPECT_EQ(o.shared_viewpoints, 0u);  // the paper's sharing by default
  o.shared_viewpoints = 32;
  const Scene scene = room();
  const Vec3 inside(3, 3, 0.15), outside(8.5, 3.15, 0.15);
  auto towards_door = [&](const Agent& agent) {
    std::size_t n = 0;
    for (const auto& f : agent.frontiers()) n += f.gaussian.mean.x() > inside.x() + 1.0 ? 1 : 0;
    return n;
  };
  AgentOptions none = o;
  none.shared_viewpoints = 0;
  Agent a(1, o, inside);
  Agent c(3, none, inside);
  Agent b(2, o, outside);
  Agent quiet(4, none, outside);
  const Vec3 up(0, 0, o.sensor_height_m);
  feed(a, scene, inside + up, 3);
  feed(c, scene, inside + up, 3);
  feed(b, scene, outside + up, 3);
  feed(quiet, scene, outside + up, 3);
  ASSERT_GE(towards_door(a), 1u);
  ASSERT_EQ(towards_door(c), towards_door(a));
  const AgentSummary sb = b.summary(1.0);
  ASSERT_FALSE(sb.viewpoints.empty());
  EXPECT_EQ(sb.viewpoints.size(), b.viewpoints().size());
  EXPECT_TRUE(quiet.summary(1.0).viewpoints.empty());

  const std::size_t before = a.frontiers().size();
  AgentSummary early = sb;  // a summary from before the teammate stored any
  early.viewpoints.clear();
  a.receive(early);
  EXPECT_EQ(towards_door(a), towards_door(c));
  a.receive(sb);
  EXPECT_EQ(towards_door(a), 0u);
  EXPECT_EQ(a.stats().teammate_viewpoints, sb.viewpoints.size());
  EXPECT_GE(a.stats().frontiers_removed_by_teammates, 1u);
  EXPECT_LT(a.frontiers().size(), before);
  a.receive(sb);  // nothing new
  EXPECT_EQ(a.stats().teammate_viewpoints, sb.viewpoints.size());

  c.receive(sb);
  EXPECT_GE(towards_door(c), 1u);
  EXPECT_EQ(c.stats().teammate_viewpoints, 0u);
}

// A loop closure that moves every pose by d moves what is anchored to them
// by d: the frontiers' means, the viewpoints' origins and meshes, and the
// trajectory nodes shared with teammates. A closure naming an unknown pose
// changes nothing.
TEST(Agent, ALoopClosureMovesWhatIsAnchoredToThePoses) {
  AgentOptions o;
  Agent a(3, o, Vec3(3, 3, 0.15));
  feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3);
  const std::vector<core::FrontierSummary> before = a.frontiers();
  const std::vector<core::StoredViewpointInfo> views = a.viewpoints();
  const AgentSummary s0 = a.summary(1.0);
  ASSERT_FALSE(before.empty());
  ASSERT_FALSE(views.empty());
  ASSERT_FALSE(s0.trajectory.empty());
  const auto mesh0 = a.viewpoint_mesh(views.front().id);
  ASSERT_TRUE(mesh0.has_value());

  const core::PoseId last = a.latest_pose_id();
  std::vector<core::PoseCorrection> bad{{last + 1, Eigen::Isometry3d::Identity()}};
  EXPECT_FALSE(a.correct_poses(bad).ok());
  EXPECT_TRUE(a.frontiers().front().gaussian.mean.isApprox(before.front().gaussian.mean));

  const Vec3 d(0.5, -0.25, 0.0);
  std::vector<core::PoseCorrection> closure;
  for (core::PoseId id = core::boot_id_base(0) + 1; id <= last; ++id) {
    closure.push_back({id, Eigen::Translation3d(Vec3(3, 3, 0.15 + o.sensor_height_m) + d) *
                               Eigen::AngleAxisd(0.0, Vec3::UnitZ())});
  }
  const core::Status applied = a.correct_poses(closure);
  ASSERT_TRUE(applied.ok()) << applied.error().message;
  const std::vector<core::FrontierSummary> after = a.frontiers();
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].uid, before[i].uid);
    EXPECT_LT((after[i].gaussian.mean - before[i].gaussian.mean - d).norm(), 1e-6);
  }
  const auto mesh1 = a.viewpoint_mesh(views.front().id);
  ASSERT_TRUE(mesh1.has_value());
  ASSERT_EQ(mesh1->vertices.size(), mesh0->vertices.size());
  EXPECT_LT((mesh1->vertices.front() - mesh0->vertices.front() - d).norm(), 1e-4);
  EXPECT_LT((a.viewpoints().front().origin - views.front().origin - d).norm(), 1e-6);
  const AgentSummary s1 = a.summary(1.0);
  ASSERT_EQ(s1.trajectory.size(), s0.trajectory.size());
  EXPECT_LT((s1.trajectory.front().position - s0.trajectory.front().position - d).norm(), 1e-9);
}

// Every id either source makes carries the boot (docs/api.md "Identity
// across restarts"): frontier uids, viewpoint ids and pose ids.
TEST_P(BothSources, IdsCarryTheBoot) {
  AgentOptions o;
  o.frontier_source = GetParam();
  o.boot = 12;
  Agent a(7, o, Vec3(3, 3, 0.15));
  feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3);
  const std::vector<core::FrontierSummary> fs = a.frontiers();
  ASSERT_FALSE(fs.empty());
  for (const auto& f : fs) {
    EXPECT_EQ(core::boot_of_id(f.uid), 12u) << f.uid;
    EXPECT_GT(f.uid, core::boot_id_base(12));
  }
  for (const auto& v : a.viewpoints()) EXPECT_EQ(core::boot_of_id(v.id), 12u) << v.id;
  EXPECT_EQ(core::boot_of_id(a.latest_pose_id()), 12u);
  o.boot = core::kMaxBoot + 1;
  EXPECT_NE(validate(o).error().message.find("boot"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Agent, BothSources, ::testing::Values("visibility", "octomap"));

// The mission area bounds the frontiers at their source: without an area the
// doorway's frontier (mean at x = 8.2 through the door in the x = 6.15 wall;
// OctoMap's at x = 5.4, free voxels in and before the doorway) is tracked
// and chosen; with one that ends at x = 5 its points (voxels) beyond are not
// frontier points, so no frontier beyond the fence is tracked, let alone
// chosen (the room's other frontiers, if any, are inside and may be chosen).
TEST_P(BothSources, TheMissionAreaBoundsTheFrontiers) {
  for (const bool fenced : {false, true}) {
    AgentOptions o;
    o.frontier_source = GetParam();
    if (fenced) o.mission_area = std::make_pair(Vec3(0, 0, -1), Vec3(5.0, 6.3, 4));
    Agent a(1, o, Vec3(3, 3, 0.15));
    a.explore();
    feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3);
    const auto beyond = [](const core::FrontierSummary& f) { return f.gaussian.mean.x() > 5.0; };
    const std::vector<core::FrontierSummary> fs = a.frontiers();
    EXPECT_EQ(std::any_of(fs.begin(), fs.end(), beyond), !fenced);
    // The chosen frontier (by its mean), if any.
    const std::optional<core::FrontierKey> key = a.summary(1.0).goal_frontier;
    const auto chosen = std::find_if(fs.begin(), fs.end(), [&](const core::FrontierSummary& f) {
      return key && core::key_of(f) == *key;
    });
    if (fenced) {
      EXPECT_TRUE(chosen == fs.end() || !beyond(*chosen)) << chosen->gaussian.mean.transpose();
    } else {
      ASSERT_NE(chosen, fs.end());
      EXPECT_TRUE(beyond(*chosen))
          << "the doorway's frontier: " << chosen->gaussian.mean.transpose();
    }
  }
  AgentOptions bad;
  bad.mission_area = std::make_pair(Vec3(0, 0, 0), Vec3(5, 0, 3));  // flat
  EXPECT_NE(validate(bad).error().message.find("mission_area"), std::string::npos);
  bad.mission_area = std::make_pair(Vec3(-2e6, 0, 0), Vec3(5, 1, 3));  // beyond the wire's range
  EXPECT_NE(validate(bad).error().message.find("mission_area"), std::string::npos);
  AgentOptions region;
  region.octomap.region = std::make_pair(Vec3(0, 0, 0), Vec3(5, 0, 3));
  EXPECT_NE(validate(region).error().message.find("octomap.region"), std::string::npos);
  region = AgentOptions{};
  region.pipeline.frontier_region = core::Box3{Vec3(0, 0, 0), Vec3(5, 1, std::nan(""))};
  EXPECT_NE(validate(region).error().message.find("frontier_region"), std::string::npos);
}

// Frontier 1 of agent 2, with its observer and reward as a summary carries.
core::FrontierSummary mates_frontier(const Vec3& mean, const Vec3& observer, double area_m2,
                                     double reward) {
  core::FrontierSummary f;
  f.owner = 2;
  f.uid = 1;
  f.version = 1;
  f.gaussian.mean = mean;
  f.gaussian.covariance = core::Mat3::Identity() * 0.1;
  f.area_m2 = area_m2;
  f.observer = observer;
  f.reward = reward;
  return f;
}

// A teammate's frontier whose mean lies outside the area is never chosen,
// though it is by far the best on offer; without an area it is chosen.
TEST(Agent, ATeammatesFrontierOutsideTheMissionAreaIsNeverChosen) {
  for (const bool fenced : {false, true}) {
    AgentOptions o;
    if (fenced) o.mission_area = std::make_pair(Vec3(0, 0, -1), Vec3(5.0, 6.3, 4));
    Agent a(1, o, Vec3(3, 3, 0.15));
    AgentSummary mate;
    mate.id = 2;
    mate.time_s = 0.05;
    mate.position = Vec3(3.5, 3, 0.15);
    mate.frontiers = {mates_frontier(Vec3(5.6, 3.15, 1.0), Vec3(4.5, 3.15, 0.15), 50.0, 1000.0)};
    a.receive(mate);
    a.explore();
    feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3);
    const std::optional<core::FrontierKey> key = a.summary(1.0).goal_frontier;
    const bool chose_mates = key && key->owner == 2 && key->uid == 1;
    EXPECT_EQ(chose_mates, !fenced) << (fenced ? "fenced" : "open");
  }
}

// The room's doorway is the agent's best goal; a teammate heard from lately
// that stands in the doorway sees what lies beyond it first, so the agent
// takes a frontier of the teammate's on the other side instead. A summary
// older than 30 s says nothing of where the teammate is now.
TEST(Agent, ATeammateStandingOnTheWayTurnsTheAgentTheOtherWay) {
  enum class Mate { kNone, kStale, kFresh };
  for (const Mate case_ : {Mate::kNone, Mate::kStale, Mate::kFresh}) {
    AgentOptions o;
    Agent a(1, o, Vec3(3, 3, 0.15));
    feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3, 100.0);
    AgentSummary mate;
    mate.id = 2;
    mate.time_s = case_ == Mate::kStale ? 60.0 : 100.2;
    mate.position = Vec3(5.6, 3.15, 0.15);
    mate.mode = Mode::kExplore;
    mate.goal = Vec3(12.5, 3.15, 0.15);  // beyond eq. 14's 6 m from the doorway
    mate.goal_frontier = core::FrontierKey{2, 5};
    // Worth 4.8 per metre after the agent's own trajectory's discount (0.4
    // at 2 m), against the doorway's 17.3 alone and 3.5 with the teammate in
    // it (x 0.2).
    mate.frontiers = {mates_frontier(Vec3(0.5, 3.15, 1.0), Vec3(1.0, 3.15, 0.15), 2.0, 24.0)};
    if (case_ != Mate::kNone) a.receive(mate);
    a.explore();
    feed(a, room(), Vec3(3, 3, 0.15 + o.sensor_height_m), 3, 100.3);
    const AgentSummary mine = a.summary(101.0);
    ASSERT_TRUE(mine.goal_frontier) << static_cast<int>(case_);
    const bool chose_mates = mine.goal_frontier->owner == 2;
    EXPECT_EQ(chose_mates, case_ == Mate::kFresh) << static_cast<int>(case_);
    if (!chose_mates) {
      EXPECT_GT(mine.goal->x(), 4.0) << static_cast<int>(case_);
    }
  }
}

// Commands change the mode; stop hands the vehicle an empty path; bad
// targets are ignored; out-of-order scans change nothing.
TEST(Agent, CommandsAndBadSamples) {
  Agent a(1, AgentOptions{}, Vec3(3, 3, 0.15));
  const Vec3 eye(3, 3, 0.85);
  feed(a, room(), eye, 2);
  EXPECT_EQ(a.mode(), Mode::kIdle);
  a.go_to(Vec3(std::nan(""), 0, 0));
  EXPECT_EQ(a.mode(), Mode::kIdle);
  a.go_to(Vec3(4, 3, 0.15));
  EXPECT_EQ(a.mode(), Mode::kGoto);
  ASSERT_TRUE(a.goal().has_value());
  a.stop();
  EXPECT_EQ(a.mode(), Mode::kStop);
  auto p = a.take_path();
  ASSERT_TRUE(p.has_value());
  EXPECT_TRUE(p->empty());
  EXPECT_FALSE(a.take_path().has_value());  // taken once
  const std::size_t scans = a.stats().scans;
  const std::vector<Vec3f> one{Vec3f(1, 1, 1)};
  EXPECT_FALSE(a.on_scan(0.05, one, one, eye, 0.0));  // older than the last
  EXPECT_FALSE(a.on_scan(5.0, one, {}, eye, 0.0));    // sizes differ
  EXPECT_FALSE(a.on_scan(5.0, one, one, eye, std::nan("")));
  EXPECT_EQ(a.stats().scans, scans);
  a.explore_sync(30.0);
  EXPECT_EQ(a.mode(), Mode::kExploreSync);
  EXPECT_EQ(a.sync_phase(), SyncPhase::kExploring);
  a.return_home();
  EXPECT_EQ(a.mode(), Mode::kReturnHome);
}

// A vehicle stopped by something its map does not show (a door frame the
// base brushes) backs off the way it came, then plans again; blocked a third
// time at the same place, the goto is given up.
TEST(Agent, ABlockedVehicleBacksOffTheWayItCame) {
  const Scene scene = room();
  const std::vector<Vec3f> samples = scene.sample(0.04);
  AgentOptions o;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.go_to(Vec3(5, 3, 0.15));
  double t = 0.0;
  const Vec3 base = drive_along_x(a, scene, samples, o.sensor_height_m, t, 1.5, 15);  // 1.5 m
  ASSERT_EQ(a.mode(), Mode::kGoto);
  (void)a.take_path();
  for (int block = 1; block <= 3; ++block) {
    a.on_motion(t, MotionFeedback{false, true, base + Vec3(0.05, 0, 0)});
    const auto path = a.take_path();
    ASSERT_TRUE(path.has_value()) << "block " << block;
    if (block < 3) {
      ASSERT_GE(path->size(), 2u);
      EXPECT_LT((path->front() - base).norm(), 1e-9);
      // Back along y = 3 to at least 0.6 m behind, never ahead.
      for (const Vec3& q : *path) {
        EXPECT_NEAR(q.y(), 3.0, 1e-9);
        EXPECT_LE(q.x(), base.x() + 1e-9);
      }
      EXPECT_GE((path->back() - base).norm(), 0.6);
      EXPECT_LT((path->back() - base).norm(), 0.8);
    } else {
      EXPECT_TRUE(path->empty());  // the goto is given up: the vehicle stops
    }
  }
  EXPECT_EQ(a.mode(), Mode::kIdle);
  EXPECT_EQ(a.stats().goals_failed, 1u);
}

// A goto given before the map knows the way is planned again as scans come
// in; one that makes no progress (a point 3 m under the floor: the only
// "path" is the topometric map's straight leg from where the agent stands)
// is given up after 60 s, and the agent idles.
TEST(Agent, AGotoIsPlannedAgainAsTheMapGrowsAndGivenUpWithoutProgress) {
  const Scene scene = room();
  const Vec3 home(1.5, 3, 0.15);
  const Vec3 eye = home + Vec3(0, 0, AgentOptions{}.sensor_height_m);
  const std::vector<Vec3f> pts = scene.visible_from(scene.sample(0.04), eye);
  const std::vector<Vec3f> origins(pts.size(), eye.cast<float>());
  Agent a(1, AgentOptions{}, home);
  a.go_to(Vec3(5, 3, 0.15));
  ASSERT_EQ(a.mode(), Mode::kGoto);
  auto first = a.take_path();
  ASSERT_TRUE(first.has_value());
  EXPECT_TRUE(first->empty());  // nothing sensed yet
  double t = 0.0;
  std::optional<std::vector<Vec3>> path;
  for (int i = 0; i < 30 && !(path && !path->empty()); ++i) {
    (void)a.on_scan(t += 0.1, pts, origins, eye, 0.0);
    path = a.take_path();
  }
  ASSERT_TRUE(path && path->size() >= 2);
  EXPECT_LT((path->back() - Vec3(5, 3, 0.15)).head<2>().norm(), 0.5);

  a.go_to(Vec3(3, 3, -3.0));
  ASSERT_EQ(a.mode(), Mode::kGoto);
  const double start = t;
  while (a.mode() == Mode::kGoto && t < start + 70.0) {
    (void)a.on_scan(t += 0.5, pts, origins, eye, 0.0);
    if (auto p = a.take_path(); p && !p->empty()) {
      a.on_motion(t, MotionFeedback{true, false, std::nullopt});  // "arrived", not moved
    }
  }
  EXPECT_EQ(a.mode(), Mode::kIdle);
  EXPECT_GT(t, start + 59.0);
  EXPECT_LT(t, start + 62.0);
}

// Exploring, the goal is a frontier: the first two blocks at one place back
// off, the third fails the goal; a block far from the last counts afresh.
TEST(Agent, AFrontierGoalFailsOnTheThirdBlockAtOnePlace) {
  const Scene scene = room();
  const std::vector<Vec3f> samples = scene.sample(0.04);
  AgentOptions o;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.explore();
  double t = 0.0;
  auto drive = [&](double x0, int steps) {
    (void)drive_along_x(a, scene, samples, o.sensor_height_m, t, x0, steps);
  };
  drive(1.5, 10);
  ASSERT_TRUE(a.goal().has_value());  // the doorway's frontier
  ASSERT_EQ(a.stats().goals_failed, 0u);
  const MotionFeedback blocked{false, true, std::nullopt};
  a.on_motion(t, blocked);
  a.on_motion(t, blocked);
  EXPECT_EQ(a.stats().goals_failed, 0u);  // backed off twice
  a.on_motion(t, blocked);
  EXPECT_EQ(a.stats().goals_failed, 1u);
  // Elsewhere (more than 2 m on), one block backs off again.
  drive(3.0, 25);
  const std::size_t failed = a.stats().goals_failed;
  ASSERT_TRUE(a.goal().has_value());
  a.on_motion(t, blocked);
  EXPECT_EQ(a.stats().goals_failed, failed);
}

// Whether a path passes over a box's outline grown by 0.1 m. (Its far faces
// are not seen from the side the robot comes from: only the outline is
// kept clear of.)
bool crosses(const std::vector<Vec3>& path, const Box& box) {
  return std::any_of(path.begin(), path.end(), [&](const Vec3& q) {
    return q.x() > box.lo.x() - 0.1 && q.x() < box.hi.x() + 0.1 && q.y() > box.lo.y() - 0.1 &&
           q.y() < box.hi.y() + 0.1;
  });
}

// A box on the way from the room's middle to its doorway, and the room with it.
Box in_the_way() { return Box{Vec3(4.0, 2.6, 0.15), Vec3(4.6, 3.4, 1.2)}; }
Scene room_with(const Box& box) {
  Scene s = room();
  s.add_box(box);
  return s;
}

// A path the map loses ahead of the base (a box seen only once the robot is
// on its way) is planned again at the next update, not when the replan
// period runs out, and the new one goes round the box.
TEST(Agent, APathTheMapLosesAheadIsPlannedAgain) {
  const Scene open_room = room();
  const Box box = in_the_way();
  const Scene with_box = room_with(box);
  AgentOptions o;
  o.replan_period_s = 600.0;  // only a lost path makes it plan again
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.explore();
  double t = 0.0;
  (void)drive_along_x(a, open_room, open_room.sample(0.04), o.sensor_height_m, t, 1.5, 10);
  const auto goal = a.goal();
  ASSERT_TRUE(goal.has_value());  // the doorway's frontier
  auto first = a.take_path();
  ASSERT_TRUE(first && first->size() >= 2);
  auto through_box = [&](const std::vector<Vec3>& path) { return crosses(path, box); };
  ASSERT_TRUE(through_box(*first));  // straight along y = 3
  // With nothing new on the way, the path is kept.
  (void)drive_along_x(a, open_room, open_room.sample(0.04), o.sensor_height_m, t, 1.5, 10);
  ASSERT_TRUE(a.goal().has_value());
  ASSERT_LT((*a.goal() - *goal).norm(), 0.5);
  EXPECT_FALSE(a.take_path().has_value());
  (void)drive_along_x(a, with_box, with_box.sample(0.04), o.sensor_height_m, t, 2.6, 10);
  ASSERT_TRUE(a.goal().has_value());
  ASSERT_LT((*a.goal() - *goal).norm(), 0.5);  // the same goal: only the path changed
  const auto second = a.take_path();
  ASSERT_TRUE(second && second->size() >= 2);
  EXPECT_FALSE(through_box(*second));
}

// The ground stage on its own thread (AgentOptions::concurrent_ground) gives
// what it gives on the caller's: the same frontiers, observers, goals and
// paths update after update; and the observers and the path see the map that
// update built (a box seen at an update makes that update's path go round it).
TEST(Agent, TheGroundStageOnASecondThreadChangesNothing) {
  const Scene open_room = room();
  const Box box = in_the_way();
  const Scene with_box = room_with(box);
  AgentOptions serial;
  serial.concurrent_ground = false;
  AgentOptions concurrent;
  concurrent.concurrent_ground = true;
  Agent a(1, serial, Vec3(1.5, 3, 0.15));
  Agent b(1, concurrent, Vec3(1.5, 3, 0.15));
  a.explore();
  b.explore();
  double ta = 0.0, tb = 0.0;
  // Compares the two and returns the concurrent agent's new path.
  auto same = [&](const char* what) {
    SCOPED_TRACE(what);
    const AgentStats sa = a.stats(), sb = b.stats();
    EXPECT_GE(sb.updates, 1u);
    EXPECT_EQ(sa.updates, sb.updates);
    EXPECT_EQ(sa.frontiers, sb.frontiers);
    EXPECT_EQ(sa.paths_planned, sb.paths_planned);
    EXPECT_EQ(a.goal(), b.goal());
    const auto fa = a.frontiers(), fb = b.frontiers();
    EXPECT_EQ(fa.size(), fb.size());
    for (std::size_t i = 0; i < std::min(fa.size(), fb.size()); ++i) {
      EXPECT_EQ(fa[i].uid, fb[i].uid);
      EXPECT_EQ(fa[i].gaussian.mean, fb[i].gaussian.mean);
      EXPECT_EQ(fa[i].observer, fb[i].observer);
      EXPECT_EQ(fa[i].reward, fb[i].reward);
    }
    const auto pa = a.take_path();
    const auto pb = b.take_path();
    EXPECT_EQ(pa, pb);
    return pb;
  };
  const auto open_samples = open_room.sample(0.04);
  (void)drive_along_x(a, open_room, open_samples, serial.sensor_height_m, ta, 1.5, 10);
  (void)drive_along_x(b, open_room, open_samples, concurrent.sensor_height_m, tb, 1.5, 10);
  const auto first = same("the open room");
  ASSERT_TRUE(first && first->size() >= 2);
  ASSERT_TRUE(crosses(*first, box));  // straight along y = 3
  const auto box_samples = with_box.sample(0.04);
  (void)drive_along_x(a, with_box, box_samples, serial.sensor_height_m, ta, 2.6, 10);
  (void)drive_along_x(b, with_box, box_samples, concurrent.sensor_height_m, tb, 2.6, 10);
  const auto second = same("with the box");
  ASSERT_TRUE(second && second->size() >= 2);
  EXPECT_FALSE(crosses(*second, box));
}

// Between updates (the robot stands, so none runs), the ground near the
// base is rebuilt at every scan: a box seen then makes the path planned
// again round it at once.
TEST(Agent, AnObstacleSeenBetweenUpdatesMakesThePathPlannedAgain) {
  const Scene open_room = room();
  const Box box = in_the_way();
  const Scene with_box = room_with(box);
  AgentOptions o;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.explore();
  double t = 0.0;
  const Vec3 base =
      drive_along_x(a, open_room, open_room.sample(0.04), o.sensor_height_m, t, 1.5, 10);
  ASSERT_TRUE(a.goal().has_value());
  const auto first = a.take_path();
  ASSERT_TRUE(first && first->size() >= 2);
  ASSERT_TRUE(crosses(*first, box));
  const std::size_t updates = a.stats().updates;
  const Vec3 eye = base + Vec3(0, 0, o.sensor_height_m);
  const std::vector<Vec3f> pts = with_box.visible_from(with_box.sample(0.04), eye);
  std::optional<std::vector<Vec3>> second;
  for (int i = 0; i < 3 && !second; ++i) {
    (void)a.on_scan(t += 0.1, pts, std::vector<Vec3f>(pts.size(), eye.cast<float>()), eye, 0.0);
    second = a.take_path();
  }
  EXPECT_EQ(a.stats().updates, updates);  // no update ran
  ASSERT_TRUE(second && second->size() >= 2);
  EXPECT_FALSE(crosses(*second, box));
}

// Planned again at every update (the default replan period), a path to the
// same goal is handed over only when it beats what is left of the one
// followed by 1 m and 10 %: nearly equal routes do not take turns.
TEST(Agent, APathNoShorterThanWhatIsLeftOfItIsKept) {
  const Scene open_room = room();
  const std::vector<Vec3f> samples = open_room.sample(0.04);
  AgentOptions o;
  o.schedule.min_distance_m = 0.5;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.explore();
  double t = 0.0;
  (void)drive_along_x(a, open_room, samples, o.sensor_height_m, t, 1.5, 10);
  const auto goal = a.goal();
  ASSERT_TRUE(goal.has_value());  // the doorway's frontier
  ASSERT_TRUE(a.take_path().has_value());
  const std::size_t planned = a.stats().paths_planned;
  const std::size_t updates = a.stats().updates;
  // The same stretch again (updates every 0.5 m): nothing new.
  (void)drive_along_x(a, open_room, samples, o.sensor_height_m, t, 1.5, 10);
  ASSERT_GT(a.stats().updates, updates);
  ASSERT_TRUE(a.goal().has_value());
  ASSERT_LT((*a.goal() - *goal).norm(), 0.5);
  EXPECT_GT(a.stats().paths_planned, planned);  // planned again ...
  EXPECT_FALSE(a.take_path().has_value());      // ... and the path followed kept
}

// ... but a path clearly shorter than what is left is handed over: floor
// first hidden (not seen, so not traversable) makes the first path go round
// it; once seen, the straight way beats the detour.
TEST(Agent, AClearlyShorterPathReplacesTheOneFollowed) {
  const Scene open_room = room();
  const std::vector<Vec3f> samples = open_room.sample(0.04);
  AgentOptions o;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  a.explore();
  const Vec3 base(1.5, 3, 0.15);
  const Vec3 eye = base + Vec3(0, 0, o.sensor_height_m);
  std::vector<Vec3f> pts = open_room.visible_from(samples, eye);
  std::erase_if(pts, [](const Vec3f& p) {  // a patch of floor across the way
    return p.z() < 0.2f && p.x() > 2.5f && p.x() < 4.5f && p.y() > 1.2f && p.y() < 4.8f;
  });
  double t = 0.0;
  for (int i = 0; i < 3; ++i) {
    (void)a.on_scan(t += 0.1, pts, std::vector<Vec3f>(pts.size(), eye.cast<float>()), eye, 0.0);
  }
  const auto goal = a.goal();
  ASSERT_TRUE(goal.has_value());
  const auto first = a.take_path();
  ASSERT_TRUE(first && first->size() >= 2);
  auto length = [](const std::vector<Vec3>& p, std::size_t from) {
    double l = 0.0;
    for (std::size_t i = from + 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
    return l;
  };
  ASSERT_GT(length(*first, 0), (*goal - base).norm() + 1.5);  // round the patch
  // Along the first path for 1.2 m (an update runs), now seeing the patch.
  std::size_t k = 0;
  std::optional<std::vector<Vec3>> second;
  while (k + 1 < first->size() && length(*first, 0) - length(*first, k) < 1.2 && !second) {
    ++k;
    const Vec3 e = (*first)[k] + Vec3(0, 0, o.sensor_height_m);
    const std::vector<Vec3f> seen = open_room.visible_from(samples, e);
    (void)a.on_scan(t += 0.1, seen, std::vector<Vec3f>(seen.size(), e.cast<float>()), e, 0.0);
    second = a.take_path();
  }
  ASSERT_TRUE(a.goal().has_value());
  ASSERT_LT((*a.goal() - *goal).norm(), 0.5);  // the same goal
  ASSERT_TRUE(second && second->size() >= 2);
  EXPECT_LT(length(*second, 0) + 1.0, length(*first, k));
}

// The same for a goto: its path, kept while the vehicle follows it, is
// planned again once the map loses a cell of it ahead.
TEST(Agent, AGotoPathTheMapLosesAheadIsPlannedAgain) {
  const Scene open_room = room();
  const Box box = in_the_way();
  const Scene with_box = room_with(box);
  AgentOptions o;
  Agent a(1, o, Vec3(1.5, 3, 0.15));
  double t = 0.0;
  (void)drive_along_x(a, open_room, open_room.sample(0.04), o.sensor_height_m, t, 1.5, 5);
  a.go_to(Vec3(5.5, 3, 0.15));
  ASSERT_EQ(a.mode(), Mode::kGoto);
  const auto first = a.take_path();
  ASSERT_TRUE(first && first->size() >= 2);
  auto through_box = [&](const std::vector<Vec3>& path) { return crosses(path, box); };

  ASSERT_TRUE(through_box(*first));
  (void)drive_along_x(a, open_room, open_room.sample(0.04), o.sensor_height_m, t, 1.6, 5);
  EXPECT_FALSE(a.take_path().has_value());  // nothing new: the path is kept
  (void)drive_along_x(a, with_box, with_box.sample(0.04), o.sensor_height_m, t, 2.2, 10);
  ASSERT_EQ(a.mode(), Mode::kGoto);
  const auto second = a.take_path();
  ASSERT_TRUE(second && second->size() >= 2);
  EXPECT_FALSE(through_box(*second));
}

}  // namespace
}  // namespace sightline::agent
