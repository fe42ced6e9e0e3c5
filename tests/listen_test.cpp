// ListenOn: the one bind-and-listen step of the game server and the HTTP viewer endpoint.
#include "server/listen.h"

#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/system/system_error.hpp>

namespace skylane::server {
namespace {

namespace asio = boost::asio;

TEST(ListenOn, PortZeroPicksAFreePortThatAcceptsAConnection) {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io);
  const uint16_t port = ListenOn(acceptor, "127.0.0.1", 0, "", "test");
  ASSERT_NE(port, 0);
  EXPECT_TRUE(acceptor.is_open());
  EXPECT_EQ(acceptor.local_endpoint().port(), port);
  EXPECT_EQ(acceptor.local_endpoint().address().to_string(), "127.0.0.1");
  asio::ip::tcp::socket client(io);
  client.connect({asio::ip::make_address("127.0.0.1"), port});
  asio::ip::tcp::socket accepted(io);
  acceptor.accept(accepted);
  EXPECT_TRUE(accepted.is_open());
}

TEST(ListenOn, GivenPortIsTheBoundPort) {
  asio::io_context io;
  asio::ip::tcp::acceptor first(io);
  const uint16_t port = ListenOn(first, "127.0.0.1", 0, "", "test");
  first.close();
  // SO_REUSEADDR: the port just closed is free again at once.
  asio::ip::tcp::acceptor second(io);
  EXPECT_EQ(ListenOn(second, "127.0.0.1", port, "", "test"), port);
}

TEST(ListenOn, PortInUseThrows) {
  asio::io_context io;
  asio::ip::tcp::acceptor first(io);
  const uint16_t port = ListenOn(first, "127.0.0.1", 0, "", "test");
  asio::ip::tcp::acceptor second(io);
  EXPECT_THROW(ListenOn(second, "127.0.0.1", port, "", "test"), boost::system::system_error);
}

TEST(ListenOn, BadHostThrows) {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io);
  EXPECT_THROW(ListenOn(acceptor, "not-an-address", 0, "", "test"), boost::system::system_error);
  EXPECT_FALSE(acceptor.is_open());
}

}  // namespace
}  // namespace skylane::server
