#pragma once

// The base station's bearer token (issue 6): generated at the mission's
// first start, printed once, and kept with the mission only as its SHA-256
// (meta.server_token_hash), so a restarted server checks the same token
// without the database holding it. The token is 128 random bits: a plain
// hash is enough (no password stretching needed for a random secret).

#include <optional>
#include <string>
#include <string_view>

#include "sightline/core/result.h"
#include "sightline/storage/mission_store.h"

namespace sightline::server {

/// "sha256:" followed by 64 lower-case hex digits.
std::string token_hash(std::string_view token);
/// 32 hex digits from the system's random device.
std::string random_token();

struct TokenChoice {
  /// The token to print (a new one, or one given); empty when the mission's
  /// stored hash is used and the token is not known here.
  std::string token;
  /// What requests are checked against (token_hash form).
  std::string hash;
  bool generated = false;
};

/// Picks the mission's token: `given` (the --token flag or
/// $SIGHTLINE_TOKEN) becomes the mission's, replacing a stored one; else the
/// stored hash is kept; else a new random token is made. A new or given
/// token's hash is stored durably before this returns. Errors: a given token
/// shorter than 16 characters or longer than 256 (kInvalidArgument), the
/// database (kIo).
core::Result<TokenChoice> choose_token(storage::MissionStore& store,
                                       const std::optional<std::string>& given);

}  // namespace sightline::server
