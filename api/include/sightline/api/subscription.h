#pragma once

// A typed, validating reader of one topic: what a host (the server's ingest,
// an agent's command input) reads instead of a raw Reader. take() returns
// C++ values (types.h) and instance-state changes; a sample that fails
// validate() is dropped and counted, never delivered and never thrown.
//
//   auto sub = api::Subscription<api::msg::FrontierSummary>::create(participant);
//   for (const auto& u : *sub->take()) {
//     if (u.value) store(*u.value); else remove(u.key);   // disposed or no writers
//   }

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sightline/api/convert.h"
#include "sightline/api/dds.h"
#include "sightline/api/messages.h"
#include "sightline/api/validate.h"

namespace sightline::api {

/// One delivered sample or instance-state change.
template <typename Msg>
struct Update {
  using Value = typename MessageTraits<Msg>::Value;
  using Key = typename MessageTraits<Msg>::Key;

  Key key;
  /// The instance's state when it was taken. kDisposed means the writer
  /// removed it; kNoWriters that no writer is left (its process exited, or
  /// its link has been down past the lease); a host decides what that means.
  InstanceState state = InstanceState::kAlive;
  /// The sample's value; empty for a pure state change (and for a state
  /// change whose last sample failed validation).
  std::optional<Value> value;
  SampleInfo info;
};

/// Reception counters of one topic.
struct TopicStats {
  std::uint64_t accepted = 0;    ///< valid samples delivered
  std::uint64_t rejected = 0;    ///< samples dropped by validation
  std::uint64_t disposed = 0;    ///< disposes delivered (one per instance and take)
  std::uint64_t no_writers = 0;  ///< "no writers left" delivered (likewise)
  std::string last_rejection;    ///< the latest rejection's reason
};

template <typename Msg>
class Subscription {
 public:
  using Value = typename MessageTraits<Msg>::Value;
  using Key = typename MessageTraits<Msg>::Key;

  /// On the topic MessageTraits<Msg> names, with its QoS.
  static core::Result<Subscription> create(const Participant& participant) {
    auto topic = Topic<Msg>::create(participant);
    if (!topic) return topic.error();
    return create(participant, *topic);
  }
  static core::Result<Subscription> create(const Participant& participant,
                                           const Topic<Msg>& topic) {
    auto reader = Reader<Msg>::create(participant, topic);
    if (!reader) return reader.error();
    return Subscription(std::move(*reader));
  }

  /// Takes up to `max_samples` samples (1 to kMaxTakeSamples); errors only
  /// when Cyclone fails. Call from one thread at a time.
  core::Result<std::vector<Update<Msg>>> take(std::size_t max_samples = 256) {
    auto samples = reader_.take(max_samples);
    if (!samples) return samples.error();
    std::vector<Update<Msg>> out;
    out.reserve(samples->size());
    TopicStats delta;
    for (std::size_t i = 0; i < samples->size(); ++i) {
      const Msg& m = samples->data(i);
      const SampleInfo& info = samples->info(i);
      Update<Msg> u{key_of(m), info.instance_state, std::nullopt, info};
      if (info.valid_data) {
        if (core::Status s = validate(m); s) {
          u.value = from_msg(m);
          ++delta.accepted;
        } else {
          ++delta.rejected;
          delta.last_rejection = s.error().message;
          // A removal must not be lost with a bad last sample: deliver the
          // state change alone.
          if (info.instance_state == InstanceState::kAlive) continue;
        }
      } else if (info.instance_state == InstanceState::kAlive) {
        continue;  // nothing to say
      }
      if (info.instance_state != InstanceState::kAlive && info.sample_rank == 0) {
        ++(info.instance_state == InstanceState::kDisposed ? delta.disposed : delta.no_writers);
      }
      out.push_back(std::move(u));
    }
    stats_->add(delta);
    return out;
  }

  /// A snapshot of the counters; any thread.
  TopicStats stats() const { return stats_->get(); }

  const Reader<Msg>& reader() const { return reader_; }

 private:
  class SharedStats {
   public:
    void add(const TopicStats& d) {
      const std::lock_guard<std::mutex> lock(mutex_);
      stats_.accepted += d.accepted;
      stats_.rejected += d.rejected;
      stats_.disposed += d.disposed;
      stats_.no_writers += d.no_writers;
      if (d.rejected > 0) stats_.last_rejection = d.last_rejection;
    }
    TopicStats get() const {
      const std::lock_guard<std::mutex> lock(mutex_);
      return stats_;
    }

   private:
    mutable std::mutex mutex_;
    TopicStats stats_;
  };

  explicit Subscription(Reader<Msg> reader)
      : reader_(std::move(reader)), stats_(std::make_shared<SharedStats>()) {}

  Reader<Msg> reader_;
  std::shared_ptr<SharedStats> stats_;
};

}  // namespace sightline::api
