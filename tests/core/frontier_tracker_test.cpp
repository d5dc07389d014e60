// Sequential frontier update (paper III-B, eq. 9, Algorithm 2) and SLAM
// anchoring: NotVis on constructed geometry, clustering and the KL assignment
// against brute force, pose corrections, and walks through analytic scenes.
#include "sightline/core/frontier_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "scenes.h"
#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/update_scheduler.h"

namespace sightline::core {
namespace {

// ---------------------------------------------------------------------------
// Constructed geometry.

// A closed axis-aligned box as 12 triangles: the mesh of a viewpoint inside it.
TriangleMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                            i & 4 ? hi.z() : lo.z());
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// A candidate frontier made of `corners` (all frontier points) and triangles.
Frontier make_frontier(std::vector<Vec3> vertices, std::vector<Triangle> triangles,
                       std::vector<std::int32_t> frontier_points) {
  Frontier f;
  f.vertices = std::move(vertices);
  f.triangles = std::move(triangles);
  f.frontier_points = std::move(frontier_points);
  for (const Triangle& t : f.triangles) {
    f.area_m2 += triangle_area(f.vertices[t[0]], f.vertices[t[1]], f.vertices[t[2]]);
  }
  f.gaussian = fit_gaussian(f.vertices);
  return f;
}

// A square patch c +- u +- v of two triangles, every corner a frontier point.
Frontier square(const Vec3& c, const Vec3& u, const Vec3& v) {
  return make_frontier({c - u - v, c + u - v, c + u + v, c - u + v}, {{0, 1, 2}, {0, 2, 3}},
                       {0, 1, 2, 3});
}

ViewpointFrontiers make_view(const Vec3& origin, const TriangleMesh& mesh,
                             std::vector<Frontier> candidates = {}) {
  ViewpointFrontiers vf;
  vf.viewpoint = origin;
  vf.mesh.vertices = mesh.vertices;
  vf.mesh.triangles = mesh.triangles;
  vf.frontiers = std::move(candidates);
  return vf;
}

StarMeshIndex index_of(const Vec3& origin, const TriangleMesh& mesh) {
  std::vector<Vec3f> v;
  for (const Vec3& p : mesh.vertices) v.push_back(p.cast<float>());
  return StarMeshIndex(origin, std::move(v), mesh.triangles);
}

// An agent's trajectory and tracker; each feed() adds a pose at the view.
class Rig {
 public:
  explicit Rig(const TrackerOptions& options = {}) : tracker(traj, options) {}
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  UpdateReport feed(const ViewpointFrontiers& vf, bool store) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = vf.viewpoint;
    return feed(vf, store, pose);
  }
  UpdateReport feed(const ViewpointFrontiers& vf, bool store, const Eigen::Isometry3d& pose) {
    EXPECT_TRUE(traj.add(next_id, time_s, pose).ok());
    auto r = tracker.update(vf, next_id, time_s, store);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    last_id = next_id;
    ++next_id;
    time_s += 1.0;
    return r.ok() ? std::move(r).value() : UpdateReport{};
  }

  Trajectory traj;
  FrontierTracker tracker;
  PoseId next_id = 1;
  PoseId last_id = 0;
  double time_s = 0.0;
};

// ---------------------------------------------------------------------------
// Options.

TEST(TrackerOptions, DefaultsAndValidation) {
  const TrackerOptions o;
  EXPECT_DOUBLE_EQ(o.visibility_margin_m, 0.005);  // eta_vis
  EXPECT_DOUBLE_EQ(o.max_range_m, 9.0);            // d_max
  EXPECT_DOUBLE_EQ(o.min_area_m2, 0.2);            // eta_area
  EXPECT_TRUE(validate(o).ok());
  const auto message = [](const TrackerOptions& x) {
    const Status s = validate(x);
    return s.ok() ? std::string() : s.error().message;
  };
  TrackerOptions bad;
  bad.max_range_m = 0;
  EXPECT_NE(message(bad).find("max_range_m"), std::string::npos);
  bad = {};
  bad.kl_min_sigma_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(bad).find("kl_min_sigma_m"), std::string::npos);
  bad = {};
  bad.max_kl_cost = 0;
  EXPECT_NE(message(bad).find("max_kl_cost"), std::string::npos);
  bad = {};
  bad.max_viewpoints = 0;
  EXPECT_NE(message(bad).find("max_viewpoints"), std::string::npos);
  bad = {};
  bad.cluster_tolerance_m = -1;
  EXPECT_NE(message(bad).find("cluster_tolerance_m"), std::string::npos);
  bad = {};
  bad.supersede_distance_m = 11;
  EXPECT_NE(message(bad).find("supersede_distance_m"), std::string::npos);
  const Trajectory t;
  EXPECT_THROW(FrontierTracker(t, bad), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// NotVis (eq. 9) on constructed geometry: a viewpoint at the origin inside an
// 8 m box.

const Vec3 kLo(-4, -4, -4);
const Vec3 kHi(4, 4, 4);

TEST(NotVis, FrontierInsideTheVisibleVolumeLosesItsTriangles) {
  const StarMeshIndex view = index_of(Vec3::Zero(), box_mesh(kLo, kHi));
  Frontier f = square(Vec3(2, 1, 0.5), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  const NotVisCounts c = apply_not_vis(f, view, 0.005, 9.0);
  EXPECT_TRUE(c.in_range);
  EXPECT_EQ(c.triangles_removed, 2u);
  EXPECT_EQ(c.tests, 4u);  // each frontier point once
  EXPECT_TRUE(f.triangles.empty());
  EXPECT_TRUE(f.vertices.empty());
  EXPECT_TRUE(f.frontier_points.empty());
  EXPECT_DOUBLE_EQ(f.area_m2, 0.0);
}

TEST(NotVis, FrontierBehindAWallKeepsItsTriangles) {
  const StarMeshIndex view = index_of(Vec3::Zero(), box_mesh(kLo, kHi));
  Frontier f = square(Vec3(5, 1, 0.5), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));  // beyond x = 4
  const Frontier before = f;
  const NotVisCounts c = apply_not_vis(f, view, 0.005, 9.0);
  EXPECT_TRUE(c.in_range);
  EXPECT_EQ(c.triangles_removed, 0u);
  EXPECT_EQ(f.triangles, before.triangles);
  EXPECT_EQ(f.vertices, before.vertices);
}

TEST(NotVis, ATriangleGoesOnlyWhenAllItsFrontierPointsAreObserved) {
  const StarMeshIndex view = index_of(Vec3::Zero(), box_mesh(kLo, kHi));
  // Triangle 0 inside; triangle 1 shares an edge and has a vertex behind the
  // +x wall; triangle 2 is inside with a vertex that is not a frontier point
  // behind the wall (only frontier points are tested).
  Frontier f = make_frontier({Vec3(3, 0, 0), Vec3(3, 1, 0), Vec3(3, 0, 1), Vec3(5, 1, 1),
                              Vec3(2, -1, 0), Vec3(2, -2, 0), Vec3(6, -1.5, 1)},
                             {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}}, {0, 1, 2, 3, 4, 5});
  f.mesh_vertices = {10, 11, 12, 13, 14, 15, 16};
  f.mesh_triangles = {20, 21, 22};
  const NotVisCounts c = apply_not_vis(f, view, 0.005, 9.0);
  EXPECT_EQ(c.triangles_removed, 2u);
  ASSERT_EQ(f.triangles.size(), 1u);
  // V_f and F_f shrink to the remaining triangle; the mesh mapping follows.
  ASSERT_EQ(f.vertices.size(), 3u);
  EXPECT_EQ(f.vertices[f.triangles[0][1]], Vec3(5, 1, 1));
  EXPECT_EQ(f.frontier_points.size(), 3u);
  EXPECT_EQ(f.mesh_triangles, std::vector<std::int32_t>({21}));
  EXPECT_EQ(f.mesh_vertices, std::vector<std::int32_t>({11, 13, 12}));
  EXPECT_NEAR(f.area_m2, triangle_area(Vec3(3, 1, 0), Vec3(5, 1, 1), Vec3(3, 0, 1)), 1e-12);
}

TEST(NotVis, TheEtaVisMarginSeparatesFourFromSixMillimetres) {
  const StarMeshIndex view = index_of(Vec3::Zero(), box_mesh(kLo, kHi));
  // Frontier points on rays towards the +x wall (x = 4), each `gap` short of
  // the wall along its own ray (the wall is hit at t = 4 / d.x).
  const std::vector<Vec3> dirs = {Vec3(1, 0.3, 0).normalized(), Vec3(1, -0.3, 0.2).normalized(),
                                  Vec3(1, 0, -0.3).normalized()};
  const auto at_gap = [&](double gap) {
    std::vector<Vec3> v;
    for (const Vec3& d : dirs) v.push_back(d * (4.0 / d.x() - gap));
    return make_frontier(v, {{0, 1, 2}}, {0, 1, 2});
  };
  for (const Vec3& d : dirs) {
    ASSERT_TRUE(view.first_hit(d * 3.0).has_value());
    EXPECT_NEAR(*view.first_hit(d * 3.0), 4.0 / d.x(), 1e-6);
  }
  Frontier four = at_gap(0.004);
  EXPECT_EQ(apply_not_vis(four, view, 0.005, 9.0).triangles_removed, 0u);
  Frontier six = at_gap(0.006);
  EXPECT_EQ(apply_not_vis(six, view, 0.005, 9.0).triangles_removed, 1u);

  // The same through the tracker's step (a): a stored viewpoint and a later
  // candidate 4 mm / 6 mm in front of its wall.
  for (const double gap : {0.004, 0.006}) {
    Rig rig;
    rig.feed(make_view(Vec3::Zero(), box_mesh(kLo, kHi)), true);
    const Frontier cand = at_gap(gap);
    ASSERT_GT(cand.area_m2, 0.2);
    // The second viewpoint is far away and sees nothing of the first box.
    const Vec3 far(0, 30, 0);
    const UpdateReport r = rig.feed(make_view(far, box_mesh(far + kLo, far + kHi), {cand}), false);
    EXPECT_EQ(r.viewpoints_consulted, 1u);
    EXPECT_EQ(r.added.size(), gap < 0.005 ? 1u : 0u) << "gap " << gap;
    EXPECT_EQ(r.candidate_triangles_removed, gap < 0.005 ? 0u : 1u);
  }
}

TEST(NotVis, RangeCullingSkipsFrontiersBeyondDmax) {
  const StarMeshIndex view =
      index_of(Vec3::Zero(), box_mesh(Vec3::Constant(-20), Vec3::Constant(20)));
  Frontier f = square(Vec3(9.5, 0, 0), Vec3(0, 0.3, 0), Vec3(0, 0, 0.3));  // all beyond 9 m
  const NotVisCounts c = apply_not_vis(f, view, 0.005, 9.0);
  EXPECT_FALSE(c.in_range);
  EXPECT_EQ(c.tests, 0u);
  EXPECT_EQ(f.triangles.size(), 2u);
  // Within range of a larger d_max, it is observed.
  EXPECT_EQ(apply_not_vis(f, view, 0.005, 12.0).triangles_removed, 2u);
}

TEST(NotVis, TransformMapsTheFrontierIntoTheViewFrame) {
  // The view was built in a frame shifted by +10 m in x; the frontier is given
  // in the world frame.
  const Vec3 shift(10, 0, 0);
  const StarMeshIndex view = index_of(shift, box_mesh(shift + kLo, shift + kHi));
  Eigen::Isometry3d to_view = Eigen::Isometry3d::Identity();
  to_view.translation() = shift;
  Frontier inside = square(Vec3(2, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  EXPECT_EQ(apply_not_vis(inside, view, 0.005, 9.0, to_view).triangles_removed, 2u);
  Frontier untransformed = square(Vec3(2, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  EXPECT_EQ(apply_not_vis(untransformed, view, 0.005, 9.0).triangles_removed, 0u);
}

// Steps (a) and (b) in the tracker on constructed viewpoints.
TEST(FrontierTracker, NewCandidatesAreTestedAgainstStoredViewpoints) {
  Rig rig;
  rig.feed(make_view(Vec3::Zero(), box_mesh(kLo, kHi)), true);
  ASSERT_EQ(rig.tracker.viewpoint_count(), 1u);
  // From a second viewpoint 7 m away, two candidates: one inside the first
  // box (already observed), one behind its +y wall.
  const Vec3 b(0, 7, 0);
  const Frontier inside = square(Vec3(0, 3, 0), Vec3(0.5, 0, 0), Vec3(0, 0, 0.5));
  const Frontier behind = square(Vec3(0, 5, 0), Vec3(0.5, 0, 0), Vec3(0, 0, 0.5));
  const UpdateReport r = rig.feed(
      make_view(b, box_mesh(b + Vec3(-1, -1, -1), b + Vec3(1, 1, 1)), {inside, behind}), false);
  EXPECT_EQ(r.candidates, 2u);
  EXPECT_EQ(r.candidate_triangles, 4u);
  EXPECT_EQ(r.candidate_triangles_removed, 2u);
  EXPECT_EQ(r.viewpoints_consulted, 1u);
  ASSERT_EQ(r.added.size(), 1u);
  const auto f = rig.tracker.frontier(r.added[0]);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->gaussian.mean.y(), 5.0, 1e-9);
  EXPECT_EQ(f->version, 1u);
  EXPECT_EQ(f->anchor, rig.last_id);
  EXPECT_NEAR(f->area_m2, 1.0, 1e-9);
}

TEST(FrontierTracker, OldFrontiersObservedByTheNewViewpointAreRemoved) {
  Rig rig;
  // A frontier seen from far away (its viewpoint's box does not contain it).
  const Vec3 a(0, -20, 0);
  const Frontier f = square(Vec3(1, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  const UpdateReport r1 = rig.feed(make_view(a, box_mesh(a + kLo, a + kHi), {f}), true);
  ASSERT_EQ(r1.added.size(), 1u);
  // A viewpoint whose box contains it: every triangle observed, the frontier
  // is updated, no cluster matches it, so it is removed.
  const UpdateReport r2 = rig.feed(make_view(Vec3::Zero(), box_mesh(kLo, kHi)), false);
  EXPECT_EQ(r2.old_frontiers_in_range, 1u);
  EXPECT_EQ(r2.old_frontiers_updated, 1u);
  EXPECT_EQ(r2.old_triangles_removed, 2u);
  EXPECT_EQ(r2.removed, r1.added);
  EXPECT_EQ(rig.tracker.frontier_count(), 0u);
  EXPECT_FALSE(rig.tracker.frontier(r1.added[0]).has_value());
}

// A teammate's viewpoint (observe_from) removes what it observed of the
// frontiers as the tracker's own new viewpoint would, trims a frontier it
// saw part of (its uid kept), leaves those it did not see or that lie out of
// range, stores nothing and adds no candidate; bad input changes nothing.
TEST(FrontierTracker, ATeammatesViewpointRemovesWhatItObserved) {
  Rig rig;
  const Vec3 a(0, -20, 0);
  // For a teammate at the origin in the box kLo..kHi: a frontier inside the
  // box (seen); a strip in the plane y = 2 from x = 3 to 5, across the box's
  // wall at x = 4, whose first quad lies inside (partly seen); one outside
  // the wall (behind it); one on the wall itself (on the teammate's mesh:
  // not observed, though within the supersede distance); one 40 m away (out
  // of range).
  const Frontier seen = square(Vec3(1, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  std::vector<Vec3> strip_vertices;
  for (const double x : {3.0, 3.5, 4.5, 5.0}) {
    strip_vertices.emplace_back(x, 2, -0.5);
    strip_vertices.emplace_back(x, 2, 0.5);
  }
  const Frontier strip = make_frontier(
      strip_vertices, {{0, 2, 3}, {0, 3, 1}, {2, 4, 5}, {2, 5, 3}, {4, 6, 7}, {4, 7, 5}},
      {0, 1, 2, 3, 4, 5, 6, 7});
  const Frontier behind = square(Vec3(6, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  const Frontier on_wall = square(Vec3(4, -2, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5));
  const Frontier far = square(Vec3(0, 40, 0), Vec3(0.5, 0, 0), Vec3(0, 0, 0.5));
  const UpdateReport r1 =
      rig.feed(make_view(a, box_mesh(a + kLo, a + kHi), {seen, strip, behind, on_wall, far}), true);
  ASSERT_EQ(r1.added.size(), 5u);
  const std::size_t viewpoints = rig.tracker.viewpoint_count();
  std::map<std::pair<int, int>, std::uint64_t> at;  // uid by the mean's rounded x, y
  for (const TrackedFrontier& f : rig.tracker.frontiers()) {
    at[{static_cast<int>(std::lround(f.gaussian.mean.x())),
        static_cast<int>(std::lround(f.gaussian.mean.y()))}] = f.uid;
  }
  ASSERT_EQ(at.size(), 5u);
  const std::uint64_t seen_uid = at.at({1, 0}), strip_uid = at.at({4, 2});
  const std::uint64_t behind_uid = at.at({6, 0}), wall_uid = at.at({4, -2});
  const double strip_area = rig.tracker.frontier(strip_uid)->area_m2;

  EXPECT_FALSE(rig.tracker.observe_from(Vec3::Zero(), box_mesh(kLo, kHi), 999, rig.time_s).ok());
  TriangleMesh nan = box_mesh(kLo, kHi);
  nan.vertices[0].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(rig.tracker.observe_from(Vec3::Zero(), nan, rig.last_id, rig.time_s).ok());
  EXPECT_EQ(rig.tracker.frontier_count(), 5u);

  auto r = rig.tracker.observe_from(Vec3::Zero(), box_mesh(kLo, kHi), rig.last_id, rig.time_s);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->candidates, 0u);
  EXPECT_TRUE(r->added.empty());
  EXPECT_FALSE(r->viewpoint_stored);
  EXPECT_EQ(r->old_frontiers_in_range, 4u);  // not the far one
  EXPECT_EQ(r->removed, std::vector<std::uint64_t>{seen_uid});
  ASSERT_EQ(r->updated.size(), 1u);
  EXPECT_EQ(r->updated[0].uid, strip_uid);
  const auto trimmed = rig.tracker.frontier(strip_uid);
  ASSERT_TRUE(trimmed.has_value());
  EXPECT_NEAR(trimmed->area_m2, 0.75 * strip_area, 1e-9);  // the quad inside went
  EXPECT_GT(trimmed->gaussian.mean.x(), 4.0);
  EXPECT_TRUE(rig.tracker.frontier(behind_uid).has_value());
  EXPECT_TRUE(rig.tracker.frontier(wall_uid).has_value());
  EXPECT_EQ(rig.tracker.frontier_count(), 4u);
  EXPECT_EQ(rig.tracker.viewpoint_count(), viewpoints);
}

TEST(FrontierTracker, OldFrontiersOutOfRangeAreNotTested) {
  Rig rig;
  const Vec3 a(0, -20, 0);
  rig.feed(make_view(a, box_mesh(a + kLo, a + kHi),
                     {square(Vec3(0, -9, 0), Vec3(0.5, 0, 0), Vec3(0, 0, 0.5))}),
           true);
  const Vec3 b(0, 5, 0);
  const UpdateReport r = rig.feed(make_view(b, box_mesh(b + kLo, b + kHi)), false);
  EXPECT_EQ(r.old_frontiers_in_range, 0u);
  EXPECT_EQ(r.notvis_tests, 0u);
  EXPECT_EQ(rig.tracker.frontier_count(), 1u);
}

TEST(FrontierTracker, BadInputIsAnErrorAndChangesNothing) {
  Rig rig;
  rig.feed(make_view(Vec3::Zero(), box_mesh(kLo, kHi),
                     {square(Vec3(5, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5))}),
           true);
  const std::size_t frontiers = rig.tracker.frontier_count();
  ViewpointFrontiers vf = make_view(Vec3(1, 0, 0), box_mesh(kLo, kHi));
  EXPECT_FALSE(rig.tracker.update(vf, 999, 5.0, true).ok());           // unknown anchor
  EXPECT_FALSE(rig.tracker.update(vf, rig.last_id, -1.0, true).ok());  // earlier time
  EXPECT_FALSE(
      rig.tracker.update(vf, rig.last_id, std::numeric_limits<double>::infinity(), true).ok());
  ViewpointFrontiers bad_index = vf;
  bad_index.mesh.triangles.push_back({0, 1, 99});
  EXPECT_FALSE(rig.tracker.update(bad_index, rig.last_id, 5.0, true).ok());
  ViewpointFrontiers bad_fp = vf;
  bad_fp.frontiers.push_back(square(Vec3(1, 1, 1), Vec3(0.5, 0, 0), Vec3(0, 0.5, 0)));
  bad_fp.frontiers.back().frontier_points.push_back(7);
  EXPECT_FALSE(rig.tracker.update(bad_fp, rig.last_id, 5.0, true).ok());
  ViewpointFrontiers nan = vf;
  nan.mesh.vertices[0].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(rig.tracker.update(nan, rig.last_id, 5.0, true).error().code, ErrorCode::kNonFinite);
  EXPECT_EQ(rig.tracker.frontier_count(), frontiers);
  EXPECT_EQ(rig.tracker.viewpoint_count(), 1u);
}

TEST(FrontierTracker, LimitsEvictTheOldestViewpointAndTheSmallestFrontier) {
  TrackerOptions o;
  o.max_viewpoints = 2;
  o.max_frontiers = 2;
  Rig rig(o);
  for (int i = 0; i < 3; ++i) {
    const Vec3 c(100.0 * i, 0, 0);
    // Three frontiers of areas 1, 4 and 2.25 m^2, each beyond the box.
    const UpdateReport r =
        rig.feed(make_view(c, box_mesh(c + kLo, c + kHi),
                           {square(c + Vec3(6, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5)),
                            square(c + Vec3(0, 6, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)),
                            square(c + Vec3(0, 0, 6), Vec3(0.75, 0, 0), Vec3(0, 0.75, 0))}),
                 true);
    EXPECT_EQ(r.viewpoints_evicted, i < 2 ? 0u : 1u);
    EXPECT_LE(rig.tracker.frontier_count(), 2u);
    EXPECT_LE(rig.tracker.viewpoint_count(), 2u);
  }
  const auto vps = rig.tracker.viewpoints_near(Vec3(100, 0, 0), 1000);
  ASSERT_EQ(vps.size(), 2u);
  EXPECT_EQ(vps[0].id, 1u);  // viewpoint 0 was evicted
  EXPECT_EQ(vps[1].id, 2u);
  const std::vector<StoredViewpointInfo> all = rig.tracker.viewpoints();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].id, 1u);
  EXPECT_EQ(all[1].id, 2u);
  EXPECT_FALSE(rig.tracker.viewpoint_mesh(0).has_value());
  ASSERT_TRUE(rig.tracker.viewpoint_mesh(2).has_value());
  EXPECT_EQ(rig.tracker.viewpoint_mesh(2)->triangles.size(), 12u);
  // The two largest frontiers overall (4 m^2 each, the newest dropped first
  // on a tie) survive.
  for (const TrackedFrontier& f : rig.tracker.frontiers()) EXPECT_NEAR(f.area_m2, 4.0, 1e-9);
}

TEST(FrontierTracker, TheViewpointMemoryLimitEvictsTheOldest) {
  TrackerOptions o;
  o.max_viewpoint_bytes = std::size_t{1} << 20;
  Rig rig(o);
  std::size_t evicted = 0;
  std::size_t peak = 0;
  for (int i = 0; i < 80; ++i) {
    const Vec3 c(20.0 * i, 0, 0);
    evicted += rig.feed(make_view(c, box_mesh(c + kLo, c + kHi)), true).viewpoints_evicted;
    peak = std::max(peak, rig.tracker.viewpoint_count());
  }
  EXPECT_GT(evicted, 0u);
  EXPECT_EQ(rig.tracker.viewpoint_count() + evicted, 80u);
  EXPECT_LT(peak, 80u);
  // The records and meshes stay within the limit (the grid's few bytes aside).
  EXPECT_LE(rig.tracker.viewpoint_memory_bytes(), o.max_viewpoint_bytes + 64u * peak);
  // The newest is kept, the oldest went.
  EXPECT_EQ(rig.tracker.viewpoints_near(Vec3(20.0 * 79, 0, 0), 1.0).size(), 1u);
  EXPECT_TRUE(rig.tracker.viewpoints_near(Vec3::Zero(), 1.0).empty());
}

// ---------------------------------------------------------------------------
// Clustering (c) against a brute-force implementation of the same definition.

std::vector<std::int32_t> brute_force_clusters(const std::vector<Vec3>& v,
                                               const std::vector<Triangle>& t, double tol,
                                               double dia) {
  std::vector<std::int32_t> cluster(t.size(), -1);
  auto centroid = [&](std::size_t i) { return (v[t[i][0]] + v[t[i][1]] + v[t[i][2]]) / 3.0; };
  auto touch = [&](std::size_t a, std::size_t b) {
    for (const std::int32_t x : t[a]) {
      for (const std::int32_t y : t[b]) {
        if ((v[x] - v[y]).squaredNorm() <= tol * tol) return true;
      }
    }
    return false;
  };
  std::int32_t next = 0;
  for (std::size_t seed = 0; seed < t.size(); ++seed) {
    if (cluster[seed] >= 0) continue;
    const std::int32_t id = next++;
    cluster[seed] = id;
    std::vector<std::size_t> queue = {seed};
    while (!queue.empty()) {
      const std::size_t r = queue.back();
      queue.pop_back();
      for (std::size_t x = 0; x < t.size(); ++x) {
        if (cluster[x] >= 0 || (centroid(x) - centroid(seed)).norm() > dia) continue;
        if (!touch(r, x)) continue;
        cluster[x] = id;
        queue.push_back(x);
      }
    }
  }
  return cluster;
}

TEST(ClusterTriangles, MatchesBruteForceOnRandomSoups) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Vec3> v;
    std::vector<Triangle> t;
    const int blobs = 1 + trial % 4;
    for (int b = 0; b < blobs; ++b) {
      const Vec3 c = Vec3(u(rng), u(rng), u(rng)) * 6.0;
      const int n = 5 + (trial * 7 + b * 3) % 30;
      for (int k = 0; k < n; ++k) {
        const auto base = static_cast<std::int32_t>(v.size());
        const Vec3 p = c + Vec3(u(rng), u(rng), u(rng)) * 2.0;
        v.push_back(p);
        v.push_back(p + Vec3(u(rng), u(rng), u(rng)) * 0.3);
        v.push_back(p + Vec3(u(rng), u(rng), u(rng)) * 0.3);
        // Some triangles share a vertex with the previous one.
        if (k > 0 && k % 3 == 0) {
          t.push_back({base - 1, base, base + 1});
        } else {
          t.push_back({base, base + 1, base + 2});
        }
      }
    }
    const double tol = 0.1 + 0.05 * (trial % 8);
    const double dia = trial % 2 == 0 ? 1000.0 : 2.5;
    EXPECT_EQ(cluster_triangles(v, t, tol, dia), brute_force_clusters(v, t, tol, dia))
        << "trial " << trial;
  }
}

TEST(ClusterTriangles, SharedVerticesJoinAtZeroToleranceAndTheDiameterLimitSplits) {
  // A strip of 10 triangles along x sharing vertices, 1 m per triangle.
  std::vector<Vec3> v;
  std::vector<Triangle> t;
  for (int i = 0; i <= 10; ++i) {
    v.emplace_back(i, 0, 0);
    v.emplace_back(i, 1, 0);
  }
  for (int i = 0; i < 10; ++i) t.push_back({2 * i, 2 * i + 2, 2 * i + 1});
  std::vector<std::int32_t> one(10, 0);
  EXPECT_EQ(cluster_triangles(v, t, 0.0, 100.0), one);
  // Centroids 1 m apart: a 4.5 m limit from the seed's centroid takes 5.
  const auto split = cluster_triangles(v, t, 0.0, 4.5);
  EXPECT_EQ(split, std::vector<std::int32_t>({0, 0, 0, 0, 0, 1, 1, 1, 1, 1}));
  // A far copy is its own cluster.
  v.emplace_back(50, 0, 0);
  v.emplace_back(51, 0, 0);
  v.emplace_back(50, 1, 0);
  t.push_back({22, 23, 24});
  EXPECT_EQ(cluster_triangles(v, t, 0.6, 100.0).back(), 1);
  EXPECT_TRUE(cluster_triangles(v, {}, 0.6, 100.0).empty());
}

// ---------------------------------------------------------------------------
// KL cost and the old/new assignment (d) against brute force.

Gaussian3 random_gaussian(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Gaussian3 g;
  g.mean = Vec3(u(rng), u(rng), u(rng)) * 3.0;
  Mat3 a;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) a(i, j) = u(rng);
  }
  a.col(2) *= 0.01;  // frontiers are thin patches
  g.covariance = a * a.transpose();
  return g;
}

// Minimum over all partial matchings of the sum of matched costs plus
// `unassigned` per unmatched row, pairs dearer than `unassigned` forbidden.
double brute_force_objective(const CostMatrix& c, double unassigned) {
  std::vector<char> used(c.cols, 0);
  std::function<double(std::size_t)> best = [&](std::size_t row) -> double {
    if (row == c.rows) return 0.0;
    double b = unassigned + best(row + 1);
    for (std::size_t col = 0; col < c.cols; ++col) {
      if (used[col] || !(c.at(row, col) <= unassigned)) continue;
      used[col] = 1;
      b = std::min(b, c.at(row, col) + best(row + 1));
      used[col] = 0;
    }
    return b;
  };
  return best(0);
}

TEST(FrontierCorrespondence, CostsAreTheRegularisedKlDivergence) {
  std::mt19937 rng(5);
  std::vector<Gaussian3> old_f, clusters;
  for (int i = 0; i < 3; ++i) old_f.push_back(random_gaussian(rng));
  for (int i = 0; i < 4; ++i) clusters.push_back(random_gaussian(rng));
  const CostMatrix c = correspondence_costs(old_f, clusters, 0.5);
  ASSERT_EQ(c.rows, 3u);
  ASSERT_EQ(c.cols, 4u);
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_DOUBLE_EQ(c.at(i, j), kl_divergence(old_f[i], clusters[j], 0.5));
      EXPECT_GE(c.at(i, j), 0.0);
    }
  }
  // Identity costs nothing; KL is asymmetric.
  EXPECT_NEAR(kl_divergence(old_f[0], old_f[0], 0.5), 0.0, 1e-12);
  EXPECT_GT(std::abs(c.at(0, 1) - kl_divergence(clusters[1], old_f[0], 0.5)), 1e-6);
  // A thin frontier moved d across itself costs about d^2 / (2 sigma^2): with
  // sigma = 0.5 m, 2 nats per metre squared (the basis of max_kl_cost = 8).
  Gaussian3 flat;
  flat.covariance = Vec3(1.0, 1.0, 0.0).asDiagonal();
  Gaussian3 moved = flat;
  moved.mean = Vec3(0, 0, 1.0);
  EXPECT_NEAR(kl_divergence(flat, moved, 0.5), 2.0, 1e-9);
  moved.mean = Vec3(0, 0, 2.0);
  EXPECT_NEAR(kl_divergence(flat, moved, 0.5), 8.0, 1e-9);
}

TEST(FrontierCorrespondence, AssignmentMatchesBruteForceOverAllMatchings) {
  std::mt19937 rng(17);
  int with_unmatched = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t rows = static_cast<std::size_t>(trial % 6);
    const std::size_t cols = static_cast<std::size_t>((trial / 6) % 6);
    std::vector<Gaussian3> old_f, clusters;
    for (std::size_t i = 0; i < rows; ++i) old_f.push_back(random_gaussian(rng));
    for (std::size_t j = 0; j < cols; ++j) clusters.push_back(random_gaussian(rng));
    const double max_cost = trial % 3 == 0 ? 2.0 : 8.0;
    const auto a = match_frontiers(old_f, clusters, 0.5, max_cost);
    ASSERT_TRUE(a.ok());
    const CostMatrix c = correspondence_costs(old_f, clusters, 0.5);
    ASSERT_EQ(a->row_to_col.size(), rows);
    ASSERT_EQ(a->col_to_row.size(), cols);
    double total = 0.0;
    std::size_t unmatched = 0;
    for (std::size_t i = 0; i < rows; ++i) {
      const std::int32_t j = a->row_to_col[i];
      if (j < 0) {
        ++unmatched;
        continue;
      }
      EXPECT_EQ(a->col_to_row[static_cast<std::size_t>(j)], static_cast<std::int32_t>(i));
      EXPECT_LE(c.at(i, static_cast<std::size_t>(j)), max_cost);
      total += c.at(i, static_cast<std::size_t>(j));
    }
    with_unmatched += unmatched > 0 && cols > 0 ? 1 : 0;
    EXPECT_NEAR(total, a->total_cost, 1e-9);
    EXPECT_NEAR(total + max_cost * static_cast<double>(unmatched),
                brute_force_objective(c, max_cost), 1e-9)
        << "trial " << trial << " (" << rows << " x " << cols << ")";
  }
  EXPECT_GT(with_unmatched, 10);  // the limit was exercised
}

TEST(FrontierCorrespondence, HandBuiltCases) {
  // Two old frontiers, each moved a little, plus a new one far away: each
  // keeps its partner (cost << limit), the far one stays unmatched.
  Gaussian3 a;
  a.covariance = Vec3(1.0, 0.5, 0.0).asDiagonal();
  Gaussian3 b = a;
  b.mean = Vec3(10, 0, 0);
  Gaussian3 a2 = a, b2 = b, far = a;
  a2.mean += Vec3(0.3, 0, 0.2);
  b2.mean += Vec3(-0.2, 0.1, 0.3);
  far.mean = Vec3(0, 20, 0);
  const std::vector<Gaussian3> old_f = {a, b};
  const std::vector<Gaussian3> clusters = {far, b2, a2};
  const auto m = match_frontiers(old_f, clusters, 0.5, 8.0);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->row_to_col, std::vector<std::int32_t>({2, 1}));
  EXPECT_EQ(m->col_to_row[0], -1);
  // Greedy on the cheapest pair would be wrong here: old 0 is cheapest to
  // cluster 0 (0.34 nats), but then old 1 is left with cluster 1 (4 nats);
  // the optimum pairs old 0 with cluster 1 and old 1 with cluster 0 (1.0).
  Gaussian3 p, q;
  p.covariance = q.covariance = Vec3(0.2, 0.2, 0.0).asDiagonal();
  q.mean = Vec3(1.2, 0, 0);
  Gaussian3 c0 = p, c1 = p;
  c0.mean = Vec3(0.55, 0, 0);  // between p and q, a little nearer p
  c1.mean = Vec3(-0.7, 0, 0);  // near p only
  const std::vector<Gaussian3> olds = {p, q};
  const std::vector<Gaussian3> news = {c0, c1};
  const CostMatrix cm = correspondence_costs(olds, news, 0.5);
  const auto g = match_frontiers(olds, news, 0.5, 1e3);
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(g->total_cost, brute_force_objective(cm, 1e3), 1e-9);
  EXPECT_EQ(g->row_to_col, std::vector<std::int32_t>({1, 0}));
  // Nothing to match.
  const auto none = match_frontiers({}, clusters, 0.5, 8.0);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->col_to_row, std::vector<std::int32_t>({-1, -1, -1}));
  EXPECT_FALSE(match_frontiers(old_f, clusters, 0.0, 8.0).ok());
  EXPECT_FALSE(match_frontiers(old_f, clusters, 0.5, -1.0).ok());
}

// ---------------------------------------------------------------------------
// SLAM anchoring.

Eigen::Isometry3d pose(const Vec3& t, double yaw_rad, double roll_rad = 0.0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() =
      (Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(roll_rad, Vec3::UnitX()))
          .toRotationMatrix();
  p.translation() = t;
  return p;
}

TEST(FrontierTracker, APoseCorrectionMovesAnchoredFrontiersAndViewpointsExactly) {
  Rig rig;
  const Vec3 a(2, 1, 0.5);
  const Eigen::Isometry3d pose_a = pose(a, 0.4, 0.05);
  // Two frontiers beyond the walls of the box around a.
  rig.feed(make_view(a, box_mesh(a + kLo, a + kHi),
                     {square(a + Vec3(6, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5)),
                      square(a + Vec3(0, -6, 1), Vec3(0.7, 0, 0), Vec3(0, 0, 0.4))}),
           true, pose_a);
  const PoseId anchor = rig.last_id;
  // A later pose with its own frontier, not corrected.
  const Vec3 b(40, 0, 0);
  rig.feed(make_view(b, box_mesh(b + kLo, b + kHi),
                     {square(b + Vec3(6, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 0.5))}),
           true, pose(b, 0.0));
  const std::vector<TrackedFrontier> before = rig.tracker.frontiers();
  ASSERT_EQ(before.size(), 3u);
  const Vec3 inside_a = a + Vec3(1, 1, 1);  // observed from a
  ASSERT_TRUE(rig.tracker.observed(inside_a));
  ASSERT_EQ(rig.tracker.viewpoints_near(a, 0.1).size(), 1u);
  // Its mesh, world frame: the box around a (8 corners, 12 triangles).
  const std::uint64_t view_a = rig.tracker.viewpoints_near(a, 0.1)[0].id;
  const std::optional<TriangleMesh> mesh_a = rig.tracker.viewpoint_mesh(view_a);
  ASSERT_TRUE(mesh_a.has_value());
  EXPECT_EQ(mesh_a->vertices.size(), 8u);
  EXPECT_EQ(mesh_a->triangles.size(), 12u);
  for (const Vec3& p : mesh_a->vertices) {
    EXPECT_LT((p - a).cwiseAbs().maxCoeff(), 4.0 + 1e-5) << p.transpose();
    EXPECT_GT((p - a).cwiseAbs().minCoeff(), 4.0 - 1e-5) << p.transpose();
  }

  // Loop closure: pose a moves by 3 m and turns by 0.3 rad.
  const Eigen::Isometry3d corrected = pose(a + Vec3(1, 3, -0.5), 0.7, 0.02);
  ASSERT_TRUE(rig.traj.correct(anchor, corrected).ok());
  const Eigen::Isometry3d delta = corrected * pose_a.inverse();

  const auto check = [&](const char* when) {
    const std::vector<TrackedFrontier> after = rig.tracker.frontiers();
    ASSERT_EQ(after.size(), before.size()) << when;
    for (std::size_t k = 0; k < after.size(); ++k) {
      ASSERT_EQ(after[k].uid, before[k].uid);
      ASSERT_EQ(after[k].vertices.size(), before[k].vertices.size());
      const bool moved = after[k].anchor == anchor;
      for (std::size_t i = 0; i < after[k].vertices.size(); ++i) {
        const Vec3 expected = moved ? Vec3(delta * before[k].vertices[i]) : before[k].vertices[i];
        EXPECT_LT((after[k].vertices[i] - expected).norm(), 1e-9) << when;
        EXPECT_EQ(after[k].vertex_anchors[i], after[k].anchor);
      }
      EXPECT_NEAR(after[k].area_m2, before[k].area_m2, 1e-9);
      EXPECT_LT((after[k].gaussian.mean -
                 (moved ? Vec3(delta * before[k].gaussian.mean) : before[k].gaussian.mean))
                    .norm(),
                1e-9);
    }
    // The viewpoint moved with its pose: found at the new origin, not the old;
    // what it observed moved too.
    const auto near_new = rig.tracker.viewpoints_near(delta * a, 1e-6);
    ASSERT_EQ(near_new.size(), 1u) << when;
    EXPECT_EQ(near_new[0].anchor, anchor);
    EXPECT_LT((near_new[0].origin - delta * a).norm(), 1e-9);
    EXPECT_TRUE(rig.tracker.viewpoints_near(a, 0.1).empty()) << when;
    EXPECT_TRUE(rig.tracker.observed(delta * inside_a)) << when;
    const std::optional<TriangleMesh> moved_mesh = rig.tracker.viewpoint_mesh(view_a);
    ASSERT_TRUE(moved_mesh.has_value()) << when;
    ASSERT_EQ(moved_mesh->vertices.size(), mesh_a->vertices.size());
    EXPECT_EQ(moved_mesh->triangles, mesh_a->triangles);
    for (std::size_t i = 0; i < mesh_a->vertices.size(); ++i) {
      EXPECT_LT((moved_mesh->vertices[i] - delta * mesh_a->vertices[i]).norm(), 1e-9) << when;
    }
    const auto summaries = rig.tracker.summaries(7);
    ASSERT_EQ(summaries.size(), after.size());
    for (std::size_t k = 0; k < summaries.size(); ++k) {
      EXPECT_EQ(summaries[k].owner, 7u);
      EXPECT_EQ(summaries[k].uid, after[k].uid);
      EXPECT_LT((summaries[k].gaussian.mean - after[k].gaussian.mean).norm(), 1e-9);
      EXPECT_FALSE(summaries[k].observer.has_value());
    }
  };
  check("before the next update");  // stale caches: computed from the trajectory
  // An update elsewhere refreshes the caches (and the viewpoint grid).
  const Vec3 c(80, 0, 0);
  rig.feed(make_view(c, box_mesh(c + kLo, c + kHi)), false);
  check("after the next update");
}

TEST(FrontierTracker, RemnantsKeepTheirOwnAnchor) {
  // An old frontier of two triangles; a second viewpoint observes one of
  // them and sees a new candidate touching the other. The re-clustered
  // frontier keeps the old vertices on the old pose and the new on the new.
  Rig rig;
  const Vec3 a(-20, 0, 0);
  const Frontier old_f =
      make_frontier({Vec3(3, 0, 0), Vec3(3, 1, 0), Vec3(3, 0, 1), Vec3(5, 1, 1), Vec3(5, 0, 2)},
                    {{0, 1, 2}, {1, 3, 2}, {2, 3, 4}}, {0, 1, 2, 3, 4});
  rig.feed(make_view(a, box_mesh(a + kLo, a + kHi), {old_f}), true);
  const PoseId pa = rig.last_id;
  const Frontier cand =
      make_frontier({Vec3(5.2, 1, 1), Vec3(5.2, 2, 1), Vec3(5.2, 1, 2)}, {{0, 1, 2}}, {0, 1, 2});
  const UpdateReport r = rig.feed(make_view(Vec3::Zero(), box_mesh(kLo, kHi), {cand}), false);
  const PoseId pb = rig.last_id;
  ASSERT_EQ(r.updated.size(), 1u);
  EXPECT_EQ(r.updated[0].version, 2u);
  const auto f = rig.tracker.frontier(r.updated[0].uid);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->triangles.size(), 3u);  // two remnants and the candidate
  EXPECT_EQ(f->anchor, pb);
  std::set<PoseId> anchors(f->vertex_anchors.begin(), f->vertex_anchors.end());
  EXPECT_EQ(anchors, std::set<PoseId>({pa, pb}));
  // Correct only pose a: only the remnant's vertices move.
  const Eigen::Isometry3d shift = pose(a + Vec3(0, 0, 1), 0.0);
  ASSERT_TRUE(rig.traj.correct(pa, shift).ok());
  const auto g = rig.tracker.frontier(f->uid);
  for (std::size_t i = 0; i < f->vertices.size(); ++i) {
    const Vec3 expected =
        f->vertex_anchors[i] == pa ? f->vertices[i] + Vec3(0, 0, 1) : f->vertices[i];
    EXPECT_LT((g->vertices[i] - expected).norm(), 1e-9);
  }
}

// ---------------------------------------------------------------------------
// Sequential updates through analytic scenes.

// Points on the inside of a box (a room or a corridor: convex, so all of them
// are visible from inside) within `radius` of `eye`, on a 0.1 m grid with a
// jitter that depends only on the grid cell, so every eye sees the same
// surface samples.
std::vector<Vec3f> box_interior_points(const test::Box& b, const Vec3& eye, double radius) {
  constexpr double kStep = 0.1;
  const auto jitter = [](std::int64_t i, std::int64_t j, int k) {
    std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                      static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                      static_cast<std::uint64_t>(k) * 0x165667B19E3779F9ull;
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 32;
    return (static_cast<double>(h % 1000) / 1000.0 - 0.5) * 0.06;
  };
  std::vector<Vec3f> pts;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      const double at = side == 0 ? b.lo[axis] : b.hi[axis];
      if (std::abs(at - eye[axis]) > radius) continue;
      const double u0 = std::max(b.lo[u], eye[u] - radius), u1 = std::min(b.hi[u], eye[u] + radius);
      const double v0 = std::max(b.lo[v], eye[v] - radius), v1 = std::min(b.hi[v], eye[v] + radius);
      for (auto i = static_cast<std::int64_t>(std::ceil(u0 / kStep));
           i <= static_cast<std::int64_t>(std::floor(u1 / kStep)); ++i) {
        for (auto j = static_cast<std::int64_t>(std::ceil(v0 / kStep));
             j <= static_cast<std::int64_t>(std::floor(v1 / kStep)); ++j) {
          Vec3 p;
          p[axis] = at;
          p[u] = std::clamp(static_cast<double>(i) * kStep + jitter(i, j, 2 * axis + side), b.lo[u],
                            b.hi[u]);
          p[v] = std::clamp(static_cast<double>(j) * kStep + jitter(j, i, 2 * axis + side + 7),
                            b.lo[v], b.hi[v]);
          if ((p - eye).norm() <= radius) pts.push_back(p.cast<float>());
        }
      }
    }
  }
  return pts;
}

ViewpointFrontiers frontiers_from(const std::vector<Vec3f>& points, const Vec3& eye) {
  VoxelCache cache;
  (void)cache.insert(points, eye.cast<float>());
  auto r = compute_viewpoint_frontiers(cache, eye, FrontierPipelineOptions{});
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : ViewpointFrontiers{};
}

ViewpointFrontiers in_box(const test::Box& b, const Vec3& eye) {
  return frontiers_from(box_interior_points(b, eye, 10.0), eye);
}

ViewpointFrontiers in_scene(const test::Scene& scene, const std::vector<Vec3f>& samples,
                            const Vec3& eye) {
  std::vector<Vec3f> near;
  for (const Vec3f& p : samples) {
    if ((p.cast<double>() - eye).norm() <= 10.0) near.push_back(p);
  }
  return frontiers_from(scene.visible_from(near, eye), eye);
}

TEST(FrontierTrackerScenes, ClosedCorridorEndIsRemovedOnceObserved) {
  // 2 m x 2.5 m corridor from x = -3 to a closed end at x = 22; the agent
  // walks from x = 0 towards the end, updating every metre.
  const test::Box corridor{Vec3(-3, -1, 0), Vec3(22, 1, 2.5)};
  Rig rig;
  UpdateScheduler schedule;
  std::uint64_t ahead_uid = 0;
  bool removed_seen = false;
  for (int i = 0; i <= 19; ++i) {
    const Vec3 eye(i, 0.1, 1.0);
    const ScheduleDecision d = schedule.offer(eye, static_cast<double>(i));
    ASSERT_TRUE(d.process);
    const UpdateReport r = rig.feed(in_box(corridor, eye), d.store_viewpoint);
    const auto fs = rig.tracker.frontiers();
    if (i == 0) {
      ASSERT_EQ(fs.size(), 1u);  // the end ahead; the wall behind is within range
      ahead_uid = fs[0].uid;
    }
    const bool end_in_view = eye.x() + 9.0 > 22.0 + 3.0;  // the whole end wall within d_max
    if (eye.x() + 9.0 < 21.0) {
      // The end is out of range: exactly one frontier, ahead, with the uid it
      // had at the start, a new version each update.
      ASSERT_EQ(fs.size(), 1u) << "at x = " << eye.x();
      EXPECT_EQ(fs[0].uid, ahead_uid);
      EXPECT_EQ(fs[0].version, static_cast<std::uint32_t>(i + 1));
      EXPECT_GT(fs[0].gaussian.mean.x(), eye.x() + 5.0);
      EXPECT_TRUE(i == 0 || r.added.empty());
    }
    if (std::find(r.removed.begin(), r.removed.end(), ahead_uid) != r.removed.end()) {
      removed_seen = true;
    }
    if (end_in_view) {
      EXPECT_EQ(fs.size(), 0u) << "frontier left at x = " << eye.x();
    }
  }
  EXPECT_TRUE(removed_seen);
  EXPECT_EQ(rig.tracker.frontier_count(), 0u);
}

TEST(FrontierTrackerScenes, OpenCorridorFrontiersThatWerePassedDisappear) {
  // A long corridor open beyond range both ways: walking 20 m leaves exactly
  // the frontier behind the start and the one ahead of the agent, nothing in
  // between (every intermediate position of the ahead frontier was passed and
  // observed; candidates behind the agent are pruned by stored viewpoints).
  const test::Box corridor{Vec3(-60, -1, 0), Vec3(90, 1, 2.5)};
  Rig rig;
  UpdateScheduler schedule;
  std::uint64_t ahead_uid = 0;
  std::uint64_t behind_uid = 0;
  for (int i = 0; i <= 20; ++i) {
    const Vec3 eye(i, 0.1, 1.0);
    const ScheduleDecision d = schedule.offer(eye, static_cast<double>(i));
    rig.feed(in_box(corridor, eye), d.store_viewpoint);
    const auto fs = rig.tracker.frontiers();
    ASSERT_EQ(fs.size(), 2u) << "at x = " << eye.x();
    for (const TrackedFrontier& f : fs) {
      const bool ahead = f.gaussian.mean.x() > eye.x();
      if (i == 0) (ahead ? ahead_uid : behind_uid) = f.uid;
      EXPECT_EQ(f.uid, ahead ? ahead_uid : behind_uid) << "at x = " << eye.x();
      for (const std::int32_t k : f.frontier_points) {
        const double x = f.vertices[static_cast<std::size_t>(k)].x();
        EXPECT_TRUE(ahead ? x > eye.x() + 5.0 : x < -5.0)
            << "frontier point at x = " << x << " with the agent at " << eye.x();
      }
    }
  }
  // The frontier behind was never changed after the agent left it.
  EXPECT_EQ(rig.tracker.frontier(behind_uid)->version, 1u);
  EXPECT_EQ(rig.tracker.frontier(ahead_uid)->version, 21u);
}

// A 6 x 5 x 3 m room with a 1 m doorway in its +x wall into a second room
// whose far wall (x = 10.5) is out of range until the agent is near the door.
const test::Box kDoor{Vec3(2.9, 0.2, -0.1), Vec3(3.1, 1.2, 2.0)};
test::Scene two_rooms() {
  test::Scene s;
  s.add_box(test::Box{Vec3(-3, -2.5, 0), Vec3(3, 2.5, 3)}, {kDoor});
  s.add_box(test::Box{Vec3(3, -3, 0), Vec3(10.5, 4, 3)}, {kDoor});
  return s;
}

TEST(FrontierTrackerScenes, DoorwayFrontierKeepsItsUidAsTheAgentApproaches) {
  const test::Scene scene = two_rooms();
  const std::vector<Vec3f> samples = scene.sample(0.1);
  Rig rig;
  UpdateScheduler schedule;
  std::uint64_t door_uid = 0;
  double peak_area = 0.0;
  double last_area = 0.0;
  const Vec3 door_centre(3.0, 0.7, 1.0);
  for (int i = 0; i <= 5; ++i) {
    const Vec3 eye(-2.5 + i, 0.7, 1.2);
    const ScheduleDecision d = schedule.offer(eye, static_cast<double>(i));
    const UpdateReport r = rig.feed(in_scene(scene, samples, eye), d.store_viewpoint);
    if (i == 0) {
      ASSERT_EQ(r.added.size(), 1u);
      door_uid = r.added[0];
    }
    const auto f = rig.tracker.frontier(door_uid);
    ASSERT_TRUE(f.has_value()) << "door frontier lost at x = " << eye.x();
    EXPECT_EQ(f->version, static_cast<std::uint32_t>(i + 1));
    // It is the frontier nearest the door, and there is no other near it.
    for (const TrackedFrontier& g : rig.tracker.frontiers()) {
      if (g.uid == door_uid) continue;
      EXPECT_GT((g.gaussian.mean - door_centre).norm(), (f->gaussian.mean - door_centre).norm());
      EXPECT_GT((g.gaussian.mean - door_centre).norm(), 3.0) << "duplicate near the door";
    }
    peak_area = std::max(peak_area, f->area_m2);
    last_area = f->area_m2;
  }
  // Once the second room's far wall comes within range the frontier shrinks
  // to what is still hidden, and keeps its uid.
  EXPECT_LT(last_area, 0.75 * peak_area);
}

TEST(FrontierTrackerScenes, AFrontierSeenAgainFromAnotherViewpointIsNotDuplicated) {
  test::Scene scene;
  scene.add_box(test::Box{Vec3(-3, -2.5, 0), Vec3(3, 2.5, 3)}, {kDoor});  // open beyond
  const std::vector<Vec3f> samples = scene.sample(0.1);
  Rig rig;
  const std::vector<Vec3> eyes = {Vec3(0, -1, 1.2), Vec3(0, -1, 1.2), Vec3(0, 0.5, 1.2),
                                  Vec3(-1.5, 0.5, 1.2), Vec3(-1.5, -1.5, 1.2)};
  std::uint64_t uid = 0;
  for (std::size_t k = 0; k < eyes.size(); ++k) {
    // Every viewpoint stored; the second is the first again (seen twice from
    // the same place).
    rig.feed(in_scene(scene, samples, eyes[k]), true);
    const auto fs = rig.tracker.frontiers();
    ASSERT_EQ(fs.size(), 1u) << "viewpoint " << k;
    if (k == 0) uid = fs[0].uid;
    EXPECT_EQ(fs[0].uid, uid) << "viewpoint " << k;
    EXPECT_GT(fs[0].gaussian.mean.x(), 2.5);
  }
}

TEST(FrontierTrackerScenes, ViewpointsConsultedStayBoundedAlongALongCorridor) {
  // 80 m of corridor, open ahead, a viewpoint stored at every 2 m update:
  // the stored count grows to 41 while each update consults only the few
  // viewpoints within d_max of a candidate (hash grid and range culling).
  const test::Box corridor{Vec3(-3, -1, 0), Vec3(200, 1, 2.5)};
  TrackerOptions o;
  Rig rig(o);
  UpdateScheduleOptions so;
  so.min_distance_m = 2.0;
  so.viewpoint_spacing_m = 2.0;
  UpdateScheduler schedule(so);
  std::size_t max_consulted = 0;
  std::size_t max_candidates = 0;
  std::size_t max_tests = 0;
  std::size_t updates = 0;
  for (int i = 0; i <= 80; i += 2) {
    const Vec3 eye(i, 0.1, 1.0);
    const ScheduleDecision d = schedule.offer(eye, static_cast<double>(i));
    ASSERT_TRUE(d.store_viewpoint);
    const UpdateReport r = rig.feed(in_box(corridor, eye), true);
    ++updates;
    // Viewpoints within d_max + a frontier's extent of a candidate: at 2 m
    // spacing, at most about (9 + 4.5) / 2 per side.
    EXPECT_LE(r.viewpoints_consulted, 8u) << "at x = " << eye.x();
    EXPECT_LE(r.viewpoints_consulted + r.viewpoint_pairs_culled, 16u) << "at x = " << eye.x();
    max_consulted = std::max(max_consulted, r.viewpoints_consulted);
    max_candidates = std::max(max_candidates, r.viewpoints_consulted + r.viewpoint_pairs_culled);
    max_tests = std::max(max_tests, r.notvis_tests);
    EXPECT_LE(r.notvis_tests, 400u);
  }
  EXPECT_EQ(rig.tracker.viewpoint_count(), updates);
  EXPECT_GE(rig.tracker.viewpoint_count(), 40u);
  EXPECT_GE(max_consulted, 1u);  // the index was used at all
  // All but the newest viewpoints lie out of range of the current position.
  EXPECT_LE(rig.tracker.viewpoints_near(Vec3(80, 0.1, 1.0), 9.0).size(), 5u);
  EXPECT_EQ(rig.tracker.frontier_count(), 1u);  // the end ahead
  RecordProperty("max_viewpoints_consulted", static_cast<int>(max_consulted));
  RecordProperty("max_viewpoints_returned", static_cast<int>(max_candidates));
  RecordProperty("max_notvis_tests", static_cast<int>(max_tests));
}

TEST(FrontierTrackerScenes, AnAgentDwellingInPlaceDoesNotPileUpFrontierTriangles) {
  // A corridor open beyond range both ways; the agent stays within 0.2 m of
  // one place for 40 updates (a robot stuck or turning on the spot: too
  // little motion to store a viewpoint after the first). Each view re-detects
  // the same two range-sphere frontiers; the remnants of the previous ones
  // lie on the new mesh give or take the small move, and a point of the
  // range sphere lies at d_max give or take rounding. Without the tolerance
  // beyond d_max those remnants were never superseded and each update added
  // its triangles again: 539 triangles after 40 updates against 86 from the
  // first view (at most 194 with the tolerance).
  const test::Box corridor{Vec3(-60, -1, 0), Vec3(90, 1, 2.5)};
  Rig rig;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  std::size_t first = 0;
  std::size_t most = 0;
  for (int i = 0; i < 40; ++i) {
    const Vec3 eye(jitter(rng), 0.1 + jitter(rng), 1.0);
    rig.feed(in_box(corridor, eye), i == 0);
    std::size_t triangles = 0;
    for (const TrackedFrontier& f : rig.tracker.frontiers()) triangles += f.triangles.size();
    if (i == 0) first = triangles;
    most = std::max(most, triangles);
    // Remnants of a view or two may stay as fragments, never a pile.
    EXPECT_LE(rig.tracker.frontier_count(), 6u) << "update " << i;
  }
  ASSERT_GT(first, 0u);
  EXPECT_LE(most, 3 * first);
}

TEST(FrontierTrackerScenes, DeterministicAcrossRuns) {
  const test::Scene scene = two_rooms();
  const std::vector<Vec3f> samples = scene.sample(0.1);
  const auto run = [&]() {
    Rig rig;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> log;
    for (int i = 0; i <= 3; ++i) {
      const UpdateReport r = rig.feed(in_scene(scene, samples, Vec3(-2.5 + i, 0.7, 1.2)), true);
      for (const auto u : r.added) log.emplace_back(u, 1);
      for (const auto& u : r.updated) log.emplace_back(u.uid, u.version);
    }
    std::vector<Vec3> vertices;
    for (const auto& f : rig.tracker.frontiers()) {
      vertices.insert(vertices.end(), f.vertices.begin(), f.vertices.end());
    }
    return std::make_pair(log, vertices);
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace sightline::core
