#include "dds_test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <string>

#include "sightline/api/dds_config.h"

namespace sightline::api::testing {
namespace {

// This binary talks DDS on loopback and nowhere else, whatever the caller's
// environment says: CYCLONEDDS_URI is forced to the loopback file before the
// first test runs (and before any participant exists).
class LoopbackOnly : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string uri = "file://" + std::string(default_dds_config_path());
    ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
  }
};

[[maybe_unused]] ::testing::Environment* const kLoopbackOnly =
    ::testing::AddGlobalTestEnvironment(new LoopbackOnly);

}  // namespace

ParticipantOptions unique_scope() {
  static std::atomic<unsigned> counter{0};
  const unsigned n = counter.fetch_add(1);
  const auto pid = static_cast<unsigned>(getpid());
  ParticipantOptions options;
  options.domain_id = ((pid % 46u) * 5u + n) % 231u;
  options.partition = "sightline-test-" + std::to_string(pid) + "-" + std::to_string(n);
  return options;
}

}  // namespace sightline::api::testing
