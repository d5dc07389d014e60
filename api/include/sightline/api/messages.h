#pragma once

// The generated message types (idlc, from api/idl/*.idl) under readable
// names, and what each one travels as: its topic, QoS, the C++ value it
// converts to (types.h) and the key that names its instances.
//
//   api::msg::FrontierSummary == sightline_msg_dds__FrontierSummary_
//   DDS type name "sightline::msg::dds_::FrontierSummary_", topic rt/sightline/frontiers
//
// Includes Cyclone headers: for the translation units that talk DDS only.

#include <string_view>

#include "sightline/api/dds.h"
#include "sightline/api/limits.h"
#include "sightline/api/topics.h"
#include "sightline/api/types.h"
#include "sightline/msg/agent_status.h"
#include "sightline/msg/command.h"
#include "sightline/msg/command_ack.h"
#include "sightline/msg/coverage_sample.h"
#include "sightline/msg/frontier_summary.h"
#include "sightline/msg/pose_correction.h"
#include "sightline/msg/topo_edge.h"
#include "sightline/msg/topo_node.h"
#include "sightline/msg/trajectory_sample.h"
#include "sightline/msg/viewpoint.h"

namespace sightline::api {

namespace msg {
using AgentStatus = ::sightline_msg_dds__AgentStatus_;
using TrajectorySample = ::sightline_msg_dds__TrajectorySample_;
using PoseCorrection = ::sightline_msg_dds__PoseCorrection_;
using FrontierSummary = ::sightline_msg_dds__FrontierSummary_;
using Viewpoint = ::sightline_msg_dds__Viewpoint_;
using TopoNode = ::sightline_msg_dds__TopoNode_;
using TopoEdge = ::sightline_msg_dds__TopoEdge_;
using Command = ::sightline_msg_dds__Command_;
using CommandAck = ::sightline_msg_dds__CommandAck_;
using CoverageSample = ::sightline_msg_dds__CoverageSample_;
}  // namespace msg

// The IDL's bounds and ours are one.
static_assert(sightline_msg_dds__Viewpoint_Constants_MAX_VERTICES == kMaxViewpointVertices);
static_assert(sightline_msg_dds__Viewpoint_Constants_MAX_TRIANGLES == kMaxViewpointTriangles);
static_assert(sightline_msg_dds__CommandAck_Constants_MAX_REASON_BYTES == kMaxAckReasonBytes);
static_assert(sizeof(msg::CommandAck{}.reason) == kMaxAckReasonBytes + 1);

template <>
struct MessageTraits<msg::AgentStatus> {
  using Value = AgentStatus;
  using Key = AgentKey;
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__AgentStatus__desc; }
  static constexpr std::string_view topic_name = topic_names::kAgentStatus;
  static QosProfile qos() { return agent_status_qos(); }
};

template <>
struct MessageTraits<msg::TrajectorySample> {
  using Value = TrajectorySample;
  using Key = AgentKey;
  static const dds_topic_descriptor_t& descriptor() {
    return sightline_msg_dds__TrajectorySample__desc;
  }
  static constexpr std::string_view topic_name = topic_names::kTrajectory;
  static QosProfile qos() { return trajectory_qos(); }
};

template <>
struct MessageTraits<msg::PoseCorrection> {
  using Value = PoseCorrection;
  using Key = PoseKey;
  static const dds_topic_descriptor_t& descriptor() {
    return sightline_msg_dds__PoseCorrection__desc;
  }
  static constexpr std::string_view topic_name = topic_names::kPoseCorrections;
  static QosProfile qos() { return pose_corrections_qos(); }
};

template <>
struct MessageTraits<msg::FrontierSummary> {
  using Value = core::FrontierSummary;
  using Key = core::FrontierKey;
  static const dds_topic_descriptor_t& descriptor() {
    return sightline_msg_dds__FrontierSummary__desc;
  }
  static constexpr std::string_view topic_name = topic_names::kFrontiers;
  static QosProfile qos() { return frontiers_qos(); }
};

template <>
struct MessageTraits<msg::Viewpoint> {
  using Value = Viewpoint;
  using Key = ViewpointKey;
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__Viewpoint__desc; }
  static constexpr std::string_view topic_name = topic_names::kViewpoints;
  static QosProfile qos() { return viewpoints_qos(); }
};

template <>
struct MessageTraits<msg::TopoNode> {
  using Value = TopoNode;
  using Key = TopoNodeRef;
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__TopoNode__desc; }
  static constexpr std::string_view topic_name = topic_names::kTopoNodes;
  static QosProfile qos() { return topo_nodes_qos(); }
};

template <>
struct MessageTraits<msg::TopoEdge> {
  using Value = TopoEdge;
  using Key = TopoEdgeKey;
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__TopoEdge__desc; }
  static constexpr std::string_view topic_name = topic_names::kTopoEdges;
  static QosProfile qos() { return topo_edges_qos(); }
};

template <>
struct MessageTraits<msg::Command> {
  using Value = Command;
  using Key = AgentKey;  // the target agent: its current order
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__Command__desc; }
  static constexpr std::string_view topic_name = topic_names::kCommands;
  static QosProfile qos() { return commands_qos(); }
};

template <>
struct MessageTraits<msg::CommandAck> {
  using Value = CommandAck;
  using Key = CommandAckKey;
  static const dds_topic_descriptor_t& descriptor() { return sightline_msg_dds__CommandAck__desc; }
  static constexpr std::string_view topic_name = topic_names::kCommandAcks;
  static QosProfile qos() { return command_acks_qos(); }
};

template <>
struct MessageTraits<msg::CoverageSample> {
  using Value = CoverageSample;
  using Key = CoverageKey;
  static const dds_topic_descriptor_t& descriptor() {
    return sightline_msg_dds__CoverageSample__desc;
  }
  static constexpr std::string_view topic_name = topic_names::kCoverage;
  static QosProfile qos() { return coverage_qos(); }
};

}  // namespace sightline::api
