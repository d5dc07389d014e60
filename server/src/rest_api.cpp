#include "sightline/server/rest_api.h"

#include <fmt/format.h>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "goto_command.h"
#include "json_codec.h"
#include "sightline/server/token.h"

namespace sightline::server {
namespace {

using codec::agent_json;
using codec::append_frontier;
using codec::command_json;
using codec::dump;
using codec::frontier_json;
using codec::name_of;
using codec::vec;
using nlohmann::json;

// -- request parsing --------------------------------------------------------

struct BadRequest {
  std::string message;
};

std::optional<std::string> percent_decode(std::string_view in) {
  std::string out;
  out.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const char c = in[i];
    if (c == '+') {
      out += ' ';
    } else if (c == '%') {
      if (i + 2 >= in.size()) return std::nullopt;
      if (!std::isxdigit(static_cast<unsigned char>(in[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(in[i + 2]))) {
        return std::nullopt;
      }
      unsigned v = 0;
      const auto r = std::from_chars(in.data() + i + 1, in.data() + i + 3, v, 16);
      if (r.ec != std::errc() || r.ptr != in.data() + i + 3) return std::nullopt;
      out += static_cast<char>(v);
      i += 2;
    } else {
      out += c;
    }
  }
  return out;
}

struct Target {
  std::vector<std::string> segments;  ///< path split at '/', decoded
  std::map<std::string, std::string> query;
};

std::optional<Target> parse_target(std::string_view target, std::string& why) {
  Target t;
  const std::size_t q = target.find('?');
  const std::string_view path = target.substr(0, q);
  if (path.empty() || path.front() != '/') {
    why = "the request target must be an absolute path";
    return std::nullopt;
  }
  std::size_t start = 1;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    if (end > start) {
      auto seg = percent_decode(path.substr(start, end - start));
      if (!seg) {
        why = "bad percent-encoding in the path";
        return std::nullopt;
      }
      t.segments.push_back(*seg);
    }
    start = end + 1;
  }
  if (q != std::string_view::npos) {
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
      const std::size_t amp = rest.find('&');
      const std::string_view pair = rest.substr(0, amp);
      rest = amp == std::string_view::npos ? std::string_view{} : rest.substr(amp + 1);
      if (pair.empty()) continue;
      const std::size_t eq = pair.find('=');
      auto key = percent_decode(pair.substr(0, eq));
      auto value =
          percent_decode(eq == std::string_view::npos ? std::string_view{} : pair.substr(eq + 1));
      if (!key || !value) {
        why = "bad percent-encoding in the query";
        return std::nullopt;
      }
      if (!t.query.emplace(*key, *value).second) {
        why = "query parameter '" + *key + "' given twice";
        return std::nullopt;
      }
    }
  }
  return t;
}

double parse_double(const std::string& name, const std::string& text) {
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw BadRequest{"'" + name + "' must be a finite number, got '" + text + "'"};
  }
  return v;
}

std::uint64_t parse_uint(const std::string& name, const std::string& text,
                         std::uint64_t max = UINT64_MAX) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || v > max) {
    throw BadRequest{"'" + name + "' must be an integer in [0, " + std::to_string(max) +
                     "], got '" + text + "'"};
  }
  return v;
}

std::vector<double> parse_list(const std::string& name, const std::string& text,
                               std::size_t count) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    out.push_back(parse_double(name, text.substr(start, comma - start)));
    start = comma + 1;
  }
  if (out.size() != count) {
    throw BadRequest{"'" + name + "' must hold " + std::to_string(count) +
                     " comma-separated numbers"};
  }
  return out;
}

core::FrontierKey parse_frontier_key(const std::string& name, const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) {
    throw BadRequest{"'" + name + "' must be OWNER/UID, got '" + text + "'"};
  }
  return {static_cast<core::AgentId>(parse_uint(name, text.substr(0, slash), UINT32_MAX)),
          parse_uint(name, text.substr(slash + 1))};
}

RouteEnd parse_route_end(const std::string& name, const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string value = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (kind == "agent") {
    return static_cast<core::AgentId>(parse_uint(name, value, UINT32_MAX));
  }
  if (kind == "point") {
    const auto p = parse_list(name, value, 3);
    return core::Vec3(p[0], p[1], p[2]);
  }
  if (kind == "frontier") return parse_frontier_key(name, value);
  throw BadRequest{"'" + name + "' must be agent:ID, point:X,Y,Z or frontier:OWNER/UID"};
}

std::vector<double> parse_box(const std::string& text) {
  std::vector<double> box = parse_list("bbox", text, 6);
  for (int k = 0; k < 3; ++k) {
    if (box[k] > box[k + 3]) throw BadRequest{"'bbox' must be x0,y0,z0,x1,y1,z1 with lo <= hi"};
  }
  return box;
}

bool inside(const std::vector<double>& box, const core::Vec3& p) {
  for (int k = 0; k < 3; ++k) {
    if (!(p[k] >= box[k] && p[k] <= box[k + 3])) return false;
  }
  return true;
}

void only(const Target& t, std::initializer_list<const char*> allowed) {
  for (const auto& [k, v] : t.query) {
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; })) {
      throw BadRequest{"unknown query parameter '" + k + "'"};
    }
  }
}

// -- responses --------------------------------------------------------------

HttpResponse respond(int status, const char* content_type, std::string body) {
  HttpResponse r;
  r.status = status;
  r.content_type = content_type;
  r.body = std::move(body);
  return r;
}

HttpResponse ok_json(const json& j) { return respond(200, "application/json", dump(j)); }

// The viewpoint that pruned a frontier (TeamPlanner::observed_by), or null.
json pruned_json(const std::optional<api::ViewpointKey>& by) {
  if (!by) return nullptr;
  return {{"agent", by->agent}, {"viewpoint", by->viewpoint_id}};
}

// A frontier in a list: append_frontier's object with "pruned_by".
void append_listed_frontier(std::string& out, const core::FrontierSummary& f,
                            const std::optional<api::ViewpointKey>& by) {
  append_frontier(out, f);
  out.pop_back();  // the object's '}'
  if (by) {
    fmt::format_to(std::back_inserter(out), R"(,"pruned_by":{{"agent":{},"viewpoint":{}}}}})",
                   by->agent, by->viewpoint_id);
  } else {
    out += R"(,"pruned_by":null})";
  }
}

core::Vec3 json_point(const json& j, const char* name) {
  if (!j.is_array() || j.size() != 3)
    throw BadRequest{std::string("'") + name + "' must be [x, y, z]"};
  core::Vec3 p;
  for (int k = 0; k < 3; ++k) {
    if (!j[static_cast<std::size_t>(k)].is_number()) {
      throw BadRequest{std::string("'") + name + "' must hold numbers"};
    }
    p[k] = j[static_cast<std::size_t>(k)].get<double>();
  }
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e6) {
    throw BadRequest{std::string("'") + name + "' must be finite and within 1e6 m"};
  }
  return p;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

HttpResponse error_response(int status, const std::string& code, const std::string& message) {
  return respond(status, "application/json",
                 json{{"error", {{"code", code}, {"message", message}}}}.dump(
                     -1, ' ', false, json::error_handler_t::replace));
}

RestApi::RestApi(RestOptions options, RestBackend backend)
    : options_(std::move(options)), backend_(std::move(backend)) {
  token_hash_ = options_.token.empty() ? options_.token_hash : server::token_hash(options_.token);
  options_.max_page = std::clamp<std::size_t>(options_.max_page, 1, 100000);
  options_.default_page = std::clamp<std::size_t>(options_.default_page, 1, options_.max_page);
  options_.response_cache_entries = std::min<std::size_t>(options_.response_cache_entries, 100000);
  options_.min_planner_rebuild_s = std::isfinite(options_.min_planner_rebuild_s)
                                       ? std::clamp(options_.min_planner_rebuild_s, 0.0, 3600.0)
                                       : 1.0;
}

RestApi::~RestApi() { stop_planner(); }

std::shared_ptr<const TeamPlanner> RestApi::build_planner(const MissionState& state) const {
  const std::lock_guard<std::mutex> build_lock(build_mutex_);
  {
    // Another request (or the thread) built one for this or a newer
    // revision meanwhile: keep it (never go back to an older state).
    const std::lock_guard<std::mutex> lock(planner_mutex_);
    if (planner_ && planner_->revision() >= state.revision) return planner_;
  }
  const double started = now_s();
  auto built = TeamPlanner::build(state, options_.planner, &viewpoint_index_);
  viewpoint_index_.prune();
  const double t = now_s();
  const std::lock_guard<std::mutex> lock(planner_mutex_);
  planner_built_at_s_ = t;  // a failed build waits out the period too
  planner_build_s_ = t - started;
  if (!built) {
    // Logged when the reason changes, not every period.
    if (built.error().message != planner_error_) {
      spdlog::warn("route planner for revision {}: {}", state.revision, built.error().message);
    }
    planner_error_ = built.error().message;
    return nullptr;
  }
  planner_error_.clear();
  planner_ = std::make_shared<const TeamPlanner>(std::move(*built));
  ++planner_generation_;
  return planner_;
}

std::shared_ptr<const TeamPlanner> RestApi::planner_for(
    const std::shared_ptr<const MissionState>& state) const {
  {
    const std::lock_guard<std::mutex> lock(planner_mutex_);
    const bool fresh = planner_ && planner_->revision() == state->revision;
    const bool too_soon = now_s() - planner_built_at_s_ < options_.min_planner_rebuild_s;
    if (background_ || fresh || too_soon) return planner_;
  }
  // On the request's thread (before start_planner()): concurrent requests
  // that find it stale build one after another, each on its own snapshot.
  auto built = build_planner(*state);
  if (built) return built;
  const std::lock_guard<std::mutex> lock(planner_mutex_);
  return planner_;
}

void RestApi::start_planner() {
  background_ = true;
  planner_worker_.start([this] { run_planner(); });
}

void RestApi::stop_planner() { planner_worker_.stop(); }

void RestApi::run_planner() {
  using clock = std::chrono::steady_clock;
  const auto seconds = [](double s) {
    return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(s));
  };
  // A changed revision is noticed within `poll`; builds are at least
  // min_planner_rebuild_s apart.
  const double poll = std::clamp(options_.min_planner_rebuild_s, 0.02, 0.25);
  auto next = clock::now();
  while (planner_worker_.sleep_until(next)) {
    std::shared_ptr<const MissionState> state;
    try {
      state = backend_.snapshot ? backend_.snapshot() : nullptr;
    } catch (const std::exception& e) {
      spdlog::error("route planner: no snapshot: {}", e.what());
    }
    std::uint64_t have = 0;
    bool any = false;
    {
      const std::lock_guard<std::mutex> lock(planner_mutex_);
      any = planner_ != nullptr;
      if (any) have = planner_->revision();
    }
    if (!state || (any && have == state->revision)) {
      next = clock::now() + seconds(poll);
      continue;
    }
    const auto started = clock::now();
    try {
      build_planner(*state);
    } catch (const std::exception& e) {
      spdlog::error("route planner: {}", e.what());
    }
    next =
        std::max(clock::now() + seconds(poll), started + seconds(options_.min_planner_rebuild_s));
  }
}

bool RestApi::autonomous(core::AgentId agent) const {
  return backend_.is_autonomous && backend_.is_autonomous(agent);
}

bool RestApi::token_ok(const std::string& a) const {
  // "Bearer" is case-insensitive (RFC 6750); the token's hash is compared
  // in constant time (hashes have one length).
  if (token_hash_.empty() || a.size() < 8 || a.size() > 7 + 256) return false;
  std::string scheme = a.substr(0, 7);
  for (char& ch : scheme) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (scheme != "bearer ") return false;
  const std::string presented = server::token_hash(std::string_view(a).substr(7));
  if (presented.size() != token_hash_.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < presented.size(); ++i) {
    diff |= static_cast<unsigned char>(presented[i]) ^ static_cast<unsigned char>(token_hash_[i]);
  }
  return diff == 0;
}

HttpResponse RestApi::handle(const HttpRequest& request) const {
  std::string why;
  const auto target = parse_target(request.target, why);
  if (!target) return error_response(400, "bad_request", why);
  const std::vector<std::string>& seg = target->segments;

  if (seg.size() == 1 && seg[0] == "healthz") {
    if (request.method != "GET") {
      HttpResponse r = error_response(405, "method_not_allowed", "use GET");
      r.allow = "GET";
      return r;
    }
    return ok_json({{"status", "ok"}});
  }

  // Authorisation: the bearer token, except reads behind open_reads. The
  // stream needs it always (stream_hub.h), and so does its plain GET (426
  // with the token, 401 without), so a page can check its token with it.
  const bool read = request.method == "GET";
  const bool stream = seg.size() == 3 && seg[0] == "api" && seg[2] == "stream";
  if (!(read && options_.open_reads && !stream) && !token_ok(request.authorization)) {
    return error_response(401, "unauthorized",
                          request.authorization.empty()
                              ? "this request needs 'Authorization: Bearer <token>'"
                              : "the token is not this server's");
  }

  const bool metrics = seg.size() == 1 && seg[0] == "metrics";
  const bool api = seg.size() >= 2 && seg[0] == "api" && seg[1] == "v1";
  if (!metrics && !api) return error_response(404, "not_found", "no such path");
  const bool command_post = api && seg.size() == 5 && seg[2] == "agents" &&
                            (seg[4] == "commands" || seg[4] == "autonomy");
  if (command_post != (request.method == "POST")) {
    HttpResponse r = error_response(405, "method_not_allowed",
                                    command_post ? "this path takes POST" : "this path takes GET");
    r.allow = command_post ? "POST" : "GET";
    return r;
  }
  if (api && seg.size() == 3 && seg[2] == "stream") {
    HttpResponse r = error_response(426, "upgrade_required",
                                    "the stream is a WebSocket: connect with an Upgrade request");
    r.upgrade = "websocket";
    return r;
  }
  if (api && seg.size() == 3 && seg[2] == "openapi.json")
    return ok_json(json::parse(openapi_json()));

  const std::shared_ptr<const MissionState> state =
      backend_.snapshot ? backend_.snapshot() : nullptr;
  if (!state) return error_response(503, "unavailable", "no mission state yet");
  // /metrics carries counters and commands move in the database without a
  // state revision: never cached, nor anything but GET.
  // Agents carry the autonomy switch, which moves without a revision too.
  const bool commands =
      api && seg.size() >= 3 && (seg[2] == "commands" || seg[2] == "events" || seg[2] == "agents");
  if (options_.response_cache_entries == 0 || metrics || commands || !read ||
      (api && seg.size() >= 5 && seg[2] == "agents" && seg[4] == "commands")) {
    return compute(request, state);
  }
  const std::uint64_t generation = planner_generation_.load();
  {
    const std::lock_guard<std::mutex> lock(cache_mutex_);
    // A request on an older snapshot, or that read the planner generation
    // just before a newer planner came, neither clears the newer cache nor
    // is served from it (nor stored, below).
    const bool older = state->revision < cache_revision_ ||
                       (state->revision == cache_revision_ && generation < cache_generation_);
    if (!older) {
      if (cache_revision_ != state->revision || cache_generation_ != generation) {
        cache_.clear();
        cache_order_.clear();
        cache_revision_ = state->revision;
        cache_generation_ = generation;
      }
      if (const auto hit = cache_.find(request.target); hit != cache_.end()) return hit->second;
    }
  }
  HttpResponse out = compute(request, state);
  if (out.status == 200 && out.cacheable) {
    const std::lock_guard<std::mutex> lock(cache_mutex_);
    if (cache_revision_ == state->revision && cache_generation_ == generation &&
        planner_generation_.load() == generation && cache_.emplace(request.target, out).second) {
      cache_order_.push_back(request.target);
      while (cache_order_.size() > options_.response_cache_entries) {
        cache_.erase(cache_order_.front());
        cache_order_.pop_front();
      }
    }
  }
  return out;
}

HttpResponse RestApi::compute(const HttpRequest& request,
                              const std::shared_ptr<const MissionState>& state) const {
  std::string why;
  const auto target = parse_target(request.target, why);
  if (!target) return error_response(400, "bad_request", why);
  const std::vector<std::string>& seg = target->segments;
  const bool metrics = seg.size() == 1 && seg[0] == "metrics";
  try {
    if (metrics) {
      only(*target, {});
      std::ostringstream m;
      std::size_t reachable = 0;
      for (const auto& [id, a] : state->agents) reachable += a.reachable ? 1 : 0;
      m << "# HELP sightline_agents Agents the base station knows.\n"
        << "# TYPE sightline_agents gauge\nsightline_agents " << state->agents.size() << "\n"
        << "# HELP sightline_agents_reachable Agents with a live DDS writer.\n"
        << "# TYPE sightline_agents_reachable gauge\nsightline_agents_reachable " << reachable
        << "\n"
        << "# HELP sightline_frontiers Alive frontiers.\n"
        << "# TYPE sightline_frontiers gauge\nsightline_frontiers " << state->frontiers.size()
        << "\n"
        << "# HELP sightline_viewpoints Stored viewpoints.\n"
        << "# TYPE sightline_viewpoints gauge\nsightline_viewpoints " << state->viewpoints.size()
        << "\n"
        << "# HELP sightline_topo_nodes Topometric nodes.\n"
        << "# TYPE sightline_topo_nodes gauge\nsightline_topo_nodes " << state->topo_nodes.size()
        << "\n"
        << "# HELP sightline_state_revision Changes applied to the mission state.\n"
        << "# TYPE sightline_state_revision counter\nsightline_state_revision " << state->revision
        << "\n";
      {
        const std::lock_guard<std::mutex> lock(planner_mutex_);
        m << "# HELP sightline_route_planner_builds_total Route planners built (routes, pruned "
             "marks).\n"
          << "# TYPE sightline_route_planner_builds_total counter\n"
          << "sightline_route_planner_builds_total " << planner_generation_.load() << "\n"
          << "# HELP sightline_route_planner_revision The state revision the planner was built "
             "from.\n"
          << "# TYPE sightline_route_planner_revision gauge\n"
          << "sightline_route_planner_revision " << (planner_ ? planner_->revision() : 0) << "\n"
          << "# HELP sightline_route_planner_build_seconds The last build's time.\n"
          << "# TYPE sightline_route_planner_build_seconds gauge\n"
          << "sightline_route_planner_build_seconds " << planner_build_s_ << "\n";
      }
      if (backend_.metrics) m << backend_.metrics();
      return respond(200, "text/plain; version=0.0.4", m.str());
    }
    const std::string& what = seg.size() >= 3 ? seg[2] : std::string();
    if (what == "agents" && seg.size() == 3) {
      only(*target, {});
      json items = json::array();
      for (const auto& [id, a] : state->agents) items.push_back(agent_json(a, autonomous(id)));
      return ok_json({{"items", items}, {"total", items.size()}});
    }
    if (what == "agents" && seg.size() == 4) {
      only(*target, {});
      const auto id = static_cast<core::AgentId>(parse_uint("agent id", seg[3], UINT32_MAX));
      const auto it = state->agents.find(id);
      if (it == state->agents.end()) {
        return error_response(404, "not_found", "no agent " + seg[3]);
      }
      return ok_json(agent_json(it->second, autonomous(id)));
    }
    if (what == "frontiers" && seg.size() == 3) {
      only(*target, {"owner", "min_reward", "bbox", "state", "limit", "offset"});
      const auto& q = target->query;
      std::optional<core::AgentId> owner;
      if (q.count("owner")) {
        owner = static_cast<core::AgentId>(parse_uint("owner", q.at("owner"), UINT32_MAX));
      }
      const double min_reward =
          q.count("min_reward") ? parse_double("min_reward", q.at("min_reward")) : -INFINITY;
      std::optional<std::vector<double>> box;
      if (q.count("bbox")) box = parse_box(q.at("bbox"));
      // alive: every frontier an agent reports; open: those no teammate's
      // viewpoint has observed; pruned: those one has (the assignment
      // leaves them out). Each item names its pruning viewpoint or null.
      const std::string state_filter = q.count("state") ? q.at("state") : "alive";
      if (state_filter != "alive" && state_filter != "open" && state_filter != "pruned") {
        throw BadRequest{
            "'state' must be alive, open or pruned (removed frontiers are in the history)"};
      }
      const std::size_t limit = q.count("limit")
                                    ? parse_uint("limit", q.at("limit"), options_.max_page)
                                    : options_.default_page;
      if (limit == 0) throw BadRequest{"'limit' must be at least 1"};
      const std::size_t offset = q.count("offset") ? parse_uint("offset", q.at("offset")) : 0;
      // The marks lag the state by at most min_planner_rebuild_s; without a
      // planner (it could not be built) every mark is null.
      const auto planner = planner_for(state);
      const auto pruned_by = [&](const core::FrontierKey& k) -> std::optional<api::ViewpointKey> {
        return planner ? planner->observed_by(k) : std::nullopt;
      };
      const bool by_state = state_filter != "alive";
      std::string body = R"({"items":[)";
      body.reserve(256 * std::min(limit, state->frontiers.size()) + 64);
      std::size_t total = 0;
      std::size_t listed = 0;
      const auto list = [&](const core::FrontierSummary& f,
                            const std::optional<api::ViewpointKey>& by) {
        if (listed > 0) body += ',';
        append_listed_frontier(body, f, by);
        ++listed;
      };
      auto it = state->frontiers.begin();
      if (owner) it = state->frontiers.lower_bound(core::FrontierKey{*owner, 0});
      const bool unfiltered = !q.count("min_reward") && !box && state_filter == "alive";
      if (unfiltered && !owner) {
        // No filter: the total is the map's size, and the page is reached
        // by walking to it (no need to visit what follows).
        total = state->frontiers.size();
        std::advance(it, std::min(offset, total));
        for (; it != state->frontiers.end() && listed < limit; ++it) {
          list(it->second, pruned_by(it->first));
        }
      } else {
        for (; it != state->frontiers.end(); ++it) {
          const auto& [key, f] = *it;
          if (owner && key.owner != *owner) break;  // keys are ordered by owner
          if (!(f.reward >= min_reward)) continue;
          if (box && !inside(*box, f.gaussian.mean)) continue;
          // A mark is looked up only where it decides or is listed.
          std::optional<api::ViewpointKey> by;
          if (by_state) {
            by = pruned_by(key);
            if ((state_filter == "open" && by) || (state_filter == "pruned" && !by)) continue;
          }
          if (total >= offset && listed < limit) list(f, by_state ? by : pruned_by(key));
          ++total;
        }
      }
      fmt::format_to(std::back_inserter(body), R"(],"total":{},"offset":{},"limit":{}}})", total,
                     offset, limit);
      HttpResponse out = respond(200, "application/json", std::move(body));
      out.cacheable = planner != nullptr;  // (a new planner clears the cache)
      return out;
    }
    if (what == "frontiers" && seg.size() == 5) {
      only(*target, {});
      const core::FrontierKey key{
          static_cast<core::AgentId>(parse_uint("owner", seg[3], UINT32_MAX)),
          parse_uint("uid", seg[4])};
      const auto it = state->frontiers.find(key);
      if (it == state->frontiers.end()) {
        return error_response(404, "not_found", "no alive frontier " + seg[3] + "/" + seg[4]);
      }
      json j = frontier_json(it->second);
      const auto planner = planner_for(state);
      j["pruned_by"] = pruned_json(planner ? planner->observed_by(key) : std::nullopt);
      HttpResponse out = ok_json(j);
      out.cacheable = planner != nullptr;  // (a new planner clears the cache)
      return out;
    }
    if (what == "agents" && seg.size() == 5 && seg[4] == "autonomy") {
      only(*target, {});
      const auto id = static_cast<core::AgentId>(parse_uint("agent id", seg[3], UINT32_MAX));
      if (!backend_.set_autonomous) {
        return error_response(503, "unavailable", "there is no assignment cycle");
      }
      const json j = json::parse(request.body, nullptr, false);
      if (j.is_discarded() || !j.is_object() || j.size() != 1 || !j.contains("enabled") ||
          !j.at("enabled").is_boolean()) {
        throw BadRequest{"the body must be {\"enabled\": true} or {\"enabled\": false}"};
      }
      if (!state->agents.count(id)) return error_response(404, "not_found", "no agent " + seg[3]);
      backend_.set_autonomous(id, j.at("enabled").get<bool>());
      return ok_json({{"agent", id}, {"autonomous", autonomous(id)}});
    }
    if (what == "agents" && seg.size() == 5 && seg[4] == "commands") {
      only(*target, {});
      const auto id = static_cast<core::AgentId>(parse_uint("agent id", seg[3], UINT32_MAX));
      return post_command(id, request.body, *state);
    }
    if (what == "commands" && seg.size() <= 4) {
      if (backend_.store == nullptr) {
        return error_response(503, "unavailable", "no mission database");
      }
      if (seg.size() == 4) {
        only(*target, {});
        const auto id =
            static_cast<storage::CommandId>(parse_uint("command id", seg[3], INT64_MAX));
        auto c = backend_.store->get_command(id);
        if (!c) {
          return c.error().code == storage::ErrorCode::kNotFound
                     ? error_response(404, "not_found", "no command " + seg[3])
                     : error_response(500, "internal", c.error().message);
        }
        json j = command_json(*c);
        json history = json::array();
        if (auto h = backend_.store->command_history(id)) {
          for (const auto& t : *h) {
            history.push_back({{"from", t.from ? json(storage::to_string(*t.from)) : json(nullptr)},
                               {"to", storage::to_string(t.to)},
                               {"stamp_s", t.stamp_s},
                               {"reason", t.reason}});
          }
        }
        j["transitions"] = history;
        return ok_json(j);
      }
      only(*target, {"agent", "active", "after", "limit"});
      const auto& q = target->query;
      storage::CommandQuery cq;
      if (q.count("agent")) {
        cq.agent = static_cast<core::AgentId>(parse_uint("agent", q.at("agent"), UINT32_MAX));
      }
      if (q.count("active")) {
        if (q.at("active") != "true" && q.at("active") != "false") {
          throw BadRequest{"'active' must be true or false"};
        }
        cq.active_only = q.at("active") == "true";
      }
      if (q.count("after")) {
        cq.after_id =
            static_cast<storage::CommandId>(parse_uint("after", q.at("after"), INT64_MAX));
      }
      cq.limit =
          q.count("limit") ? parse_uint("limit", q.at("limit"), 10000) : options_.default_page;
      if (cq.limit == 0) throw BadRequest{"'limit' must be at least 1"};
      auto list = backend_.store->list_commands(cq);
      if (!list) return error_response(500, "internal", list.error().message);
      json items = json::array();
      for (const auto& c : *list) items.push_back(command_json(c));
      return ok_json({{"items", items}});
    }
    if (what == "topometric" && seg.size() == 3) {
      only(*target, {});
      json nodes = json::array();
      for (const auto& [ref, n] : state->topo_nodes) nodes.push_back(codec::topo_node_json(ref, n));
      json edges = json::array();
      for (const auto& [key, e] : state->topo_edges) edges.push_back(codec::topo_edge_json(key, e));
      return ok_json({{"nodes", nodes}, {"edges", edges}});
    }
    if (what == "viewpoints" && seg.size() == 3) {
      only(*target, {"agent", "bbox", "limit", "offset"});
      const auto& q = target->query;
      std::optional<core::AgentId> agent;
      if (q.count("agent")) {
        agent = static_cast<core::AgentId>(parse_uint("agent", q.at("agent"), UINT32_MAX));
      }
      std::optional<std::vector<double>> box;
      if (q.count("bbox")) box = parse_box(q.at("bbox"));
      const std::size_t limit = q.count("limit")
                                    ? parse_uint("limit", q.at("limit"), options_.max_page)
                                    : options_.default_page;
      if (limit == 0) throw BadRequest{"'limit' must be at least 1"};
      const std::size_t offset = q.count("offset") ? parse_uint("offset", q.at("offset")) : 0;
      json items = json::array();
      std::size_t total = 0;
      for (const auto& [key, v] : state->viewpoints) {
        if (agent && key.agent != *agent) continue;
        if (box && !inside(*box, v->position)) continue;
        if (total >= offset && items.size() < limit)
          items.push_back(codec::viewpoint_summary_json(*v));
        ++total;
      }
      return ok_json({{"items", items}, {"total", total}, {"offset", offset}, {"limit", limit}});
    }
    if (what == "viewpoints" && seg.size() == 5) {
      only(*target, {});
      const api::ViewpointKey key{
          static_cast<core::AgentId>(parse_uint("agent", seg[3], UINT32_MAX)),
          parse_uint("viewpoint id", seg[4])};
      const auto it = state->viewpoints.find(key);
      if (it == state->viewpoints.end()) {
        return error_response(404, "not_found", "no viewpoint " + seg[3] + "/" + seg[4]);
      }
      return ok_json(codec::viewpoint_json(*it->second));
    }
    if (what == "events" && seg.size() == 3) {
      if (backend_.store == nullptr) {
        return error_response(503, "unavailable", "no mission database");
      }
      only(*target, {"after", "before", "min_severity", "limit"});
      const auto& q = target->query;
      storage::EventQuery eq;
      if (q.count("after") && q.count("before")) {
        throw BadRequest{"give at most one of 'after' and 'before'"};
      }
      if (q.count("before")) {
        eq.order = storage::EventQuery::Order::kNewestFirst;
        eq.cursor = static_cast<storage::EventId>(parse_uint("before", q.at("before"), INT64_MAX));
      } else if (q.count("after")) {
        eq.cursor = static_cast<storage::EventId>(parse_uint("after", q.at("after"), INT64_MAX));
      }
      if (q.count("min_severity")) {
        const auto sev = storage::severity_from_string(q.at("min_severity"));
        if (!sev) throw BadRequest{"'min_severity' must be debug, info, warning or error"};
        eq.min_severity = *sev;
      }
      eq.limit =
          q.count("limit") ? parse_uint("limit", q.at("limit"), 10000) : options_.default_page;
      if (eq.limit == 0) throw BadRequest{"'limit' must be at least 1"};
      auto page = backend_.store->list_events(eq);
      if (!page) return error_response(500, "internal", page.error().message);
      json items = json::array();
      for (const auto& e : page->events) items.push_back(codec::event_json(e));
      return ok_json(
          {{"items", items},
           {"next_cursor", page->next_cursor ? json(*page->next_cursor) : json(nullptr)}});
    }
    if (what == "coverage" && seg.size() == 3) {
      only(*target, {"after", "limit"});
      const auto& q = target->query;
      // Keyset paging on the sample index: samples after `after`, oldest first.
      const std::optional<std::uint64_t> after =
          q.count("after") ? std::optional(parse_uint("after", q.at("after"), UINT32_MAX))
                           : std::nullopt;
      const std::size_t limit =
          q.count("limit") ? parse_uint("limit", q.at("limit"), 10000) : 10000;
      if (limit == 0) throw BadRequest{"'limit' must be at least 1"};
      auto it = after ? state->coverage.upper_bound(static_cast<std::uint32_t>(*after))
                      : state->coverage.begin();
      json items = json::array();
      for (; it != state->coverage.end() && items.size() < limit; ++it) {
        items.push_back(codec::coverage_json(it->second));
      }
      const bool more = it != state->coverage.end();
      return ok_json(
          {{"items", items},
           {"next_cursor", more && !items.empty() ? json(items.back()["index"]) : json(nullptr)}});
    }
    if (what == "route" && seg.size() == 3) {
      only(*target, {"from", "to"});
      const auto& q = target->query;
      if (!q.count("from") || !q.count("to")) throw BadRequest{"'from' and 'to' are required"};
      const RouteEnd from = parse_route_end("from", q.at("from"));
      const RouteEnd to = parse_route_end("to", q.at("to"));
      const auto planner = planner_for(state);
      if (!planner) {
        std::string failed;
        {
          const std::lock_guard<std::mutex> lock(planner_mutex_);
          failed = planner_error_;
        }
        if (!failed.empty()) {
          return error_response(500, "internal", "the route planner could not be built: " + failed);
        }
        HttpResponse r =
            error_response(503, "unavailable", "the route planner is not built yet; retry");
        r.retry_after_s = 1;
        return r;
      }
      auto r = planner->route(from, to);
      if (!r) {
        return r.error().code == core::ErrorCode::kNotFound
                   ? error_response(404, "not_found", r.error().message)
                   : error_response(400, "bad_request", r.error().message);
      }
      json w = json::array();
      for (const core::Vec3& p : r->waypoints) w.push_back(vec(p));
      HttpResponse out = ok_json(
          {{"length_m", r->length_m}, {"waypoints", w}, {"state_revision", planner->revision()}});
      // A route from an older planner (rebuilt at most once a period) must
      // not be cached under this newer revision.
      out.cacheable = planner->revision() == state->revision;
      return out;
    }
    return error_response(404, "not_found", "no such path");
  } catch (const BadRequest& e) {
    return error_response(400, "bad_request", e.message);
  }
}

HttpResponse RestApi::post_command(core::AgentId agent, const std::string& body,
                                   const MissionState& state) const {
  if (!backend_.send_command) return error_response(503, "unavailable", "commands are not served");
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    throw BadRequest{"the body must be a JSON object, e.g. {\"kind\": \"explore\"}"};
  }
  for (const auto& [k, v] : j.items()) {
    if (k != "kind" && k != "duration_s" && k != "point" && k != "frontier") {
      throw BadRequest{"unknown field '" + k + "'"};
    }
  }
  if (!j.contains("kind") || !j.at("kind").is_string()) throw BadRequest{"'kind' is required"};
  const std::string kind = j.at("kind");
  const auto a = state.agents.find(agent);
  if (a == state.agents.end())
    return error_response(404, "not_found", "no agent " + std::to_string(agent));
  api::Command c;
  c.target = agent;
  json params = json::object();
  auto no_extra = [&](std::initializer_list<const char*> allowed) {
    for (const auto& [k, v] : j.items()) {
      if (k == "kind") continue;
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* x) { return k == x; })) {
        throw BadRequest{"'" + k + "' does not apply to '" + kind + "'"};
      }
    }
  };
  if (kind == "explore") {
    no_extra({});
    c.kind = api::CommandKind::kExplore;
  } else if (kind == "explore_sync") {
    no_extra({"duration_s"});
    if (!j.contains("duration_s") || !j.at("duration_s").is_number()) {
      throw BadRequest{"'explore_sync' needs 'duration_s' (seconds)"};
    }
    c.duration_s = j.at("duration_s").get<double>();
    if (!(c.duration_s > 0.0 && c.duration_s <= 86400.0)) {
      throw BadRequest{"'duration_s' must be in (0, 86400]"};
    }
    c.kind = api::CommandKind::kExploreSync;
    params["duration_s"] = c.duration_s;
  } else if (kind == "goto") {
    no_extra({"point", "frontier"});
    if (j.contains("point") == j.contains("frontier")) {
      throw BadRequest{"'goto' needs exactly one of 'point' and 'frontier'"};
    }
    if (j.contains("point")) {
      c.kind = api::CommandKind::kGotoPoint;
      c.target_point = json_point(j.at("point"), "point");
      params["point"] = vec(c.target_point);
    } else {
      const json& f = j.at("frontier");
      if (!f.is_object() || !f.contains("owner") || !f.contains("uid") ||
          !f.at("owner").is_number_unsigned() || !f.at("uid").is_number_unsigned() ||
          f.at("owner").get<std::uint64_t>() > UINT32_MAX) {
        throw BadRequest{"'frontier' must be {\"owner\": N, \"uid\": N}"};
      }
      const core::FrontierKey key{f.at("owner").get<core::AgentId>(),
                                  f.at("uid").get<std::uint64_t>()};
      const auto it = state.frontiers.find(key);
      if (it == state.frontiers.end()) {
        return error_response(404, "not_found", "no alive frontier " + name_of(key));
      }
      if (!it->second.observer) {
        return error_response(409, "conflict", name_of(key) + " has no observer to go to");
      }
      const auto owner = state.agents.find(key.owner);
      if (owner != state.agents.end() && !can_reach_observer(a->second.kind, owner->second.kind)) {
        return error_response(409, "conflict",
                              "agent " + std::to_string(agent) + " is a UGV and " + name_of(key) +
                                  " is a UAV's frontier: its observer is airborne");
      }
      c = goto_frontier_command(agent, it->second, params);
    }
  } else if (kind == "stop") {
    no_extra({});
    c.kind = api::CommandKind::kStop;
  } else if (kind == "return_home") {
    no_extra({});
    c.kind = api::CommandKind::kReturnHome;
  } else {
    throw BadRequest{"'kind' must be explore, explore_sync, goto, stop or return_home"};
  }
  if (!a->second.reachable) {
    return error_response(
        409, "conflict",
        "agent " + std::to_string(agent) +
            " is not reachable (no live DDS writer): it cannot take a command now");
  }
  auto sent = backend_.send_command(c, dump(params));
  if (!sent) {
    return sent.error().code == core::ErrorCode::kInvalidArgument
               ? error_response(400, "bad_request", sent.error().message)
               : error_response(500, "internal", sent.error().message);
  }
  if (backend_.on_operator_command) backend_.on_operator_command(agent);
  HttpResponse r = ok_json(command_json(*sent));
  r.status = 201;
  return r;
}

const std::string& RestApi::openapi_json() {
  static const std::string text = [] {
    const json error_ref = {{"$ref", "#/components/schemas/Error"}};
    auto get = [&](const char* summary, json params) {
      return json{{"get",
                   {{"summary", summary},
                    {"parameters", std::move(params)},
                    {"responses",
                     {{"200", {{"description", "OK"}}},
                      {"400",
                       {{"description", "bad parameters"},
                        {"content", {{"application/json", {{"schema", error_ref}}}}}}},
                      {"401", {{"description", "no or wrong token"}}},
                      {"404", {{"description", "not found"}}},
                      {"503",
                       {{"description",
                         "no mission state yet; for a route also: the route planner is not "
                         "built yet (Retry-After)"}}}}}}}};
    };
    auto q = [](const char* name, const char* type, const char* description) {
      return json{{"name", name},
                  {"in", "query"},
                  {"required", false},
                  {"description", description},
                  {"schema", {{"type", type}}}};
    };
    auto p = [](const char* name, const char* type) {
      return json{{"name", name}, {"in", "path"}, {"required", true}, {"schema", {{"type", type}}}};
    };
    json paths = {
        {"/healthz", get("Liveness (no token needed)", json::array())},
        {"/metrics", get("Prometheus text format", json::array())},
        {"/api/v1/agents", get("Every agent", json::array())},
        {"/api/v1/agents/{id}", get("One agent", json::array({p("id", "integer")}))},
        {"/api/v1/frontiers",
         get("Alive frontiers, by (owner, uid), paged",
             json::array({q("owner", "integer", "only this owner's"),
                          q("min_reward", "number", "reward at least this"),
                          q("bbox", "string", "x0,y0,z0,x1,y1,z1: mean inside"),
                          q("state", "string",
                            "alive (default: every reported frontier), open (not observed by a "
                            "teammate's viewpoint) or pruned (observed by one; each item's "
                            "pruned_by names it)"),
                          q("limit", "integer", "page size, 1 to the server's maximum"),
                          q("offset", "integer", "items to skip")}))},
        {"/api/v1/frontiers/{owner}/{uid}",
         get("One alive frontier", json::array({p("owner", "integer"), p("uid", "integer")}))},
        {"/api/v1/topometric", get("The topometric nodes and edges", json::array())},
        {"/api/v1/route",
         get("Shortest route on the merged map",
             json::array({q("from", "string", "agent:ID, point:X,Y,Z or frontier:OWNER/UID"),
                          q("to", "string", "agent:ID, point:X,Y,Z or frontier:OWNER/UID")}))},
        {"/api/v1/commands", get("Commands, by id (keyset paging)",
                                 json::array({q("agent", "integer", "only this agent's"),
                                              q("active", "boolean", "only those not finished"),
                                              q("after", "integer", "ids after this"),
                                              q("limit", "integer", "page size")}))},
        {"/api/v1/commands/{id}",
         get("One command with its transitions", json::array({p("id", "integer")}))},
        {"/api/v1/agents/{id}/commands",
         {{"post",
           {{"summary",
             "Issue a command: {kind: explore | explore_sync (duration_s) | goto (point [x,y,z] "
             "or frontier {owner, uid}) | stop | return_home}"},
            {"parameters", json::array({p("id", "integer")})},
            {"requestBody",
             {{"required", true},
              {"content", {{"application/json", {{"schema", {{"type", "object"}}}}}}}}},
            {"responses",
             {{"201", {{"description", "created and sent; the command record"}}},
              {"400", {{"description", "bad body"}}},
              {"401", {{"description", "no or wrong token"}}},
              {"404", {{"description", "unknown agent or frontier"}}},
              {"409", {{"description", "the agent cannot take it now (unreachable)"}}},
              {"413", {{"description", "body too large"}}}}}}}}},
        {"/api/v1/agents/{id}/autonomy",
         {{"post",
           {{"summary",
             "Autonomous mode on or off ({enabled: bool}): the assignment cycle sends the agent "
             "its share of the team assignment; any command takes it out"},
            {"parameters", json::array({p("id", "integer")})},
            {"responses",
             {{"200", {{"description", "{agent, autonomous}"}}},
              {"400", {{"description", "bad body"}}},
              {"401", {{"description", "no or wrong token"}}},
              {"404", {{"description", "unknown agent"}}}}}}}}},
        {"/api/v1/viewpoints",
         get("Viewpoints without their meshes, paged",
             json::array({q("agent", "integer", "only this agent's"),
                          q("bbox", "string", "x0,y0,z0,x1,y1,z1: sensor position inside"),
                          q("limit", "integer", "page size"),
                          q("offset", "integer", "items to skip")}))},
        {"/api/v1/viewpoints/{agent}/{id}",
         get("One viewpoint with its mesh (vertices x,y,z,...; triangles i,j,k,...)",
             json::array({p("agent", "integer"), p("id", "integer")}))},
        {"/api/v1/events",
         get("The event log (keyset paging on the id)",
             json::array({q("after", "integer", "oldest first, ids after this"),
                          q("before", "integer", "newest first, ids before this (0: newest)"),
                          q("min_severity", "string", "debug, info, warning or error"),
                          q("limit", "integer", "page size")}))},
        {"/api/v1/coverage",
         get("A simulated mission's ground truth over time (empty otherwise): explored and "
             "reachable free volume, fraction, team distance; keyset paging on the index",
             json::array({q("after", "integer", "samples after this index"),
                          q("limit", "integer", "page size (at most 10000)")}))},
        {"/api/v1/stream",
         get("WebSocket (Upgrade required, else 426): a snapshot, then deltas at most 10 a "
             "second. The token as 'Authorization: Bearer' or subprotocol 'bearer.<token>'",
             json::array())},
        {"/api/v1/openapi.json", get("This document", json::array())}};
    json doc = {
        {"openapi", "3.0.3"},
        {"info", {{"title", "Sightline base station"}, {"version", "1"}}},
        {"servers", json::array({{{"url", "/"}}})},
        {"components",
         {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}},
          {"schemas",
           {{"Error",
             {{"type", "object"},
              {"properties",
               {{"error",
                 {{"type", "object"},
                  {"properties",
                   {{"code", {{"type", "string"}}}, {"message", {{"type", "string"}}}}}}}}}}}}}}},
        {"security", json::array({{{"bearer", json::array()}}})},
        {"paths", paths}};
    return doc.dump(2);
  }();
  return text;
}

}  // namespace sightline::server
