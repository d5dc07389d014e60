#pragma once

// sightline-sim run's ground truth for the base station: the explored share
// of the world's reachable free space, published on rt/sightline/sim/coverage
// (docs/api.md) from the simulator's own DDS participant. Not an agent and
// not gated by the comms model: the operator's plot is a simulator feature.
// Cyclone stays in coverage_feed.cpp.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "sightline/api/types.h"
#include "sightline/core/result.h"

namespace sightline::tools {

class CoverageFeed {
 public:
  static core::Result<std::unique_ptr<CoverageFeed>> create(std::uint32_t domain_id,
                                                            const std::string& partition);
  ~CoverageFeed();
  CoverageFeed(const CoverageFeed&) = delete;
  CoverageFeed& operator=(const CoverageFeed&) = delete;

  /// Publishes the next sample (its index is the count published so far).
  /// Past api::kMaxCoverageSamples it stops and says so once.
  core::Status publish(double stamp_s, double explored_m3, double reachable_m3, double distance_m);
  /// Waits until readers have what was published, or the deadline.
  bool flush(std::chrono::steady_clock::time_point deadline);

 private:
  struct Impl;
  explicit CoverageFeed(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::tools
