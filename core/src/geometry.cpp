#include "sightline/core/geometry.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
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
    case ErrorCode::kTransport:
      return "transport_error";
    case ErrorCode::kNotFound:
      return "not_found";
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

double kl_divergence(const Gaussian3& p, const Gaussian3& q, double min_sigma_m) {
  const Mat3 reg = Mat3::Identity() * (min_sigma_m * min_sigma_m);
  const Mat3 sp = 0.5 * (p.covariance + p.covariance.transpose()) + reg;
  const Mat3 sq = 0.5 * (q.covariance + q.covariance.transpose()) + reg;
  const Eigen::LLT<Mat3> lq(sq);
  const Eigen::LLT<Mat3> lp(sp);
  if (lq.info() != Eigen::Success || lp.info() != Eigen::Success) {
    return std::numeric_limits<double>::infinity();
  }
  const Vec3 d = q.mean - p.mean;
  const double trace = lq.solve(sp).trace();
  const double mahalanobis = d.dot(lq.solve(d));
  // log det from the Cholesky factors' diagonals.
  double logdet_q = 0.0, logdet_p = 0.0;
  for (int i = 0; i < 3; ++i) {
    logdet_q += 2.0 * std::log(lq.matrixL()(i, i));
    logdet_p += 2.0 * std::log(lp.matrixL()(i, i));
  }
  return 0.5 * (trace + mahalanobis - 3.0 + logdet_q - logdet_p);
}

}  // namespace sightline::core
