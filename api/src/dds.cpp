#include "sightline/api/dds.h"

#include <algorithm>
#include <cstdlib>
#include <string>

#include "sightline/api/dds_config.h"

namespace sightline::api {

const char* to_string(InstanceState state) {
  switch (state) {
    case InstanceState::kAlive:
      return "alive";
    case InstanceState::kDisposed:
      return "disposed";
    case InstanceState::kNoWriters:
      return "no_writers";
  }
  return "unknown";
}

namespace detail {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

dds_duration_t seconds_to_duration(double s) { return static_cast<dds_duration_t>(s * 1e9); }

// Topics, writers and readers all get the full profile: Cyclone merges the
// topic's QoS into endpoints only for policies the endpoint leaves unset, and
// a reader and a writer whose policies disagree would silently not match.
QosPtr make_qos(const QosProfile& p, const std::string& partition) {
  QosPtr qos(dds_create_qos());
  if (!qos) return qos;
  dds_qset_reliability(qos.get(),
                       p.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                               : DDS_RELIABILITY_BEST_EFFORT,
                       seconds_to_duration(p.max_blocking_time_s));
  dds_qset_durability(qos.get(), p.durability == Durability::kTransientLocal
                                     ? DDS_DURABILITY_TRANSIENT_LOCAL
                                     : DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, p.history_depth);
  dds_qset_writer_data_lifecycle(qos.get(), p.autodispose_unregistered);
  if (!partition.empty()) dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}

core::Status check_profile(const QosProfile& p, const std::string& topic) {
  if (p.history_depth < 1) {
    return core::make_error(
        core::ErrorCode::kInvalidArgument,
        "QoS of " + topic + ": history_depth must be >= 1, got " + std::to_string(p.history_depth));
  }
  if (!(p.max_blocking_time_s >= 0.0 && p.max_blocking_time_s <= 3600.0)) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "QoS of " + topic + ": max_blocking_time_s must be in [0, 3600]");
  }
  return core::Ok{};
}

core::Error out_of_memory(std::string_view call, std::string_view subject) {
  return core::make_error(core::ErrorCode::kTransport,
                          std::string(call) + "(" + std::string(subject) + "): out of memory");
}

}  // namespace

Entity::~Entity() {
  // Children are gone by now (each keeps its parent alive), so this deletes
  // exactly one entity and whatever Cyclone created implicitly under it.
  // Nothing useful can be done with an error in a destructor.
  static_cast<void>(dds_delete(handle_));
}

core::Error dds_error(std::string_view call, std::string_view subject, dds_return_t rc) {
  const core::ErrorCode code = rc == DDS_RETCODE_BAD_PARAMETER ? core::ErrorCode::kInvalidArgument
                                                               : core::ErrorCode::kTransport;
  std::string message(call);
  message += "(";
  message += subject;
  message += "): ";
  message += dds_strretcode(rc);
  message += " (" + std::to_string(rc) + ")";
  return core::make_error(code, std::move(message));
}

core::Result<EntityPtr> create_participant(std::uint32_t domain_id) {
  const dds_entity_t p =
      dds_create_participant(static_cast<dds_domainid_t>(domain_id), nullptr, nullptr);
  if (p < 0) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    core::Error e = dds_error("dds_create_participant", "domain " + std::to_string(domain_id), p);
    e.message += std::string("; CYCLONEDDS_URI=") + (uri != nullptr ? uri : "(unset)");
    return e;
  }
  return std::make_shared<const Entity>(p, nullptr);
}

core::Result<EntityPtr> create_topic(const EntityPtr& participant,
                                     const dds_topic_descriptor_t& descriptor,
                                     const std::string& name, const QosProfile& qos) {
  if (core::Status s = check_profile(qos, name); !s) return s.error();
  QosPtr q = make_qos(qos, {});
  if (!q) return out_of_memory("dds_create_qos", name);
  const dds_entity_t t =
      dds_create_topic(participant->get(), &descriptor, name.c_str(), q.get(), nullptr);
  if (t < 0) return dds_error("dds_create_topic", name, t);
  return std::make_shared<const Entity>(t, participant);
}

core::Result<EntityPtr> create_writer(const EntityPtr& participant, const EntityPtr& topic,
                                      const std::string& topic_name, const QosProfile& qos,
                                      const std::string& partition) {
  if (core::Status s = check_profile(qos, topic_name); !s) return s.error();
  QosPtr q = make_qos(qos, partition);
  if (!q) return out_of_memory("dds_create_qos", topic_name);
  const dds_entity_t w = dds_create_writer(participant->get(), topic->get(), q.get(), nullptr);
  if (w < 0) return dds_error("dds_create_writer", topic_name, w);
  // Cyclone's implicit publisher is a child of the participant; the writer
  // keeps the topic (and through it the participant) alive.
  return std::make_shared<const Entity>(w, topic);
}

core::Result<std::pair<EntityPtr, EntityPtr>> create_reader(const EntityPtr& participant,
                                                            const EntityPtr& topic,
                                                            const std::string& topic_name,
                                                            const QosProfile& qos,
                                                            const std::string& partition) {
  if (core::Status s = check_profile(qos, topic_name); !s) return s.error();
  QosPtr q = make_qos(qos, partition);
  if (!q) return out_of_memory("dds_create_qos", topic_name);
  const dds_entity_t r = dds_create_reader(participant->get(), topic->get(), q.get(), nullptr);
  if (r < 0) return dds_error("dds_create_reader", topic_name, r);
  auto reader = std::make_shared<const Entity>(r, topic);
  const dds_entity_t c = dds_create_readcondition(r, DDS_ANY_STATE);
  if (c < 0) return dds_error("dds_create_readcondition", topic_name, c);
  auto condition = std::make_shared<const Entity>(c, reader);
  return std::make_pair(std::move(reader), std::move(condition));
}

core::Status write(dds_entity_t writer, const std::string& topic_name, const void* sample) {
  const dds_return_t rc = dds_write(writer, sample);
  if (rc < 0) return dds_error("dds_write", topic_name, rc);
  return core::Ok{};
}

core::Status dispose(dds_entity_t writer, const std::string& topic_name, const void* key_sample) {
  const dds_return_t rc = dds_dispose(writer, key_sample);
  if (rc < 0) return dds_error("dds_dispose", topic_name, rc);
  return core::Ok{};
}

core::Result<InstanceHandle> register_instance(dds_entity_t writer, const std::string& topic_name,
                                               const void* key_sample) {
  dds_instance_handle_t handle = 0;
  const dds_return_t rc = dds_register_instance(writer, &handle, key_sample);
  if (rc < 0) return dds_error("dds_register_instance", topic_name, rc);
  return InstanceHandle{handle};
}

core::Status unregister_instance(dds_entity_t writer, const std::string& topic_name,
                                 const void* key_sample) {
  const dds_return_t rc = dds_unregister_instance(writer, key_sample);
  if (rc < 0) return dds_error("dds_unregister_instance", topic_name, rc);
  return core::Ok{};
}

core::Result<std::uint32_t> matched_readers(dds_entity_t writer, const std::string& topic_name) {
  dds_publication_matched_status_t status{};
  const dds_return_t rc = dds_get_publication_matched_status(writer, &status);
  if (rc < 0) return dds_error("dds_get_publication_matched_status", topic_name, rc);
  return std::uint32_t{status.current_count};
}

core::Result<std::uint32_t> matched_writers(dds_entity_t reader, const std::string& topic_name) {
  dds_subscription_matched_status_t status{};
  const dds_return_t rc = dds_get_subscription_matched_status(reader, &status);
  if (rc < 0) return dds_error("dds_get_subscription_matched_status", topic_name, rc);
  return std::uint32_t{status.current_count};
}

core::Result<bool> wait_for_readers(dds_entity_t writer, const std::string& topic_name,
                                    std::uint32_t count, Deadline deadline) {
  // A private waitset on the writer's own status condition: it triggers on
  // every change of the matched count.
  const dds_entity_t participant = dds_get_participant(writer);
  if (participant < 0) return dds_error("dds_get_participant", topic_name, participant);
  const dds_entity_t ws = dds_create_waitset(participant);
  if (ws < 0) return dds_error("dds_create_waitset", topic_name, ws);
  const Entity waitset(ws, nullptr);
  dds_return_t rc = dds_set_status_mask(writer, DDS_PUBLICATION_MATCHED_STATUS);
  if (rc < 0) return dds_error("dds_set_status_mask", topic_name, rc);
  rc = dds_waitset_attach(ws, writer, 0);
  if (rc < 0) return dds_error("dds_waitset_attach", topic_name, rc);
  for (;;) {
    auto matched = matched_readers(writer, topic_name);
    if (!matched) return matched.error();
    if (*matched >= count) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    rc = dds_waitset_wait(ws, nullptr, 0, timeout_until(deadline));
    if (rc < 0) return dds_error("dds_waitset_wait", topic_name, rc);
  }
}

core::Result<bool> wait_for_acks(dds_entity_t writer, const std::string& topic_name,
                                 Deadline deadline) {
  const dds_return_t rc = dds_wait_for_acks(writer, timeout_until(deadline));
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  if (rc < 0) return dds_error("dds_wait_for_acks", topic_name, rc);
  return true;
}

core::Result<Loan> take(dds_entity_t reader, const std::string& topic_name,
                        std::size_t max_samples) {
  if (max_samples < 1 || max_samples > kMaxTakeSamples) {
    return core::make_error(core::ErrorCode::kInvalidArgument,
                            "take(" + topic_name + "): max_samples must be in [1, " +
                                std::to_string(kMaxTakeSamples) + "], got " +
                                std::to_string(max_samples));
  }
  Loan loan;
  loan.buffers.assign(max_samples, nullptr);  // buffers[0] == nullptr asks for a loan
  std::vector<dds_sample_info_t> infos(max_samples);
  const dds_return_t n = dds_take(reader, loan.buffers.data(), infos.data(), max_samples,
                                  static_cast<std::uint32_t>(max_samples));
  if (n < 0) return dds_error("dds_take", topic_name, n);
  const auto count = static_cast<std::size_t>(n);
  loan.buffers.resize(count);
  loan.infos.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const dds_sample_info_t& in = infos[i];
    SampleInfo out;
    out.valid_data = in.valid_data;
    switch (in.instance_state) {
      case DDS_IST_ALIVE:
        out.instance_state = InstanceState::kAlive;
        break;
      case DDS_IST_NOT_ALIVE_DISPOSED:
        out.instance_state = InstanceState::kDisposed;
        break;
      case DDS_IST_NOT_ALIVE_NO_WRITERS:
        out.instance_state = InstanceState::kNoWriters;
        break;
    }
    out.source_timestamp_ns = in.source_timestamp;
    out.instance = in.instance_handle;
    out.publication = in.publication_handle;
    out.sample_rank = in.sample_rank;
    loan.infos.push_back(out);
  }
  return loan;
}

void return_loan(dds_entity_t reader, Loan& loan) noexcept {
  if (!loan.buffers.empty() && loan.buffers[0] != nullptr) {
    // Fails only for a reader already deleted, which our ownership rules out.
    static_cast<void>(dds_return_loan(reader, loan.buffers.data(),
                                      static_cast<std::int32_t>(loan.buffers.size())));
  }
  loan.buffers.clear();
  loan.infos.clear();
}

dds_duration_t timeout_until(Deadline deadline) {
  if (deadline == Deadline::max()) return DDS_INFINITY;
  const auto left = deadline - std::chrono::steady_clock::now();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
  return std::clamp<std::int64_t>(ns, 0, DDS_INFINITY);
}

}  // namespace detail

core::Result<Participant> Participant::create(const ParticipantOptions& options) {
  if (options.domain_id > 230) {
    return core::make_error(
        core::ErrorCode::kInvalidArgument,
        "domain_id must be in [0, 230], got " + std::to_string(options.domain_id));
  }
  if (auto config = ensure_dds_config(); !config) return config.error();
  auto entity = detail::create_participant(options.domain_id);
  if (!entity) return entity.error();
  return Participant(std::move(*entity), options);
}

core::Result<GuardCondition> GuardCondition::create(const Participant& participant) {
  const dds_entity_t g = dds_create_guardcondition(participant.handle());
  if (g < 0) return detail::dds_error("dds_create_guardcondition", "guard", g);
  return GuardCondition(std::make_shared<const detail::Entity>(g, participant.entity()));
}

core::Status GuardCondition::trigger() {
  const dds_return_t rc = dds_set_guardcondition(handle(), true);
  if (rc < 0) return detail::dds_error("dds_set_guardcondition", "guard", rc);
  return core::Ok{};
}

core::Status GuardCondition::reset() {
  const dds_return_t rc = dds_set_guardcondition(handle(), false);
  if (rc < 0) return detail::dds_error("dds_set_guardcondition", "guard", rc);
  return core::Ok{};
}

core::Result<bool> GuardCondition::triggered() const {
  bool value = false;
  const dds_return_t rc = dds_read_guardcondition(handle(), &value);
  if (rc < 0) return detail::dds_error("dds_read_guardcondition", "guard", rc);
  return value;
}

core::Result<WaitSet> WaitSet::create(const Participant& participant) {
  const dds_entity_t ws = dds_create_waitset(participant.handle());
  if (ws < 0) return detail::dds_error("dds_create_waitset", "waitset", ws);
  return WaitSet(std::make_shared<const detail::Entity>(ws, participant.entity()));
}

core::Status WaitSet::attach_condition(dds_entity_t condition, Token token) {
  const dds_return_t rc =
      dds_waitset_attach(entity_->get(), condition, static_cast<dds_attach_t>(token));
  if (rc < 0) return detail::dds_error("dds_waitset_attach", "waitset", rc);
  ++attached_;
  return core::Ok{};
}

core::Status WaitSet::detach_condition(dds_entity_t condition) {
  const dds_return_t rc = dds_waitset_detach(entity_->get(), condition);
  if (rc < 0) return detail::dds_error("dds_waitset_detach", "waitset", rc);
  if (attached_ > 0) --attached_;
  return core::Ok{};
}

core::Result<std::vector<WaitSet::Token>> WaitSet::wait_until(Deadline deadline) {
  std::vector<dds_attach_t> triggered(std::max<std::size_t>(attached_, 1));
  const dds_return_t n = dds_waitset_wait(entity_->get(), triggered.data(), triggered.size(),
                                          detail::timeout_until(deadline));
  if (n < 0) return detail::dds_error("dds_waitset_wait", "waitset", n);
  // More may have triggered than were attached through this object (a
  // condition attached and deleted); Cyclone fills at most the buffer.
  triggered.resize(std::min(static_cast<std::size_t>(n), triggered.size()));
  std::vector<Token> tokens;
  tokens.reserve(triggered.size());
  for (dds_attach_t a : triggered) tokens.push_back(static_cast<Token>(a));
  return tokens;
}

}  // namespace sightline::api
