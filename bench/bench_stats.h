#pragma once

// Summary figures of a benchmark's samples (milliseconds or any unit).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

namespace sightline::bench {

struct Stats {
  double median = 0, p95 = 0, max = 0, mean = 0;
  std::size_t n = 0;
};

/// Median (the upper one of an even count), the 95th percentile by the
/// nearest rank, the maximum and the mean; all 0 for no samples.
inline Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.n = v.size();
  s.median = v[v.size() / 2];
  s.p95 = v[std::min(
      v.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(v.size()))) - 1)];
  s.max = v.back();
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

}  // namespace sightline::bench
