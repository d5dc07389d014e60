// core::floor_to_int: std::floor without libm, saturating.
#include "sightline/core/floor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace sightline::core {
namespace {

constexpr std::int64_t kLimit = std::int64_t{1} << 62;

std::int64_t reference(double x) { return static_cast<std::int64_t>(std::floor(x)); }

TEST(Floor, FloorToIntIsStdFloor) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> wide(-1e6, 1e6);
  std::uniform_int_distribution<int> small(-50, 50);
  // Past 2^52 every double is whole: up to the saturation bound.
  std::uniform_real_distribution<double> huge(std::ldexp(1.0, 52), std::ldexp(1.0, 62));
  for (int i = 0; i < 30000; ++i) {
    // Random values, whole numbers and their neighbours (where a truncating
    // cast and floor part), and values beyond the mantissa's fraction bits.
    const double v = i % 3 == 0   ? wide(rng)
                     : i % 3 == 1 ? static_cast<double>(small(rng))
                                  : (i % 2 == 0 ? 1.0 : -1.0) * huge(rng);
    for (const double x : {v, std::nextafter(v, -1e300), std::nextafter(v, 1e300)}) {
      if (std::abs(x) >= std::ldexp(1.0, 62)) continue;
      EXPECT_EQ(floor_to_int(x), reference(x)) << x;
    }
  }
  EXPECT_EQ(floor_to_int(-0.0), 0);
  EXPECT_EQ(floor_to_int(-1e-300), -1);
  EXPECT_EQ(floor_to_int(0.999999999999), 0);
  EXPECT_EQ(floor_to_int(-4.5e15), -4'500'000'000'000'000);
  const double below = std::nextafter(std::ldexp(1.0, 62), 0.0);
  EXPECT_EQ(floor_to_int(below), reference(below));
  EXPECT_EQ(floor_to_int(-below), reference(-below));
  static_assert(floor_to_int(-2.5) == -3);
  static_assert(floor_to_int(2.5) == 2);
}

TEST(Floor, FloorToIntSaturates) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(floor_to_int(std::ldexp(1.0, 62)), kLimit);
  EXPECT_EQ(floor_to_int(-std::ldexp(1.0, 62)), -kLimit);
  EXPECT_EQ(floor_to_int(1e300), kLimit);
  EXPECT_EQ(floor_to_int(-1e300), -kLimit);
  EXPECT_EQ(floor_to_int(inf), kLimit);
  EXPECT_EQ(floor_to_int(-inf), -kLimit);
  EXPECT_EQ(floor_to_int(std::numeric_limits<double>::quiet_NaN()), -kLimit);
}

}  // namespace
}  // namespace sightline::core
