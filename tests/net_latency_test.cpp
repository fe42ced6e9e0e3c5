// The latency paths of the network: batched writes (client and server), the lazily re-armed
// step timer, and busy polling on both sides.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <boost/asio.hpp>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "net_test_support.h"
#include "proto/frame_codec.h"
#include "server/event_loop.h"
#include "server/server.h"
#include "skylane.pb.h"

namespace skylane {
namespace {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;
using client::Client;
using nettest::Options;

std::string Frame(const wire::Envelope& env) {
  std::string payload;
  env.SerializeToString(&payload);
  return EncodeFrame(payload);
}

wire::Envelope ObservationFor(int drone) {
  wire::Envelope env;
  auto* o = env.mutable_observation();
  o->set_room("r");
  o->set_episode(3);
  o->set_step(7);
  o->set_drone(drone);
  for (int i = 0; i < 2; ++i) {
    auto* d = o->add_drones();
    d->set_kind(wire::AT_NODE);
    d->set_node(i);
    d->set_next(-1);
    d->set_status(wire::STATUS_ACTIVE);
  }
  return env;
}

// A fake server: one accepted socket the test reads and writes by hand.
struct FakeServer {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor{io, {asio::ip::make_address("127.0.0.1"), 0}};
  asio::ip::tcp::socket peer{io};
  uint16_t port() const { return acceptor.local_endpoint().port(); }
  // Bytes readable right now (non-blocking).
  std::string Available() {
    std::string out;
    char buf[4096];
    while (true) {
      const ssize_t n = ::recv(peer.native_handle(), buf, sizeof buf, MSG_DONTWAIT);
      if (n <= 0) break;
      out.append(buf, static_cast<size_t>(n));
    }
    return out;
  }
  // Blocks until `frames` whole frames arrived (or 5 s passed); returns them decoded.
  std::vector<wire::Envelope> ReadFrames(int frames) {
    FrameDecoder decoder;
    std::vector<wire::Envelope> out;
    const auto deadline = Clock::now() + std::chrono::seconds(5);
    std::string payload;
    while (static_cast<int>(out.size()) < frames && Clock::now() < deadline) {
      const std::string bytes = Available();
      decoder.Feed(bytes.data(), bytes.size());
      while (decoder.Next(payload) == FrameDecoder::Status::kFrame) {
        wire::Envelope env;
        EXPECT_TRUE(env.ParseFromString(payload));
        out.push_back(env);
      }
      if (bytes.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return out;
  }
};

TEST(ClientBatching, ActionsOfOneStepLeaveTogether) {
  FakeServer fake;
  Client c(Options("batcher"));
  std::thread accept([&] { fake.acceptor.accept(fake.peer); });
  c.ConnectRaw("127.0.0.1", fake.port());
  accept.join();
  // Both drones' observations of one step arrive in one write.
  asio::write(fake.peer, asio::buffer(Frame(ObservationFor(0)) + Frame(ObservationFor(1))));

  auto first = c.NextObservation();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->drone, 0);
  c.Act(*first, 4);
  // Held: drone 1's observation is already here, so its action will follow.
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  EXPECT_TRUE(fake.Available().empty()) << "the first action left alone";

  auto second = c.NextObservation();
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->drone, 1);
  c.Act(*second, 5);
  const auto got = fake.ReadFrames(2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].action().drone(), 0);
  EXPECT_EQ(got[0].action().target(), 4);
  EXPECT_EQ(got[1].action().drone(), 1);
  EXPECT_EQ(got[1].action().target(), 5);
  EXPECT_EQ(got[1].action().episode(), 3u);
  EXPECT_EQ(got[1].action().step(), 7);
}

TEST(ClientBatching, ALoneActionLeavesAtOnceAndCloseFlushesHeldOnes) {
  FakeServer fake;
  Client c(Options("single"));
  std::thread accept([&] { fake.acceptor.accept(fake.peer); });
  c.ConnectRaw("127.0.0.1", fake.port());
  accept.join();
  asio::write(fake.peer, asio::buffer(Frame(ObservationFor(1))));
  auto obs = c.NextObservation();
  ASSERT_TRUE(obs.has_value());
  c.Act(*obs, 2);  // nothing else pending: sent now
  ASSERT_EQ(fake.ReadFrames(1).size(), 1u);

  asio::write(fake.peer, asio::buffer(Frame(ObservationFor(0)) + Frame(ObservationFor(1))));
  obs = c.NextObservation();
  ASSERT_TRUE(obs.has_value());
  c.Act(*obs, 3);  // held
  c.Close();       // ... and flushed by Close
  const auto got = fake.ReadFrames(1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].action().target(), 3);
}

TEST(ServerBatching, AStepsMessagesKeepTheirOrder) {
  // The server queues a step's StepResult and the next Observations and writes them in one go
  // once the handler returns; the order on the wire must stay result first, then observations.
  nettest::TestServer server(nettest::Config({nettest::Room("r", 2)}));
  client::ClientOptions o = Options("reader");
  o.observations = wire::OBSERVE_PER_DRONE;  // reads the per-drone messages raw
  Client c(o);
  c.Connect("127.0.0.1", server.port());
  c.Join("r");
  c.Claim(2);
  for (int step = 0; step < 5; ++step) {
    std::vector<client::DroneObservation> obs;
    for (int i = 0; i < 2; ++i) {
      auto o = c.NextObservation();
      ASSERT_TRUE(o.has_value());
      EXPECT_EQ(o->step, step);
      obs.push_back(*o);
    }
    for (const auto& o : obs) c.Act(o, o.view().me().pos.node);  // both wait
    // Raw frames now: the result of this step, then one observation per drone.
    auto result = c.Receive(std::chrono::milliseconds(5000));
    ASSERT_TRUE(result.has_value());
    ASSERT_TRUE(result->has_step_result()) << result->DebugString();
    EXPECT_EQ(result->step_result().step(), step + 1);
    std::vector<int> drones;
    for (int i = 0; i < 2; ++i) {
      auto o = c.Receive(std::chrono::milliseconds(5000));
      ASSERT_TRUE(o.has_value());
      ASSERT_TRUE(o->has_observation()) << o->DebugString();
      EXPECT_EQ(o->observation().step(), step + 1);
      drones.push_back(o->observation().drone());
    }
    EXPECT_NE(drones[0], drones[1]);
    // Answer them by hand (both wait), then expect the next result first again.
    for (int d : drones) {
      wire::Envelope a;
      a.mutable_action()->set_episode(result->step_result().episode());
      a.mutable_action()->set_step(step + 1);
      a.mutable_action()->set_drone(d);
      a.mutable_action()->set_target(result->step_result().drones(d).node());  // wait
      c.Send(a);
    }
    auto next = c.Receive(std::chrono::milliseconds(5000));
    ASSERT_TRUE(next.has_value());
    ASSERT_TRUE(next->has_step_result()) << next->DebugString();
    EXPECT_EQ(next->step_result().step(), step + 2);
    ++step;  // two steps per iteration
  }
  c.Goodbye();
}

TEST(StepTimer, AStallAfterFastStepsTimesOutAfterTheFullTimeout) {
  // The timer is armed once and re-armed lazily; a stall at a later step must still get the
  // whole timeout, counted from that step's start.
  constexpr int kTimeoutMs = 200;
  nettest::TestServer server(nettest::Config({nettest::Room("r", 2, kTimeoutMs, 60)}));
  Client c(Options("staller"));
  c.Connect("127.0.0.1", server.port());
  const auto room = c.Join("r");
  c.Claim(2);
  int timeouts = 0;
  c.on_step_result = [&](const wire::StepResult& r) {
    for (const auto& e : r.events()) timeouts += e.type() == wire::EVENT_TIMEOUT;
  };
  SearchPolicy policy(std::make_shared<ShortestPaths>(room.graph));
  // 3 answered steps of ~60 ms each: the deadline armed at step 0 passes during step 2, which
  // must not time out; then step 3 stalls (drone 1 never acts) and must get the full timeout.
  int step = -1;
  Clock::time_point stall_start;
  while (true) {
    auto obs = c.NextObservation();
    ASSERT_TRUE(obs.has_value());
    if (obs->step >= 3) {
      // Stall: act for one drone only.
      if (step != obs->step) stall_start = Clock::now();
      step = obs->step;
      if (obs->drone == 0) c.Act(*obs, policy.Act(obs->view()));
      break;
    }
    if (obs->drone == 0) std::this_thread::sleep_for(std::chrono::milliseconds(60));
    c.Act(*obs, policy.Act(obs->view()));
  }
  // Wait for the result of the stalled step.
  const int before = timeouts;
  EXPECT_EQ(before, 0) << "a step that was answered in time timed out (stale deadline)";
  while (timeouts == before) {
    auto env = c.Receive(std::chrono::milliseconds(3000));
    ASSERT_TRUE(env.has_value()) << "the stalled step never timed out";
    if (env->has_step_result()) {
      for (const auto& e : env->step_result().events()) timeouts += e.type() == wire::EVENT_TIMEOUT;
      EXPECT_EQ(env->step_result().step(), step + 1);
    }
  }
  const double waited_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - stall_start).count();
  EXPECT_GE(waited_ms, kTimeoutMs - 5) << "timed out early: a stale deadline fired";
  EXPECT_LT(waited_ms, 20.0 * kTimeoutMs);
}

TEST(EventLoop, BusyPollingRunsHandlersAndTimersAndReturnsWhenIdle) {
  asio::io_context io;
  int posted = 0;
  bool fired = false;
  asio::steady_timer timer(io, std::chrono::milliseconds(20));
  timer.async_wait([&](const boost::system::error_code& ec) { fired = !ec; });
  for (int i = 0; i < 5; ++i) asio::post(io, [&] { ++posted; });
  const auto t0 = Clock::now();
  server::RunEventLoop(io, std::chrono::microseconds(200));
  EXPECT_EQ(posted, 5);
  EXPECT_TRUE(fired);
  EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(19));
}

TEST(EventLoop, BusyPollingServerAndClientFlyEpisodes) {
  auto config = nettest::Config({nettest::Room("r", 3)});
  config.busy_poll_us = 50;
  nettest::TestServer server(config);
  auto o = Options("busy");
  o.busy_poll = std::chrono::microseconds(50);
  Client c(o);
  c.Connect("127.0.0.1", server.port());
  const auto room = c.Join("r");
  c.Claim(3);
  EXPECT_EQ(nettest::Fly(c, room, 5), 5);
  c.Goodbye();
}

}  // namespace
}  // namespace skylane
