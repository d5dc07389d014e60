#pragma once

// Which Cyclone DDS configuration a process uses. Cyclone reads the
// environment variable CYCLONEDDS_URI when a process creates its first
// participant of a domain; without it Cyclone uses every multicast-capable
// interface of the machine. Sightline defaults to loopback only
// (deploy/cyclonedds/loopback.xml): nothing leaves the machine unless an
// operator points CYCLONEDDS_URI elsewhere (deploy/cyclonedds/multihost.xml).

#include <string>
#include <string_view>

#include "sightline/core/result.h"

namespace sightline::api {

/// Absolute path of the loopback configuration, compiled in
/// (deploy/cyclonedds/loopback.xml of the source tree).
std::string_view default_dds_config_path();

/// Makes sure CYCLONEDDS_URI is set: when it is unset or empty, sets it to
/// `config_path` (default: default_dds_config_path()) as a file:// URI.
/// A value already set, by the operator or a test, is kept. Returns the value
/// in effect. Errors (kIo) when it would set a file that does not exist: a
/// missing config must never fall back to Cyclone's all-interfaces default.
///
/// Every binary calls it at the top of main(), before it starts threads
/// (setenv is not thread safe); Participant::create() calls it too, so no
/// participant is ever made without it.
core::Result<std::string> ensure_dds_config(std::string_view config_path = {});

}  // namespace sightline::api
