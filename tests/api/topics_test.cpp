// The wire's names and QoS are what docs/api.md says, and the DDS
// configuration defaults to loopback (dds_config.h).

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "sightline/api/dds_config.h"
#include "sightline/api/messages.h"
#include "sightline/api/topics.h"

namespace sightline::api {
namespace {

template <typename Msg>
void expect_traits_match(const TopicInfo& info) {
  EXPECT_EQ(MessageTraits<Msg>::topic_name, info.name);
  EXPECT_EQ(std::string(MessageTraits<Msg>::descriptor().m_typename), info.type_name)
      << "IDL module nesting must give the ROS 2 form sightline::msg::dds_::Name_";
  EXPECT_EQ(MessageTraits<Msg>::qos(), info.qos);
}

TEST(Topics, NamesTypesAndQosAgreeWithTheGeneratedTypes) {
  const auto topics = all_topics();
  expect_traits_match<msg::AgentStatus>(topics[0]);
  expect_traits_match<msg::TrajectorySample>(topics[1]);
  expect_traits_match<msg::PoseCorrection>(topics[2]);
  expect_traits_match<msg::FrontierSummary>(topics[3]);
  expect_traits_match<msg::Viewpoint>(topics[4]);
  expect_traits_match<msg::TopoNode>(topics[5]);
  expect_traits_match<msg::TopoEdge>(topics[6]);
  expect_traits_match<msg::Command>(topics[7]);
  expect_traits_match<msg::CommandAck>(topics[8]);
  expect_traits_match<msg::CoverageSample>(topics[9]);
  for (const TopicInfo& t : topics) {
    EXPECT_EQ(t.name.substr(0, 13), "rt/sightline/") << t.name;
    EXPECT_EQ(t.type_name.substr(0, 22), "sightline::msg::dds_::") << t.type_name;
  }
}

TEST(Topics, StateTopicsAreReliableTransientLocalKeepLastOne) {
  for (const TopicInfo& t : all_topics()) {
    if (t.name == topic_names::kTrajectory) continue;
    EXPECT_EQ(t.qos.reliability, Reliability::kReliable) << t.name;
    EXPECT_EQ(t.qos.durability, Durability::kTransientLocal) << t.name;
    EXPECT_EQ(t.qos.history_depth, 1) << t.name;
    EXPECT_FALSE(t.qos.autodispose_unregistered) << t.name;
  }
}

TEST(Topics, TrajectoryIsBestEffortVolatileKeepLastN) {
  const QosProfile q = trajectory_qos();
  EXPECT_EQ(q.reliability, Reliability::kBestEffort);
  EXPECT_EQ(q.durability, Durability::kVolatile);
  EXPECT_EQ(q.history_depth, kTrajectoryHistoryDepth);
  // Pose corrections are the reliable path for the trajectory.
  EXPECT_EQ(pose_corrections_qos().reliability, Reliability::kReliable);
}

// Restores CYCLONEDDS_URI whatever a test does to it.
class DdsConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* v = std::getenv("CYCLONEDDS_URI")) saved_ = v;
  }
  void TearDown() override {
    if (saved_) {
      setenv("CYCLONEDDS_URI", saved_->c_str(), 1);
    } else {
      unsetenv("CYCLONEDDS_URI");
    }
  }
  std::optional<std::string> saved_;
};

TEST_F(DdsConfigTest, LoopbackFileSelectsLoInterfaceWithoutMulticast) {
  std::ifstream in{std::string(default_dds_config_path())};
  ASSERT_TRUE(in.good()) << default_dds_config_path();
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos);
  EXPECT_NE(xml.find("<MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
}

TEST_F(DdsConfigTest, SetsTheLoopbackFileWhenUnset) {
  unsetenv("CYCLONEDDS_URI");
  auto uri = ensure_dds_config();
  ASSERT_TRUE(uri.ok()) << uri.error().message;
  EXPECT_EQ(*uri, "file://" + std::string(default_dds_config_path()));
  ASSERT_NE(std::getenv("CYCLONEDDS_URI"), nullptr);
  EXPECT_EQ(std::string(std::getenv("CYCLONEDDS_URI")), *uri);
}

TEST_F(DdsConfigTest, KeepsAValueAlreadySet) {
  setenv("CYCLONEDDS_URI", "file:///somewhere/else.xml", 1);
  auto uri = ensure_dds_config();
  ASSERT_TRUE(uri.ok());
  EXPECT_EQ(*uri, "file:///somewhere/else.xml");
}

TEST_F(DdsConfigTest, RefusesAMissingFileInsteadOfFallingBackToAllInterfaces) {
  unsetenv("CYCLONEDDS_URI");
  auto uri = ensure_dds_config("/nonexistent/sightline/cyclonedds.xml");
  ASSERT_FALSE(uri.ok());
  EXPECT_EQ(uri.error().code, core::ErrorCode::kIo);
  EXPECT_NE(uri.error().message.find("/nonexistent/sightline/cyclonedds.xml"), std::string::npos);
  EXPECT_EQ(std::getenv("CYCLONEDDS_URI"), nullptr);
}

}  // namespace
}  // namespace sightline::api
