#include "validation.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace sightline::storage::validation {
namespace {

std::string named(std::string_view field) { return std::string(field); }

// Returns the length of the UTF-8 sequence at `s[i]`, or 0 when it is not a
// well-formed one (overlong forms, surrogates, code points above U+10FFFF).
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  const auto continuation = [&](std::size_t k) {
    return k < s.size() && (byte(k) & 0xC0U) == 0x80U;
  };
  if (c < 0x80U) return 1;
  if (c >= 0xC2U && c <= 0xDFU) return continuation(i + 1) ? 2 : 0;
  if (c >= 0xE0U && c <= 0xEFU) {
    if (!continuation(i + 1) || !continuation(i + 2)) return 0;
    if (c == 0xE0U && byte(i + 1) < 0xA0U) return 0;   // overlong
    if (c == 0xEDU && byte(i + 1) >= 0xA0U) return 0;  // surrogate
    return 3;
  }
  if (c >= 0xF0U && c <= 0xF4U) {
    if (!continuation(i + 1) || !continuation(i + 2) || !continuation(i + 3)) return 0;
    if (c == 0xF0U && byte(i + 1) < 0x90U) return 0;   // overlong
    if (c == 0xF4U && byte(i + 1) >= 0x90U) return 0;  // above U+10FFFF
    return 4;
  }
  return 0;
}

}  // namespace

Status check_id(std::uint64_t id, std::string_view field) {
  if (id > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return make_error(ErrorCode::kLimitExceeded,
                      named(field) + " = " + std::to_string(id) +
                          " is above 2^63 - 1, the largest id the database stores");
  }
  return Ok{};
}

Status check_finite(double value, std::string_view field) {
  if (!std::isfinite(value)) {
    return make_error(ErrorCode::kNonFinite, named(field) + " is not finite");
  }
  return Ok{};
}

Status check_finite(const core::Vec3& value, std::string_view field) {
  if (!value.allFinite()) return make_error(ErrorCode::kNonFinite, named(field) + " is not finite");
  return Ok{};
}

Status check_text(std::string_view text, std::string_view field, std::size_t max_bytes,
                  std::size_t min_bytes) {
  if (text.size() > max_bytes) {
    return make_error(ErrorCode::kLimitExceeded,
                      named(field) + " has " + std::to_string(text.size()) +
                          " bytes, more than the limit of " + std::to_string(max_bytes));
  }
  if (text.size() < min_bytes) {
    return make_error(ErrorCode::kInvalidArgument, named(field) + " is empty");
  }
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '\0') {
      return make_error(ErrorCode::kInvalidArgument,
                        named(field) + " contains a NUL byte at offset " + std::to_string(i));
    }
    const std::size_t n = utf8_sequence(text, i);
    if (n == 0) {
      return make_error(ErrorCode::kInvalidArgument,
                        named(field) + " is not valid UTF-8 at offset " + std::to_string(i));
    }
    i += n;
  }
  return Ok{};
}

Status check_json(std::string_view json, std::string_view field) {
  if (json.size() > kMaxJsonBytes) {
    return make_error(ErrorCode::kLimitExceeded,
                      named(field) + " has " + std::to_string(json.size()) +
                          " bytes, more than the limit of " + std::to_string(kMaxJsonBytes));
  }
  // nlohmann's accept() also rejects invalid UTF-8 inside strings; SQLite's
  // json_valid() checks the same again in the schema's CHECK constraints.
  if (!nlohmann::json::accept(json.begin(), json.end())) {
    return make_error(ErrorCode::kInvalidArgument, named(field) + " is not valid JSON");
  }
  return Ok{};
}

Status check_command_kind(std::string_view kind) {
  if (kind.empty() || kind.size() > kMaxCommandKindBytes) {
    return make_error(
        ErrorCode::kInvalidArgument,
        "command kind must have 1 to " + std::to_string(kMaxCommandKindBytes) + " characters");
  }
  for (char c : kind) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!allowed) {
      return make_error(ErrorCode::kInvalidArgument,
                        "command kind '" + std::string(kind) + "' may contain only [a-z0-9_-]");
    }
  }
  return Ok{};
}

#define SIGHTLINE_CHECK(expr)    \
  do {                           \
    if (auto _s = (expr); !_s) { \
      return _s;                 \
    }                            \
  } while (false)

Status check(const AgentRecord& agent) {
  SIGHTLINE_CHECK(check_text(agent.name, "agent.name", kMaxTextBytes));
  SIGHTLINE_CHECK(check_json(agent.status_json, "agent.status_json"));
  if (agent.kind != AgentKind::kUnknown && agent.kind != AgentKind::kUgv &&
      agent.kind != AgentKind::kUav) {
    return make_error(ErrorCode::kInvalidArgument, "agent.kind is not a known kind");
  }
  if (agent.last_heard_s) SIGHTLINE_CHECK(check_finite(*agent.last_heard_s, "agent.last_heard_s"));
  return Ok{};
}

Status check(const PoseRecord& pose) {
  SIGHTLINE_CHECK(check_id(pose.id, "pose.id"));
  SIGHTLINE_CHECK(check_finite(pose.stamp_s, "pose.stamp_s"));
  SIGHTLINE_CHECK(check_finite(pose.position, "pose.position"));
  if (!pose.orientation.coeffs().allFinite()) {
    return make_error(ErrorCode::kNonFinite, "pose.orientation is not finite");
  }
  if (std::abs(pose.orientation.norm() - 1.0) > 1e-6) {
    return make_error(ErrorCode::kInvalidArgument,
                      "pose.orientation is not a unit quaternion (norm " +
                          std::to_string(pose.orientation.norm()) + ")");
  }
  return Ok{};
}

Status check(const ViewpointRecord& viewpoint) {
  SIGHTLINE_CHECK(check_id(viewpoint.id, "viewpoint.id"));
  SIGHTLINE_CHECK(check_id(viewpoint.anchor, "viewpoint.anchor"));
  SIGHTLINE_CHECK(check_finite(viewpoint.stamp_s, "viewpoint.stamp_s"));
  SIGHTLINE_CHECK(check_finite(viewpoint.position, "viewpoint.position"));
  constexpr std::size_t kMaxItems = kMaxBlobBytes / 12;
  if (viewpoint.vertices.size() > kMaxItems) {
    return make_error(ErrorCode::kLimitExceeded,
                      "viewpoint mesh has " + std::to_string(viewpoint.vertices.size()) +
                          " vertices, more than the limit of " + std::to_string(kMaxItems) +
                          " (a " + std::to_string(kMaxBlobBytes) + "-byte BLOB)");
  }
  if (viewpoint.triangles.size() > kMaxItems) {
    return make_error(ErrorCode::kLimitExceeded,
                      "viewpoint mesh has " + std::to_string(viewpoint.triangles.size()) +
                          " triangles, more than the limit of " + std::to_string(kMaxItems) +
                          " (a " + std::to_string(kMaxBlobBytes) + "-byte BLOB)");
  }
  for (std::size_t i = 0; i < viewpoint.vertices.size(); ++i) {
    for (float c : viewpoint.vertices[i]) {
      if (!std::isfinite(c)) {
        return make_error(ErrorCode::kNonFinite,
                          "viewpoint mesh vertex " + std::to_string(i) + " is not finite");
      }
    }
  }
  const std::size_t n = viewpoint.vertices.size();
  for (std::size_t i = 0; i < viewpoint.triangles.size(); ++i) {
    for (std::uint32_t v : viewpoint.triangles[i]) {
      if (v >= n) {
        return make_error(ErrorCode::kInvalidArgument,
                          "viewpoint mesh triangle " + std::to_string(i) + " refers to vertex " +
                              std::to_string(v) + " of " + std::to_string(n));
      }
    }
  }
  return Ok{};
}

Status check(const TopoNodeRecord& node) {
  if (node.kind != core::TopoNodeKind::kTrajectory && node.kind != core::TopoNodeKind::kFrontier) {
    return make_error(ErrorCode::kInvalidArgument, "topo_node.kind is not a known kind");
  }
  SIGHTLINE_CHECK(check_id(node.pose, "topo_node.pose"));
  SIGHTLINE_CHECK(check_id(node.frontier.uid, "topo_node.frontier.uid"));
  SIGHTLINE_CHECK(check_finite(node.stamp_s, "topo_node.stamp_s"));
  SIGHTLINE_CHECK(check_finite(node.position, "topo_node.position"));
  return Ok{};
}

Status check(const TopoEdgeRecord& edge) {
  switch (edge.kind) {
    case core::TopoEdgeKind::kTrajectory:
    case core::TopoEdgeKind::kDetected:
    case core::TopoEdgeKind::kAgentLink:
    case core::TopoEdgeKind::kFrontier:
      return Ok{};
  }
  return make_error(ErrorCode::kInvalidArgument, "topo_edge.kind is not a known kind");
}

Status check(const core::FrontierSummary& frontier) {
  SIGHTLINE_CHECK(check_id(frontier.uid, "frontier.uid"));
  SIGHTLINE_CHECK(check_id(frontier.anchor, "frontier.anchor"));
  SIGHTLINE_CHECK(check_finite(frontier.gaussian.mean, "frontier.mean"));
  if (!frontier.gaussian.covariance.allFinite()) {
    return make_error(ErrorCode::kNonFinite, "frontier.covariance is not finite");
  }
  SIGHTLINE_CHECK(check_finite(frontier.area_m2, "frontier.area_m2"));
  SIGHTLINE_CHECK(check_finite(frontier.reward, "frontier.reward"));
  SIGHTLINE_CHECK(check_finite(frontier.updated_s, "frontier.updated_s"));
  if (frontier.observer) SIGHTLINE_CHECK(check_finite(*frontier.observer, "frontier.observer"));
  return Ok{};
}

Status check(const EventRecord& event) {
  SIGHTLINE_CHECK(check_finite(event.stamp_s, "event.stamp_s"));
  if (!severity_from_string(to_string(event.severity))) {
    return make_error(ErrorCode::kInvalidArgument, "event.severity is not a known severity");
  }
  SIGHTLINE_CHECK(check_text(event.source, "event.source", kMaxTextBytes, 1));
  SIGHTLINE_CHECK(check_text(event.message, "event.message", kMaxTextBytes));
  if (event.detail_json) SIGHTLINE_CHECK(check_json(*event.detail_json, "event.detail_json"));
  return Ok{};
}

Status check(const NewCommand& command) {
  SIGHTLINE_CHECK(check_command_kind(command.kind));
  SIGHTLINE_CHECK(check_json(command.params_json, "command.params_json"));
  SIGHTLINE_CHECK(check_finite(command.stamp_s, "command.stamp_s"));
  return Ok{};
}

#undef SIGHTLINE_CHECK

}  // namespace sightline::storage::validation
