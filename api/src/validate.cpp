#include "sightline/api/validate.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>

namespace sightline::api {
namespace {

using core::ErrorCode;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Collects the first failure of a sample's checks; later checks are no-ops.
// The subject names the instance ("frontier 3/17") so that a log line says
// which sample of which sender was dropped.
class Checker {
 public:
  explicit Checker(std::string subject) : subject_(std::move(subject)) {}

  bool ok() const { return !error_.has_value(); }

  void fail(ErrorCode code, const std::string& what) {
    if (ok()) error_ = core::make_error(code, subject_ + ": " + what);
  }

  bool finite(const char* field, double v) {
    if (ok() && !std::isfinite(v))
      fail(ErrorCode::kNonFinite, std::string(field) + " is " + num(v));
    return ok();
  }

  template <std::size_t N>
  bool finite(const char* field, const double (&v)[N]) {
    for (std::size_t i = 0; i < N && ok(); ++i) {
      if (!std::isfinite(v[i])) {
        fail(ErrorCode::kNonFinite,
             std::string(field) + "[" + std::to_string(i) + "] is " + num(v[i]));
      }
    }
    return ok();
  }

  void coordinates(const char* field, const double (&v)[3]) {
    if (!finite(field, v)) return;
    for (std::size_t i = 0; i < 3; ++i) {
      if (std::abs(v[i]) > kMaxCoordinateM) {
        fail(ErrorCode::kInvalidArgument, std::string(field) + "[" + std::to_string(i) +
                                              "] = " + num(v[i]) + " is beyond +-" +
                                              num(kMaxCoordinateM) + " m");
        return;
      }
    }
  }

  void stamp(const char* field, double v) {
    if (finite(field, v) && (v < 0.0 || v > kMaxStampS)) {
      fail(ErrorCode::kInvalidArgument,
           std::string(field) + " = " + num(v) + " is outside [0, " + num(kMaxStampS) + "] s");
    }
  }

  void magnitude(const char* field, double v) {
    if (finite(field, v) && (v < 0.0 || v > kMaxMagnitude)) {
      fail(ErrorCode::kInvalidArgument,
           std::string(field) + " = " + num(v) + " is outside [0, " + num(kMaxMagnitude) + "]");
    }
  }

  void angle(const char* field, double v) {
    if (finite(field, v) && std::abs(v) > kMaxAngleRad) {
      fail(ErrorCode::kInvalidArgument,
           std::string(field) + " = " + num(v) + " is beyond +-" + num(kMaxAngleRad) + " rad");
    }
  }

  // Enumerations are uint8 on the wire with values 0..last.
  void enumeration(const char* field, std::uint8_t v, std::uint8_t last) {
    if (ok() && v > last) {
      fail(ErrorCode::kInvalidArgument, std::string(field) + " = " + std::to_string(v) +
                                            " is not a known value (0 to " + std::to_string(last) +
                                            ")");
    }
  }

  // A boolean's byte as received: anything but 0 or 1 is rejected before the
  // field is ever loaded as a bool (which would be undefined behaviour).
  bool flag(const char* field, const bool& b) {
    std::uint8_t raw = 0;
    static_assert(sizeof(bool) == 1);
    std::memcpy(&raw, &b, 1);
    if (ok() && raw > 1) {
      fail(ErrorCode::kInvalidArgument,
           std::string(field) + " = " + std::to_string(raw) + " is not a boolean");
    }
    return ok() && raw == 1;
  }

  void quaternion(const char* field, const double (&q)[4]) {
    if (!finite(field, q)) return;
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
      fail(ErrorCode::kInvalidArgument, std::string(field) + " has norm " + num(norm) +
                                            ", not 1 within " + num(kQuaternionNormTolerance));
    }
  }

  void covariance(const double (&c)[9]) {
    if (!ok()) return;
    if (core::Status s = validate_covariance(c); !s) fail(s.error().code, s.error().message);
  }

  core::Status status() && {
    if (error_) return std::move(*error_);
    return core::Ok{};
  }

 private:
  std::string subject_;
  std::optional<core::Error> error_;
};

std::string key(std::uint64_t a, std::uint64_t b) {
  return std::to_string(a) + "/" + std::to_string(b);
}

}  // namespace

core::Status validate_covariance(const double (&c)[9]) {
  double max_abs = 0.0;
  for (std::size_t i = 0; i < 9; ++i) {
    if (!std::isfinite(c[i])) {
      return core::make_error(ErrorCode::kNonFinite,
                              "covariance[" + std::to_string(i) + "] is " + num(c[i]));
    }
    max_abs = std::max(max_abs, std::abs(c[i]));
  }
  if (max_abs > kMaxMagnitude) {
    return core::make_error(ErrorCode::kInvalidArgument,
                            "covariance entry " + num(max_abs) + " exceeds " + num(kMaxMagnitude));
  }
  const double sym_tol = kCovarianceSymmetryTolerance * (1.0 + max_abs);
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const double cij = c[3 * i + j];
      const double cji = c[3 * j + i];
      if (std::abs(cij - cji) > sym_tol) {
        return core::make_error(ErrorCode::kInvalidArgument,
                                "covariance not symmetric: c[" + std::to_string(i) + "][" +
                                    std::to_string(j) + "] = " + num(cij) + " but c[" +
                                    std::to_string(j) + "][" + std::to_string(i) +
                                    "] = " + num(cji));
      }
    }
  }
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = 0.5 * (c[3 * i + j] + c[3 * j + i]);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(m, Eigen::EigenvaluesOnly);
  if (solver.info() != Eigen::Success) {
    return core::make_error(ErrorCode::kInvalidArgument, "covariance eigenvalues did not converge");
  }
  const Eigen::Vector3d ev = solver.eigenvalues();  // ascending
  if (ev(0) < -kCovariancePsdTolerance * (1.0 + std::max(ev(2), 0.0))) {
    return core::make_error(ErrorCode::kInvalidArgument,
                            "covariance not positive semi-definite: smallest eigenvalue " +
                                num(ev(0)) + " (largest " + num(ev(2)) + ")");
  }
  return core::Ok{};
}

bool is_clean_utf8(const char* text, std::size_t size) {
  const auto* s = reinterpret_cast<const unsigned char*>(text);
  std::size_t i = 0;
  while (i < size) {
    const unsigned char c = s[i];
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) return false;
      ++i;
      continue;
    }
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if ((c & 0xe0) == 0xc0) {
      len = 2;
      cp = c & 0x1fu;
    } else if ((c & 0xf0) == 0xe0) {
      len = 3;
      cp = c & 0x0fu;
    } else if ((c & 0xf8) == 0xf0) {
      len = 4;
      cp = c & 0x07u;
    } else {
      return false;  // a continuation byte or 0xf8..0xff where a sequence starts
    }
    if (size - i < len) return false;
    for (std::size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (s[i + k] & 0x3fu);
    }
    static constexpr std::uint32_t kMinForLength[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMinForLength[len]) return false;       // overlong
    if (cp >= 0xd800 && cp <= 0xdfff) return false;  // surrogate
    if (cp > 0x10ffff) return false;
    i += len;
  }
  return true;
}

core::Status validate(const msg::AgentStatus& m) {
  Checker c("agent_status " + std::to_string(m.agent));
  c.enumeration("kind", m.kind, sightline_msg_dds__AgentStatus_Constants_KIND_UAV);
  c.enumeration("mode", m.mode, sightline_msg_dds__AgentStatus_Constants_MODE_RETURN_HOME);
  c.enumeration("sync_phase", m.sync_phase, sightline_msg_dds__AgentStatus_Constants_SYNC_RESUMING);
  c.enumeration("link", m.link, sightline_msg_dds__AgentStatus_Constants_LINK_UP);
  c.coordinates("position", m.position);
  c.angle("yaw_rad", m.yaw_rad);
  c.finite("goal", m.goal);
  if (c.flag("has_goal", m.has_goal)) c.coordinates("goal", m.goal);
  c.flag("has_goal_frontier", m.has_goal_frontier);
  c.stamp("stamp_s", m.stamp_s);
  c.magnitude("distance_m", m.distance_m);
  if (c.ok() && m.boot > core::kMaxBoot) {
    c.fail(ErrorCode::kInvalidArgument,
           "boot = " + std::to_string(m.boot) + " is above " + std::to_string(core::kMaxBoot));
  }
  c.finite("mission_area_min", m.mission_area_min);
  c.finite("mission_area_max", m.mission_area_max);
  if (c.flag("has_mission_area", m.has_mission_area)) {
    c.coordinates("mission_area_min", m.mission_area_min);
    c.coordinates("mission_area_max", m.mission_area_max);
    for (std::size_t i = 0; i < 3 && c.ok(); ++i) {
      if (!(m.mission_area_min[i] < m.mission_area_max[i])) {
        c.fail(ErrorCode::kInvalidArgument,
               "mission_area_min[" + std::to_string(i) + "] = " + num(m.mission_area_min[i]) +
                   " is not below mission_area_max[" + std::to_string(i) +
                   "] = " + num(m.mission_area_max[i]));
      }
    }
  }
  return std::move(c).status();
}

core::Status validate(const msg::TrajectorySample& m) {
  Checker c("trajectory " + key(m.agent, m.pose_id));
  c.stamp("stamp_s", m.stamp_s);
  c.coordinates("position", m.position);
  c.quaternion("orientation", m.orientation);
  return std::move(c).status();
}

core::Status validate(const msg::PoseCorrection& m) {
  Checker c("pose_correction " + key(m.agent, m.pose_id));
  c.coordinates("position", m.position);
  c.quaternion("orientation", m.orientation);
  c.stamp("stamp_s", m.stamp_s);
  return std::move(c).status();
}

core::Status validate(const msg::FrontierSummary& m) {
  Checker c("frontier " + key(m.owner, m.uid));
  c.coordinates("mean", m.mean);
  c.covariance(m.covariance);
  c.magnitude("area_m2", m.area_m2);
  c.magnitude("reward", m.reward);
  c.finite("observer", m.observer);
  if (c.flag("has_observer", m.has_observer)) c.coordinates("observer", m.observer);
  c.stamp("updated_s", m.updated_s);
  return std::move(c).status();
}

core::Status validate(const msg::Viewpoint& m) {
  Checker c("viewpoint " + key(m.agent, m.viewpoint_id));
  c.stamp("stamp_s", m.stamp_s);
  c.coordinates("position", m.position);
  if (!c.ok()) return std::move(c).status();

  const std::uint32_t nv = m.vertices._length;
  const std::uint32_t nt = m.triangles._length;
  if (nv % 3 != 0) {
    c.fail(ErrorCode::kInvalidArgument,
           "vertices holds " + std::to_string(nv) + " floats, not a multiple of 3");
  } else if (nv / 3 > kMaxViewpointVertices) {
    c.fail(ErrorCode::kLimitExceeded, std::to_string(nv / 3) + " vertices exceed the limit of " +
                                          std::to_string(kMaxViewpointVertices));
  } else if (nv > 0 && m.vertices._buffer == nullptr) {
    c.fail(ErrorCode::kInvalidArgument, "vertices has a length but no buffer");
  } else if (nt % 3 != 0) {
    c.fail(ErrorCode::kInvalidArgument,
           "triangles holds " + std::to_string(nt) + " indices, not a multiple of 3");
  } else if (nt / 3 > kMaxViewpointTriangles) {
    c.fail(ErrorCode::kLimitExceeded, std::to_string(nt / 3) + " triangles exceed the limit of " +
                                          std::to_string(kMaxViewpointTriangles));
  } else if (nt > 0 && m.triangles._buffer == nullptr) {
    c.fail(ErrorCode::kInvalidArgument, "triangles has a length but no buffer");
  }
  if (!c.ok()) return std::move(c).status();

  for (std::uint32_t i = 0; i < nv; ++i) {
    const float v = m.vertices._buffer[i];
    if (!std::isfinite(v)) {
      c.fail(ErrorCode::kNonFinite, "vertex " + std::to_string(i / 3) + " coordinate " +
                                        std::to_string(i % 3) + " is " + num(v));
      break;
    }
    if (std::abs(v) > kMaxCoordinateM) {
      c.fail(ErrorCode::kInvalidArgument, "vertex " + std::to_string(i / 3) + " coordinate " +
                                              num(v) + " is beyond +-" + num(kMaxCoordinateM) +
                                              " m");
      break;
    }
  }
  const std::uint32_t vertex_count = nv / 3;
  for (std::uint32_t i = 0; i < nt && c.ok(); ++i) {
    if (m.triangles._buffer[i] >= vertex_count) {
      c.fail(ErrorCode::kInvalidArgument, "triangle " + std::to_string(i / 3) + " index " +
                                              std::to_string(m.triangles._buffer[i]) +
                                              " >= vertex count " + std::to_string(vertex_count));
    }
  }
  return std::move(c).status();
}

core::Status validate(const msg::TopoNode& m) {
  Checker c("topo_node " + key(m.agent, m.node_id));
  c.enumeration("kind", m.kind, sightline_msg_dds__TopoNode_Constants_KIND_FRONTIER);
  c.coordinates("position", m.position);
  c.stamp("stamp_s", m.stamp_s);
  return std::move(c).status();
}

core::Status validate(const msg::TopoEdge& m) {
  Checker c("topo_edge " + std::to_string(m.agent) + "/" + key(m.from_node, m.to_node));
  c.enumeration("kind", m.kind, sightline_msg_dds__TopoEdge_Constants_KIND_TRAVERSABLE);
  c.magnitude("length_m", m.length_m);
  if (c.ok() && m.from_node == m.to_node)
    c.fail(ErrorCode::kInvalidArgument, "edge is a self-loop");
  return std::move(c).status();
}

core::Status validate(const msg::Command& m) {
  Checker c("command " + std::to_string(m.command_id) + " for agent " +
            std::to_string(m.target_agent));
  if (m.command_id == 0) c.fail(ErrorCode::kInvalidArgument, "command_id must be > 0");
  c.enumeration("kind", m.kind, sightline_msg_dds__Command_Constants_KIND_RETURN_HOME);
  c.finite("duration_s", m.duration_s);
  c.finite("target_point", m.target_point);
  c.flag("explore_after", m.explore_after);
  c.stamp("issued_s", m.issued_s);
  if (!c.ok()) return std::move(c).status();
  if (m.kind == sightline_msg_dds__Command_Constants_KIND_EXPLORE_SYNC &&
      !(m.duration_s > 0.0 && m.duration_s <= kMaxExploreSyncS)) {
    c.fail(ErrorCode::kInvalidArgument, "explore_sync duration_s = " + num(m.duration_s) +
                                            " is outside (0, " + num(kMaxExploreSyncS) + "] s");
  }
  if (m.kind == sightline_msg_dds__Command_Constants_KIND_GOTO_POINT) {
    c.coordinates("target_point", m.target_point);
  }
  return std::move(c).status();
}

core::Status validate(const msg::CommandAck& m) {
  Checker c("command_ack " + key(m.agent, m.command_id));
  c.enumeration("state", m.state, sightline_msg_dds__CommandAck_Constants_STATE_FAILED);
  c.stamp("stamp_s", m.stamp_s);
  if (!c.ok()) return std::move(c).status();
  const void* nul = std::memchr(m.reason, '\0', sizeof m.reason);
  if (nul == nullptr) {
    c.fail(ErrorCode::kLimitExceeded,
           "reason is not terminated within " + std::to_string(kMaxAckReasonBytes) + " bytes");
  } else {
    const auto length = static_cast<std::size_t>(static_cast<const char*>(nul) - m.reason);
    if (!is_clean_utf8(m.reason, length)) {
      c.fail(ErrorCode::kInvalidArgument, "reason is not clean UTF-8 text");
    }
  }
  return std::move(c).status();
}

core::Status validate(const msg::CoverageSample& m) {
  Checker c("coverage_sample " + std::to_string(m.index));
  if (m.index >= kMaxCoverageSamples) {
    c.fail(ErrorCode::kLimitExceeded, "index = " + std::to_string(m.index) + " is not below " +
                                          std::to_string(kMaxCoverageSamples));
  }
  c.stamp("stamp_s", m.stamp_s);
  c.magnitude("explored_m3", m.explored_m3);
  c.magnitude("reachable_m3", m.reachable_m3);
  c.magnitude("distance_m", m.distance_m);
  if (!c.ok()) return std::move(c).status();
  if (m.explored_m3 > m.reachable_m3 * (1.0 + 1e-9)) {
    c.fail(ErrorCode::kInvalidArgument, "explored_m3 = " + num(m.explored_m3) +
                                            " exceeds reachable_m3 = " + num(m.reachable_m3));
  }
  return std::move(c).status();
}

}  // namespace sightline::api
