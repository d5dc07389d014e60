#include "sightline/api/types.h"

namespace sightline::api {

const char* to_string(VehicleKind kind) {
  switch (kind) {
    case VehicleKind::kUgv:
      return "ugv";
    case VehicleKind::kUav:
      return "uav";
  }
  return "unknown";
}

const char* to_string(AgentMode mode) {
  switch (mode) {
    case AgentMode::kIdle:
      return "idle";
    case AgentMode::kExplore:
      return "explore";
    case AgentMode::kExploreSync:
      return "explore_sync";
    case AgentMode::kGoto:
      return "goto";
    case AgentMode::kStop:
      return "stop";
    case AgentMode::kReturnHome:
      return "return_home";
  }
  return "unknown";
}

const char* to_string(SyncPhase phase) {
  switch (phase) {
    case SyncPhase::kExploring:
      return "exploring";
    case SyncPhase::kReturning:
      return "returning";
    case SyncPhase::kSyncing:
      return "syncing";
    case SyncPhase::kResuming:
      return "resuming";
  }
  return "unknown";
}

const char* to_string(LinkState link) {
  switch (link) {
    case LinkState::kDown:
      return "down";
    case LinkState::kUp:
      return "up";
  }
  return "unknown";
}

const char* to_string(CommandKind kind) {
  switch (kind) {
    case CommandKind::kExplore:
      return "explore";
    case CommandKind::kExploreSync:
      return "explore_sync";
    case CommandKind::kGotoPoint:
      return "goto_point";
    case CommandKind::kGotoFrontier:
      return "goto_frontier";
    case CommandKind::kGotoNode:
      return "goto_node";
    case CommandKind::kStop:
      return "stop";
    case CommandKind::kReturnHome:
      return "return_home";
  }
  return "unknown";
}

const char* to_string(AckState state) {
  switch (state) {
    case AckState::kAccepted:
      return "accepted";
    case AckState::kRejected:
      return "rejected";
    case AckState::kCompleted:
      return "completed";
    case AckState::kFailed:
      return "failed";
  }
  return "unknown";
}

const char* to_string(TopoEdgeKind kind) {
  switch (kind) {
    case TopoEdgeKind::kTrajectory:
      return "trajectory";
    case TopoEdgeKind::kTraversable:
      return "traversable";
  }
  return "unknown";
}

}  // namespace sightline::api
