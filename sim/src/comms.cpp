#include "sightline/sim/comms.h"

#include <cmath>
#include <deque>
#include <stdexcept>
#include <string>

namespace sightline::sim {

namespace {

core::Error option_error(const std::string& field, const std::string& what) {
  return core::make_error(core::ErrorCode::kInvalidArgument, "CommsOptions." + field + " " + what);
}

constexpr std::size_t kNone = static_cast<std::size_t>(-1);

}  // namespace

core::Status validate(const CommsOptions& o) {
  if (!std::isfinite(o.range_m) || !(o.range_m > 0.0) || o.range_m > 1e5) {
    return option_error("range_m", "must be in (0, 1e5]");
  }
  if (o.wall_penetration < 0 || o.wall_penetration > 100) {
    return option_error("wall_penetration", "must be in [0, 100]");
  }
  if (!std::isfinite(o.relay_range_m) || !(o.relay_range_m > 0.0) || o.relay_range_m > 1e5) {
    return option_error("relay_range_m", "must be in (0, 1e5]");
  }
  if (!std::isfinite(o.surface_margin_m) || !(o.surface_margin_m > 0.0) ||
      o.surface_margin_m > 0.1) {
    return option_error("surface_margin_m", "must be in (0, 0.1]");
  }
  return core::Ok{};
}

CommsModel::CommsModel(const RayCaster& world, const core::Vec3& base_station,
                       const CommsOptions& options)
    : world_(&world), base_(base_station), options_(options) {
  if (const core::Status s = validate(options); !s.ok()) {
    throw std::invalid_argument(s.error().message);
  }
  if (!base_station.allFinite()) {
    throw std::invalid_argument("CommsModel: base station position is not finite");
  }
  static_adjacency_.resize(1);
}

int CommsModel::walls_between(const core::Vec3& a, const core::Vec3& b, int stop_after) const {
  const core::Vec3 d = b - a;
  const double length = d.norm();
  const double margin = options_.surface_margin_m;
  if (!(length > 2.0 * margin)) return 0;
  const core::Vec3 unit = d / length;
  const double t_end = length - margin;
  double t = margin;
  int crossings = 0;
  // Every cast advances t by at least the margin, so this ends.
  while (t < t_end) {
    const std::optional<double> hit = world_->cast(a + t * unit, unit, t_end - t);
    if (!hit) break;
    ++crossings;
    if ((crossings + 1) / 2 > stop_after) break;
    t += *hit + margin;
  }
  return (crossings + 1) / 2;
}

bool CommsModel::link_up(const core::Vec3& a, const core::Vec3& b, double range_m) const {
  if (!a.allFinite() || !b.allFinite()) return false;
  if ((b - a).squaredNorm() > range_m * range_m) return false;
  return walls_between(a, b, options_.wall_penetration) <= options_.wall_penetration;
}

void CommsModel::drop_relay(const core::Vec3& position) {
  if (!position.allFinite()) {
    throw std::invalid_argument("CommsModel::drop_relay: position is not finite");
  }
  relays_.push_back(position);
  const std::size_t k = relays_.size();  // static index of the new relay
  static_adjacency_.emplace_back();
  for (std::size_t i = 0; i < k; ++i) {
    // Every link to a relay uses the relay's range.
    if (link_up(static_node(i), position, options_.relay_range_m)) {
      static_adjacency_[i].push_back(k);
      static_adjacency_[k].push_back(i);
    }
  }
}

std::vector<bool> CommsModel::reach(const std::vector<core::Vec3>& agents,
                                    std::size_t source_agent) const {
  const std::size_t n_static = 1 + relays_.size();
  std::vector<bool> static_seen(n_static, false);
  std::vector<bool> agent_seen(agents.size(), false);
  // Queue entries: static nodes as i, agents as n_static + j.
  std::deque<std::size_t> queue;
  if (source_agent == kNone) {
    static_seen[0] = true;
    queue.push_back(0);
  } else {
    agent_seen[source_agent] = true;
    queue.push_back(n_static + source_agent);
  }
  while (!queue.empty()) {
    const std::size_t u = queue.front();
    queue.pop_front();
    if (u < n_static) {
      for (const std::size_t v : static_adjacency_[u]) {
        if (!static_seen[v]) {
          static_seen[v] = true;
          queue.push_back(v);
        }
      }
      const double range = u == 0 ? options_.range_m : options_.relay_range_m;
      for (std::size_t j = 0; j < agents.size(); ++j) {
        if (agent_seen[j] || !link_up(static_node(u), agents[j], range)) continue;
        agent_seen[j] = true;
        if (options_.agents_as_relays) queue.push_back(n_static + j);
      }
      continue;
    }
    const std::size_t a = u - n_static;
    for (std::size_t v = 0; v < n_static; ++v) {
      const double range = v == 0 ? options_.range_m : options_.relay_range_m;
      if (!static_seen[v] && link_up(agents[a], static_node(v), range)) {
        static_seen[v] = true;
        queue.push_back(v);
      }
    }
    // The source talks to other agents directly; they pass it on only as relays.
    for (std::size_t j = 0; j < agents.size(); ++j) {
      if (agent_seen[j] || !link_up(agents[a], agents[j], options_.range_m)) continue;
      agent_seen[j] = true;
      if (options_.agents_as_relays) queue.push_back(n_static + j);
    }
  }
  return agent_seen;
}

bool CommsModel::connected_to_base(const core::Vec3& agent,
                                   const std::vector<core::Vec3>& other_agents) const {
  std::vector<core::Vec3> agents{agent};
  if (options_.agents_as_relays)
    agents.insert(agents.end(), other_agents.begin(), other_agents.end());
  return reach(agents, kNone)[0];
}

std::vector<bool> CommsModel::connected_to_base_all(const std::vector<core::Vec3>& agents) const {
  return reach(agents, kNone);
}

bool CommsModel::connected(const core::Vec3& a, const core::Vec3& b,
                           const std::vector<core::Vec3>& other_agents) const {
  std::vector<core::Vec3> agents{a, b};
  if (options_.agents_as_relays)
    agents.insert(agents.end(), other_agents.begin(), other_agents.end());
  return reach(agents, 0)[1];
}

void CommsModel::record(double time_s, const std::vector<core::Vec3>& agent_positions) {
  if (!std::isfinite(time_s)) throw std::invalid_argument("CommsModel::record: time not finite");
  if (time_s < last_record_s_) {
    throw std::invalid_argument("CommsModel::record: time " + std::to_string(time_s) +
                                " s is earlier than the previous record's " +
                                std::to_string(last_record_s_) + " s");
  }
  last_record_s_ = time_s;
  const std::vector<bool> up = connected_to_base_all(agent_positions);
  if (history_.size() < agent_positions.size()) history_.resize(agent_positions.size());
  for (std::size_t i = 0; i < history_.size(); ++i) {
    std::vector<LinkInterval>& h = history_[i];
    const bool now = i < up.size() && up[i];
    const bool was = !h.empty() && std::isinf(h.back().end_s);
    if (now && !was) {
      h.push_back(LinkInterval{time_s, std::numeric_limits<double>::infinity()});
    } else if (!now && was) {
      if (h.back().start_s == time_s) {
        h.pop_back();  // up and down at the same instant: never up
      } else {
        h.back().end_s = time_s;
      }
    }
  }
}

std::vector<LinkInterval> CommsModel::history(std::size_t agent) const {
  return agent < history_.size() ? history_[agent] : std::vector<LinkInterval>{};
}

bool CommsModel::was_up(std::size_t agent, double time_s) const {
  if (agent >= history_.size()) return false;
  for (const LinkInterval& interval : history_[agent]) {
    if (time_s >= interval.start_s && time_s < interval.end_s) return true;
  }
  return false;
}

}  // namespace sightline::sim
