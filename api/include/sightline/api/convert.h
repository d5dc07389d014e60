#pragma once

// The thin layer between the wire's generated types (messages.h) and the C++
// values hosts use (types.h, core::FrontierSummary). to_msg() fills every
// field; from_msg() expects a message that passed validate() (validate.h).
// On any other the value means nothing, but reading it is still safe
// (booleans are read as bytes, unknown enumerations map to their first
// value) as long as each sequence holds the length it claims, which Cyclone
// guarantees. Subscription (subscription.h) always validates first.
//
// Frames and units are the same on both sides (world frame, metres, mission
// clock seconds); quaternions are (x, y, z, w) on the wire and normalised on
// the way in; viewpoint vertices are floats on the wire.

#include <cstdint>
#include <vector>

#include "sightline/api/messages.h"
#include "sightline/api/types.h"

namespace sightline::api {

msg::AgentStatus to_msg(const AgentStatus& v);
AgentStatus from_msg(const msg::AgentStatus& m);

msg::TrajectorySample to_msg(const TrajectorySample& v);
TrajectorySample from_msg(const msg::TrajectorySample& m);

msg::PoseCorrection to_msg(const PoseCorrection& v);
PoseCorrection from_msg(const msg::PoseCorrection& m);

msg::FrontierSummary to_msg(const core::FrontierSummary& v);
core::FrontierSummary from_msg(const msg::FrontierSummary& m);

/// The arrays a msg::Viewpoint's sequences point into.
struct ViewpointBuffers {
  std::vector<float> vertices;
  std::vector<std::uint32_t> triangles;
};
/// Fills `buffers` and returns a message whose sequences point into them
/// (not owned: _release is false). It is valid while `buffers` lives and is
/// not changed. Triangle indices are copied as they are; negative ones
/// become huge and fail validation.
msg::Viewpoint to_msg(const Viewpoint& v, ViewpointBuffers& buffers);
Viewpoint from_msg(const msg::Viewpoint& m);

msg::TopoNode to_msg(const TopoNode& v);
TopoNode from_msg(const msg::TopoNode& m);

msg::TopoEdge to_msg(const TopoEdge& v);
TopoEdge from_msg(const msg::TopoEdge& m);

msg::Command to_msg(const Command& v);
Command from_msg(const msg::Command& m);

/// A reason longer than kMaxAckReasonBytes is cut at a UTF-8 character
/// boundary.
msg::CommandAck to_msg(const CommandAck& v);
CommandAck from_msg(const msg::CommandAck& m);
msg::CoverageSample to_msg(const CoverageSample& v);
CoverageSample from_msg(const msg::CoverageSample& m);

// Keys: the instance a message belongs to, and a message with only its key
// fields set (for dispose and unregister).

AgentKey key_of(const msg::AgentStatus& m);
AgentKey key_of(const msg::TrajectorySample& m);
PoseKey key_of(const msg::PoseCorrection& m);
core::FrontierKey key_of(const msg::FrontierSummary& m);
ViewpointKey key_of(const msg::Viewpoint& m);
TopoNodeRef key_of(const msg::TopoNode& m);
TopoEdgeKey key_of(const msg::TopoEdge& m);
AgentKey key_of(const msg::Command& m);
CommandAckKey key_of(const msg::CommandAck& m);
CoverageKey key_of(const msg::CoverageSample& m);

void set_key(msg::AgentStatus& m, const AgentKey& k);
void set_key(msg::TrajectorySample& m, const AgentKey& k);
void set_key(msg::PoseCorrection& m, const PoseKey& k);
void set_key(msg::FrontierSummary& m, const core::FrontierKey& k);
void set_key(msg::Viewpoint& m, const ViewpointKey& k);
void set_key(msg::TopoNode& m, const TopoNodeRef& k);
void set_key(msg::TopoEdge& m, const TopoEdgeKey& k);
void set_key(msg::Command& m, const AgentKey& k);
void set_key(msg::CommandAck& m, const CommandAckKey& k);
void set_key(msg::CoverageSample& m, const CoverageKey& k);

}  // namespace sightline::api
