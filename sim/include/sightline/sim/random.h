#pragma once

// Seeded sampling that gives the same numbers on every standard library.
// std::uniform_real_distribution and std::normal_distribution are
// implementation-defined; std::mt19937_64 is not, so the simulator draws its
// raw bits from it and shapes them here. Same seed, same world, same scans
// (normal samples go through std::log and std::sqrt, so across maths libraries
// they may differ in the last bit).

#include <cmath>
#include <cstdint>
#include <random>

namespace sightline::sim {

/// Uniform double in [0, 1) from the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Uniform double in [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}

/// Uniform integer in [lo, hi] (inclusive). The modulo bias is below 2^-40 for
/// the small ranges the simulator uses.
inline std::int64_t uniform_int(std::mt19937_64& rng, std::int64_t lo, std::int64_t hi) {
  const auto span = static_cast<std::uint64_t>(hi - lo) + 1u;
  return lo + static_cast<std::int64_t>(rng() % span);
}

/// Standard normal samples by Marsaglia's polar method: two per accepted pair
/// of draws, no trigonometry.
class NormalSampler {
 public:
  double operator()(std::mt19937_64& rng) {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0;
    double v = 0.0;
    double s = 0.0;
    do {
      u = 2.0 * uniform01(rng) - 1.0;
      v = 2.0 * uniform01(rng) - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double factor = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * factor;
    has_spare_ = true;
    return u * factor;
  }

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace sightline::sim
