#include "coverage_feed.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "sightline/api/limits.h"
#include "sightline/api/publication.h"

namespace sightline::tools {

struct CoverageFeed::Impl {
  std::optional<api::Participant> participant;
  std::optional<api::Publication<api::msg::CoverageSample>> samples;
  std::uint32_t next_index = 0;
};

CoverageFeed::CoverageFeed(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CoverageFeed::~CoverageFeed() = default;

core::Result<std::unique_ptr<CoverageFeed>> CoverageFeed::create(std::uint32_t domain_id,
                                                                 const std::string& partition) {
  auto impl = std::make_unique<Impl>();
  auto p = api::Participant::create({domain_id, partition});
  if (!p) return p.error();
  impl->participant.emplace(std::move(*p));
  auto pub = api::Publication<api::msg::CoverageSample>::create(*impl->participant);
  if (!pub) return pub.error();
  impl->samples.emplace(std::move(*pub));
  return std::unique_ptr<CoverageFeed>(new CoverageFeed(std::move(impl)));
}

core::Status CoverageFeed::publish(double stamp_s, double explored_m3, double reachable_m3,
                                   double distance_m) {
  Impl& m = *impl_;
  if (m.next_index >= api::kMaxCoverageSamples) {
    return core::make_error(
        core::ErrorCode::kLimitExceeded,
        "coverage series full (" + std::to_string(api::kMaxCoverageSamples) + " samples)");
  }
  // Voxel counts can round the explored volume just past the reachable one.
  const api::CoverageSample s{m.next_index, stamp_s, std::min(explored_m3, reachable_m3),
                              reachable_m3, distance_m};
  if (core::Status st = m.samples->publish(s); !st) return st;
  ++m.next_index;
  return core::Ok{};
}

bool CoverageFeed::flush(std::chrono::steady_clock::time_point deadline) {
  auto r = impl_->samples->writer().wait_for_acks(deadline);
  return r && *r;
}

}  // namespace sightline::tools
