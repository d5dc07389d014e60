#pragma once

// Blocking HTTP/1.1 and WebSocket clients for the server tests, to
// 127.0.0.1. Beast stays in http_client.cpp (compiled once).

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace sightline::test {

using nlohmann::json;

inline constexpr const char* kTestToken = "0123456789abcdef";

enum class Method { kGet, kPost, kPut, kDelete };

struct Reply {
  int status = 0;
  std::string content_type;
  std::string body;
  json doc() const { return json::parse(body); }
  std::string code() const { return doc().at("error").at("code"); }
};

/// One request on its own connection. `authorization`, when not empty, is
/// sent as the whole header instead of "Bearer <token>". A transport error
/// fails the calling test and gives status 0.
Reply request(std::uint16_t port, Method method, const std::string& target,
              std::optional<std::string> token = kTestToken, const std::string& body = "",
              const std::string& authorization = "");

Reply get(std::uint16_t port, const std::string& target,
          std::optional<std::string> token = kTestToken);

/// A keep-alive connection, held open until destroyed.
class Connection {
 public:
  explicit Connection(std::uint16_t port);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Reply get(const std::string& target);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A WebSocket client. Connecting fails with the HTTP status of a refused
/// upgrade (status()) or a transport error (error()).
class WsClient {
 public:
  struct Options {
    /// Sent as "Authorization: Bearer <token>".
    std::optional<std::string> token;
    /// Sent as Sec-WebSocket-Protocol.
    std::string subprotocol;
    std::string target = "/api/v1/stream";
  };
  WsClient(std::uint16_t port, const Options& options);
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  bool connected() const;
  /// A refused upgrade's HTTP status (0 when accepted or not answered).
  int status() const;
  std::string error() const;
  /// The subprotocol the server selected.
  std::string subprotocol() const;
  /// The next text message, or nullopt when none arrived by `timeout` or the
  /// connection closed (then closed() and close_code() tell).
  std::optional<std::string> read(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  bool closed() const;
  int close_code() const;
  /// Drops the TCP connection without a closing handshake.
  void drop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::test
