#pragma once

// How records map to table rows: the column lists the queries select and the
// decoders that turn a row back into a record. Decoders trust nothing in the
// file: a value of the wrong type, an unknown enum text, an id out of range or
// a mesh BLOB of the wrong shape becomes kCorrupt through the RowReader.
//
// Mesh BLOBs are the records' own memory (float32 x y z, uint32 a b c, 12
// bytes per item), bound without a copy; the format is little-endian, which
// is checked at compile time.

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "sightline/storage/records.h"
#include "sqlite.h"

namespace sightline::storage::codec {

static_assert(std::endian::native == std::endian::little,
              "mesh BLOBs are stored little-endian straight from memory");
static_assert(sizeof(std::array<float, 3>) == 12 && sizeof(std::array<std::uint32_t, 3>) == 12,
              "mesh items must be packed");

template <typename T>
std::span<const std::byte> blob_of(const std::vector<T>& items) {
  return std::as_bytes(std::span<const T>(items));
}

// Column lists, in the order the decoders read them.
inline constexpr const char* kAgentColumns = "agent_id, kind, name, status_json, last_heard_s";
inline constexpr const char* kPoseColumns =
    "agent_id, pose_id, stamp_s, px, py, pz, qw, qx, qy, qz, corrected";
inline constexpr const char* kViewpointColumns =
    "agent_id, viewpoint_id, anchor_pose, stamp_s, px, py, pz, vertices, triangles";
inline constexpr const char* kTopoNodeColumns =
    "agent_id, node_id, kind, pose_id, stamp_s, px, py, pz, frontier_owner, frontier_uid";
inline constexpr const char* kTopoEdgeColumns = "agent_id, from_node, to_agent, to_node, kind";
/// Shared by frontiers and frontier_history.
inline constexpr const char* kFrontierColumns =
    "owner, uid, version, mx, my, mz, cxx, cxy, cxz, cyx, cyy, cyz, czx, czy, czz, area_m2, "
    "reward, ox, oy, oz, anchor_pose, updated_s, state, removed_s";
inline constexpr const char* kCommandColumns =
    "command_id, agent_id, kind, params_json, state, reason, created_s, sent_s, accepted_s, "
    "rejected_s, completed_s, failed_s, updated_s";
inline constexpr const char* kTransitionColumns =
    "command_id, from_state, to_state, stamp_s, reason";
inline constexpr const char* kEventColumns =
    "event_id, stamp_s, severity, source, message, detail_json";

AgentRecord read_agent(sqlite::RowReader& row);
PoseRecord read_pose(sqlite::RowReader& row);
ViewpointRecord read_viewpoint(sqlite::RowReader& row);
TopoNodeRecord read_topo_node(sqlite::RowReader& row);
TopoEdgeRecord read_topo_edge(sqlite::RowReader& row);
FrontierRecord read_frontier(sqlite::RowReader& row);
CommandRecord read_command(sqlite::RowReader& row);
CommandTransition read_transition(sqlite::RowReader& row);
EventRecord read_event(sqlite::RowReader& row);

const char* to_sql(core::TopoNodeKind kind);
const char* to_sql(core::TopoEdgeKind kind);

/// Steps `stmt` to the end, decoding each row with `decode`; resets it.
template <typename Decode>
auto collect(sqlite::Statement& stmt, std::string_view table, Decode decode)
    -> Result<std::vector<decltype(decode(std::declval<sqlite::RowReader&>()))>> {
  std::vector<decltype(decode(std::declval<sqlite::RowReader&>()))> out;
  for (;;) {
    auto row = stmt.step();
    if (!row) return row.error();
    if (!*row) break;
    sqlite::RowReader reader(stmt, table);
    auto value = decode(reader);
    if (!reader.ok()) {
      (void)stmt.reset();
      return reader.status().error();
    }
    out.push_back(std::move(value));
  }
  if (auto s = stmt.reset(); !s) return s.error();
  return out;
}

}  // namespace sightline::storage::codec
