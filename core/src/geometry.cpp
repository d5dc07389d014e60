#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid_argument";
    case ErrorCode::kNonFinite:
      return "non_finite";
    case ErrorCode::kDegenerateInput:
      return "degenerate_input";
    case ErrorCode::kHullFailure:
      return "hull_failure";
    case ErrorCode::kParse:
      return "parse_error";
    case ErrorCode::kIo:
      return "io_error";
    case ErrorCode::kLimitExceeded:
      return "limit_exceeded";
  }
  return "unknown";
}

Gaussian3 fit_gaussian(const std::vector<Vec3>& points) {
  Gaussian3 g;
  if (points.empty()) return g;
  for (const Vec3& p : points) g.mean += p;
  g.mean /= static_cast<double>(points.size());
  for (const Vec3& p : points) {
    const Vec3 d = p - g.mean;
    g.covariance += d * d.transpose();
  }
  g.covariance /= static_cast<double>(points.size());
  return g;
}

}  // namespace sightline::core
