#pragma once

// A typed writer of one topic that takes C++ values (types.h): converts,
// checks the value with the same rules every reader applies (validate.h),
// and writes. A value that would be rejected at the other end is an Error
// here and nothing is sent.
//
//   auto pub = api::Publication<api::msg::FrontierSummary>::create(participant);
//   pub->publish(summary);                          // new or changed frontier
//   pub->dispose(core::FrontierKey{owner, uid});    // removed frontier

#include <type_traits>
#include <utility>

#include "sightline/api/convert.h"
#include "sightline/api/dds.h"
#include "sightline/api/messages.h"
#include "sightline/api/validate.h"

namespace sightline::api {

template <typename Msg>
class Publication {
 public:
  using Value = typename MessageTraits<Msg>::Value;
  using Key = typename MessageTraits<Msg>::Key;

  /// On the topic MessageTraits<Msg> names, with its QoS.
  static core::Result<Publication> create(const Participant& participant) {
    auto topic = Topic<Msg>::create(participant);
    if (!topic) return topic.error();
    return create(participant, *topic);
  }
  static core::Result<Publication> create(const Participant& participant, const Topic<Msg>& topic) {
    auto writer = Writer<Msg>::create(participant, topic);
    if (!writer) return writer.error();
    return Publication(std::move(*writer));
  }

  /// Writes `value` as the latest sample of its instance. Call from one
  /// thread at a time (viewpoints reuse conversion buffers).
  core::Status publish(const Value& value) {
    Msg m = encode(value);
    if (core::Status s = validate(m); !s) return s;
    return writer_.write(m);
  }
  /// Removes instance `key`: readers see it disposed.
  core::Status dispose(const Key& key) {
    Msg m{};
    set_key(m, key);
    return writer_.dispose(m);
  }
  /// Stops writing instance `key` without removing it (readers see
  /// kNoWriters once no other writer has it).
  core::Status unregister(const Key& key) {
    Msg m{};
    set_key(m, key);
    return writer_.unregister_instance(m);
  }

  Writer<Msg>& writer() { return writer_; }
  const Writer<Msg>& writer() const { return writer_; }

 private:
  static constexpr bool kHasSequences = std::is_same_v<Msg, msg::Viewpoint>;
  struct NoBuffers {};

  explicit Publication(Writer<Msg> writer) : writer_(std::move(writer)) {}

  Msg encode(const Value& value) {
    if constexpr (kHasSequences) {
      return to_msg(value, buffers_);
    } else {
      return to_msg(value);
    }
  }

  Writer<Msg> writer_;
  [[no_unique_address]] std::conditional_t<kHasSequences, ViewpointBuffers, NoBuffers> buffers_;
};

}  // namespace sightline::api
