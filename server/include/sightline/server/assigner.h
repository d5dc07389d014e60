#pragma once

// The base station's assignment cycle (issue 6): agents the operator has put
// in autonomous mode get their share of the team assignment (TeamPlanner::
// assign) as goto commands; the others, and autonomous agents out of
// contact, keep their own onboard selection.
//
// A cycle runs every period_s, and sooner (at most every min_cycle_s) when
// the mission state changed. An agent takes part when it is autonomous,
// reachable (a live DDS writer), reports its link up and was heard within
// contact_timeout_s. Its task is sent as goto-frontier when the frontier is
// its own (it knows it by uid) and as goto-point to the frontier's observer
// when it is a teammate's. A task is not re-sent while it stands: a new one
// replaces it only when its frontier is gone, or the new utility beats the
// sent one's by switch_gain, and never sooner than min_command_interval_s
// after the last command to that agent (no goal thrashing). Any operator
// command to an agent takes it out of autonomous mode (the operator drives
// it from then on). Autonomy is in memory only: after a server restart every
// agent is back to its onboard selection until the operator says otherwise
// (the safe default).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "sightline/core/result.h"
#include "sightline/server/mission_state.h"
#include "sightline/server/team_planner.h"
#include "sightline/server/worker.h"
#include "sightline/storage/records.h"

namespace sightline::server {

struct AssignerOptions {
  /// A cycle at least this often, s. Range [0.1, 3600].
  double period_s = 2.0;
  /// And at most this often when the state changes, s. Range [0.01, period_s].
  double min_cycle_s = 0.5;
  /// An agent not heard for this long is out of contact, s. Range (0, 3600].
  double contact_timeout_s = 5.0;
  /// Commands to one agent at most once per this, s. Range [0, 3600].
  double min_command_interval_s = 5.0;
  /// A standing task is replaced only by one this many times as useful.
  /// Range [1, 100].
  double switch_gain = 1.25;
  TeamPlannerOptions planner;
};

struct AssignerBackend {
  /// The latest state; null until there is one.
  std::function<std::shared_ptr<const MissionState>()> snapshot;
  /// Issues a command (IngestServer::send_command).
  std::function<core::Result<storage::CommandRecord>(const api::Command&, const std::string&)>
      send_command;
  /// Server clock (Unix seconds), comparable with AgentState::last_heard_s.
  /// Absent: the system clock.
  std::function<double()> now_s;
};

/// What one cycle did.
struct AssignmentCycle {
  std::uint64_t revision = 0;               ///< of the state it planned on
  std::vector<core::AgentId> participants;  ///< autonomous and in contact
  std::vector<TeamTask> tasks;              ///< the assignment
  std::vector<std::uint64_t> commands;      ///< ids of the commands sent
  std::size_t frontiers_pruned = 0;         ///< observed by a teammate's viewpoint
  std::string error;                        ///< why nothing was planned, if so
};

struct AssignerStats {
  std::uint64_t cycles = 0;
  std::uint64_t commands_sent = 0;
  std::uint64_t commands_failed = 0;
  std::uint64_t kept = 0;  ///< tasks left standing (same frontier or not better enough)
  std::string last_error;
};

class Assigner {
 public:
  /// Errors: options out of range, no snapshot or send_command (kInvalidArgument).
  static core::Result<std::unique_ptr<Assigner>> create(AssignerOptions options,
                                                        AssignerBackend backend);
  ~Assigner();
  Assigner(const Assigner&) = delete;
  Assigner& operator=(const Assigner&) = delete;

  /// The operator's switch. Any thread.
  void set_autonomous(core::AgentId agent, bool on);
  bool autonomous(core::AgentId agent) const;
  /// An operator command went to `agent`: it leaves autonomous mode.
  void on_operator_command(core::AgentId agent);

  /// One cycle now (the thread's, or a test's).
  AssignmentCycle cycle();

  void start();
  /// Idempotent; the destructor calls it.
  void stop();
  AssignerStats stats() const;

 private:
  Assigner(AssignerOptions options, AssignerBackend backend);
  void run();
  double now() const;

  struct Standing {
    core::FrontierKey frontier;
    double utility = 0.0;
    double sent_s = 0.0;
  };

  AssignerOptions options_;
  AssignerBackend backend_;

  mutable std::mutex mutex_;
  std::map<core::AgentId, bool> autonomous_;
  std::map<core::AgentId, Standing> standing_;
  AssignerStats stats_;

  std::mutex cycle_mutex_;  // one cycle at a time
  ViewpointIndexCache viewpoint_index_;

  Worker worker_;
};

}  // namespace sightline::server
