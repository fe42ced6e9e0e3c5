// The one listen step of the server's endpoints: bind with SO_REUSEADDR, listen, warn off loopback.
#pragma once

#include <boost/asio.hpp>
#include <cstdint>
#include <string>
#include <string_view>

namespace skylane::server {

// Opens `acceptor` on host:port with SO_REUSEADDR, binds and listens; returns the bound port (the
// chosen one when port == 0). When host is not a loopback address, logs one warning
// "<log_prefix>bound to <host>, which is not a loopback address: <exposure>". Throws what Asio
// throws (a bad address, a port in use).
uint16_t ListenOn(boost::asio::ip::tcp::acceptor& acceptor, const std::string& host, uint16_t port,
                  std::string_view log_prefix, std::string_view exposure);

}  // namespace skylane::server
