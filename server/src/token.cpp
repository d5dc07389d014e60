#include "sightline/server/token.h"

#include <openssl/evp.h>

#include <array>
#include <random>

namespace sightline::server {

std::string token_hash(std::string_view token) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int size = 0;
  if (EVP_Digest(token.data(), token.size(), digest.data(), &size, EVP_sha256(), nullptr) != 1) {
    return {};  // never matches: compared against a stored "sha256:..." value
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "sha256:";
  for (unsigned int i = 0; i < size; ++i) {
    out += kHex[digest[i] >> 4U];
    out += kHex[digest[i] & 0xFU];
  }
  return out;
}

std::string random_token() {
  std::random_device device;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 4; ++i) {
    std::uint32_t w = device();
    for (int k = 0; k < 8; ++k) {
      t += kHex[w & 0xFU];
      w >>= 4U;
    }
  }
  return t;
}

core::Result<TokenChoice> choose_token(storage::MissionStore& store,
                                       const std::optional<std::string>& given) {
  auto meta = store.meta();
  if (!meta) return core::Error{core::ErrorCode::kIo, "mission meta: " + meta.error().message};
  TokenChoice c;
  if (given) {
    if (given->size() < 16 || given->size() > 256) {
      return core::Error{core::ErrorCode::kInvalidArgument,
                         "the token must be 16 to 256 characters"};
    }
    c.token = *given;
  } else if (meta->server_token_hash && meta->server_token_hash->rfind("sha256:", 0) == 0) {
    c.hash = *meta->server_token_hash;
    return c;
  } else {
    c.token = random_token();
    c.generated = true;
  }
  c.hash = token_hash(c.token);
  if (c.hash.empty()) return core::Error{core::ErrorCode::kIo, "SHA-256 unavailable"};
  if (meta->server_token_hash != c.hash) {
    if (auto s = store.set_server_token_hash(c.hash); !s) {
      return core::Error{core::ErrorCode::kIo, "storing the token hash: " + s.error().message};
    }
  }
  return c;
}

}  // namespace sightline::server
