#pragma once

// Shared by the api tests: every test on its own DDS domain and partition,
// on loopback only, and waits with deadlines (no sleeps).

#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

#include "expect_ok.h"
#include "sightline/api/dds.h"
#include "sightline/api/subscription.h"

namespace sightline::api::testing {

/// How long a test waits for something that happens in milliseconds.
inline constexpr std::chrono::seconds kWaitLimit{10};

/// A domain id and partition no other test, in this process or another
/// running at the same time, uses: domain (pid % 46) * 5 plus a per-process
/// counter, within 0..230, and a partition named after the pid and the
/// counter, so that even two processes whose domains collide never match.
ParticipantOptions unique_scope();

/// The value of `r`; an error throws, which fails the test with its message
/// (gtest reports exceptions from a test body).
template <typename T>
T must(core::Result<T> r) {
  if (!r) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

/// Takes from `sub` until `count` updates have arrived or kWaitLimit passes,
/// waiting on a WaitSet in between. Returns what arrived.
template <typename Msg>
std::vector<Update<Msg>> take_at_least(const Participant& participant, Subscription<Msg>& sub,
                                       std::size_t count) {
  std::vector<Update<Msg>> got;
  auto ws = WaitSet::create(participant);
  EXPECT_TRUE(ws.ok()) << ws.error().message;
  if (!ws) return got;
  EXPECT_TRUE(ws->attach(sub.reader(), 1).ok());
  const Deadline deadline = deadline_in(kWaitLimit);
  while (got.size() < count) {
    auto batch = sub.take();
    EXPECT_TRUE(batch.ok()) << batch.error().message;
    if (!batch) break;
    for (auto& u : *batch) got.push_back(std::move(u));
    if (got.size() >= count) break;
    auto woke = ws->wait_until(deadline);
    EXPECT_TRUE(woke.ok()) << woke.error().message;
    if (!woke || woke->empty()) break;  // deadline
  }
  return got;
}

}  // namespace sightline::api::testing
