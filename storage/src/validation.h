#pragma once

// Checks of records from outside before they reach the database: every
// number finite (SQLite would store NaN as NULL and the reload would fail),
// ids within SQLite's signed 64-bit INTEGER, sizes within the limits of
// records.h, text UTF-8 without NUL, JSON well formed. Each error names the
// record and the field.

#include <cstdint>
#include <string_view>

#include "sightline/storage/records.h"
#include "sightline/storage/result.h"

namespace sightline::storage::validation {

Status check_id(std::uint64_t id, std::string_view field);
Status check_finite(double value, std::string_view field);
Status check_finite(const core::Vec3& value, std::string_view field);
/// UTF-8, no NUL, at most max_bytes; `min_bytes` 1 for a required text.
Status check_text(std::string_view text, std::string_view field, std::size_t max_bytes,
                  std::size_t min_bytes = 0);
Status check_json(std::string_view json, std::string_view field);
Status check_command_kind(std::string_view kind);

Status check(const AgentRecord& agent);
Status check(const PoseRecord& pose);
Status check(const ViewpointRecord& viewpoint);
Status check(const TopoNodeRecord& node);
Status check(const TopoEdgeRecord& edge);
Status check(const core::FrontierSummary& frontier);
Status check(const EventRecord& event);
Status check(const NewCommand& command);

}  // namespace sightline::storage::validation
