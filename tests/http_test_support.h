// Helpers for the tests of the server's HTTP endpoint: a socket receive timeout and one GET.
#pragma once

#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cstdint>
#include <string>
#include <utility>

namespace skylane::httptest {

inline void ReceiveTimeout(boost::asio::ip::tcp::socket& s, int seconds) {
  timeval tv{seconds, 0};
  ::setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
}

// One GET over a fresh connection to 127.0.0.1:`port`: status and body (at most `body_limit`).
inline std::pair<int, std::string> Get(uint16_t port, const std::string& target,
                                       uint64_t body_limit = 64u << 20) {
  namespace http = boost::beast::http;
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket s(io);
  s.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  ReceiveTimeout(s, 10);
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(s, req);
  boost::beast::flat_buffer buf;
  http::response_parser<http::string_body> res;
  res.body_limit(body_limit);
  http::read(s, buf, res);
  return {static_cast<int>(res.get().result_int()), res.get().body()};
}

}  // namespace skylane::httptest
