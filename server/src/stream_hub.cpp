#include "sightline/server/stream_hub.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iterator>
#include <optional>
#include <string_view>

#include "json_codec.h"

namespace sightline::server {

struct StreamHub::Counters {
  std::atomic<std::uint64_t> connected{0};
  std::atomic<std::uint64_t> refused{0};
  std::atomic<std::uint64_t> dropped_slow{0};
  std::atomic<std::uint64_t> messages{0};
  std::atomic<std::uint64_t> coalesced{0};
  std::atomic<std::uint64_t> ticks{0};
};

namespace {

using codec::dump;
using codec::json;

// One queued change: the delta list it goes to and its JSON text.
struct Change {
  std::string key;  // what it is about; a newer change of the key replaces it
  const char* section;
  std::string text;
};

// Sections of a delta in the order they are written.
constexpr const char* kSections[] = {"agents",
                                     "frontiers",
                                     "frontiers_removed",
                                     "topo_nodes",
                                     "topo_nodes_removed",
                                     "topo_edges",
                                     "topo_edges_removed",
                                     "viewpoints",
                                     "viewpoints_removed",
                                     "commands",
                                     "events",
                                     "coverage"};

std::string frontier_key(const core::FrontierKey& k) {
  return fmt::format("f/{}/{}", k.owner, k.uid);
}

std::string frontier_text(const core::FrontierSummary& f) {
  std::string out;
  codec::append_frontier(out, f);
  return out;
}

std::string frontier_ref_text(const core::FrontierKey& k) {
  return fmt::format(R"({{"owner":{},"uid":{}}})", k.owner, k.uid);
}

// Walks two key-ordered maps together: added(k, new), changed(k, old, new)
// when differ(old, new), removed(k, old).
template <typename Map, typename Differ, typename Added, typename Removed>
void diff_maps(const Map& before, const Map& after, Differ differ, Added added, Removed removed) {
  auto a = before.begin();
  auto b = after.begin();
  while (a != before.end() || b != after.end()) {
    if (b == after.end() || (a != before.end() && a->first < b->first)) {
      removed(a->first, a->second);
      ++a;
    } else if (a == before.end() || b->first < a->first) {
      added(b->first, b->second);
      ++b;
    } else {
      if (differ(a->second, b->second)) added(b->first, b->second);
      ++a;
      ++b;
    }
  }
}

}  // namespace

// One connection's queue. Its WsChannel side runs on the connection's
// strand; push() on the hub's thread.
struct StreamHub::Client : WsChannel {
  StreamOptions options;
  std::shared_ptr<Counters> counters;
  std::function<void()> wake;

  std::mutex mutex;
  std::optional<std::string> snapshot;
  std::map<std::string, Change> pending;
  std::size_t pending_bytes = 0;
  std::uint64_t revision = 0;
  bool overflowed = false;
  bool closed = false;

  // Queues `changes` (coalescing by key); false when the client has gone.
  bool push(const std::vector<Change>& changes, std::uint64_t rev) {
    bool dropped = false;
    {
      const std::lock_guard<std::mutex> lock(mutex);
      if (closed) return false;
      if (overflowed) return true;
      revision = rev;
      for (const Change& c : changes) {
        auto [it, inserted] = pending.try_emplace(c.key, c);
        if (!inserted) {
          pending_bytes -= it->second.text.size();
          it->second = c;
          ++counters->coalesced;
        }
        pending_bytes += c.text.size();
      }
      if (pending.size() > options.max_pending_items || pending_bytes > options.max_pending_bytes) {
        overflowed = dropped = true;
        pending.clear();
        pending_bytes = 0;
      }
    }
    if (dropped) {
      ++counters->dropped_slow;
      spdlog::warn(
          "stream: a client fell behind (more than {} changes or {} bytes queued); closing",
          options.max_pending_items, options.max_pending_bytes);
    }
    if (!changes.empty() || dropped) wake();
    return true;
  }

  std::optional<std::string> next() override {
    std::map<std::string, Change> items;
    std::uint64_t rev = 0;
    {
      const std::lock_guard<std::mutex> lock(mutex);
      if (snapshot) {
        std::optional<std::string> out = std::move(snapshot);
        snapshot.reset();
        ++counters->messages;
        return out;
      }
      if (overflowed || pending.empty()) return std::nullopt;
      items.swap(pending);
      pending_bytes = 0;
      rev = revision;
    }
    std::map<std::string_view, std::string> lists;
    for (auto& [key, c] : items) {
      std::string& list = lists[c.section];
      list += list.empty() ? '[' : ',';
      list += c.text;
    }
    std::string out = fmt::format(R"({{"type":"delta","revision":{})", rev);
    for (const char* section : kSections) {
      const auto it = lists.find(section);
      if (it == lists.end()) continue;
      fmt::format_to(std::back_inserter(out), R"(,"{}":{}])", section, it->second);
    }
    out += '}';
    ++counters->messages;
    return out;
  }

  std::string close_reason() override {
    const std::lock_guard<std::mutex> lock(mutex);
    return overflowed ? "too slow: the client's queue outgrew its limit" : "";
  }

  void on_closed() override {
    const std::lock_guard<std::mutex> lock(mutex);
    closed = true;
    pending.clear();
    snapshot.reset();
  }
};

core::Result<std::unique_ptr<StreamHub>> StreamHub::create(StreamOptions o, StreamBackend backend) {
  auto bad = [](const std::string& m) {
    return core::Error{core::ErrorCode::kInvalidArgument, "StreamOptions." + m};
  };
  if (!(o.max_rate_hz >= 0.1 && o.max_rate_hz <= 100.0)) {
    return bad("max_rate_hz must be in [0.1, 100]");
  }
  if (o.max_pending_items < 16 || o.max_pending_items > 10000000) {
    return bad("max_pending_items must be in [16, 10^7]");
  }
  if (o.max_pending_bytes < (std::size_t{64} << 10) ||
      o.max_pending_bytes > (std::size_t{1} << 30)) {
    return bad("max_pending_bytes must be in [64 KiB, 1 GiB]");
  }
  if (o.max_clients < 1 || o.max_clients > 1024) return bad("max_clients must be in [1, 1024]");
  if (o.snapshot_commands > 10000 || o.snapshot_events > 10000) {
    return bad("snapshot_commands and snapshot_events must be <= 10000");
  }
  if (o.snapshot_coverage > 100000) return bad("snapshot_coverage must be <= 100000");
  if (!backend.snapshot || !backend.authorize) {
    return bad("the backend needs snapshot and authorize");
  }
  return std::unique_ptr<StreamHub>(new StreamHub(std::move(o), std::move(backend)));
}

StreamHub::StreamHub(StreamOptions options, StreamBackend backend)
    : options_(std::move(options)),
      backend_(std::move(backend)),
      counters_(std::make_shared<Counters>()) {}

StreamHub::~StreamHub() { stop(); }

std::string StreamHub::agent_text(const AgentState& a) const {
  return dump(codec::agent_json(a, backend_.is_autonomous && backend_.is_autonomous(a.id)));
}

bool StreamHub::prime() {
  if (last_) return true;
  last_ = backend_.snapshot();
  if (!last_) return false;
  for (const auto& [id, a] : last_->agents) last_agents_[id] = agent_text(a);
  if (backend_.events) {
    // Deltas carry events from now on; older ones are in the snapshot and
    // in GET /api/v1/events.
    storage::EventQuery q;
    q.order = storage::EventQuery::Order::kNewestFirst;
    q.limit = 1;
    if (auto page = backend_.events(q); page && !page->events.empty()) {
      last_event_ = page->events.front().id;
    }
  }
  return true;
}

WsAccept StreamHub::accept(const HttpRequest& request, std::function<void()> wake) {
  WsAccept out;
  if (request.target != "/api/v1/stream") {
    out.refusal = error_response(404, "not_found", "the only WebSocket is /api/v1/stream");
    return out;
  }
  // The token: a header, or (browsers) the subprotocol "bearer.<token>".
  bool ok = !request.authorization.empty() && backend_.authorize(request.authorization);
  std::string_view offered = request.websocket_protocols;
  while (!ok && !offered.empty()) {
    const std::size_t comma = offered.find(',');
    std::string_view p = offered.substr(0, comma);
    while (!p.empty() && p.front() == ' ') p.remove_prefix(1);
    while (!p.empty() && p.back() == ' ') p.remove_suffix(1);
    if (p.substr(0, 7) == "bearer." && backend_.authorize("Bearer " + std::string(p.substr(7)))) {
      ok = true;
      out.subprotocol = std::string(p);
    }
    offered = comma == std::string_view::npos ? std::string_view() : offered.substr(comma + 1);
  }
  if (!ok) {
    ++counters_->refused;
    out.refusal = error_response(401, "unauthorized",
                                 "the stream needs 'Authorization: Bearer <token>' or the "
                                 "WebSocket subprotocol 'bearer.<token>'");
    return out;
  }

  const std::lock_guard<std::mutex> tick_lock(tick_mutex_);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::erase_if(clients_, [](const std::shared_ptr<Client>& c) {
      const std::lock_guard<std::mutex> client_lock(c->mutex);
      return c->closed;
    });
    if (clients_.size() >= options_.max_clients) {
      ++counters_->refused;
      out.refusal = error_response(
          503, "unavailable",
          "the stream has its most clients (" + std::to_string(options_.max_clients) + ")");
      return out;
    }
  }
  if (!prime()) {
    out.refusal = error_response(503, "unavailable", "no mission state yet");
    return out;
  }
  // Up to date first (the clients there get what changed), so that the
  // snapshot is the current state and the next delta follows from it.
  advance();

  // The snapshot: the state the next deltas start from.
  const MissionState& s = *last_;
  std::string text = fmt::format(R"({{"type":"snapshot","revision":{},"agents":[)", s.revision);
  bool first = true;
  for (const auto& [id, a] : s.agents) {
    if (!first) text += ',';
    first = false;
    text += last_agents_[id];
  }
  text += R"(],"frontiers":[)";
  first = true;
  for (const auto& [key, f] : s.frontiers) {
    if (!first) text += ',';
    first = false;
    codec::append_frontier(text, f);
  }
  json nodes = json::array();
  for (const auto& [ref, n] : s.topo_nodes) nodes.push_back(codec::topo_node_json(ref, n));
  json edges = json::array();
  for (const auto& [key, e] : s.topo_edges) edges.push_back(codec::topo_edge_json(key, e));
  json viewpoints = json::array();
  for (const auto& [key, v] : s.viewpoints) {
    viewpoints.push_back(codec::viewpoint_summary_json(*v));
  }
  json commands = json::array();
  if (backend_.recent_commands && options_.snapshot_commands > 0) {
    for (const auto& c : backend_.recent_commands(options_.snapshot_commands)) {
      commands.push_back(codec::command_json(c));
    }
  }
  json events = json::array();
  if (backend_.events && options_.snapshot_events > 0) {
    storage::EventQuery q;
    q.order = storage::EventQuery::Order::kNewestFirst;
    q.cursor = last_event_ + 1;  // up to the last event the deltas will not carry
    q.limit = options_.snapshot_events;
    if (auto page = backend_.events(q)) {
      for (auto it = page->events.rbegin(); it != page->events.rend(); ++it) {
        events.push_back(codec::event_json(*it));
      }
    }
  }
  json coverage = json::array();
  const std::size_t skip = s.coverage.size() > options_.snapshot_coverage
                               ? s.coverage.size() - options_.snapshot_coverage
                               : 0;
  for (auto it = std::next(s.coverage.begin(), static_cast<std::ptrdiff_t>(skip));
       it != s.coverage.end(); ++it) {
    coverage.push_back(codec::coverage_json(it->second));
  }
  fmt::format_to(
      std::back_inserter(text),
      R"(],"topo_nodes":{},"topo_edges":{},"viewpoints":{},"commands":{},"events":{},"coverage":{}}})",
      dump(nodes), dump(edges), dump(viewpoints), dump(commands), dump(events), dump(coverage));

  auto client = std::make_shared<Client>();
  client->options = options_;
  client->counters = counters_;
  client->wake = std::move(wake);
  client->snapshot = std::move(text);
  client->revision = s.revision;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    clients_.push_back(client);
  }
  ++counters_->connected;
  out.channel = client;
  return out;
}

void StreamHub::on_command(const storage::CommandRecord& command) {
  const std::lock_guard<std::mutex> lock(mutex_);
  pending_commands_[command.id] = command;
}

void StreamHub::tick() {
  const std::lock_guard<std::mutex> tick_lock(tick_mutex_);
  ++counters_->ticks;
  if (!last_) {
    prime();
    return;
  }
  advance();
}

void StreamHub::advance() {
  std::shared_ptr<const MissionState> now = backend_.snapshot();
  if (!now) return;

  std::vector<Change> changes;
  // Agents every time: they are few, and their autonomy switch moves
  // without a state revision.
  for (const auto& [id, agent] : now->agents) {
    std::string text = agent_text(agent);
    std::string& known = last_agents_[id];
    if (text != known) {
      known = text;
      changes.push_back({fmt::format("a/{}", id), "agents", std::move(text)});
    }
  }
  if (now != last_ && now->revision != last_->revision) {
    const MissionState& a = *last_;
    const MissionState& b = *now;
    diff_maps(
        a.frontiers, b.frontiers,
        [](const core::FrontierSummary& x, const core::FrontierSummary& y) {
          return x.version != y.version || x.updated_s != y.updated_s;
        },
        [&](const core::FrontierKey& k, const core::FrontierSummary& f) {
          changes.push_back({frontier_key(k), "frontiers", frontier_text(f)});
        },
        [&](const core::FrontierKey& k, const core::FrontierSummary&) {
          changes.push_back({frontier_key(k), "frontiers_removed", frontier_ref_text(k)});
        });
    diff_maps(
        a.topo_nodes, b.topo_nodes,
        [](const api::TopoNode& x, const api::TopoNode& y) {
          return x.position != y.position || x.stamp_s != y.stamp_s || x.kind != y.kind;
        },
        [&](const api::TopoNodeRef& k, const api::TopoNode& n) {
          changes.push_back({fmt::format("n/{}/{}", k.agent, k.node_id), "topo_nodes",
                             dump(codec::topo_node_json(k, n))});
        },
        [&](const api::TopoNodeRef& k, const api::TopoNode&) {
          changes.push_back({fmt::format("n/{}/{}", k.agent, k.node_id), "topo_nodes_removed",
                             fmt::format(R"({{"agent":{},"id":{}}})", k.agent, k.node_id)});
        });
    diff_maps(
        a.topo_edges, b.topo_edges,
        [](const api::TopoEdge& x, const api::TopoEdge& y) {
          return x.kind != y.kind || x.length_m != y.length_m;
        },
        [&](const api::TopoEdgeKey& k, const api::TopoEdge& e) {
          changes.push_back({fmt::format("e/{}/{}/{}", k.agent, k.from, k.to), "topo_edges",
                             dump(codec::topo_edge_json(k, e))});
        },
        [&](const api::TopoEdgeKey& k, const api::TopoEdge&) {
          changes.push_back(
              {fmt::format("e/{}/{}/{}", k.agent, k.from, k.to), "topo_edges_removed",
               fmt::format(R"({{"agent":{},"from":{},"to":{}}})", k.agent, k.from, k.to)});
        });
    diff_maps(
        a.viewpoints, b.viewpoints,
        [](const std::shared_ptr<const api::Viewpoint>& x,
           const std::shared_ptr<const api::Viewpoint>& y) { return x != y; },
        [&](const api::ViewpointKey& k, const std::shared_ptr<const api::Viewpoint>& v) {
          changes.push_back({fmt::format("p/{}/{}", k.agent, k.viewpoint_id), "viewpoints",
                             dump(codec::viewpoint_summary_json(*v))});
        },
        [&](const api::ViewpointKey& k, const std::shared_ptr<const api::Viewpoint>&) {
          changes.push_back({fmt::format("p/{}/{}", k.agent, k.viewpoint_id), "viewpoints_removed",
                             fmt::format(R"({{"agent":{},"id":{}}})", k.agent, k.viewpoint_id)});
        });
    diff_maps(
        a.coverage, b.coverage,
        [](const api::CoverageSample& x, const api::CoverageSample& y) {
          return x.stamp_s != y.stamp_s || x.explored_m3 != y.explored_m3 ||
                 x.reachable_m3 != y.reachable_m3 || x.distance_m != y.distance_m;
        },
        [&](std::uint32_t k, const api::CoverageSample& c) {
          // Zero-padded: the queue is key-ordered, samples keep their order.
          changes.push_back(
              {fmt::format("g/{:010}", k), "coverage", dump(codec::coverage_json(c))});
        },
        [](std::uint32_t, const api::CoverageSample&) {});  // samples are never removed
    last_ = now;
  }
  if (backend_.events) {
    // At most 10 pages of 1000 per tick; the rest follow next tick.
    for (int page_no = 0; page_no < 10; ++page_no) {
      storage::EventQuery q;
      q.cursor = last_event_;
      q.limit = 1000;
      auto page = backend_.events(q);
      if (!page) {
        spdlog::warn("stream: events not read: {}", page.error().message);
        break;
      }
      for (const auto& e : page->events) {
        // Zero-padded: the queue is key-ordered, events keep their order.
        changes.push_back({fmt::format("v/{:020}", e.id), "events", dump(codec::event_json(e))});
        last_event_ = std::max(last_event_, e.id);
      }
      if (!page->next_cursor) break;
    }
  }
  std::vector<std::shared_ptr<Client>> clients;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [id, c] : pending_commands_) {
      changes.push_back({fmt::format("c/{:020}", id), "commands", dump(codec::command_json(c))});
    }
    pending_commands_.clear();
    clients = clients_;
  }
  std::vector<Client*> gone;
  for (const auto& c : clients) {
    if (!c->push(changes, last_->revision)) gone.push_back(c.get());
  }
  if (!gone.empty()) {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::erase_if(clients_, [&](const std::shared_ptr<Client>& c) {
      return std::find(gone.begin(), gone.end(), c.get()) != gone.end();
    });
  }
}

void StreamHub::start() {
  worker_.start([this] { run(); });
}

void StreamHub::run() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / options_.max_rate_hz));
  auto next = std::chrono::steady_clock::now();
  for (;;) {
    try {
      tick();
    } catch (const std::exception& e) {
      spdlog::error("stream: tick failed: {}", e.what());
    }
    // Behind (a long tick): tick again at once, but never catch up in a burst.
    next = std::max(next + period, std::chrono::steady_clock::now());
    if (!worker_.sleep_until(next)) return;
  }
}

void StreamHub::stop() { worker_.stop(); }

StreamStats StreamHub::stats() const {
  StreamStats s;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& c : clients_) {
      const std::lock_guard<std::mutex> client_lock(c->mutex);
      s.clients += c->closed ? 0 : 1;
    }
  }
  s.connected = counters_->connected.load();
  s.refused = counters_->refused.load();
  s.dropped_slow = counters_->dropped_slow.load();
  s.messages = counters_->messages.load();
  s.coalesced = counters_->coalesced.load();
  s.ticks = counters_->ticks.load();
  return s;
}

}  // namespace sightline::server
