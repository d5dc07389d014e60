#pragma once

// floor() to an integer without a libm call: this project builds for the
// baseline x86-64, which has no rounding instruction (SSE4.1's roundsd), so
// std::floor is a function call in the simulator's per-ray and the voxel
// cache's per-point loops.

#include <cstdint>

namespace sightline::core {

/// std::floor(v) as an integer, saturated to [-2^62, 2^62] (NaN gives
/// -2^62). Equal to static_cast<std::int64_t>(std::floor(v)) for every v in
/// that range.
constexpr std::int64_t floor_to_int(double v) {
  constexpr double kLimit = 4611686018427387904.0;  // 2^62
  if (!(v > -kLimit)) return -(std::int64_t{1} << 62);
  if (!(v < kLimit)) return std::int64_t{1} << 62;
  const auto t = static_cast<std::int64_t>(v);  // towards zero
  return static_cast<double>(t) > v ? t - 1 : t;
}

}  // namespace sightline::core
