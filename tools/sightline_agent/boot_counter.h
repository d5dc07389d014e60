#pragma once

// The onboard process's boot counter (core::Boot): a small file in the
// robot's state directory, `agent-<id>.boot`, holding the boot the next
// start will use. A start reads it and durably writes the next value
// (temporary file, fsync, rename, fsync of the directory) before it sends
// anything, so a crash at any point never reuses a boot: at worst one is
// skipped. Removing the file starts again at boot 0, whose ids the base
// station may already hold: do that only for a new mission (a new database).

#include <filesystem>

#include "sightline/core/frontier_summary.h"
#include "sightline/core/result.h"

namespace sightline::tools {

/// This start's boot for agent `id`, from `dir` (created when missing).
/// Errors (the file named): a directory that cannot be created, a counter
/// that is not a single decimal number in [0, kMaxBoot], a counter already
/// past kMaxBoot (every boot used), a write that fails.
core::Result<core::Boot> take_boot(const std::filesystem::path& dir, core::AgentId id);

/// Where boots are counted when no directory is given: $XDG_STATE_HOME/
/// sightline, else $HOME/.local/state/sightline; an error when neither
/// variable is set.
core::Result<std::filesystem::path> default_state_dir();

}  // namespace sightline::tools
