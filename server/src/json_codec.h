#pragma once

// The JSON forms of the mission's things, shared by the REST API and the
// WebSocket stream (so a frontier in a stream delta is byte for byte the
// frontier of GET /api/v1/frontiers). Internal to the server library.

#include <nlohmann/json.hpp>
#include <string>

#include "sightline/server/mission_state.h"
#include "sightline/storage/records.h"

namespace sightline::server::codec {

using nlohmann::json;

/// Text from anywhere may be any bytes: invalid UTF-8 is replaced rather
/// than thrown on.
std::string dump(const json& j);

json vec(const core::Vec3& v);
json optional_number(const std::optional<double>& v);
std::string name_of(const core::FrontierKey& k);  ///< "owner/uid"
const char* kind_name(storage::AgentKind k);      ///< "ugv", "uav", "unknown"

json frontier_json(const core::FrontierSummary& f);
/// The same text as dump(frontier_json(f)), written with fmt (the REST hot
/// path: 7x less time per page than through json objects).
void append_frontier(std::string& out, const core::FrontierSummary& f);
/// `autonomous`: the assignment cycle drives it (assigner.h).
json agent_json(const AgentState& a, bool autonomous = false);
json command_json(const storage::CommandRecord& c);
json topo_node_json(const api::TopoNodeRef& ref, const api::TopoNode& n);
json topo_edge_json(const api::TopoEdgeKey& key, const api::TopoEdge& e);
/// A viewpoint without its mesh (its size instead).
json viewpoint_summary_json(const api::Viewpoint& v);
/// With the mesh: "vertices" [x,y,z,...] and "triangles" [i,j,k,...].
json viewpoint_json(const api::Viewpoint& v);
json event_json(const storage::EventRecord& e);
/// {"index", "t_s", "explored_m3", "reachable_m3", "fraction", "distance_m"}.
json coverage_json(const api::CoverageSample& s);

}  // namespace sightline::server::codec
