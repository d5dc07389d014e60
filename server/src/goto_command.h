#pragma once

// The goto command that sends an agent to a frontier, for the REST API and
// the assignment cycle alike. Internal to the server library.

#include <nlohmann/json.hpp>

#include "json_codec.h"
#include "sightline/api/types.h"
#include "sightline/core/frontier_summary.h"

namespace sightline::server {

/// Agents know only their own frontiers: an agent's own goes as
/// goto-frontier, a teammate's as goto-point to its observer with
/// explore_after (the agent explores from there, as from its own frontier).
/// `f` must have an observer. Adds "frontier" (and "point",
/// "explore_after") to `params`.
inline api::Command goto_frontier_command(core::AgentId agent, const core::FrontierSummary& f,
                                          nlohmann::json& params) {
  api::Command c;
  c.target = agent;
  const core::FrontierKey key = core::key_of(f);
  params["frontier"] = {{"owner", key.owner}, {"uid", key.uid}};
  if (key.owner == agent) {
    c.kind = api::CommandKind::kGotoFrontier;
    c.frontier = key;
  } else {
    c.kind = api::CommandKind::kGotoPoint;
    c.target_point = *f.observer;
    c.explore_after = true;
    params["point"] = codec::vec(c.target_point);
    params["explore_after"] = true;
  }
  return c;
}

}  // namespace sightline::server
