#include "sightline/storage/records.h"

#include "sightline/storage/result.h"

namespace sightline::storage {

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid_argument";
    case ErrorCode::kNonFinite:
      return "non_finite";
    case ErrorCode::kLimitExceeded:
      return "limit_exceeded";
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kReadOnly:
      return "read_only";
    case ErrorCode::kNotADatabase:
      return "not_a_database";
    case ErrorCode::kCorrupt:
      return "corrupt";
    case ErrorCode::kSchemaTooNew:
      return "schema_too_new";
    case ErrorCode::kMigrationFailed:
      return "migration_failed";
    case ErrorCode::kBusy:
      return "busy";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kIllegalTransition:
      return "illegal_transition";
    case ErrorCode::kQueueFull:
      return "queue_full";
    case ErrorCode::kTimeout:
      return "timeout";
    case ErrorCode::kClosed:
      return "closed";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "unknown";
}

const char* to_string(AgentKind kind) {
  switch (kind) {
    case AgentKind::kUnknown:
      return "unknown";
    case AgentKind::kUgv:
      return "ugv";
    case AgentKind::kUav:
      return "uav";
  }
  return "?";
}

std::optional<AgentKind> agent_kind_from_string(std::string_view text) {
  for (AgentKind kind : {AgentKind::kUnknown, AgentKind::kUgv, AgentKind::kUav}) {
    if (text == to_string(kind)) return kind;
  }
  return std::nullopt;
}

const char* to_string(FrontierState state) {
  return state == FrontierState::kAlive ? "alive" : "removed";
}

const char* to_string(CommandState state) {
  switch (state) {
    case CommandState::kCreated:
      return "created";
    case CommandState::kSent:
      return "sent";
    case CommandState::kAccepted:
      return "accepted";
    case CommandState::kRejected:
      return "rejected";
    case CommandState::kCompleted:
      return "completed";
    case CommandState::kFailed:
      return "failed";
  }
  return "?";
}

std::optional<CommandState> command_state_from_string(std::string_view text) {
  for (CommandState state :
       {CommandState::kCreated, CommandState::kSent, CommandState::kAccepted,
        CommandState::kRejected, CommandState::kCompleted, CommandState::kFailed}) {
    if (text == to_string(state)) return state;
  }
  return std::nullopt;
}

bool is_terminal(CommandState state) {
  return state == CommandState::kRejected || state == CommandState::kCompleted ||
         state == CommandState::kFailed;
}

bool is_legal_transition(CommandState from, CommandState to) {
  using S = CommandState;
  switch (from) {
    case S::kCreated:
      return to == S::kSent || to == S::kFailed;
    case S::kSent:
      return to == S::kAccepted || to == S::kRejected || to == S::kCompleted || to == S::kFailed;
    case S::kAccepted:
      return to == S::kCompleted || to == S::kFailed;
    case S::kRejected:
    case S::kCompleted:
    case S::kFailed:
      return false;
  }
  return false;
}

const char* to_string(Severity severity) {
  switch (severity) {
    case Severity::kDebug:
      return "debug";
    case Severity::kInfo:
      return "info";
    case Severity::kWarning:
      return "warning";
    case Severity::kError:
      return "error";
  }
  return "?";
}

std::optional<Severity> severity_from_string(std::string_view text) {
  for (Severity s : {Severity::kDebug, Severity::kInfo, Severity::kWarning, Severity::kError}) {
    if (text == to_string(s)) return s;
  }
  return std::nullopt;
}

}  // namespace sightline::storage
