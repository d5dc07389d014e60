#include "sightline/server/ingest_server.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "sightline/api/dds.h"
#include "sightline/api/messages.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"
#include "sightline/api/validate.h"

namespace sightline::server {
namespace {

double unix_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

core::Error store_error(const char* what, const storage::Error& e) {
  return core::Error{core::ErrorCode::kIo, std::string(what) + ": " + e.message};
}

template <typename Msg>
core::Result<api::Subscription<Msg>> subscribe(const api::Participant& p) {
  return api::Subscription<Msg>::create(p);
}

// Rounds taken at stop after the first: 1,024 x take_per_round per topic.
constexpr int kMaxDrainRounds = 1024;

// Rate limit for the rejection warning of one topic.
struct RejectionLog {
  std::uint64_t logged = 0;
  std::chrono::steady_clock::time_point last{};
};

}  // namespace

struct IngestServer::Impl {
  IngestOptions options;
  std::unique_ptr<storage::MissionStore> store;
  std::optional<api::Participant> participant;
  std::optional<api::Subscription<api::msg::AgentStatus>> status;
  std::optional<api::Subscription<api::msg::TrajectorySample>> trajectory;
  std::optional<api::Subscription<api::msg::PoseCorrection>> corrections;
  std::optional<api::Subscription<api::msg::FrontierSummary>> frontiers;
  std::optional<api::Subscription<api::msg::Viewpoint>> viewpoints;
  std::optional<api::Subscription<api::msg::TopoNode>> topo_nodes;
  std::optional<api::Subscription<api::msg::TopoEdge>> topo_edges;
  std::optional<api::Subscription<api::msg::CommandAck>> acks;
  std::optional<api::Subscription<api::msg::CoverageSample>> coverage;
  std::optional<api::Publication<api::msg::Command>> commands;
  std::mutex commands_mutex;  // Publication is one thread at a time
  // The command last written to each agent's instance (under commands_mutex):
  // once it reaches a final state the instance is disposed, so an agent
  // process that restarts does not carry out a finished order again.
  std::map<core::AgentId, std::uint64_t> last_command;
  std::optional<api::GuardCondition> stop_guard;
  std::optional<api::WaitSet> waitset;

  MissionFolder folder;                          // ingest thread only (after start)
  double mission_start_unix_s = 0.0;             // the mission clock's zero (meta.created_unix_s)
  std::array<RejectionLog, 9> rejection_logs{};  // one per subscription
  std::uint64_t last_committed = 0;

  mutable std::mutex mutex;
  mutable std::condition_variable published;
  std::shared_ptr<const MissionState> snap;
  FoldStats fold_stats;
  std::uint64_t batches_failed = 0;
  std::string last_store_error;

  std::mutex stop_mutex;
  bool stopped = false;
  storage::Status close_status = storage::Ok{};
  std::thread thread;

  void run();
  /// One pass over every subscription; returns the samples taken.
  std::size_t round(storage::WriteBatch& batch);
  void publish_snapshot();
  void log_rejections(bool final_report);
  std::vector<TopicCounters> topic_counters() const;
};

core::Result<std::unique_ptr<IngestServer>> IngestServer::start(IngestOptions options) {
  if (options.take_per_round < 1 || options.take_per_round > api::kMaxTakeSamples) {
    return core::Error{core::ErrorCode::kInvalidArgument, "take_per_round out of [1, 4096]"};
  }
  auto impl = std::make_unique<Impl>();
  auto store = storage::open_mission_store(options.db_path);
  if (!store) return store_error(options.db_path.c_str(), store.error());
  impl->store = std::move(*store);
  auto mission = impl->store->load_mission();
  if (!mission) return store_error("load_mission", mission.error());
  impl->folder = MissionFolder(state_from_snapshot(*mission));
  impl->mission_start_unix_s = mission->meta.created_unix_s;
  impl->folder.remember_pose_stamps(mission->poses);
  spdlog::info(
      "mission {} ({}): reloaded {} agents, {} frontiers, {} viewpoints, {} nodes, {} edges",
      mission->meta.mission_name, mission->meta.mission_id, mission->agents.size(),
      mission->frontiers.size(), mission->viewpoints.size(), mission->topo_nodes.size(),
      mission->topo_edges.size());

  auto p = api::Participant::create({options.domain_id, options.partition});
  if (!p) return p.error();
  impl->participant.emplace(std::move(*p));
  const api::Participant& part = *impl->participant;
#define SIGHTLINE_SUBSCRIBE(member, Msg)     \
  do {                                       \
    auto s = subscribe<api::msg::Msg>(part); \
    if (!s) return s.error();                \
    impl->member.emplace(std::move(*s));     \
  } while (false)
  SIGHTLINE_SUBSCRIBE(status, AgentStatus);
  SIGHTLINE_SUBSCRIBE(trajectory, TrajectorySample);
  SIGHTLINE_SUBSCRIBE(corrections, PoseCorrection);
  SIGHTLINE_SUBSCRIBE(frontiers, FrontierSummary);
  SIGHTLINE_SUBSCRIBE(viewpoints, Viewpoint);
  SIGHTLINE_SUBSCRIBE(topo_nodes, TopoNode);
  SIGHTLINE_SUBSCRIBE(topo_edges, TopoEdge);
  SIGHTLINE_SUBSCRIBE(acks, CommandAck);
  SIGHTLINE_SUBSCRIBE(coverage, CoverageSample);
#undef SIGHTLINE_SUBSCRIBE
  auto commands = api::Publication<api::msg::Command>::create(part);
  if (!commands) return commands.error();
  impl->commands.emplace(std::move(*commands));
  auto guard = api::GuardCondition::create(part);
  if (!guard) return guard.error();
  impl->stop_guard.emplace(std::move(*guard));
  auto ws = api::WaitSet::create(part);
  if (!ws) return ws.error();
  impl->waitset.emplace(std::move(*ws));
  api::WaitSet& w = *impl->waitset;
  for (const core::Status& s :
       {w.attach(impl->status->reader(), 1), w.attach(impl->trajectory->reader(), 1),
        w.attach(impl->corrections->reader(), 1), w.attach(impl->frontiers->reader(), 1),
        w.attach(impl->viewpoints->reader(), 1), w.attach(impl->topo_nodes->reader(), 1),
        w.attach(impl->topo_edges->reader(), 1), w.attach(impl->acks->reader(), 1),
        w.attach(impl->coverage->reader(), 1), w.attach(*impl->stop_guard, 0)}) {
    if (!s) return s.error();
  }
  impl->options = std::move(options);
  impl->publish_snapshot();
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<IngestServer>(new IngestServer(std::move(impl)));
}

IngestServer::IngestServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

IngestServer::~IngestServer() { (void)stop(); }

storage::Status IngestServer::stop() {
  const std::lock_guard<std::mutex> lock(impl_->stop_mutex);
  if (impl_->stopped) return impl_->close_status;
  impl_->stopped = true;
  if (auto s = impl_->stop_guard->trigger(); !s) {
    // Cannot wake the thread: a broken invariant, not an input problem.
    spdlog::critical("stop: {}", s.error().message);
    std::terminate();
  }
  impl_->thread.join();
  impl_->log_rejections(true);
  impl_->close_status = impl_->store->close();
  if (!impl_->close_status) {
    spdlog::error("mission database: {}", impl_->close_status.error().message);
  }
  return impl_->close_status;
}

std::shared_ptr<const MissionState> IngestServer::snapshot() const {
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->snap;
}

bool IngestServer::wait_for(const std::function<bool(const MissionState&)>& done,
                            std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  return impl_->published.wait_until(lock, deadline, [&] { return done(*impl_->snap); });
}

IngestStats IngestServer::stats() const {
  IngestStats s;
  s.topics = impl_->topic_counters();
  s.store = impl_->store->stats();
  const std::lock_guard<std::mutex> lock(impl_->mutex);
  s.fold = impl_->fold_stats;
  s.batches_failed = impl_->batches_failed;
  s.last_store_error = impl_->last_store_error;
  return s;
}

storage::MissionStore& IngestServer::store() { return *impl_->store; }

core::Result<storage::CommandRecord> IngestServer::send_command(api::Command command,
                                                                const std::string& params_json) {
  const double now = unix_now_s();
  // The wire's stamps are the mission clock: seconds since the mission began.
  command.issued_s = std::max(0.0, now - impl_->mission_start_unix_s);
  command.command_id = 1;  // checked with a placeholder id before anything is stored
  if (auto s = api::validate(api::to_msg(command)); !s) return s.error();
  // One command at a time from creation to the DDS write: the topic keeps
  // the latest sample per agent, so ids must reach it in order (else an
  // older command would replace a newer one).
  const std::lock_guard<std::mutex> lock(impl_->commands_mutex);
  storage::NewCommand nc;
  nc.agent = command.target;
  nc.kind = api::to_string(command.kind);
  nc.params_json = params_json;
  nc.stamp_s = now;
  auto created = impl_->store->create_command(std::move(nc));
  if (!created) return store_error("create_command", created.error());
  command.command_id = static_cast<std::uint64_t>(created->id);
  // 'sent' is recorded before the write: an agent may acknowledge within a
  // millisecond, and its 'accepted' must find the command past 'created'.
  auto sent = impl_->store->transition_command(created->id, storage::CommandState::kSent, now);
  if (!sent) return store_error("command sent", sent.error());
  const core::Status written = impl_->commands->publish(command);
  if (!written) {
    auto failed =
        impl_->store->transition_command(created->id, storage::CommandState::kFailed, unix_now_s(),
                                         "not sent: " + written.error().message);
    if (failed && impl_->options.on_command) impl_->options.on_command(*failed);
    return written.error();
  }
  impl_->last_command[command.target] = command.command_id;
  if (impl_->options.on_command) impl_->options.on_command(*sent);
  {
    // The timeline names who sent it: the team assignment marks its own.
    const auto params = nlohmann::json::parse(params_json, nullptr, /*allow_exceptions=*/false);
    const bool assigned = params.is_object() && params.contains("source") &&
                          params["source"].is_string() && params["source"] == "assignment";
    storage::WriteBatch b;
    storage::EventRecord e;
    e.stamp_s = now;
    e.source = assigned ? "assignment" : "operator";
    e.message = "command " + std::to_string(sent->id) + " (" + sent->kind + ") sent to agent " +
                std::to_string(sent->agent);
    if (auto s = b.append_event(std::move(e)); s) {
      if (auto w = impl_->store->write(std::move(b)); !w) {
        spdlog::error("mission database: command event not stored: {}", w.error().message);
      }
    }
  }
  return *sent;
}

void IngestServer::Impl::publish_snapshot() {
  auto next = std::make_shared<const MissionState>(folder.state());
  {
    const std::lock_guard<std::mutex> lock(mutex);
    snap = std::move(next);
    fold_stats = folder.stats();
  }
  published.notify_all();
}

std::vector<TopicCounters> IngestServer::Impl::topic_counters() const {
  std::vector<TopicCounters> out;
  auto add = [&out](const auto& sub) {
    const api::TopicStats t = sub->stats();
    out.push_back(TopicCounters{sub->reader().topic_name(), t.accepted, t.rejected, t.disposed,
                                t.no_writers, t.last_rejection});
  };
  add(status);
  add(trajectory);
  add(corrections);
  add(frontiers);
  add(viewpoints);
  add(topo_nodes);
  add(topo_edges);
  add(acks);
  add(coverage);
  return out;
}

void IngestServer::Impl::log_rejections(bool final_report) {
  const auto now = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(options.rejection_log_period_s);
  const std::vector<TopicCounters> counters = topic_counters();
  for (std::size_t i = 0; i < counters.size(); ++i) {
    RejectionLog& log = rejection_logs.at(i);  // one per subscription
    const TopicCounters& c = counters[i];
    if (c.rejected == log.logged) continue;
    if (!final_report && now - log.last < period) continue;
    spdlog::warn("{}: {} samples rejected ({} in all); latest: {}", c.topic,
                 c.rejected - log.logged, c.rejected, c.last_rejection);
    log.logged = c.rejected;
    log.last = now;
  }
}

std::size_t IngestServer::Impl::round(storage::WriteBatch& batch) {
  const double now = unix_now_s();
  const std::size_t n = options.take_per_round;
  std::size_t count = 0;
  auto drain = [n, &count](auto& sub, auto&& on_value, auto&& on_gone) {
    auto taken = sub->take(n);
    if (!taken) {
      spdlog::error("take: {}", taken.error().message);
      return;
    }
    count += taken->size();
    for (auto& u : *taken) {
      if (u.value) on_value(*u.value);
      if (u.state != api::InstanceState::kAlive && u.info.sample_rank == 0) {
        on_gone(u.key, u.state);
      }
    }
  };
  using api::InstanceState;
  drain(
      status, [&](const api::AgentStatus& v) { folder.on_status(v, now, batch); },
      [&](const api::AgentKey& k, InstanceState) {
        // Disposed or no writers: either way the agent is not talking now.
        folder.on_agent_unreachable(k.agent, now, batch);
      });
  drain(
      trajectory, [&](const api::TrajectorySample& v) { folder.on_trajectory(v, batch); },
      [](const api::AgentKey&, InstanceState) {});
  drain(
      corrections, [&](const api::PoseCorrection& v) { folder.on_pose_correction(v, batch); },
      [](const api::PoseKey&, InstanceState) {});
  drain(
      frontiers, [&](const core::FrontierSummary& v) { folder.on_frontier(v, batch); },
      [&](const core::FrontierKey& k, InstanceState s) {
        if (s == InstanceState::kDisposed) folder.on_frontier_removed(k, now, batch);
      });
  drain(
      viewpoints, [&](const api::Viewpoint& v) { folder.on_viewpoint(v, batch); },
      [&](const api::ViewpointKey& k, InstanceState s) {
        if (s == InstanceState::kDisposed) folder.on_viewpoint_removed(k, batch);
      });
  drain(
      topo_nodes, [&](const api::TopoNode& v) { folder.on_topo_node(v, batch); },
      [&](const api::TopoNodeRef& k, InstanceState s) {
        if (s == InstanceState::kDisposed) folder.on_topo_node_removed(k, batch);
      });
  drain(
      topo_edges, [&](const api::TopoEdge& v) { folder.on_topo_edge(v, batch); },
      [&](const api::TopoEdgeKey& k, InstanceState s) {
        if (s == InstanceState::kDisposed) folder.on_topo_edge_removed(k, batch);
      });
  std::vector<api::CommandAck> new_acks;
  drain(
      acks,
      [&](const api::CommandAck& v) {
        folder.on_command_ack(v);
        new_acks.push_back(v);
      },
      [](const api::CommandAckKey&, InstanceState) {});
  drain(
      coverage, [&](const api::CoverageSample& v) { folder.on_coverage(v); },
      [](const api::CoverageKey&, InstanceState) {});  // the series stays when the sim ends
  if (!batch.empty()) {
    const std::size_t ops = batch.size();
    if (auto s = store->write(std::move(batch)); !s) {
      spdlog::error("mission database: {} operations not stored: {}", ops, s.error().message);
      const std::lock_guard<std::mutex> lock(mutex);
      ++batches_failed;
      last_store_error = s.error().message;
    }
    batch = storage::WriteBatch();
  }
  // Acknowledgements move commands (created by issue 6's dispatcher) through
  // their lifecycle, durably and behind the batch above; each step is also an
  // event of the agent's (a rejection or a failure a warning, with why).
  storage::WriteBatch events;
  for (const api::CommandAck& a : new_acks) {
    auto r = store->transition_command(static_cast<storage::CommandId>(a.command_id),
                                       command_state_of(a.state), now, a.reason);
    if (r) {
      const bool bad = r->state == storage::CommandState::kRejected ||
                       r->state == storage::CommandState::kFailed;
      storage::EventRecord e;
      e.stamp_s = now;
      e.severity = bad ? storage::Severity::kWarning : storage::Severity::kInfo;
      e.source = "agent/" + std::to_string(a.agent);
      e.message = "command " + std::to_string(r->id) + " (" + r->kind + ") " +
                  storage::to_string(r->state) + (r->reason.empty() ? "" : ": " + r->reason);
      if (auto s = events.append_event(std::move(e)); !s) {
        spdlog::debug("command {}: no event: {}", r->id, s.error().message);
      }
    }
    if (r && (r->state == storage::CommandState::kCompleted ||
              r->state == storage::CommandState::kFailed ||
              r->state == storage::CommandState::kRejected)) {
      // Finished: take it off the wire, unless a newer command replaced it.
      const std::lock_guard<std::mutex> lock(commands_mutex);
      const auto last = last_command.find(a.agent);
      if (last != last_command.end() && last->second == a.command_id) {
        if (auto s = commands->dispose(api::AgentKey{a.agent}); !s) {
          spdlog::warn("command {}: not disposed: {}", a.command_id, s.error().message);
        }
        last_command.erase(last);
      }
    }
    if (r && options.on_command) options.on_command(*r);
    if (!r && r.error().code != storage::ErrorCode::kNotFound &&
        r.error().code != storage::ErrorCode::kIllegalTransition) {
      spdlog::error("command {}: {}", a.command_id, r.error().message);
    } else if (!r) {
      spdlog::debug("ack of command {} from agent {}: {}", a.command_id, a.agent,
                    r.error().message);
    }
  }
  if (!events.empty()) {
    if (auto s = store->write(std::move(events)); !s) {
      spdlog::error("mission database: command events not stored: {}", s.error().message);
    }
  }
  return count;
}

void IngestServer::Impl::run() {
  using clock = std::chrono::steady_clock;
  const auto snapshot_period = std::chrono::milliseconds(options.snapshot_period_ms);
  auto last_publish = clock::now();
  std::uint64_t published_revision = folder.state().revision;
  storage::WriteBatch batch;
  for (;;) {
    const bool dirty = folder.state().revision != published_revision;
    const storage::StoreStats ss = store->stats();
    const bool pending = ss.queue_ops > 0;
    const api::Deadline deadline =
        dirty ? last_publish + snapshot_period
              : clock::now() + (pending ? std::chrono::milliseconds(20) : std::chrono::seconds(1));
    auto woke = waitset->wait_until(deadline);
    if (!woke) {
      spdlog::error("wait: {}", woke.error().message);
    }
    bool stop_now = false;
    if (auto t = stop_guard->triggered(); t && *t) stop_now = true;
    std::size_t taken = round(batch);
    // On the way out, take what has arrived (a round takes at most
    // take_per_round of each topic); bounded, for writers that never pause.
    for (int extra = 0; stop_now && taken > 0 && extra < kMaxDrainRounds; ++extra) {
      taken = round(batch);
    }
    if (folder.state().revision != published_revision &&
        (stop_now || clock::now() - last_publish >= snapshot_period)) {
      publish_snapshot();
      published_revision = folder.state().revision;
      last_publish = clock::now();
    }
    log_rejections(false);
    if (options.on_commit) {
      const storage::StoreStats now_stats = store->stats();
      if (now_stats.committed_ops != last_committed) {
        last_committed = now_stats.committed_ops;
        options.on_commit(now_stats);
      }
    }
    if (stop_now) break;
  }
  if (auto s = store->flush(); !s) spdlog::error("flush: {}", s.error().message);
  if (options.on_commit) options.on_commit(store->stats());
}

}  // namespace sightline::server
