#include "server/listen.h"

#include <spdlog/spdlog.h>

namespace skylane::server {

uint16_t ListenOn(boost::asio::ip::tcp::acceptor& acceptor, const std::string& host, uint16_t port,
                  std::string_view log_prefix, std::string_view exposure) {
  const auto address = boost::asio::ip::make_address(host);
  const boost::asio::ip::tcp::endpoint endpoint(address, port);
  acceptor.open(endpoint.protocol());
  acceptor.set_option(boost::asio::ip::tcp::acceptor::reuse_address(true));
  acceptor.bind(endpoint);
  acceptor.listen();
  if (!address.is_loopback()) {
    spdlog::warn("{}bound to {}, which is not a loopback address: {}", log_prefix, host, exposure);
  }
  return acceptor.local_endpoint().port();
}

}  // namespace skylane::server
