#include "json_codec.h"

#include <fmt/format.h>

#include <cmath>
#include <iterator>

namespace sightline::server::codec {

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string name_of(const core::FrontierKey& k) {
  return std::to_string(k.owner) + "/" + std::to_string(k.uid);
}

json vec(const core::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

json frontier_json(const core::FrontierSummary& f) {
  json c = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c.push_back(f.gaussian.covariance(r, k));
  }
  return {{"owner", f.owner},        {"uid", f.uid},
          {"version", f.version},    {"mean", vec(f.gaussian.mean)},
          {"covariance", c},         {"area_m2", f.area_m2},
          {"reward", f.reward},      {"observer", f.observer ? vec(*f.observer) : json(nullptr)},
          {"anchor_pose", f.anchor}, {"updated_s", f.updated_s}};
}

const char* kind_name(storage::AgentKind k) {
  switch (k) {
    case storage::AgentKind::kUgv:
      return "ugv";
    case storage::AgentKind::kUav:
      return "uav";
    case storage::AgentKind::kUnknown:
      break;
  }
  return "unknown";
}

json agent_json(const AgentState& a, bool autonomous) {
  json j = {{"id", a.id},
            {"kind", kind_name(a.kind)},
            {"reachable", a.reachable},
            {"autonomous", autonomous},
            {"last_heard_s", a.last_heard_s ? json(*a.last_heard_s) : json(nullptr)}};
  if (a.status) {
    const api::AgentStatus& s = *a.status;
    j["position"] = vec(s.position);
    j["yaw_rad"] = s.yaw_rad;
    j["mode"] = api::to_string(s.mode);
    j["sync_phase"] = api::to_string(s.sync_phase);
    j["goal"] = s.goal ? vec(*s.goal) : json(nullptr);
    j["goal_frontier"] =
        s.goal_frontier ? json{{"owner", s.goal_frontier->owner}, {"uid", s.goal_frontier->uid}}
                        : json(nullptr);
    j["link"] = api::to_string(s.link);
    j["stamp_s"] = s.stamp_s;
    j["distance_m"] = s.distance_m;
    j["boot"] = s.boot;
    j["mission_area"] = s.mission_area ? json{{"min", vec(s.mission_area->first)},
                                              {"max", vec(s.mission_area->second)}}
                                       : json(nullptr);
  } else {
    j["position"] = a.latest_pose ? vec(a.latest_pose->pose.translation()) : json(nullptr);
    j["mode"] = nullptr;
  }
  return j;
}

namespace {

// Shortest round-trip doubles, like nlohmann's; non-finite as null.
void append_number(std::string& out, double v) {
  if (std::isfinite(v)) {
    fmt::format_to(std::back_inserter(out), "{}", v);
  } else {
    out += "null";
  }
}

void append_vec(std::string& out, const core::Vec3& v) {
  out += '[';
  append_number(out, v.x());
  out += ',';
  append_number(out, v.y());
  out += ',';
  append_number(out, v.z());
  out += ']';
}

}  // namespace

void append_frontier(std::string& out, const core::FrontierSummary& f) {
  fmt::format_to(std::back_inserter(out), R"({{"owner":{},"uid":{},"version":{},"mean":)", f.owner,
                 f.uid, f.version);
  append_vec(out, f.gaussian.mean);
  out += R"(,"covariance":[)";
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      if (r + k > 0) out += ',';
      append_number(out, f.gaussian.covariance(r, k));
    }
  }
  out += R"(],"area_m2":)";
  append_number(out, f.area_m2);
  out += R"(,"reward":)";
  append_number(out, f.reward);
  out += R"(,"observer":)";
  if (f.observer) {
    append_vec(out, *f.observer);
  } else {
    out += "null";
  }
  fmt::format_to(std::back_inserter(out), R"(,"anchor_pose":{},"updated_s":)", f.anchor);
  append_number(out, f.updated_s);
  out += '}';
}

json command_json(const storage::CommandRecord& c) {
  json params = json::parse(c.params_json, nullptr, false);
  if (params.is_discarded()) params = c.params_json;  // the table checks json_valid
  return {{"id", c.id},
          {"agent", c.agent},
          {"kind", c.kind},
          {"params", params},
          {"state", storage::to_string(c.state)},
          {"reason", c.reason},
          {"created_s", c.created_s},
          {"sent_s", optional_number(c.sent_s)},
          {"accepted_s", optional_number(c.accepted_s)},
          {"rejected_s", optional_number(c.rejected_s)},
          {"completed_s", optional_number(c.completed_s)},
          {"failed_s", optional_number(c.failed_s)},
          {"updated_s", c.updated_s}};
}

json topo_node_json(const api::TopoNodeRef& ref, const api::TopoNode& n) {
  return {{"agent", ref.agent},
          {"id", ref.node_id},
          {"kind", n.kind == core::TopoNodeKind::kFrontier ? "frontier" : "trajectory"},
          {"position", vec(n.position)},
          {"stamp_s", n.stamp_s}};
}

json topo_edge_json(const api::TopoEdgeKey& key, const api::TopoEdge& e) {
  return {{"agent", key.agent},
          {"from", key.from},
          {"to", key.to},
          {"kind", e.kind == api::TopoEdgeKind::kTraversable ? "traversable" : "trajectory"},
          {"length_m", e.length_m}};
}

json viewpoint_summary_json(const api::Viewpoint& v) {
  return {{"agent", v.agent},
          {"id", v.viewpoint_id},
          {"anchor_pose", v.anchor},
          {"stamp_s", v.stamp_s},
          {"position", vec(v.position)},
          {"vertex_count", v.mesh.vertices.size()},
          {"triangle_count", v.mesh.triangles.size()}};
}

json viewpoint_json(const api::Viewpoint& v) {
  json j = viewpoint_summary_json(v);
  json vertices = json::array();
  for (const core::Vec3& p : v.mesh.vertices) {
    for (int k = 0; k < 3; ++k) vertices.push_back(p[k]);
  }
  json triangles = json::array();
  for (const auto& t : v.mesh.triangles) {
    for (int k = 0; k < 3; ++k) triangles.push_back(t[k]);
  }
  j["vertices"] = std::move(vertices);
  j["triangles"] = std::move(triangles);
  return j;
}

json event_json(const storage::EventRecord& e) {
  json detail = nullptr;
  if (e.detail_json) {
    detail = json::parse(*e.detail_json, nullptr, false);
    if (detail.is_discarded()) detail = *e.detail_json;
  }
  return {
      {"id", e.id},         {"stamp_s", e.stamp_s}, {"severity", storage::to_string(e.severity)},
      {"source", e.source}, {"message", e.message}, {"detail", detail}};
}

json coverage_json(const api::CoverageSample& s) {
  return {{"index", s.index},
          {"t_s", s.stamp_s},
          {"explored_m3", s.explored_m3},
          {"reachable_m3", s.reachable_m3},
          {"fraction", s.fraction()},
          {"distance_m", s.distance_m}};
}

}  // namespace sightline::server::codec
