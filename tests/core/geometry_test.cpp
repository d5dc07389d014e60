// Gaussian fitting and the KL divergence used for frontier correspondence.
#include "sightline/core/geometry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace sightline::core {
namespace {

Gaussian3 g(const Vec3& mean, const Vec3& var) {
  Gaussian3 out;
  out.mean = mean;
  out.covariance = var.asDiagonal();
  return out;
}

TEST(KlDivergence, MatchesTheClosedFormForDiagonalGaussians) {
  const Gaussian3 p = g(Vec3(0, 0, 0), Vec3(1, 2, 3));
  const Gaussian3 q = g(Vec3(1, -1, 2), Vec3(2, 1, 4));
  // 0.5 * sum_i (s_p/s_q + d^2/s_q - 1 + ln(s_q/s_p))
  double expected = 0;
  const Vec3 sp(1, 2, 3), sq(2, 1, 4), d(1, -1, 2);
  for (int i = 0; i < 3; ++i) {
    expected += sp[i] / sq[i] + d[i] * d[i] / sq[i] - 1 + std::log(sq[i] / sp[i]);
  }
  expected *= 0.5;
  EXPECT_NEAR(kl_divergence(p, q, 1e-9), expected, 1e-9);
  EXPECT_NEAR(kl_divergence(p, p, 1e-9), 0.0, 1e-12);
  EXPECT_GT(kl_divergence(q, p, 1e-9), 0.0);
}

TEST(KlDivergence, AgreesWithMonteCarloForAFullCovariance) {
  Gaussian3 p, q;
  p.mean = Vec3(0.5, 0, 1);
  p.covariance << 2, 0.5, 0.2, 0.5, 1, 0.1, 0.2, 0.1, 0.5;
  q.mean = Vec3(0, 0.3, 0.8);
  q.covariance << 1.5, -0.2, 0, -0.2, 1.2, 0.3, 0, 0.3, 0.8;
  // E_p[log p(x) - log q(x)] by sampling.
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 1);
  const Eigen::LLT<Mat3> lp(p.covariance);
  auto logpdf = [](const Gaussian3& gg, const Vec3& x) {
    const Eigen::LLT<Mat3> l(gg.covariance);
    const Vec3 d = x - gg.mean;
    double logdet = 0;
    for (int i = 0; i < 3; ++i) logdet += 2 * std::log(l.matrixL()(i, i));
    return -0.5 * (d.dot(l.solve(d)) + logdet + 3 * std::log(2 * M_PI));
  };
  double sum = 0;
  const int samples = 200000;
  for (int i = 0; i < samples; ++i) {
    const Vec3 x = p.mean + lp.matrixL() * Vec3(n(rng), n(rng), n(rng));
    sum += logpdf(p, x) - logpdf(q, x);
  }
  EXPECT_NEAR(kl_divergence(p, q, 1e-9), sum / samples, 0.02);
}

TEST(KlDivergence, RegularisationMakesFlatFrontiersComparable) {
  // Two flat patches (zero variance in z): finite thanks to min_sigma.
  const Gaussian3 a = g(Vec3(0, 0, 0), Vec3(1, 1, 0));
  const Gaussian3 b = g(Vec3(0.2, 0, 0), Vec3(1, 1, 0));
  const double d = kl_divergence(a, b, 0.1);
  EXPECT_TRUE(std::isfinite(d));
  EXPECT_GT(d, 0.0);
  EXPECT_LT(d, kl_divergence(a, g(Vec3(3, 0, 0), Vec3(1, 1, 0)), 0.1));
}

TEST(FitGaussian, MeanAndPopulationCovariance) {
  const std::vector<Vec3> pts = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(2, 2, 0)};
  const Gaussian3 f = fit_gaussian(pts);
  EXPECT_LT((f.mean - Vec3(1, 1, 0)).norm(), 1e-12);
  EXPECT_NEAR(f.covariance(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(f.covariance(1, 1), 1.0, 1e-12);
  EXPECT_NEAR(f.covariance(0, 1), 0.0, 1e-12);
  EXPECT_EQ(fit_gaussian({}).mean, Vec3::Zero());
}

}  // namespace
}  // namespace sightline::core
