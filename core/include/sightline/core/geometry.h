#pragma once

// Basic geometric types shared by every module. Coordinates are metres in the
// frame of the caller (the agent's odometry/SLAM frame on board, the world frame
// in the simulator).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace sightline::core {

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;

/// Indices of a triangle's three vertices into a vertex array.
using Triangle = std::array<std::int32_t, 3>;

/// An indexed triangle mesh.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
};

/// True when every coordinate is finite.
inline bool is_finite(const Vec3& p) { return p.allFinite(); }

/// Area of triangle (a, b, c) in square metres.
inline double triangle_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

/// Mean and (population) covariance of a set of points.
struct Gaussian3 {
  Vec3 mean = Vec3::Zero();
  Mat3 covariance = Mat3::Zero();
};

/// Sample mean and population covariance (divides by n). Empty input gives zeros.
Gaussian3 fit_gaussian(const std::vector<Vec3>& points);

/// Kullback-Leibler divergence D(p || q) between two 3-D Gaussians, nats.
/// Frontier covariances are often nearly singular (a flat patch), so both are
/// regularised by adding min_sigma_m^2 to every variance first (> 0).
double kl_divergence(const Gaussian3& p, const Gaussian3& q, double min_sigma_m);

}  // namespace sightline::core
