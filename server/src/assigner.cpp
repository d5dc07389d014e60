#include "sightline/server/assigner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "goto_command.h"
#include "json_codec.h"

namespace sightline::server {

core::Result<std::unique_ptr<Assigner>> Assigner::create(AssignerOptions o,
                                                         AssignerBackend backend) {
  auto bad = [](const std::string& m) {
    return core::Error{core::ErrorCode::kInvalidArgument, "AssignerOptions." + m};
  };
  if (!(o.period_s >= 0.1 && o.period_s <= 3600.0)) return bad("period_s must be in [0.1, 3600]");
  if (!(o.min_cycle_s >= 0.01 && o.min_cycle_s <= o.period_s)) {
    return bad("min_cycle_s must be in [0.01, period_s]");
  }
  if (!(o.contact_timeout_s > 0.0 && o.contact_timeout_s <= 3600.0)) {
    return bad("contact_timeout_s must be in (0, 3600]");
  }
  if (!(o.min_command_interval_s >= 0.0 && o.min_command_interval_s <= 3600.0)) {
    return bad("min_command_interval_s must be in [0, 3600]");
  }
  if (!(o.switch_gain >= 1.0 && o.switch_gain <= 100.0)) {
    return bad("switch_gain must be in [1, 100]");
  }
  if (auto s = validate(o.planner); !s) return s.error();
  if (!backend.snapshot || !backend.send_command) {
    return bad("the backend needs snapshot and send_command");
  }
  return std::unique_ptr<Assigner>(new Assigner(std::move(o), std::move(backend)));
}

Assigner::Assigner(AssignerOptions options, AssignerBackend backend)
    : options_(std::move(options)), backend_(std::move(backend)) {}

Assigner::~Assigner() { stop(); }

double Assigner::now() const {
  if (backend_.now_s) return backend_.now_s();
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void Assigner::set_autonomous(core::AgentId agent, bool on) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    autonomous_[agent] = on;
    if (!on) standing_.erase(agent);
  }
  spdlog::info("agent {}: autonomous {}", agent, on ? "on" : "off");
}

bool Assigner::autonomous(core::AgentId agent) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = autonomous_.find(agent);
  return it != autonomous_.end() && it->second;
}

void Assigner::on_operator_command(core::AgentId agent) {
  bool was = false;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = autonomous_.find(agent);
    was = it != autonomous_.end() && it->second;
    if (was) it->second = false;
    standing_.erase(agent);
  }
  if (was) spdlog::info("agent {}: autonomous off (an operator command)", agent);
}

AssignmentCycle Assigner::cycle() {
  const std::lock_guard<std::mutex> cycle_lock(cycle_mutex_);
  AssignmentCycle out;
  const auto fail = [&](std::string why) {
    out.error = std::move(why);
    const std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.cycles;
    stats_.last_error = out.error;
    return out;
  };
  const std::shared_ptr<const MissionState> state = backend_.snapshot();
  if (!state) return fail("no mission state yet");
  out.revision = state->revision;
  const double t = now();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, on] : autonomous_) {
      if (!on) continue;
      const auto a = state->agents.find(id);
      if (a == state->agents.end()) continue;
      const AgentState& s = a->second;
      const bool heard = s.last_heard_s && t - *s.last_heard_s <= options_.contact_timeout_s;
      if (s.reachable && heard && s.status && s.status->link == api::LinkState::kUp) {
        out.participants.push_back(id);
      }
    }
  }
  if (out.participants.empty()) {
    const std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.cycles;
    return out;
  }
  auto planner = TeamPlanner::build(*state, options_.planner, &viewpoint_index_);
  viewpoint_index_.prune();
  if (!planner) return fail(planner.error().message);
  auto assigned = planner->assign(out.participants);
  if (!assigned) return fail(assigned.error().message);
  out.tasks = assigned->tasks;
  out.frontiers_pruned = assigned->frontiers_pruned;

  for (const TeamTask& task : out.tasks) {
    const auto f = state->frontiers.find(task.frontier);
    if (f == state->frontiers.end() || !f->second.observer) continue;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const auto st = standing_.find(task.agent);
      if (st != standing_.end()) {
        const Standing& was = st->second;
        const bool alive = state->frontiers.count(was.frontier) > 0;
        const bool same = was.frontier == task.frontier;
        const bool better = task.utility > options_.switch_gain * was.utility;
        const bool too_soon = t - was.sent_s < options_.min_command_interval_s;
        if (same || too_soon || (alive && !better)) {
          ++stats_.kept;
          continue;
        }
      }
    }
    nlohmann::json params = nlohmann::json::object();
    api::Command c = goto_frontier_command(task.agent, f->second, params);
    params["source"] = "assignment";
    params["utility"] = task.utility;
    auto sent = backend_.send_command(c, codec::dump(params));
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!sent) {
      ++stats_.commands_failed;
      stats_.last_error = sent.error().message;
      spdlog::warn("assignment: agent {} to {}: {}", task.agent, codec::name_of(task.frontier),
                   sent.error().message);
      continue;
    }
    // The operator may have switched it off meanwhile: then the command
    // stands as sent, but the agent is no longer followed.
    if (autonomous_[task.agent]) standing_[task.agent] = {task.frontier, task.utility, t};
    ++stats_.commands_sent;
    out.commands.push_back(static_cast<std::uint64_t>(sent->id));
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.cycles;
  return out;
}

void Assigner::start() {
  worker_.start([this] { run(); });
}

void Assigner::run() {
  using clock = std::chrono::steady_clock;
  const auto to_duration = [](double s) {
    return std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(s));
  };
  std::uint64_t planned_revision = 0;
  auto last = clock::now() - to_duration(options_.period_s);
  for (;;) {
    // Wait for the next period, or, once min_cycle_s has passed, for a
    // changed state (checked every min_cycle_s).
    const auto earliest = last + to_duration(options_.min_cycle_s);
    const auto latest = last + to_duration(options_.period_s);
    if (!worker_.sleep_until(earliest)) return;
    while (clock::now() < latest) {
      const auto state = backend_.snapshot();
      if (state && state->revision != planned_revision) break;
      const auto next = std::min(latest, clock::now() + to_duration(options_.min_cycle_s));
      if (!worker_.sleep_until(next)) return;
    }
    last = clock::now();
    try {
      planned_revision = cycle().revision;
    } catch (const std::exception& e) {
      spdlog::error("assignment cycle failed: {}", e.what());
    }
  }
}

void Assigner::stop() { worker_.stop(); }

AssignerStats Assigner::stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace sightline::server
