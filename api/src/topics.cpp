#include "sightline/api/topics.h"

namespace sightline::api {
namespace {

// Reasons: docs/api.md "Topics and QoS".
QosProfile state() {
  QosProfile q;
  q.reliability = Reliability::kReliable;
  q.durability = Durability::kTransientLocal;
  q.history_depth = 1;
  return q;
}

}  // namespace

QosProfile agent_status_qos() { return state(); }

QosProfile trajectory_qos() {
  QosProfile q;
  q.reliability = Reliability::kBestEffort;
  q.durability = Durability::kVolatile;
  q.history_depth = kTrajectoryHistoryDepth;
  return q;
}

QosProfile pose_corrections_qos() { return state(); }
QosProfile frontiers_qos() { return state(); }
QosProfile viewpoints_qos() { return state(); }
QosProfile topo_nodes_qos() { return state(); }
QosProfile topo_edges_qos() { return state(); }
QosProfile commands_qos() { return state(); }
QosProfile command_acks_qos() { return state(); }
QosProfile coverage_qos() { return state(); }

std::array<TopicInfo, 10> all_topics() {
  return {{
      {topic_names::kAgentStatus, "sightline::msg::dds_::AgentStatus_", agent_status_qos()},
      {topic_names::kTrajectory, "sightline::msg::dds_::TrajectorySample_", trajectory_qos()},
      {topic_names::kPoseCorrections, "sightline::msg::dds_::PoseCorrection_",
       pose_corrections_qos()},
      {topic_names::kFrontiers, "sightline::msg::dds_::FrontierSummary_", frontiers_qos()},
      {topic_names::kViewpoints, "sightline::msg::dds_::Viewpoint_", viewpoints_qos()},
      {topic_names::kTopoNodes, "sightline::msg::dds_::TopoNode_", topo_nodes_qos()},
      {topic_names::kTopoEdges, "sightline::msg::dds_::TopoEdge_", topo_edges_qos()},
      {topic_names::kCommands, "sightline::msg::dds_::Command_", commands_qos()},
      {topic_names::kCommandAcks, "sightline::msg::dds_::CommandAck_", command_acks_qos()},
      {topic_names::kCoverage, "sightline::msg::dds_::CoverageSample_", coverage_qos()},
  }};
}

}  // namespace sightline::api
