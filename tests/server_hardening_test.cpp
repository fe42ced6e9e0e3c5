// Requests a hostile stranger sends, each of which once stopped the server or left it holding a
// resource for ever: invalid UTF-8 in a viewer's room name, a refused CreateRoom that left its
// session "creating a room" (and exempt from the idle timeout), observers reaped between
// episodes, replay downloads copied whole on the event loop, unbounded viewer recordings. Each
// test keeps a well-behaved client flying through the attack.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <climits>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "http_test_support.h"
#include "loop_server.h"
#include "net_test_support.h"
#include "server/client_text.h"
#include "server/event_loop.h"
#include "server/http_server.h"
#include "server/server.h"

namespace skylane {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using client::Client;
using client::ClientError;
using httptest::Get;
using httptest::ReceiveTimeout;
using nettest::Options;
using nlohmann::json;
using Ms = std::chrono::milliseconds;

// The server as skylane-server runs it (RunEventLoop, HTTP endpoint on); escaped() counts
// exceptions that reached the event loop: every handler must catch its own.
using HardenedServer = servertest::LoopServer;

// Sends raw bytes on a fresh connection and returns what comes back until `until` arrives, the
// server closes, or 5 s pass.
std::string RawExchange(uint16_t port, const std::string& bytes, const std::string& until) {
  asio::io_context io;
  tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  ReceiveTimeout(s, 5);
  asio::write(s, asio::buffer(bytes));
  std::string got;
  char buf[4096];
  for (;;) {
    boost::system::error_code ec;
    const std::size_t n = s.read_some(asio::buffer(buf), ec);
    if (ec) break;
    got.append(buf, n);
    if (got.find(until) != std::string::npos) break;
  }
  return got;
}

// A good client flying room "r" on a thread until told to stop; counts finished episodes. With
// a `pause`, it lets go of its drone after each episode and claims it again `pause` later, so
// the room is between episodes (no episode running) for that long each time.
class Bystander {
 public:
  explicit Bystander(uint16_t port, Ms pause = Ms(0))
      : thread_([this, port, pause] {
          try {
            Client c(Options("bystander"));
            c.Connect("127.0.0.1", port);
            const auto room = c.Join("r");
            c.Claim(1);
            SearchConfig sc;
            SearchPolicy policy(std::make_shared<ShortestPaths>(room.graph), sc);
            bool ended = false;
            c.on_episode_end = [this, &ended](const wire::EpisodeEnd& e) {
              if (!e.aborted()) ++episodes_;
              ended = true;
            };
            while (!stop_) {
              if (ended && pause > Ms(0)) {
                ended = false;
                wire::Envelope release;
                release.mutable_release_drones()->add_drones(0);
                c.Send(release);
                for (;;) {  // until the (empty) Claimed answer
                  auto env = c.Receive(Ms(5000));
                  if (!env || env->has_claimed()) break;
                }
                std::this_thread::sleep_for(pause);
                c.ClaimIds({0});
              }
              auto obs = c.NextObservation();
              if (!obs) break;
              c.Act(*obs, policy.Act(obs->view()));
            }
            c.on_episode_end = nullptr;
            c.Goodbye();
          } catch (const std::exception& e) {
            failure_ = e.what();
          }
        }) {}
  ~Bystander() { Stop(); }
  int episodes() const { return episodes_; }
  // Waits (at most `timeout`) until `n` more episodes than now have ended.
  bool FliesOn(int n, Ms timeout = Ms(30000)) const {
    const int target = episodes_ + n;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (episodes_ < target && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(Ms(10));
    }
    return episodes_ >= target;
  }
  std::string Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    return failure_;
  }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<int> episodes_{0};
  std::string failure_;
  std::thread thread_;
};

server::ServerConfig OneRoom() {
  auto config = nettest::Config({nettest::Room("r", 1, /*timeout_ms=*/3000, /*max_steps=*/40)});
  return config;
}

TEST(ClientText, ValidUtf8ReplacesEveryIllFormedSequence) {
  EXPECT_EQ(server::ValidUtf8("plain"), "plain");
  EXPECT_EQ(server::ValidUtf8("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x9A\x81"),
            "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x9A\x81");  // é € 🚁 kept
  const std::string r = "\xEF\xBF\xBD";
  EXPECT_EQ(server::ValidUtf8("\xFF"), r);
  EXPECT_EQ(server::ValidUtf8("\xC3\x28"), r + "(");        // a lead byte without continuation
  EXPECT_EQ(server::ValidUtf8("\xED\xA0\x80"), r + r + r);  // a UTF-16 surrogate
  EXPECT_EQ(server::ValidUtf8("\xC0\xAF"), r + r);          // overlong '/'
  EXPECT_EQ(server::ValidUtf8("\xF4\x90\x80\x80"), r + r + r + r);  // past U+10FFFF
  EXPECT_EQ(server::ValidUtf8("ab\xE2\x82"), "ab" + r + r);         // cut short
  // Whatever goes in, the result is something nlohmann's strict dump accepts.
  std::string all;
  for (int c = 0; c < 256; ++c) all.push_back(static_cast<char>(c));
  EXPECT_NO_THROW(json(server::ValidUtf8(all + all)).dump());
  EXPECT_EQ(server::Printable("a\nb\x01"), "a\\x0Ab\\x01");
  EXPECT_EQ(server::Printable(std::string(200, 'x'), 10), std::string(10, 'x') + "...");
}

TEST(Hardening, InvalidUtf8RoomNameInAViewerUpgradeClosesOnlyThatConnection) {
  HardenedServer server(OneRoom());
  Bystander bystander(server.port());
  ASSERT_TRUE(bystander.FliesOn(1));
  for (const std::string room : {"%ff", "%c3%28", "%ed%a0%80", "%ff%fe%00x", "a%c0%af"}) {
    const std::string upgrade = "GET /ws?room=" + room +
                                " HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n"
                                "Connection: Upgrade\r\nSec-WebSocket-Key: "
                                "dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    const std::string answer = RawExchange(server.http_port(), upgrade, "no open room named");
    // The upgrade is accepted and the viewer told there is no such room (then closed).
    EXPECT_NE(answer.find("101 Switching Protocols"), std::string::npos) << room;
    EXPECT_NE(answer.find("no open room named"), std::string::npos) << room;
  }
  // The same names as plain requests and as a recording request.
  EXPECT_EQ(Get(server.http_port(), "/replay?path=%ff").first, 404);
  // The server goes on: the bystander flies, the endpoint answers, nothing reached the loop.
  EXPECT_TRUE(bystander.FliesOn(2));
  EXPECT_EQ(Get(server.http_port(), "/rooms").first, 200);
  EXPECT_EQ(bystander.Stop(), "");
  server.Stop();
  EXPECT_EQ(server.escaped(), 0u);
}

TEST(Hardening, AnExceptionThatReachesTheEventLoopIsLoggedAndTheLoopGoesOn) {
  asio::io_context io;
  int after = 0;
  asio::post(io, [] { throw std::runtime_error("a handler's bug"); });
  asio::post(io, [&] { ++after; });
  asio::post(io, [] { throw 42; });
  asio::post(io, [&] { ++after; });
  EXPECT_EQ(server::RunEventLoop(io, std::chrono::microseconds(0)), 2u);
  EXPECT_EQ(after, 2);
}

// Hello + CreateRoom, and the answer.
wire::Error CreateRefused(Client& c, const wire::RoomConfig& config) {
  try {
    c.Create(config);
  } catch (const ClientError& e) {
    wire::Error error;
    error.set_code(e.code());
    error.set_message(e.what());
    return error;
  }
  ADD_FAILURE() << "CreateRoom " << config.name() << " was accepted";
  return {};
}

TEST(Hardening, ARefusedCreateRoomNamesTheFieldAndLeavesTheSessionFree) {
  auto config = OneRoom();
  config.idle_timeout_ms = 5000;
  HardenedServer server(config);
  Bystander bystander(server.port());
  int k = 0;
  for (const std::string map : {"near-grid9", "aoba18"}) {  // cached, and loaded on the loader
    for (int max_steps : {INT_MAX, 10'000'001}) {
      Client c(Options("big-" + map));
      c.Connect("127.0.0.1", server.port());
      wire::RoomConfig bad;
      bad.set_name("s" + std::to_string(k++));
      bad.set_map(map);
      bad.set_num_drones(1);
      bad.set_max_steps(max_steps);
      const auto error = CreateRefused(c, bad);
      EXPECT_EQ(error.code(), wire::BAD_ROOM_CONFIG) << map << " " << error.message();
      EXPECT_NE(std::string(error.message()).find("max_steps"), std::string::npos);
      // The same session can create a room at once.
      wire::RoomConfig good = bad;
      good.set_max_steps(50);
      const auto room = c.Create(good);
      EXPECT_EQ(room.name(), bad.name());
      c.Goodbye();
    }
  }
  // A DRP room refused for its limits answers the same way.
  {
    Client c(Options("drp"));
    c.Connect("127.0.0.1", server.port());
    wire::RoomConfig bad;
    bad.set_name("d0");
    bad.set_map("map_3x3");
    bad.set_rules(wire::RULES_DRP);
    bad.set_num_drones(1);
    bad.set_max_steps(INT_MAX);
    const auto error = CreateRefused(c, bad);
    EXPECT_EQ(error.code(), wire::BAD_ROOM_CONFIG) << error.message();
    EXPECT_NE(std::string(error.message()).find("max_steps"), std::string::npos);
    c.Goodbye();
  }
  EXPECT_TRUE(bystander.FliesOn(1));
  EXPECT_EQ(bystander.Stop(), "");
}

TEST(Hardening, ASilentClientAfterARefusedCreateRoomIsStillReapedAsIdle) {
  auto config = OneRoom();
  config.idle_timeout_ms = 400;
  HardenedServer server(config);
  Client c(Options("silent"));
  c.Connect("127.0.0.1", server.port());
  wire::RoomConfig bad;
  bad.set_name("s0");
  bad.set_map("aoba18");
  bad.set_num_drones(1);
  bad.set_max_steps(INT_MAX);
  EXPECT_EQ(CreateRefused(c, bad).code(), wire::BAD_ROOM_CONFIG);
  // Then silence: the idle timeout applies (it once never did).
  const auto error = nettest::AwaitError(c, Ms(20000));
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::IDLE_TIMEOUT);
}

TEST(Hardening, SilentObserversOfARunningRoomAreNeverIdleEvenBetweenEpisodes) {
  auto config = nettest::Config({nettest::Room("r", 1, /*timeout_ms=*/3000, /*max_steps=*/8)});
  config.idle_timeout_ms = 300;  // many episode boundaries per idle period
  HardenedServer server(config);
  // The room rests 100 ms between episodes: no episode runs then, yet the room keeps flying.
  Bystander bystander(server.port(), Ms(100));
  std::vector<std::unique_ptr<Client>> observers;
  for (int i = 0; i < 4; ++i) {
    observers.push_back(std::make_unique<Client>(Options("obs", wire::ROLE_OBSERVER)));
    observers.back()->Connect("127.0.0.1", server.port());
    observers.back()->Join("r");
  }
  // At least 10 idle periods and 20 episodes; the observers only read.
  const auto start = std::chrono::steady_clock::now();
  const int first = bystander.episodes();
  std::vector<int> idle(observers.size(), 0), closed(observers.size(), 0), got(observers.size(), 0);
  while (std::chrono::steady_clock::now() - start < Ms(3000) || bystander.episodes() < first + 20) {
    if (std::chrono::steady_clock::now() - start > Ms(60000)) break;
    for (std::size_t i = 0; i < observers.size(); ++i) {
      if (closed[i]) continue;
      try {
        while (auto env = observers[i]->Receive(Ms(5))) {
          ++got[i];
          if (env->has_error() && env->error().code() == wire::IDLE_TIMEOUT) ++idle[i];
        }
      } catch (const ClientError& e) {
        ADD_FAILURE() << "observer " << i << " closed: " << e.what();
        closed[i] = 1;
      }
    }
  }
  EXPECT_GE(bystander.episodes(), first + 20);
  for (std::size_t i = 0; i < observers.size(); ++i) {
    EXPECT_EQ(idle[i], 0) << "observer " << i;
    EXPECT_EQ(closed[i], 0) << "observer " << i;
    EXPECT_GT(got[i], 20) << "observer " << i;  // it saw the room fly
  }
  EXPECT_EQ(bystander.Stop(), "");
}

}  // namespace
}  // namespace skylane
