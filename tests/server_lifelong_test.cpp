// Lifelong rooms over loopback: a client of the current protocol and one announcing minor 2 (which
// predates lifelong rooms) both fly a lifelong room's episodes to the horizon with the search
// module; the room reports itself as lifelong and its drones as staying in the world.
#include <gtest/gtest.h>

#include "client/client.h"
#include "net_test_support.h"
#include "proto/wire.h"
#include "server/server.h"

namespace skylane {
namespace {

server::RoomSpec LifelongRoom() {
  server::RoomSpec spec = nettest::Room("l", 3, 3000, 80);
  spec.lifelong = true;
  spec.order_rate = 150;
  return spec;
}

int FlyAs(uint16_t port, uint32_t minor, int episodes, wire::RoomInfo* info) {
  client::ClientOptions o = nettest::Options(minor < wire::kProtocolMinor ? "old" : "new");
  o.protocol_minor = minor;
  client::Client c(o);
  c.Connect("127.0.0.1", port);
  const auto handle = c.Join("l");
  *info = handle.info;
  c.Claim(3);
  const int done = nettest::Fly(c, handle, episodes);
  c.Goodbye();
  return done;
}

TEST(LifelongRoom, CurrentAndOlderClientsFlyItToTheHorizon) {
  nettest::TestServer server(nettest::Config({LifelongRoom()}));
  for (uint32_t minor : {wire::kProtocolMinor, uint32_t{2}}) {
    wire::RoomInfo info;
    EXPECT_EQ(FlyAs(server.port(), minor, 2, &info), 2) << "minor " << minor;
    EXPECT_EQ(info.config().mode(), wire::MODE_LIFELONG);
    EXPECT_FALSE(info.config().vanish_at_goal());
    EXPECT_EQ(info.config().max_steps(), 80);
  }
}

}  // namespace
}  // namespace skylane
