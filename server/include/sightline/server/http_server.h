#pragma once

// HTTP/1.1 over Boost.Beast for the REST API (issue 6). Beast and Asio stay
// in http_server.cpp: this header is plain C++.
//
// Listens on 127.0.0.1 by default. Limits are explicit: request header and
// body sizes (413 beyond the body limit, with a JSON error), open
// connections (503 for one more, then closed), the time a client may take
// to send a request (the connection is closed), requests per connection
// (keep-alive until then). Handlers run on the server's threads and must be
// thread-safe (RestApi::handle is). WebSocket upgrades go to a WsHandler
// (the stream, stream_hub.h); its connections count against max_connections.
//
//   auto http = server::HttpServer::start({.port = 8080}, [&](const HttpRequest& r) {
//     return api.handle(r);
//   });
//   (*http)->port();   // the bound port (useful with port 0)
//   (*http)->stop();

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "sightline/core/result.h"
#include "sightline/server/rest_api.h"

namespace sightline::server {

struct HttpServerOptions {
  /// IPv4 or IPv6 literal. Anything but loopback exposes the mission.
  std::string address = "127.0.0.1";
  /// 0: an ephemeral port (see port()).
  std::uint16_t port = 8080;
  /// Threads running handlers, [1, 64].
  int threads = 2;
  /// Largest request body, bytes; beyond it 413. [0, 64 MiB].
  std::size_t max_body_bytes = std::size_t{1} << 20;
  /// Largest request header block, bytes (Beast's parser limit). [1 KiB, 1 MiB].
  std::size_t max_header_bytes = 16 * 1024;
  /// Most open connections; one more gets 503 and is closed. [1, 100000].
  std::size_t max_connections = 256;
  /// A client must deliver a whole request within this, ms. [10, 600000].
  int request_timeout_ms = 10000;
  /// Requests served on one keep-alive connection before it is closed.
  int max_requests_per_connection = 10000;
  /// Requests per second from one client address (token bucket: this
  /// rate, bursts up to twice it); beyond it 429 with Retry-After. 0: no
  /// limit (benchmarks). [0, 10^7].
  double max_requests_per_s = 2000.0;
  /// Largest WebSocket message a client may send, bytes (the stream's
  /// clients send none); beyond it the connection is closed. [1, 1 MiB].
  std::size_t max_ws_message_bytes = 4096;
};

/// A WebSocket connection's application side (e.g. the stream). HttpServer
/// calls it on the connection's strand, one call at a time.
class WsChannel {
 public:
  virtual ~WsChannel() = default;
  /// The next text message to send, or nullopt when nothing is pending (the
  /// channel then calls its wake function when something is).
  virtual std::optional<std::string> next() = 0;
  /// Not empty: the connection is closed with code 1008 (policy) and this
  /// reason, after the message in flight.
  virtual std::string close_reason() = 0;
  /// The connection ended, for any reason. Called once.
  virtual void on_closed() = 0;
};

struct WsAccept {
  /// Set: the upgrade is refused with this response.
  std::optional<HttpResponse> refusal;
  std::shared_ptr<WsChannel> channel;
  /// The Sec-WebSocket-Protocol to answer with (one the client offered).
  std::string subprotocol;
};

/// Counters for /metrics.
struct HttpStats {
  std::uint64_t connections_accepted = 0;
  std::uint64_t connections_refused = 0;  ///< over max_connections
  std::uint64_t requests = 0;
  std::uint64_t responses_4xx = 0;
  std::uint64_t responses_5xx = 0;
  std::size_t connections_open = 0;
  std::uint64_t websockets_accepted = 0;
  std::uint64_t websockets_refused = 0;
  std::uint64_t rate_limited = 0;  ///< requests answered 429
};

class HttpServer {
 public:
  using Handler = std::function<HttpResponse(const HttpRequest&)>;
  /// For WebSocket upgrade requests. `wake` tells the connection that its
  /// channel has a message; any thread, any time (a no-op once closed).
  using WsHandler = std::function<WsAccept(const HttpRequest&, std::function<void()> wake)>;

  /// Binds, listens and starts the threads. Errors: options out of range
  /// (kInvalidArgument), an address that does not parse or a port in use
  /// (kIo, with the reason). Without a WsHandler, upgrade requests go to
  /// `handler` like any other.
  static core::Result<std::unique_ptr<HttpServer>> start(const HttpServerOptions& options,
                                                         Handler handler,
                                                         WsHandler ws_handler = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  std::uint16_t port() const;
  HttpStats stats() const;
  /// Closes the listener and every connection, joins the threads. Idempotent.
  void stop();

 private:
  struct Impl;
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::server
