#pragma once

// A blocking HTTP/1.1 client for the server tests (Boost.Beast): one request
// per connection to 127.0.0.1.

#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace sightline::test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using nlohmann::json;

inline constexpr const char* kTestToken = "0123456789abcdef";

struct Reply {
  int status = 0;
  std::string content_type;
  std::string body;
  json doc() const { return json::parse(body); }
  std::string code() const { return doc().at("error").at("code"); }
};

// One request on its own connection.
/// `authorization`, when not empty, is sent as the whole header instead of
/// "Bearer <token>".
inline Reply request(std::uint16_t port, http::verb method, const std::string& target,
                     std::optional<std::string> token = kTestToken, const std::string& body = "",
                     const std::string& authorization = "") {
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req(method, target, 11);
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
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  beast::error_code ec;
  http::read(stream, buffer, res, ec);
  EXPECT_FALSE(ec) << ec.message();
  beast::error_code ignored;
  stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
  return {static_cast<int>(res.result_int()), std::string(res[http::field::content_type]),
          res.body()};
}

inline Reply get(std::uint16_t port, const std::string& target,
                 std::optional<std::string> token = kTestToken) {
  return request(port, http::verb::get, target, std::move(token));
}

}  // namespace sightline::test
