#pragma once

// Validation of every sample that crosses the wire, received or about to be
// sent. A sample from another process is input from outside: it is checked
// in full before anything converts or stores it, and a bad one is an Error
// whose message names the field and the rule, e.g.
// "frontier 3/17: covariance not symmetric: c[0][1] = 1 but c[1][0] = 2".
// Rules (docs/api.md "Validation rules"; tolerances in limits.h):
//   - every floating-point field finite; coordinates within kMaxCoordinateM,
//     stamps in [0, kMaxStampS], non-negative quantities in [0, kMaxMagnitude];
//   - every enumeration (uint8 on the wire) one of its listed values, every
//     boolean's byte 0 or 1 (read as a byte, never loaded as a bad bool);
//   - sequences and strings within their bounds, a sequence's buffer present
//     when its length is not zero, mesh sizes multiples of 3;
//   - covariance symmetric and positive semi-definite; quaternions of unit
//     norm; triangle indices < vertex count; reason valid UTF-8 without
//     control characters.
// Only the fields the message's kind or flags make meaningful are checked
// beyond finiteness (a goal without has_goal may hold anything finite).
// Codes: kNonFinite for NaN/infinity, kLimitExceeded for sizes over a bound,
// kInvalidArgument for the rest.

#include "sightline/api/messages.h"
#include "sightline/core/result.h"

namespace sightline::api {

core::Status validate(const msg::AgentStatus& m);
core::Status validate(const msg::TrajectorySample& m);
core::Status validate(const msg::PoseCorrection& m);
core::Status validate(const msg::FrontierSummary& m);
core::Status validate(const msg::Viewpoint& m);
core::Status validate(const msg::TopoNode& m);
core::Status validate(const msg::TopoEdge& m);
core::Status validate(const msg::Command& m);
core::Status validate(const msg::CommandAck& m);
core::Status validate(const msg::CoverageSample& m);

/// The covariance rule on its own (row-major 3x3): symmetric within
/// kCovarianceSymmetryTolerance, PSD within kCovariancePsdTolerance, entries
/// finite and at most kMaxMagnitude in absolute value.
core::Status validate_covariance(const double (&c)[9]);

/// True when `text` (`size` bytes) is valid UTF-8 (no overlong forms, no
/// surrogates, at most U+10FFFF) and holds no control character (U+0000 to
/// U+001F, U+007F).
bool is_clean_utf8(const char* text, std::size_t size);

}  // namespace sightline::api
