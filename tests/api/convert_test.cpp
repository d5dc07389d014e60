// Conversion between core / api values and the generated messages
// (convert.h), without DDS: value -> msg -> value is the identity (up to
// float vertices), the wire layout is what docs/api.md says (row-major
// covariance, x y z w quaternions), and what arrives is usable by core.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "compare.h"
#include "examples.h"
#include "expect_ok.h"
#include "sightline/api/convert.h"
#include "sightline/api/validate.h"
#include "sightline/core/trajectory.h"

namespace sightline::api {
namespace {

using testing::expect_equal;

TEST(Convert, FrontierSummaryRoundTrips) {
  const core::FrontierSummary f = testing::example_frontier();
  expect_equal(from_msg(to_msg(f)), f);
  core::FrontierSummary no_observer = f;
  no_observer.observer.reset();
  const msg::FrontierSummary m = to_msg(no_observer);
  EXPECT_FALSE(m.has_observer);
  expect_equal(from_msg(m), no_observer);
}

TEST(Convert, CovarianceIsRowMajorOnTheWire) {
  core::FrontierSummary f = testing::example_frontier();
  f.gaussian.covariance << 1, 2, 3, 2, 5, 6, 3, 6, 9;
  f.gaussian.covariance(0, 1) = 2.5;  // asymmetric on purpose: shows the order
  const msg::FrontierSummary m = to_msg(f);
  EXPECT_EQ(m.covariance[1], 2.5);  // row 0, column 1
  EXPECT_EQ(m.covariance[3], 2.0);  // row 1, column 0
  EXPECT_EQ(m.covariance[5], 6.0);
  EXPECT_EQ(from_msg(m).gaussian.covariance, f.gaussian.covariance);
}

TEST(Convert, AgentStatusRoundTrips) {
  AgentStatus s = testing::example_status();
  s.boot = 3;
  expect_equal(from_msg(to_msg(s)), s);
  AgentStatus idle;
  expect_equal(from_msg(to_msg(idle)), idle);
}

TEST(Convert, PosesTravelAsTranslationAndXyzwQuaternion) {
  const TrajectorySample s = testing::example_trajectory_sample();
  const msg::TrajectorySample m = to_msg(s);
  const Eigen::Quaterniond q(s.pose.pose.rotation());
  EXPECT_DOUBLE_EQ(m.orientation[0], q.x());
  EXPECT_DOUBLE_EQ(m.orientation[3], q.w());
  EXPECT_EQ(m.position[2], s.pose.pose.translation().z());
  expect_equal(from_msg(m), s);

  const PoseCorrection c = testing::example_pose_correction();
  expect_equal(from_msg(to_msg(c)), c);
}

TEST(Convert, SlightlyOffUnitQuaternionsArriveRigidForCore) {
  // A sender's float round-off leaves |q| = 1 +- 1e-4: valid on the wire, and
  // normalised on the way in so core's Trajectory (rigid within 1e-6) takes it.
  msg::PoseCorrection m = to_msg(testing::example_pose_correction(2, 1));
  for (double& v : m.orientation) v *= 1.0004;
  SIGHTLINE_EXPECT_OK(validate(m));
  const PoseCorrection c = from_msg(m);
  core::Trajectory trajectory;
  SIGHTLINE_EXPECT_OK(trajectory.add(1, 0.0, Eigen::Isometry3d::Identity()));
  SIGHTLINE_EXPECT_OK(trajectory.correct(c.correction.id, c.correction.pose));
}

TEST(Convert, ViewpointRoundTripsWithFloatVertices) {
  const Viewpoint v = testing::example_viewpoint();
  ViewpointBuffers buffers;
  const msg::Viewpoint m = to_msg(v, buffers);
  EXPECT_EQ(m.vertices._length, 3 * v.mesh.vertices.size());
  EXPECT_EQ(m.triangles._length, 3 * v.mesh.triangles.size());
  EXPECT_FALSE(m.vertices._release);
  EXPECT_EQ(m.vertices._buffer, buffers.vertices.data());
  expect_equal(from_msg(m), v);

  Viewpoint empty = v;
  empty.mesh = {};
  const msg::Viewpoint e = to_msg(empty, buffers);
  EXPECT_EQ(e.vertices._length, 0u);
  EXPECT_EQ(e.vertices._buffer, nullptr);
  expect_equal(from_msg(e), empty);
}

TEST(Convert, TopometricNodesAndEdgesRoundTrip) {
  for (const core::TopoNodeKind kind :
       {core::TopoNodeKind::kTrajectory, core::TopoNodeKind::kFrontier}) {
    TopoNode n = testing::example_topo_node();
    n.kind = kind;
    expect_equal(from_msg(to_msg(n)), n);
  }
  for (const TopoEdgeKind kind : {TopoEdgeKind::kTrajectory, TopoEdgeKind::kTraversable}) {
    TopoEdge e = testing::example_topo_edge();
    e.kind = kind;
    expect_equal(from_msg(to_msg(e)), e);
  }
}

TEST(Convert, EveryCommandKindRoundTrips) {
  for (int k = 0; k <= static_cast<int>(CommandKind::kReturnHome); ++k) {
    Command c = testing::example_command();
    c.kind = static_cast<CommandKind>(k);
    const msg::Command m = to_msg(c);
    SIGHTLINE_EXPECT_OK(validate(m));
    expect_equal(from_msg(m), c);
    EXPECT_STRNE(to_string(c.kind), "unknown");
  }
}

TEST(Convert, AckReasonsRoundTripAndLongOnesAreCutAtACharacter) {
  const CommandAck a = testing::example_ack();
  expect_equal(from_msg(to_msg(a)), a);

  CommandAck long_reason = a;
  long_reason.reason = std::string(kMaxAckReasonBytes - 1, 'x') + "\xc3\xbc" + "tail";
  const msg::CommandAck m = to_msg(long_reason);
  SIGHTLINE_EXPECT_OK(validate(m));
  const CommandAck back = from_msg(m);
  EXPECT_EQ(back.reason, std::string(kMaxAckReasonBytes - 1, 'x'))
      << "the 2-byte character is dropped whole";
}

TEST(Convert, CoverageSamplesRoundTripAndBadOnesAreNamed) {
  const CoverageSample s{7, 70.0, 1200.5, 5000.0, 88.25};
  const msg::CoverageSample m = to_msg(s);
  SIGHTLINE_EXPECT_OK(validate(m));
  const CoverageSample back = from_msg(m);
  EXPECT_EQ(back.index, 7u);
  EXPECT_EQ(back.stamp_s, 70.0);
  EXPECT_EQ(back.explored_m3, 1200.5);
  EXPECT_EQ(back.reachable_m3, 5000.0);
  EXPECT_EQ(back.distance_m, 88.25);
  EXPECT_DOUBLE_EQ(back.fraction(), 1200.5 / 5000.0);
  EXPECT_EQ(key_of(m).index, 7u);
  EXPECT_EQ(CoverageSample{}.fraction(), 0.0);  // nothing reachable: no division

  auto rejected = [](msg::CoverageSample bad) {
    const core::Status st = validate(bad);
    return st ? std::string() : st.error().message;
  };
  msg::CoverageSample bad = m;
  bad.explored_m3 = 5000.5;
  EXPECT_NE(rejected(bad).find("exceeds reachable_m3"), std::string::npos);
  bad = m;
  bad.index = kMaxCoverageSamples;
  EXPECT_NE(rejected(bad).find("index"), std::string::npos);
  bad = m;
  bad.distance_m = -1.0;
  EXPECT_NE(rejected(bad).find("distance_m"), std::string::npos);
  bad = m;
  bad.reachable_m3 = std::nan("");
  EXPECT_NE(rejected(bad).find("reachable_m3"), std::string::npos);
  bad = m;
  bad.stamp_s = -5.0;
  EXPECT_NE(rejected(bad).find("stamp_s"), std::string::npos);
}

TEST(Convert, KeysMatchTheInstance) {
  EXPECT_EQ(key_of(to_msg(testing::example_frontier(3, 17))), (core::FrontierKey{3, 17}));
  EXPECT_EQ(key_of(to_msg(testing::example_command(4, 9))).agent, 4u);
  EXPECT_EQ(key_of(to_msg(testing::example_ack(4, 9))), (CommandAckKey{4, 9}));
  msg::TopoEdge e{};
  set_key(e, TopoEdgeKey{1, 2, 3});
  EXPECT_EQ(key_of(e), (TopoEdgeKey{1, 2, 3}));
  msg::Viewpoint v{};
  set_key(v, ViewpointKey{5, 6});
  EXPECT_EQ(key_of(v), (ViewpointKey{5, 6}));
}

TEST(Convert, EnumNamesAreStable) {
  EXPECT_STREQ(to_string(AgentMode::kExploreSync), "explore_sync");
  EXPECT_STREQ(to_string(VehicleKind::kUav), "uav");
  EXPECT_STREQ(to_string(SyncPhase::kSyncing), "syncing");
  EXPECT_STREQ(to_string(LinkState::kUp), "up");
  EXPECT_STREQ(to_string(AckState::kFailed), "failed");
  EXPECT_STREQ(to_string(TopoEdgeKind::kTraversable), "traversable");
  EXPECT_STREQ(to_string(static_cast<AgentMode>(42)), "unknown");
}

}  // namespace
}  // namespace sightline::api
