// The client's stall timeout: a silent server (socket open, nothing arrives) or one that takes
// nothing of what is sent ends the wait with ClientError(kTimeout) naming the server, not a hang;
// a server that keeps talking keeps the wait alive.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio.hpp>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "client/client.h"
#include "proto/frame_codec.h"

namespace skylane::client {
namespace {

namespace asio = boost::asio;
using namespace std::chrono_literals;

// A peer on 127.0.0.1:<ephemeral> that accepts one connection and runs `serve` on it (then holds
// the socket open until destroyed). Its receive buffer is small, so a sender fills it soon.
class Peer {
 public:
  explicit Peer(std::function<void(asio::ip::tcp::socket&)> serve) : acceptor_(io_) {
    const asio::ip::tcp::endpoint at(asio::ip::make_address("127.0.0.1"), 0);
    acceptor_.open(at.protocol());
    acceptor_.set_option(asio::socket_base::receive_buffer_size(16384));
    acceptor_.bind(at);
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
    thread_ = std::thread([this, serve = std::move(serve)] {
      asio::ip::tcp::socket s(io_);
      boost::system::error_code ec;
      acceptor_.accept(s, ec);
      if (ec) return;
      serve(s);
      while (!done_) std::this_thread::sleep_for(10ms);
    });
  }
  ~Peer() {
    done_ = true;
    boost::system::error_code ignored;
    acceptor_.close(ignored);
    thread_.join();
  }
  uint16_t port() const { return port_; }

 private:
  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_;
  uint16_t port_ = 0;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

ClientOptions Stall(std::chrono::milliseconds timeout) {
  ClientOptions o;
  o.name = "stall-test";
  o.stall_timeout = timeout;
  return o;
}

void SendMessage(asio::ip::tcp::socket& s, const wire::Envelope& env) {
  std::string payload;
  env.SerializeToString(&payload);
  asio::write(s, asio::buffer(EncodeFrame(payload)));
}

TEST(ClientStall, ASilentServerEndsTheWaitForAnObservationWithATimeoutNamingIt) {
  Peer peer([](asio::ip::tcp::socket&) {});  // accepts, then says nothing
  Client c(Stall(300ms));
  c.ConnectRaw("127.0.0.1", peer.port());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    c.NextObservation();
    ADD_FAILURE() << "NextObservation returned from a silent server";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kTimeout) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(peer.port())), std::string::npos) << what;
    EXPECT_NE(what.find("300 ms"), std::string::npos) << what;
  }
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 300ms);
  EXPECT_LT(waited, 60s);
}

TEST(ClientStall, AServerThatKeepsTalkingKeepsTheWaitAlive) {
  // 60 messages 50 ms apart (3 s in all, twice the stall timeout), then the room closes.
  constexpr int kMessages = 60;
  Peer peer([](asio::ip::tcp::socket& s) {
    for (int i = 0; i < kMessages; ++i) {
      wire::Envelope end;
      end.mutable_episode_end()->set_episode(i);
      SendMessage(s, end);
      std::this_thread::sleep_for(50ms);
    }
    wire::Envelope closed;
    closed.mutable_room_closed()->set_room("r");
    closed.mutable_room_closed()->set_reason("done");
    SendMessage(s, closed);
  });
  Client c(Stall(1500ms));
  int ends = 0;
  c.on_episode_end = [&](const wire::EpisodeEnd&) { ++ends; };
  c.ConnectRaw("127.0.0.1", peer.port());
  EXPECT_FALSE(c.NextObservation().has_value());
  EXPECT_EQ(ends, kMessages);
  EXPECT_NE(c.end_reason().find("room r closed"), std::string::npos) << c.end_reason();
}

TEST(ClientStall, ASendTheServerTakesNothingOfEndsWithATimeout) {
  Peer peer([](asio::ip::tcp::socket&) {});  // accepts, never reads
  Client c(Stall(300ms));
  c.ConnectRaw("127.0.0.1", peer.port());
  try {
    // Far more than the socket buffers on both sides hold.
    c.SendPolicyUpdate("skylane.dqn.v1", 1, std::string(16u << 20, 'w'));
    ADD_FAILURE() << "a 16 MiB send to a server that reads nothing returned";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kTimeout) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(peer.port())), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace skylane::client
