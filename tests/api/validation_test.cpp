// Validation of received samples (validate.h, docs/api.md "Validation
// rules"): one rule at a time on a valid message, and end to end: bad samples
// written with a raw Writer are dropped and counted by the Subscription.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "dds_test_support.h"
#include "examples.h"
#include "sightline/api/convert.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"
#include "sightline/api/validate.h"

namespace sightline::api {
namespace {

using testing::must;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The error code and that the message names `field`.
template <typename Msg>
void expect_rejected(const Msg& m, core::ErrorCode code, const std::string& field) {
  const core::Status s = validate(m);
  ASSERT_FALSE(s.ok()) << "accepted, expected a complaint about " << field;
  EXPECT_EQ(s.error().code, code) << s.error().message;
  EXPECT_NE(s.error().message.find(field), std::string::npos) << s.error().message;
}

TEST(Validation, ExamplesOfEveryTypeAreValid) {
  ViewpointBuffers buffers;
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_status())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_trajectory_sample())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_pose_correction())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_frontier())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_viewpoint(), buffers)));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_topo_node())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_topo_edge())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_command())));
  SIGHTLINE_EXPECT_OK(validate(to_msg(testing::example_ack())));
  SIGHTLINE_EXPECT_OK(validate(msg::AgentStatus{}));  // all zero is a valid status
}

TEST(Validation, RejectsNonFiniteNumbers) {
  auto f = to_msg(testing::example_frontier());
  f.mean[1] = kNaN;
  expect_rejected(f, core::ErrorCode::kNonFinite, "mean[1]");
  f = to_msg(testing::example_frontier());
  f.area_m2 = kInf;
  expect_rejected(f, core::ErrorCode::kNonFinite, "area_m2");
  f = to_msg(testing::example_frontier());
  f.has_observer = false;
  f.observer[0] = kNaN;  // ignored field, but still a number on the wire
  expect_rejected(f, core::ErrorCode::kNonFinite, "observer[0]");

  auto s = to_msg(testing::example_status());
  s.position[2] = -kInf;
  expect_rejected(s, core::ErrorCode::kNonFinite, "position[2]");
  s = to_msg(testing::example_status());
  s.yaw_rad = kNaN;
  expect_rejected(s, core::ErrorCode::kNonFinite, "yaw_rad");
  s = to_msg(testing::example_status());
  s.mission_area_max[1] = kInf;
  expect_rejected(s, core::ErrorCode::kNonFinite, "mission_area_max[1]");
  s = to_msg(testing::example_status());
  s.mission_area_min[2] = s.mission_area_max[2];  // an empty box
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "mission_area_min[2]");
  s.has_mission_area = false;  // ignored when absent
  SIGHTLINE_EXPECT_OK(validate(s));

  auto t = to_msg(testing::example_trajectory_sample());
  t.orientation[3] = kNaN;
  expect_rejected(t, core::ErrorCode::kNonFinite, "orientation[3]");
  auto c = to_msg(testing::example_pose_correction());
  c.stamp_s = kNaN;
  expect_rejected(c, core::ErrorCode::kNonFinite, "stamp_s");
  auto e = to_msg(testing::example_topo_edge());
  e.length_m = kNaN;
  expect_rejected(e, core::ErrorCode::kNonFinite, "length_m");
  auto cmd = to_msg(testing::example_command());
  cmd.duration_s = kInf;
  expect_rejected(cmd, core::ErrorCode::kNonFinite, "duration_s");

  ViewpointBuffers buffers;
  auto v = to_msg(testing::example_viewpoint(), buffers);
  buffers.vertices[7] = std::numeric_limits<float>::quiet_NaN();
  expect_rejected(v, core::ErrorCode::kNonFinite, "vertex 2");
}

TEST(Validation, RejectsUnknownEnumerationValues) {
  auto s = to_msg(testing::example_status());
  s.kind = 2;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "kind");
  s = to_msg(testing::example_status());
  s.mode = 6;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "mode = 6");
  s = to_msg(testing::example_status());
  s.sync_phase = 4;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "sync_phase");
  s = to_msg(testing::example_status());
  s.link = 255;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "link");
  auto n = to_msg(testing::example_topo_node());
  n.kind = 2;
  expect_rejected(n, core::ErrorCode::kInvalidArgument, "kind");
  auto e = to_msg(testing::example_topo_edge());
  e.kind = 2;
  expect_rejected(e, core::ErrorCode::kInvalidArgument, "kind");
  auto c = to_msg(testing::example_command());
  c.kind = 7;
  expect_rejected(c, core::ErrorCode::kInvalidArgument, "kind = 7");
  auto a = to_msg(testing::example_ack());
  a.state = 4;
  expect_rejected(a, core::ErrorCode::kInvalidArgument, "state");
}

TEST(Validation, RejectsBooleansThatAreNeitherZeroNorOne) {
  // What a foreign serialiser could put in the byte; validation reads it as
  // a byte, so nothing loads an invalid bool.
  const std::uint8_t two = 2;
  auto f = to_msg(testing::example_frontier());
  std::memcpy(&f.has_observer, &two, 1);
  expect_rejected(f, core::ErrorCode::kInvalidArgument, "has_observer = 2");
  auto s = to_msg(testing::example_status());
  std::memcpy(&s.has_goal_frontier, &two, 1);
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "has_goal_frontier");
  auto c = to_msg(testing::example_command());
  std::memcpy(&c.explore_after, &two, 1);
  expect_rejected(c, core::ErrorCode::kInvalidArgument, "explore_after = 2");
}

TEST(Validation, RejectsAnAsymmetricCovariance) {
  auto f = to_msg(testing::example_frontier());
  f.covariance[1] = 0.2;  // c[0][1]; c[1][0] stays 0.1
  expect_rejected(f, core::ErrorCode::kInvalidArgument, "not symmetric");
  // Within the tolerance: accepted (round-off of R C R^T).
  f = to_msg(testing::example_frontier());
  f.covariance[5] += 1e-13;
  SIGHTLINE_EXPECT_OK(validate(f));
}

TEST(Validation, RejectsACovarianceThatIsNotPositiveSemiDefinite) {
  auto f = to_msg(testing::example_frontier());
  // Symmetric, positive diagonal, but eigenvalues 3 and -1 in the xy block.
  const double c[9] = {1, 2, 0, 2, 1, 0, 0, 0, 1};
  std::memcpy(f.covariance, c, sizeof c);
  expect_rejected(f, core::ErrorCode::kInvalidArgument, "positive semi-definite");
  f.covariance[8] = -0.5;  // a negative variance
  expect_rejected(f, core::ErrorCode::kInvalidArgument, "positive semi-definite");
  // A flat patch: a zero eigenvalue that round-off made slightly negative.
  const double flat[9] = {1, 0, 0, 0, 0.5, 0, 0, 0, -1e-12};
  std::memcpy(f.covariance, flat, sizeof flat);
  SIGHTLINE_EXPECT_OK(validate(f));
  SIGHTLINE_EXPECT_OK(validate_covariance(flat));
}

TEST(Validation, RejectsTriangleIndicesOutOfRange) {
  ViewpointBuffers buffers;
  auto v = to_msg(testing::example_viewpoint(), buffers);  // 6 vertices
  buffers.triangles[10] = 6;
  expect_rejected(v, core::ErrorCode::kInvalidArgument, "triangle 3 index 6 >= vertex count 6");
  // A negative index on the C++ side fails the same way.
  Viewpoint bad = testing::example_viewpoint();
  bad.mesh.triangles[0][0] = -1;
  expect_rejected(to_msg(bad, buffers), core::ErrorCode::kInvalidArgument, "triangle 0");
}

TEST(Validation, RejectsOversizedAndMalformedSequences) {
  Viewpoint big = testing::example_viewpoint();
  big.mesh.vertices.assign(kMaxViewpointVertices + 1, core::Vec3(1.0, 2.0, 3.0));
  ViewpointBuffers buffers;
  expect_rejected(to_msg(big, buffers), core::ErrorCode::kLimitExceeded, "vertices exceed");

  big = testing::example_viewpoint();
  big.mesh.triangles.assign(kMaxViewpointTriangles + 1, core::Triangle{0, 1, 2});
  expect_rejected(to_msg(big, buffers), core::ErrorCode::kLimitExceeded, "triangles exceed");

  auto v = to_msg(testing::example_viewpoint(), buffers);
  v.vertices._length = 17;
  expect_rejected(v, core::ErrorCode::kInvalidArgument, "not a multiple of 3");
  v = to_msg(testing::example_viewpoint(), buffers);
  v.triangles._length = 4;
  expect_rejected(v, core::ErrorCode::kInvalidArgument, "not a multiple of 3");
  v = to_msg(testing::example_viewpoint(), buffers);
  v.vertices._buffer = nullptr;
  expect_rejected(v, core::ErrorCode::kInvalidArgument, "no buffer");

  // A reason that fills its array without a terminator.
  auto a = to_msg(testing::example_ack());
  std::memset(a.reason, 'x', sizeof a.reason);
  expect_rejected(a, core::ErrorCode::kLimitExceeded, "not terminated");
}

TEST(Validation, RejectsReasonsThatAreNotCleanText) {
  auto a = to_msg(testing::example_ack());
  std::strcpy(a.reason, "bad \xc3 byte");
  expect_rejected(a, core::ErrorCode::kInvalidArgument, "UTF-8");
  std::strcpy(a.reason, "line\nbreak");
  expect_rejected(a, core::ErrorCode::kInvalidArgument, "UTF-8");
  std::strcpy(a.reason, "overlong \xc0\xaf");
  expect_rejected(a, core::ErrorCode::kInvalidArgument, "UTF-8");
  std::strcpy(a.reason, "surrogate \xed\xa0\x80");
  expect_rejected(a, core::ErrorCode::kInvalidArgument, "UTF-8");
  std::strcpy(a.reason, "ok: \xe2\x9c\x93 \xf0\x9f\x9a\x80");
  SIGHTLINE_EXPECT_OK(validate(a));
}

TEST(Validation, RejectsValuesOutOfRange) {
  auto s = to_msg(testing::example_status());
  s.position[0] = 2 * kMaxCoordinateM;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "position[0]");
  s = to_msg(testing::example_status());
  s.stamp_s = -1.0;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "stamp_s");
  s = to_msg(testing::example_status());
  s.distance_m = -0.5;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "distance_m");
  s = to_msg(testing::example_status());
  s.boot = core::kMaxBoot + 1;
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "boot");
  s.boot = core::kMaxBoot;
  SIGHTLINE_EXPECT_OK(validate(s));
  s = to_msg(testing::example_status());
  s.goal[1] = 1e7;  // has_goal: checked
  expect_rejected(s, core::ErrorCode::kInvalidArgument, "goal[1]");
  s.has_goal = false;  // no goal: only finiteness matters
  SIGHTLINE_EXPECT_OK(validate(s));

  auto f = to_msg(testing::example_frontier());
  f.reward = -1.0;
  expect_rejected(f, core::ErrorCode::kInvalidArgument, "reward");

  auto t = to_msg(testing::example_trajectory_sample());
  t.orientation[0] += 0.01;  // moves |q| by about 0.1
  t.orientation[3] += 0.1;
  expect_rejected(t, core::ErrorCode::kInvalidArgument, "orientation has norm");

  auto e = to_msg(testing::example_topo_edge());
  e.to_node = e.from_node;
  expect_rejected(e, core::ErrorCode::kInvalidArgument, "self-loop");

  auto c = to_msg(testing::example_command());
  c.command_id = 0;
  expect_rejected(c, core::ErrorCode::kInvalidArgument, "command_id");
  c = to_msg(testing::example_command());
  c.duration_s = 0.0;  // explore-sync for no time
  expect_rejected(c, core::ErrorCode::kInvalidArgument, "duration_s");
  c.kind = sightline_msg_dds__Command_Constants_KIND_STOP;  // stop ignores the duration
  SIGHTLINE_EXPECT_OK(validate(c));
  c = to_msg(testing::example_command());
  c.kind = sightline_msg_dds__Command_Constants_KIND_GOTO_POINT;
  c.target_point[2] = -5e6;
  expect_rejected(c, core::ErrorCode::kInvalidArgument, "target_point[2]");
}

TEST(Validation, BadSamplesOnTheWireAreDroppedAndCounted) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  // A raw writer sends what a Publication would refuse.
  auto topic = must(Topic<msg::FrontierSummary>::create(agent));
  auto raw = must(Writer<msg::FrontierSummary>::create(agent, topic));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));

  auto nan = to_msg(testing::example_frontier(3, 1));
  nan.mean[0] = kNaN;
  auto asymmetric = to_msg(testing::example_frontier(3, 2));
  asymmetric.covariance[2] = 5.0;
  auto non_psd = to_msg(testing::example_frontier(3, 3));
  non_psd.covariance[0] = -1.0;
  SIGHTLINE_EXPECT_OK(raw.write(nan));
  SIGHTLINE_EXPECT_OK(raw.write(asymmetric));
  SIGHTLINE_EXPECT_OK(raw.write(non_psd));
  SIGHTLINE_EXPECT_OK(raw.write(to_msg(testing::example_frontier(3, 4))));

  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  ASSERT_TRUE(got[0].value.has_value());
  EXPECT_EQ(got[0].value->uid, 4u);
  const TopicStats stats = sub.stats();
  EXPECT_EQ(stats.accepted, 1u);
  EXPECT_EQ(stats.rejected, 3u);
  EXPECT_NE(stats.last_rejection.find("frontier 3/3"), std::string::npos) << stats.last_rejection;
}

TEST(Validation, UnknownEnumsOnTheWireAreDroppedAndCounted) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant base = must(Participant::create(scope));
  Participant agent = must(Participant::create(scope));
  auto raw_status =
      must(Writer<msg::AgentStatus>::create(agent, must(Topic<msg::AgentStatus>::create(agent))));
  auto raw_ack =
      must(Writer<msg::CommandAck>::create(agent, must(Topic<msg::CommandAck>::create(agent))));
  auto statuses = must(Subscription<msg::AgentStatus>::create(base));
  auto acks = must(Subscription<msg::CommandAck>::create(base));

  auto status = to_msg(testing::example_status(1));
  status.mode = 9;
  SIGHTLINE_EXPECT_OK(raw_status.write(status));
  SIGHTLINE_EXPECT_OK(raw_status.write(to_msg(testing::example_status(2))));
  auto ack = to_msg(testing::example_ack(1, 5));
  ack.state = 200;
  SIGHTLINE_EXPECT_OK(raw_ack.write(ack));
  SIGHTLINE_EXPECT_OK(raw_ack.write(to_msg(testing::example_ack(1, 6))));

  auto got_status = testing::take_at_least(base, statuses, 1);
  ASSERT_EQ(got_status.size(), 1u);
  EXPECT_EQ(got_status[0].key.agent, 2u);
  EXPECT_EQ(statuses.stats().rejected, 1u);
  auto got_ack = testing::take_at_least(base, acks, 1);
  ASSERT_EQ(got_ack.size(), 1u);
  EXPECT_EQ(got_ack[0].key.command_id, 6u);
  EXPECT_EQ(acks.stats().rejected, 1u) << "counters are per topic";
}

TEST(Validation, OversizedSequencesNeverReachAReader) {
  // A sequence beyond its IDL bound never reaches a reader.
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  auto raw =
      must(Writer<msg::Viewpoint>::create(agent, must(Topic<msg::Viewpoint>::create(agent))));
  auto sub = must(Subscription<msg::Viewpoint>::create(base));

  Viewpoint big = testing::example_viewpoint(2, 1);
  big.mesh.vertices.assign(kMaxViewpointVertices + 1, core::Vec3(1.0, 2.0, 3.0));
  ViewpointBuffers buffers;
  const core::Status oversized = raw.write(to_msg(big, buffers));
  SIGHTLINE_EXPECT_OK(raw.write(to_msg(testing::example_viewpoint(2, 2), buffers)));

  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].key.viewpoint_id, 2u);
  // Cyclone 0.10 refuses to serialise it (DDS_RETCODE_BAD_PARAMETER); a
  // foreign writer that sent one anyway is caught by validate() (above).
  ASSERT_FALSE(oversized.ok());
  EXPECT_EQ(oversized.error().code, core::ErrorCode::kInvalidArgument) << oversized.error().message;
  EXPECT_EQ(sub.stats().rejected, 0u);
}

TEST(Validation, PublicationRefusesWhatAReaderWouldReject) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant agent = must(Participant::create(scope));
  Participant base = must(Participant::create(scope));
  auto pub = must(Publication<msg::FrontierSummary>::create(agent));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));

  core::FrontierSummary bad = testing::example_frontier(3, 1);
  bad.gaussian.covariance(0, 0) = kNaN;
  const core::Status refused = pub.publish(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, core::ErrorCode::kNonFinite);
  SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(3, 2)));

  auto got = testing::take_at_least(base, sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].key.uid, 2u);
  EXPECT_EQ(sub.stats().rejected, 0u) << "nothing bad was sent";
}

TEST(Validation, Utf8Checker) {
  EXPECT_TRUE(is_clean_utf8("", 0));
  EXPECT_TRUE(is_clean_utf8("plain ascii", 11));
  EXPECT_TRUE(is_clean_utf8("\xc3\xbc", 2));
  EXPECT_FALSE(is_clean_utf8("\xc3", 1));              // truncated
  EXPECT_FALSE(is_clean_utf8("\x80", 1));              // lone continuation
  EXPECT_FALSE(is_clean_utf8("\xf4\x90\x80\x80", 4));  // above U+10FFFF
  EXPECT_FALSE(is_clean_utf8("\x7f", 1));              // DEL
  EXPECT_FALSE(is_clean_utf8("a\0b", 3));              // embedded NUL
}

}  // namespace
}  // namespace sightline::api
