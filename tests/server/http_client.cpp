#include "http_client.h"

#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

namespace sightline::test {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

http::verb verb_of(Method m) {
  switch (m) {
    case Method::kPost:
      return http::verb::post;
    case Method::kPut:
      return http::verb::put;
    case Method::kDelete:
      return http::verb::delete_;
    case Method::kGet:
      break;
  }
  return http::verb::get;
}

tcp::endpoint local(std::uint16_t port) {
  return tcp::endpoint(asio::ip::make_address("127.0.0.1"), port);
}

Reply reply_of(const http::response<http::string_body>& res) {
  return {static_cast<int>(res.result_int()), std::string(res[http::field::content_type]),
          res.body()};
}

}  // namespace

Reply request(std::uint16_t port, Method method, const std::string& target,
              std::optional<std::string> token, const std::string& body,
              const std::string& authorization) {
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  beast::error_code ec;
  stream.connect(local(port), ec);
  if (ec) {
    ADD_FAILURE() << "connect: " << ec.message();
    return {};
  }
  http::request<http::string_body> req(verb_of(method), target, 11);
  req.set(http::field::host, "127.0.0.1");
  if (!authorization.empty()) {
    req.set(http::field::authorization, authorization);
  } else if (token) {
    req.set(http::field::authorization, "Bearer " + *token);
  }
  if (!body.empty()) {
    req.body() = body;
    req.set(http::field::content_type, "application/json");
  }
  req.prepare_payload();
  http::write(stream, req, ec);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  if (!ec) http::read(stream, buffer, res, ec);
  EXPECT_FALSE(ec) << ec.message();
  beast::error_code ignored;
  stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
  return reply_of(res);
}

Reply get(std::uint16_t port, const std::string& target, std::optional<std::string> token) {
  return request(port, Method::kGet, target, std::move(token));
}

struct Connection::Impl {
  asio::io_context ioc;
  beast::tcp_stream stream{ioc};
  beast::flat_buffer buffer;
};

Connection::Connection(std::uint16_t port) : impl_(std::make_unique<Impl>()) {
  beast::error_code ec;
  impl_->stream.connect(local(port), ec);
  EXPECT_FALSE(ec) << ec.message();
}

Connection::~Connection() {
  beast::error_code ignored;
  impl_->stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
}

Reply Connection::get(const std::string& target) {
  http::request<http::string_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  beast::error_code ec;
  http::write(impl_->stream, req, ec);
  http::response<http::string_body> res;
  if (!ec) http::read(impl_->stream, impl_->buffer, res, ec);
  EXPECT_FALSE(ec) << ec.message();
  return reply_of(res);
}

struct WsClient::Impl {
  asio::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  bool connected = false;
  bool closed = false;
  int status = 0;
  std::string error;
  std::string subprotocol;
};

WsClient::WsClient(std::uint16_t port, const Options& options) : impl_(std::make_unique<Impl>()) {
  beast::error_code ec;
  beast::get_lowest_layer(impl_->ws).connect(local(port), ec);
  if (ec) {
    impl_->error = ec.message();
    return;
  }
  impl_->ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& req) {
    if (options.token) req.set(http::field::authorization, "Bearer " + *options.token);
    if (!options.subprotocol.empty()) {
      req.set(http::field::sec_websocket_protocol, options.subprotocol);
    }
  }));
  websocket::response_type res;
  impl_->ws.handshake(res, "127.0.0.1", options.target, ec);
  if (ec) {
    impl_->error = ec.message();
    // Beast (1.74) does not hand a declined handshake's response back: ask
    // again with the same upgrade request over plain HTTP for its status.
    beast::tcp_stream probe(impl_->ioc);
    beast::error_code pec;
    probe.connect(local(port), pec);
    http::request<http::string_body> req(http::verb::get, options.target, 11);
    req.set(http::field::host, "127.0.0.1");
    req.set(http::field::upgrade, "websocket");
    req.set(http::field::connection, "Upgrade");
    req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    req.set(http::field::sec_websocket_version, "13");
    if (options.token) req.set(http::field::authorization, "Bearer " + *options.token);
    if (!options.subprotocol.empty()) {
      req.set(http::field::sec_websocket_protocol, options.subprotocol);
    }
    if (!pec) http::write(probe, req, pec);
    beast::flat_buffer buffer;
    http::response<http::string_body> declined;
    if (!pec) http::read(probe, buffer, declined, pec);
    if (!pec && declined.result_int() != 101) {
      impl_->status = static_cast<int>(declined.result_int());
    }
    return;
  }
  impl_->connected = true;
  impl_->subprotocol = std::string(res[http::field::sec_websocket_protocol]);
}

WsClient::~WsClient() {
  if (impl_->connected && !impl_->closed) {
    beast::error_code ignored;
    beast::get_lowest_layer(impl_->ws).expires_after(std::chrono::seconds(2));
    impl_->ws.close(websocket::close_code::normal, ignored);
  }
}

bool WsClient::connected() const { return impl_->connected; }
int WsClient::status() const { return impl_->status; }
std::string WsClient::error() const { return impl_->error; }
std::string WsClient::subprotocol() const { return impl_->subprotocol; }
bool WsClient::closed() const { return impl_->closed; }
int WsClient::close_code() const { return static_cast<int>(impl_->ws.reason().code); }

std::optional<std::string> WsClient::read(std::chrono::milliseconds timeout) {
  if (!impl_->connected || impl_->closed) return std::nullopt;
  impl_->buffer.clear();
  beast::error_code result = asio::error::would_block;
  impl_->ws.async_read(impl_->buffer, [&](beast::error_code ec, std::size_t) { result = ec; });
  impl_->ioc.restart();
  impl_->ioc.run_for(timeout);
  if (result == asio::error::would_block) {
    // Timed out: the read is abandoned with the connection (a test reads
    // on only when it expects nothing more).
    beast::get_lowest_layer(impl_->ws).cancel();
    impl_->ioc.restart();
    impl_->ioc.run();
    impl_->closed = true;
    return std::nullopt;
  }
  if (result) {
    impl_->closed = true;
    return std::nullopt;
  }
  return beast::buffers_to_string(impl_->buffer.data());
}

void WsClient::drop() {
  beast::error_code ignored;
  beast::get_lowest_layer(impl_->ws).socket().close(ignored);
  impl_->closed = true;
}

}  // namespace sightline::test
