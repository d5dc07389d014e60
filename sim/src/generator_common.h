#pragma once

// Private helpers shared by the simulator's sources: option range checks and
// the seeded room-width sampler of the floor generators.

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "sightline/core/result.h"

namespace sightline::sim::detail {

/// True when lo <= v <= hi (false for NaN).
inline bool in_closed(double v, double lo, double hi) { return v >= lo && v <= hi; }

inline core::Error bad_option(const std::string& field, const std::string& why) {
  return core::make_error(core::ErrorCode::kInvalidArgument, field + " " + why);
}

/// One option field and its closed range.
struct OptionRange {
  const char* name;
  double value;
  double lo;
  double hi;
};

/// The first field outside its range, as "name must be in [lo, hi], got v".
inline core::Status check_ranges(std::span<const OptionRange> ranges) {
  for (const OptionRange& r : ranges) {
    if (!in_closed(r.value, r.lo, r.hi)) {
      return bad_option(r.name, "must be in [" + std::to_string(r.lo) + ", " +
                                    std::to_string(r.hi) + "], got " + std::to_string(r.value));
    }
  }
  return core::Ok{};
}

/// Widths of rooms filling `length` along a corridor, each in [lo, hi]: a
/// seeded uniform point on the simplex spreads the slack (defined in worlds.cpp).
std::vector<double> sample_room_widths(std::mt19937_64& rng, double length, double lo, double hi);

}  // namespace sightline::sim::detail
