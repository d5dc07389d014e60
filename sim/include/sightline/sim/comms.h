#pragma once

// The simulator's radio model (issue 3, "Comms"; the paper's section V: agents
// in the Urban Circuit lose the base station for minutes and extend the
// network by dropping relay nodes). A link is up when its ends are within
// range and the straight segment between them passes through few enough walls.
// Nodes are the base station, dropped relays and, optionally, the agents
// themselves; an agent reaches the base when a chain of up links does.
// Link state over time is recorded per agent, so that later stages can gate
// what agents send on it.

#include <cstddef>
#include <limits>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/ray_caster.h"

namespace sightline::sim {

/// Parameters of CommsModel.
struct CommsOptions {
  /// Longest link between two of {base station, agent}, metres. Range (0, 1e5].
  double range_m = 80.0;
  /// Most walls a link may pass through and stay up. Range [0, 100].
  /// Walls are counted from surface crossings along the link: a closed slab is
  /// entered and left, two crossings, so walls = ceil(crossings / 2) (a
  /// single-sided surface, one crossing, counts as a wall; solids that overlap
  /// add their faces).
  int wall_penetration = 1;
  /// Longest link with a relay node at either end (relays carry weaker radios
  /// than the base station), metres. Range (0, 1e5].
  double relay_range_m = 60.0;
  /// Whether agents forward traffic for each other (a mesh network) when the
  /// caller passes every agent's position. Off: only the base station and
  /// relays forward.
  bool agents_as_relays = false;
  /// Surfaces within this distance of either end of a link are not counted
  /// (a relay set down on the floor or against a wall), and each crossing is
  /// stepped past by this much before the next cast, metres. Range (0, 0.1].
  double surface_margin_m = 1e-3;
};

/// Checks every field against its documented range; the message names the field.
core::Status validate(const CommsOptions& options);

/// An interval during which an agent was connected to the base station,
/// seconds: [start_s, end_s). end_s is +inf while the link is still up.
struct LinkInterval {
  double start_s = 0.0;
  double end_s = std::numeric_limits<double>::infinity();
};

/// Link and network queries against a world mesh, and a per-agent history of
/// connectivity to the base station. Holds a reference to the RayCaster, which
/// must outlive it. Queries are const and may run concurrently; drop_relay()
/// and record() must not run concurrently with anything else.
class CommsModel {
 public:
  /// Throws std::invalid_argument if `options` fail validate() or the base
  /// position is not finite (callers that take options from outside validate
  /// them first).
  CommsModel(const RayCaster& world, const core::Vec3& base_station,
             const CommsOptions& options = {});

  const CommsOptions& options() const { return options_; }
  const core::Vec3& base_station() const { return base_; }
  const std::vector<core::Vec3>& relays() const { return relays_; }

  /// Number of walls the segment from `a` to `b` passes through (see
  /// CommsOptions::wall_penetration), counting at most `stop_after` + 1 of
  /// them (casting stops once the answer exceeds `stop_after`).
  int walls_between(const core::Vec3& a, const core::Vec3& b,
                    int stop_after = std::numeric_limits<int>::max() - 1) const;

  /// The link between two radios of range `range_m`: up when |a - b| <=
  /// range_m and at most wall_penetration walls lie between them. False for a
  /// non-finite end.
  bool link_up(const core::Vec3& a, const core::Vec3& b, double range_m) const;
  /// The same with range_m (two agents, or an agent and the base station).
  bool link_up(const core::Vec3& a, const core::Vec3& b) const {
    return link_up(a, b, options_.range_m);
  }

  /// Adds a relay node at `position` (stays there for the rest of the run).
  /// Relay-to-relay and relay-to-base links are computed here once.
  /// Throws std::invalid_argument for a non-finite position.
  void drop_relay(const core::Vec3& position);

  /// Whether an agent at `agent` reaches the base station through a chain of up
  /// links over the base, the relays and, with agents_as_relays, the agents in
  /// `other_agents` (ignored otherwise).
  bool connected_to_base(const core::Vec3& agent,
                         const std::vector<core::Vec3>& other_agents = {}) const;

  /// connected_to_base() for every agent of a team at once, each with all the
  /// others as potential forwarders.
  std::vector<bool> connected_to_base_all(const std::vector<core::Vec3>& agents) const;

  /// Whether agents at `a` and `b` can talk: directly, or through a chain over
  /// the base station, relays and (with agents_as_relays) `other_agents`.
  bool connected(const core::Vec3& a, const core::Vec3& b,
                 const std::vector<core::Vec3>& other_agents = {}) const;

  /// Records, at `time_s`, every agent's connectivity to the base station
  /// (connected_to_base_all(agent_positions)); agent i is agent_positions[i].
  /// A state holds from the record that set it until the next one that changes
  /// it. An agent absent from a record (a shorter vector) counts as down.
  /// Throws std::invalid_argument for a non-finite time or one earlier than
  /// the previous record's.
  void record(double time_s, const std::vector<core::Vec3>& agent_positions);

  /// The intervals during which `agent` was connected, in time order; empty for
  /// an agent never recorded. The last interval is open (end_s = +inf) while
  /// the agent is still connected.
  std::vector<LinkInterval> history(std::size_t agent) const;

  /// Whether `agent` was connected at `time_s` by the recorded history (false
  /// before its first record and for an agent never recorded).
  bool was_up(std::size_t agent, double time_s) const;

 private:
  // Node i of the static network: 0 = base station, 1 + k = relay k.
  const core::Vec3& static_node(std::size_t i) const { return i == 0 ? base_ : relays_[i - 1]; }
  // Breadth-first search over the static nodes and `agents`, from agent
  // `source_agent` or, when that is npos, from the base station. Returns which
  // agents were reached. Agents other than the source forward only with
  // agents_as_relays. Links are symmetric, so reaching is connectedness.
  std::vector<bool> reach(const std::vector<core::Vec3>& agents, std::size_t source_agent) const;

  const RayCaster* world_;
  core::Vec3 base_;
  CommsOptions options_;
  std::vector<core::Vec3> relays_;
  // static_adjacency_[i] lists the static nodes with an up link to node i.
  std::vector<std::vector<std::size_t>> static_adjacency_;
  // Per agent: the intervals it was connected. Open interval last while up.
  std::vector<std::vector<LinkInterval>> history_;
  double last_record_s_ = -std::numeric_limits<double>::infinity();
};

}  // namespace sightline::sim
