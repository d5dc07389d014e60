#include "sightline/server/http_server.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/version.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace sightline::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

// A connection stop() can close: an HTTP session or a WebSocket.
class Closable {
 public:
  virtual ~Closable() = default;
  // From another thread.
  virtual void shut() = 0;
};

struct Shared {
  HttpServerOptions options;
  // Every live connection, for stop() to close them (pruned at each accept).
  std::mutex sessions_mutex;
  std::vector<std::weak_ptr<Closable>> sessions;
  HttpServer::Handler handler;
  HttpServer::WsHandler ws_handler;
  std::atomic<std::uint64_t> ws_accepted{0};
  std::atomic<std::uint64_t> ws_refused{0};
  std::atomic<std::uint64_t> rate_limited{0};

  // A token bucket per client address (max_requests_per_s).
  struct Bucket {
    double tokens = 0.0;
    std::chrono::steady_clock::time_point at;
  };
  std::mutex rate_mutex;
  std::map<std::string, Bucket> buckets;

  bool allow(const std::string& client) {
    const double rate = options.max_requests_per_s;
    if (rate <= 0.0) return true;
    const auto now = std::chrono::steady_clock::now();
    const std::lock_guard<std::mutex> lock(rate_mutex);
    if (buckets.size() > 4096) {
      // Forget addresses idle long enough to have a full bucket again.
      std::erase_if(buckets,
                    [&](const auto& kv) { return now - kv.second.at > std::chrono::seconds(10); });
    }
    auto [it, fresh] = buckets.try_emplace(client, Bucket{2.0 * rate, now});
    Bucket& b = it->second;
    if (!fresh) {
      const double dt = std::chrono::duration<double>(now - b.at).count();
      b.tokens = std::min(2.0 * rate, b.tokens + dt * rate);
      b.at = now;
    }
    if (b.tokens < 1.0) return false;
    b.tokens -= 1.0;
    return true;
  }
  std::atomic<std::size_t> open{0};
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> refused{0};
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> r4xx{0};
  std::atomic<std::uint64_t> r5xx{0};
};

// A WebSocket after its upgrade: writes what its channel has, one message
// at a time, reads (and discards) what the client sends, answers pings.
class WsSession : public Closable, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(beast::tcp_stream stream, std::shared_ptr<Shared> shared,
            std::shared_ptr<WsChannel> channel, std::string subprotocol)
      : ws_(std::move(stream)),
        shared_(std::move(shared)),
        channel_(std::move(channel)),
        subprotocol_(std::move(subprotocol)) {
    ++shared_->open;
  }
  ~WsSession() override {
    if (!closed_) channel_->on_closed();
    --shared_->open;
  }
  WsSession(const WsSession&) = delete;
  WsSession& operator=(const WsSession&) = delete;

  void start(http::request<http::string_body> req) {
    asio::dispatch(ws_.get_executor(), [self = shared_from_this(), r = std::move(req)]() mutable {
      self->begin(std::move(r));
    });
  }

  void wake() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] { self->pump(); });
  }

  void shut() override {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ignored;
      beast::get_lowest_layer(self->ws_).socket().close(ignored);
    });
  }

 private:
  void begin(http::request<http::string_body> req) {
    req_ = std::move(req);
    // The WebSocket's own timeouts (handshake, idle with pings) replace
    // the HTTP request timeout.
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(
        websocket::stream_base::decorator([proto = subprotocol_](websocket::response_type& res) {
          res.set(http::field::server, "sightline");
          if (!proto.empty()) res.set(http::field::sec_websocket_protocol, proto);
        }));
    ws_.read_message_max(shared_->options.max_ws_message_bytes);
    ws_.async_accept(req_, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return self->finish();
      ++self->shared_->ws_accepted;
      self->accepted_ = true;
      self->read();
      self->pump();
    });
  }

  void read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->finish();
      self->in_.consume(self->in_.size());
      self->read();
    });
  }

  void pump() {
    if (!accepted_ || writing_ || closing_ || closed_) return;
    const std::string reason = channel_->close_reason();
    if (!reason.empty()) {
      closing_ = true;
      ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, reason),
                      [self = shared_from_this()](beast::error_code) { self->finish(); });
      return;
    }
    std::optional<std::string> message = channel_->next();
    if (!message) return;
    out_ = std::move(*message);
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(out_),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (ec) return self->finish();
                      self->pump();
                    });
  }

  void finish() {
    if (closed_) return;
    closed_ = true;
    channel_->on_closed();
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<Shared> shared_;
  std::shared_ptr<WsChannel> channel_;
  std::string subprotocol_;
  http::request<http::string_body> req_;
  beast::flat_buffer in_;
  std::string out_;
  bool accepted_ = false;
  bool writing_ = false;
  bool closing_ = false;
  bool closed_ = false;
};

// Lets a channel wake its WebSocket from any thread, before the session
// exists (dropped: the session pumps when it starts) and after it is gone.
struct WakeSlot {
  std::mutex mutex;
  std::weak_ptr<WsSession> session;
  void wake() {
    std::shared_ptr<WsSession> s;
    {
      const std::lock_guard<std::mutex> lock(mutex);
      s = session.lock();
    }
    if (s) s->wake();
  }
};

void remember(Shared& shared, const std::shared_ptr<Closable>& c) {
  const std::lock_guard<std::mutex> lock(shared.sessions_mutex);
  auto& all = shared.sessions;
  all.erase(std::remove_if(all.begin(), all.end(),
                           [](const std::weak_ptr<Closable>& w) { return w.expired(); }),
            all.end());
  all.push_back(c);
}

class Session : public Closable, public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, std::shared_ptr<Shared> shared, bool refuse)
      : stream_(std::move(socket)), shared_(std::move(shared)), refuse_(refuse) {
    ++shared_->open;
  }
  ~Session() override { --shared_->open; }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // On the session's strand: all of a stream's I/O stays on it.
  void start() {
    asio::dispatch(stream_.get_executor(),
                   beast::bind_front_handler(&Session::begin, shared_from_this()));
  }

  // Closes the connection from another thread (stop()).
  void shut() override {
    asio::post(stream_.get_executor(), [self = shared_from_this()] { self->hard_close(); });
  }

 private:
  void begin() {
    beast::error_code ec;
    const auto remote = stream_.socket().remote_endpoint(ec);
    client_ = ec ? std::string("?") : remote.address().to_string();
    if (refuse_) {
      send(error_response(503, "unavailable", "too many connections"), 11, false);
      return;
    }
    read();
  }

  void read() {
    parser_.emplace();
    parser_->body_limit(shared_->options.max_body_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(shared_->options.max_header_bytes));
    stream_.expires_after(std::chrono::milliseconds(shared_->options.request_timeout_ms));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) return close();
    if (ec == http::error::body_limit) {
      return send(error_response(413, "payload_too_large",
                                 "the body exceeds " +
                                     std::to_string(shared_->options.max_body_bytes) + " bytes"),
                  11, false);
    }
    if (ec == http::error::header_limit) {
      return send(error_response(431, "headers_too_large",
                                 "the headers exceed " +
                                     std::to_string(shared_->options.max_header_bytes) + " bytes"),
                  11, false);
    }
    if (ec == beast::error::timeout) return close();
    if (ec && ec.category() == http::make_error_code(http::error::bad_target).category()) {
      return send(error_response(400, "bad_request", "malformed HTTP: " + ec.message()), 11, false);
    }
    if (ec) return close();
    http::request<http::string_body> req = parser_->release();
    ++shared_->requests;
    if (!shared_->allow(client_)) {
      ++shared_->rate_limited;
      HttpResponse limited = error_response(
          429, "rate_limited",
          "more than " +
              std::to_string(static_cast<long long>(shared_->options.max_requests_per_s)) +
              " requests per second from this address");
      limited.retry_after_s = 1;
      ++served_;
      return send(std::move(limited), req.version(),
                  req.keep_alive() && served_ < shared_->options.max_requests_per_connection);
    }
    HttpRequest r;
    r.method = std::string(req.method_string());
    r.target = std::string(req.target());
    if (auto it = req.find(http::field::authorization); it != req.end()) {
      r.authorization = std::string(it->value());
    }
    if (shared_->ws_handler && websocket::is_upgrade(req)) return upgrade(std::move(req), r);
    r.body = std::move(req.body());
    HttpResponse out;
    try {
      out = shared_->handler(r);
    } catch (const std::exception& e) {
      spdlog::error("{} {}: {}", r.method, r.target, e.what());
      out = error_response(500, "internal", "the request failed inside the server");
    }
    ++served_;
    const bool keep = req.keep_alive() && served_ < shared_->options.max_requests_per_connection;
    send(std::move(out), req.version(), keep);
  }

  void upgrade(http::request<http::string_body> req, HttpRequest& r) {
    r.websocket_upgrade = true;
    if (auto it = req.find(http::field::sec_websocket_protocol); it != req.end()) {
      r.websocket_protocols = std::string(it->value());
    }
    auto slot = std::make_shared<WakeSlot>();
    WsAccept accepted;
    try {
      accepted = shared_->ws_handler(r, [slot] { slot->wake(); });
    } catch (const std::exception& e) {
      spdlog::error("websocket {}: {}", r.target, e.what());
      accepted.refusal = error_response(500, "internal", "the upgrade failed inside the server");
    }
    if (accepted.refusal || !accepted.channel) {
      ++shared_->ws_refused;
      return send(accepted.refusal ? std::move(*accepted.refusal)
                                   : error_response(500, "internal", "no channel"),
                  req.version(), false);
    }
    auto ws = std::make_shared<WsSession>(std::move(stream_), shared_, std::move(accepted.channel),
                                          std::move(accepted.subprotocol));
    {
      const std::lock_guard<std::mutex> lock(slot->mutex);
      slot->session = ws;
    }
    remember(*shared_, ws);
    ws->start(std::move(req));
  }

  void send(HttpResponse out, unsigned version, bool keep_alive) {
    if (out.status >= 500) {
      ++shared_->r5xx;
    } else if (out.status >= 400) {
      ++shared_->r4xx;
    }
    auto res = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(out.status), version);
    res->set(http::field::server, "sightline");
    res->set(http::field::content_type, out.content_type);
    res->set(http::field::cache_control, out.cache_control);
    res->set("X-Content-Type-Options", "nosniff");
    if (out.status == 401) res->set(http::field::www_authenticate, "Bearer");
    if (!out.allow.empty()) res->set(http::field::allow, out.allow);
    if (!out.upgrade.empty()) res->set(http::field::upgrade, out.upgrade);
    if (out.retry_after_s > 0)
      res->set(http::field::retry_after, std::to_string(out.retry_after_s));
    res->body() = std::move(out.body);
    res->keep_alive(keep_alive);
    res->prepare_payload();
    stream_.expires_after(std::chrono::milliseconds(shared_->options.request_timeout_ms));
    http::async_write(
        stream_, *res,
        [self = shared_from_this(), res, keep_alive](beast::error_code ec, std::size_t) {
          if (ec || !keep_alive) return self->close();
          self->read();
        });
  }

  // Graceful: stop sending, then read and discard what the client still
  // sends (an unread body) until it closes or a second passes, so that the
  // response just written is not lost to a connection reset.
  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream_.expires_after(std::chrono::seconds(1));
    drain();
  }

  void drain() {
    stream_.async_read_some(asio::buffer(discard_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              if (ec) return self->hard_close();
                              self->drain();
                            });
  }

  void hard_close() {
    beast::error_code ignored;
    stream_.socket().close(ignored);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<Shared> shared_;
  bool refuse_ = false;
  int served_ = 0;
  std::string client_;  // the peer's address, for the rate limit
  std::array<char, 4096> discard_{};
};

}  // namespace

struct HttpServer::Impl {
  std::shared_ptr<Shared> shared;
  asio::io_context ioc;
  std::optional<tcp::acceptor> acceptor;
  std::vector<std::thread> threads;
  std::uint16_t port = 0;
  std::mutex stop_mutex;
  bool stopped = false;

  asio::steady_timer retry;

  explicit Impl(int n) : ioc(n), retry(ioc) {}

  void accept() {
    if (!acceptor->is_open()) return;  // stop() closed it
    acceptor->async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket s) {
      if (ec == asio::error::operation_aborted) return;
      if (ec) {
        // E.g. out of file descriptors: back off instead of spinning.
        spdlog::warn("http accept: {} (retrying in 50 ms)", ec.message());
        retry.expires_after(std::chrono::milliseconds(50));
        retry.async_wait([this](beast::error_code wait_ec) {
          if (!wait_ec) accept();
        });
        return;
      }
      const bool refuse = shared->open.load() >= shared->options.max_connections;
      if (refuse) {
        ++shared->refused;
      } else {
        ++shared->accepted;
      }
      auto session = std::make_shared<Session>(std::move(s), shared, refuse);
      remember(*shared, session);
      session->start();
      accept();
    });
  }
};

core::Result<std::unique_ptr<HttpServer>> HttpServer::start(const HttpServerOptions& o,
                                                            Handler handler, WsHandler ws_handler) {
  auto bad = [](const std::string& m) {
    return core::Error{core::ErrorCode::kInvalidArgument, "HttpServerOptions." + m};
  };
  if (o.threads < 1 || o.threads > 64) return bad("threads must be in [1, 64]");
  if (o.max_body_bytes > (std::size_t{64} << 20)) return bad("max_body_bytes must be <= 64 MiB");
  if (o.max_header_bytes < 1024 || o.max_header_bytes > (std::size_t{1} << 20)) {
    return bad("max_header_bytes must be in [1 KiB, 1 MiB]");
  }
  if (o.max_connections < 1 || o.max_connections > 100000) {
    return bad("max_connections must be in [1, 100000]");
  }
  if (o.request_timeout_ms < 10 || o.request_timeout_ms > 600000) {
    return bad("request_timeout_ms must be in [10, 600000]");
  }
  if (o.max_requests_per_connection < 1) return bad("max_requests_per_connection must be >= 1");
  if (!handler) return bad("a handler is required");
  if (!(o.max_requests_per_s >= 0.0 && o.max_requests_per_s <= 1e7)) {
    return bad("max_requests_per_s must be in [0, 10^7]");
  }
  if (o.max_ws_message_bytes < 1 || o.max_ws_message_bytes > (std::size_t{1} << 20)) {
    return bad("max_ws_message_bytes must be in [1, 1 MiB]");
  }

  auto impl = std::make_unique<Impl>(o.threads);
  impl->shared = std::make_shared<Shared>();
  impl->shared->options = o;
  impl->shared->handler = std::move(handler);
  impl->shared->ws_handler = std::move(ws_handler);
  beast::error_code ec;
  const auto address = asio::ip::make_address(o.address, ec);
  if (ec) {
    return core::Error{core::ErrorCode::kInvalidArgument,
                       "HttpServerOptions.address '" + o.address + "': " + ec.message()};
  }
  const tcp::endpoint endpoint(address, o.port);
  impl->acceptor.emplace(impl->ioc);
  auto fail = [&](const char* what) {
    return core::Error{core::ErrorCode::kIo, std::string("http ") + what + " " + o.address + ":" +
                                                 std::to_string(o.port) + ": " + ec.message()};
  };
  impl->acceptor->open(endpoint.protocol(), ec);
  if (ec) return fail("open");
  impl->acceptor->set_option(asio::socket_base::reuse_address(true), ec);
  if (ec) return fail("reuse_address");
  impl->acceptor->bind(endpoint, ec);
  if (ec) return fail("bind");
  impl->acceptor->listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return fail("listen");
  impl->port = impl->acceptor->local_endpoint().port();
  impl->accept();
  for (int i = 0; i < o.threads; ++i) {
    impl->threads.emplace_back([raw = impl.get()] { raw->ioc.run(); });
  }
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpServer::~HttpServer() { stop(); }

std::uint16_t HttpServer::port() const { return impl_->port; }

HttpStats HttpServer::stats() const {
  const Shared& s = *impl_->shared;
  return {s.accepted.load(),    s.refused.load(),    s.requests.load(),
          s.r4xx.load(),        s.r5xx.load(),       s.open.load(),
          s.ws_accepted.load(), s.ws_refused.load(), s.rate_limited.load()};
}

void HttpServer::stop() {
  const std::lock_guard<std::mutex> lock(impl_->stop_mutex);
  if (impl_->stopped) return;
  impl_->stopped = true;
  // Close the listener and every connection on their own executors, give
  // the sessions up to two seconds to finish, then stop whatever is left.
  asio::post(impl_->ioc, [raw = impl_.get()] {
    beast::error_code ignored;
    raw->acceptor->close(ignored);
    raw->retry.cancel();
  });
  {
    const std::lock_guard<std::mutex> sessions_lock(impl_->shared->sessions_mutex);
    for (const auto& w : impl_->shared->sessions) {
      if (auto session = w.lock()) session->shut();
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (impl_->shared->open.load() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  impl_->ioc.stop();
  for (std::thread& t : impl_->threads) t.join();
}

}  // namespace sightline::server
