#include "row_codec.h"

#include <cstring>
#include <limits>
#include <string>

namespace sightline::storage::codec {
namespace {

constexpr std::int64_t kMaxU32 = std::numeric_limits<std::uint32_t>::max();

std::uint32_t read_u32(sqlite::RowReader& row, int column) {
  const std::int64_t v = row.integer(column);
  if (v < 0 || v > kMaxU32) {
    row.fail(column, "value " + std::to_string(v) + " is outside 0..2^32-1");
    return 0;
  }
  return static_cast<std::uint32_t>(v);
}

std::uint64_t read_u63(sqlite::RowReader& row, int column) {
  const std::int64_t v = row.integer(column);
  if (v < 0) {
    row.fail(column, "negative id " + std::to_string(v));
    return 0;
  }
  return static_cast<std::uint64_t>(v);
}

core::Vec3 read_vec3(sqlite::RowReader& row, int column) {
  return {row.real(column), row.real(column + 1), row.real(column + 2)};
}

template <typename T>
std::vector<T> read_items(sqlite::RowReader& row, int column) {
  const auto bytes = row.blob(column);
  if (bytes.size() % sizeof(T) != 0 || bytes.size() > kMaxBlobBytes) {
    row.fail(column, "mesh BLOB of " + std::to_string(bytes.size()) +
                         " bytes (must be a multiple of 12, at most " +
                         std::to_string(kMaxBlobBytes) + ")");
    return {};
  }
  std::vector<T> items(bytes.size() / sizeof(T));
  if (!bytes.empty()) std::memcpy(items.data(), bytes.data(), bytes.size());
  return items;
}

CommandState read_state(sqlite::RowReader& row, int column) {
  const std::string text = row.text(column);
  if (!row.ok()) return CommandState::kCreated;
  auto state = command_state_from_string(text);
  if (!state) {
    row.fail(column, "unknown command state '" + text + "'");
    return CommandState::kCreated;
  }
  return *state;
}

}  // namespace

const char* to_sql(core::TopoNodeKind kind) {
  return kind == core::TopoNodeKind::kFrontier ? "frontier" : "trajectory";
}

const char* to_sql(core::TopoEdgeKind kind) {
  switch (kind) {
    case core::TopoEdgeKind::kTrajectory:
      return "trajectory";
    case core::TopoEdgeKind::kDetected:
      return "detected";
    case core::TopoEdgeKind::kAgentLink:
      return "agent_link";
    case core::TopoEdgeKind::kFrontier:
      return "frontier";
  }
  return "?";
}

AgentRecord read_agent(sqlite::RowReader& row) {
  AgentRecord a;
  a.id = read_u32(row, 0);
  const std::string kind = row.text(1);
  if (auto k = agent_kind_from_string(kind)) {
    a.kind = *k;
  } else if (row.ok()) {
    row.fail(1, "unknown agent kind '" + kind + "'");
  }
  a.name = row.text(2);
  a.status_json = row.text(3);
  a.last_heard_s = row.optional_real(4);
  return a;
}

PoseRecord read_pose(sqlite::RowReader& row) {
  PoseRecord p;
  p.agent = read_u32(row, 0);
  p.id = read_u63(row, 1);
  p.stamp_s = row.real(2);
  p.position = read_vec3(row, 3);
  const double w = row.real(6);
  const double x = row.real(7);
  const double y = row.real(8);
  const double z = row.real(9);
  p.orientation = Eigen::Quaterniond(w, x, y, z);
  const std::int64_t corrected = row.integer(10);
  if (corrected != 0 && corrected != 1) row.fail(10, "corrected flag is not 0 or 1");
  p.corrected = corrected == 1;
  return p;
}

ViewpointRecord read_viewpoint(sqlite::RowReader& row) {
  ViewpointRecord v;
  v.agent = read_u32(row, 0);
  v.id = read_u63(row, 1);
  v.anchor = read_u63(row, 2);
  v.stamp_s = row.real(3);
  v.position = read_vec3(row, 4);
  v.vertices = read_items<std::array<float, 3>>(row, 7);
  v.triangles = read_items<std::array<std::uint32_t, 3>>(row, 8);
  for (const auto& t : v.triangles) {
    for (std::uint32_t i : t) {
      if (i >= v.vertices.size()) {
        row.fail(8, "triangle refers to vertex " + std::to_string(i) + " of " +
                        std::to_string(v.vertices.size()));
        return v;
      }
    }
  }
  return v;
}

TopoNodeRecord read_topo_node(sqlite::RowReader& row) {
  TopoNodeRecord n;
  n.agent = read_u32(row, 0);
  n.id = read_u32(row, 1);
  const std::string kind = row.text(2);
  if (kind == "trajectory") {
    n.kind = core::TopoNodeKind::kTrajectory;
  } else if (kind == "frontier") {
    n.kind = core::TopoNodeKind::kFrontier;
  } else if (row.ok()) {
    row.fail(2, "unknown node kind '" + kind + "'");
  }
  n.pose = read_u63(row, 3);
  n.stamp_s = row.real(4);
  n.position = read_vec3(row, 5);
  n.frontier.owner = read_u32(row, 8);
  n.frontier.uid = read_u63(row, 9);
  return n;
}

TopoEdgeRecord read_topo_edge(sqlite::RowReader& row) {
  TopoEdgeRecord e;
  e.key.agent = read_u32(row, 0);
  e.key.from = read_u32(row, 1);
  e.key.to_agent = read_u32(row, 2);
  e.key.to = read_u32(row, 3);
  const std::string kind = row.text(4);
  bool known = false;
  for (auto k : {core::TopoEdgeKind::kTrajectory, core::TopoEdgeKind::kDetected,
                 core::TopoEdgeKind::kAgentLink, core::TopoEdgeKind::kFrontier}) {
    if (kind == to_sql(k)) {
      e.kind = k;
      known = true;
    }
  }
  if (!known && row.ok()) row.fail(4, "unknown edge kind '" + kind + "'");
  return e;
}

FrontierRecord read_frontier(sqlite::RowReader& row) {
  FrontierRecord f;
  core::FrontierSummary& s = f.summary;
  s.owner = read_u32(row, 0);
  s.uid = read_u63(row, 1);
  s.version = read_u32(row, 2);
  s.gaussian.mean = read_vec3(row, 3);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s.gaussian.covariance(r, c) = row.real(6 + 3 * r + c);
  }
  s.area_m2 = row.real(15);
  s.reward = row.real(16);
  const auto ox = row.optional_real(17);
  const auto oy = row.optional_real(18);
  const auto oz = row.optional_real(19);
  if (ox && oy && oz) {
    s.observer = core::Vec3(*ox, *oy, *oz);
  } else if (ox || oy || oz) {
    row.fail(17, "observer is partly NULL");
  }
  s.anchor = read_u63(row, 20);
  s.updated_s = row.real(21);
  const std::string state = row.text(22);
  if (state == "alive") {
    f.state = FrontierState::kAlive;
  } else if (state == "removed") {
    f.state = FrontierState::kRemoved;
  } else if (row.ok()) {
    row.fail(22, "unknown frontier state '" + state + "'");
  }
  f.removed_s = row.optional_real(23);
  return f;
}

CommandRecord read_command(sqlite::RowReader& row) {
  CommandRecord c;
  c.id = row.integer(0);
  c.agent = read_u32(row, 1);
  c.kind = row.text(2);
  c.params_json = row.text(3);
  c.state = read_state(row, 4);
  c.reason = row.text(5);
  c.created_s = row.real(6);
  c.sent_s = row.optional_real(7);
  c.accepted_s = row.optional_real(8);
  c.rejected_s = row.optional_real(9);
  c.completed_s = row.optional_real(10);
  c.failed_s = row.optional_real(11);
  c.updated_s = row.real(12);
  return c;
}

CommandTransition read_transition(sqlite::RowReader& row) {
  CommandTransition t;
  t.command = row.integer(0);
  if (row.optional_text(1)) t.from = read_state(row, 1);
  t.to = read_state(row, 2);
  t.stamp_s = row.real(3);
  t.reason = row.text(4);
  return t;
}

EventRecord read_event(sqlite::RowReader& row) {
  EventRecord e;
  e.id = row.integer(0);
  e.stamp_s = row.real(1);
  const std::string severity = row.text(2);
  if (auto s = severity_from_string(severity)) {
    e.severity = *s;
  } else if (row.ok()) {
    row.fail(2, "unknown severity '" + severity + "'");
  }
  e.source = row.text(3);
  e.message = row.text(4);
  e.detail_json = row.optional_text(5);
  return e;
}

}  // namespace sightline::storage::codec
