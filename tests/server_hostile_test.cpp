// Hostile clients: idle and slow-frame connections, input-buffer hogs, room hoarders, stalled
// drone processes, non-learners and oversized policy updates, clients that do not read. Each is
// stopped within its (small, test-sized) limit while a well-behaved client keeps flying.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

#include "client/client.h"
#include "net_test_support.h"
#include "proto/frame_codec.h"
#include "server/server.h"

namespace skylane {
namespace {

using client::Client;
using client::ClientError;
using nettest::AwaitError;
using nettest::ClosedByServer;
using nettest::Options;
using Ms = std::chrono::milliseconds;

server::ServerConfig SmallLimits() {
  auto config = nettest::Config({nettest::Room("r", 1, /*timeout_ms=*/3000, /*max_steps=*/40)});
  config.idle_timeout_ms = 300;
  config.frame_timeout_ms = 300;
  config.min_frame_bytes_per_s = 100u << 20;
  config.room_idle_close_ms = 300;
  config.max_rooms_per_client = 1;
  return config;
}

// A good client flies room "r" on a thread for `episodes` episodes.
class GoodFlyer {
 public:
  GoodFlyer(uint16_t port, int episodes)
      : thread_(
            [this, port, episodes] { done_ = nettest::GoodClientFlies(port, "r", 1, episodes); }) {}
  int Join() {
    thread_.join();
    return done_;
  }

 private:
  std::atomic<int> done_{-1};
  std::thread thread_;
};

std::chrono::steady_clock::duration Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::steady_clock::now() - t;
}

TEST(Hostile, IdleClientIsClosedWhileAFlyingClientIsNot) {
  nettest::TestServer server(SmallLimits());
  GoodFlyer good(server.port(), 30);  // flies for longer than the idle timeout
  Client idle(Options("idle"));
  idle.Connect("127.0.0.1", server.port());
  const auto start = std::chrono::steady_clock::now();
  // Bounds far from the 300 ms timeout: the order and the code are the point, and a loaded
  // machine may delay the sweep.
  const auto error = AwaitError(idle, Ms(15000));
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::IDLE_TIMEOUT);
  EXPECT_TRUE(error->fatal());
  EXPECT_GE(Since(start), Ms(250));
  EXPECT_LT(Since(start), Ms(10000));
  EXPECT_TRUE(ClosedByServer(idle));
  EXPECT_EQ(good.Join(), 30);
}

TEST(Hostile, StalledFrameIsClosedAfterTheFrameDeadline) {
  auto config = SmallLimits();
  config.idle_timeout_ms = 5000;  // well after the frame deadline (they were once 10 ms apart)
  nettest::TestServer server(config);
  Client slow(Options("slow"));
  slow.Connect("127.0.0.1", server.port());
  // Announce 1 MiB, send 10 bytes, stall. (Sends nothing else: the idle timeout would also
  // close it, but the frame deadline comes first with a distinct code.)
  std::string header;
  AppendFrame(header, std::string(1u << 20, 'x'));
  const auto start = std::chrono::steady_clock::now();
  slow.SendRaw(std::string_view(header).substr(0, kFrameHeaderSize + 10));
  const auto error = AwaitError(slow, Ms(15000));
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::FRAME_TIMEOUT);  // before the idle timeout's code
  EXPECT_TRUE(error->fatal());
  EXPECT_LT(Since(start), Ms(10000));
  EXPECT_EQ(nettest::GoodClientFlies(server.port(), "r", 1, 2), 2);
}

TEST(Hostile, PartialFramesShareOneBufferBudget) {
  auto config = SmallLimits();
  config.max_buffered_bytes = 256 * 1024;
  config.frame_timeout_ms = 30000;
  config.idle_timeout_ms = 30000;
  nettest::TestServer server(config);
  std::string frame;
  AppendFrame(frame, std::string(1u << 20, 'x'));
  // Two clients each park 200 KB of a 1 MiB frame: the second exceeds the shared budget.
  Client a(Options("a")), b(Options("b"));
  a.Connect("127.0.0.1", server.port());
  b.Connect("127.0.0.1", server.port());
  a.SendRaw(std::string_view(frame).substr(0, 200 * 1024));
  std::this_thread::sleep_for(Ms(100));
  b.SendRaw(std::string_view(frame).substr(0, 200 * 1024));
  // The pause lets the server read a's bytes first, so b is the one over the budget; on a loaded
  // machine it may read them in the other order, and then a is told (either is right).
  // Ask both in turn (up to 15 s, well inside the 30 s frame and idle deadlines): exactly one is
  // told.
  std::optional<wire::Error> error;
  int told = 0;
  const auto start = std::chrono::steady_clock::now();
  while (!error.has_value() && Since(start) < Ms(15000)) {
    for (Client* c : {&b, &a}) {
      if (!error.has_value()) {
        error = AwaitError(*c, Ms(200));
        told += error.has_value();
      }
    }
  }
  for (Client* c : {&b, &a}) {  // the other one must not be told as well
    if (auto other = AwaitError(*c, Ms(200))) told += other->code() == wire::FRAME_TOO_LARGE;
  }
  EXPECT_EQ(told, 1);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::FRAME_TOO_LARGE);
  EXPECT_NE(std::string(error->message()).find("budget"), std::string::npos);
  EXPECT_EQ(nettest::GoodClientFlies(server.port(), "r", 1, 2), 2);
}

TEST(Hostile, RoomHoarderHitsItsQuotaAndItsRoomsCloseWhenItLeaves) {
  auto config = SmallLimits();
  config.idle_timeout_ms = 10000;  // this test waits in the lobby
  nettest::TestServer server(config);
  Client hoarder(Options("hoarder"));
  hoarder.Connect("127.0.0.1", server.port());
  wire::RoomConfig rc;
  rc.set_name("mine1");
  rc.set_num_drones(1);
  hoarder.Create(rc);
  rc.set_name("mine2");
  hoarder.Send([] {
    wire::Envelope env;
    env.mutable_leave_room();
    return env;
  }());
  // Out of its room but still owning it (until it closes): the quota of 1 holds.
  try {
    // Create waits for RoomJoined; the error arrives instead.
    hoarder.Create(rc);
    ADD_FAILURE() << "a second room was created";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::TOO_MANY_ROOMS) << e.what();
  }
  Client watcher(Options("watcher"));
  watcher.Connect("127.0.0.1", server.port());
  auto has = [&](const std::string& name) {
    for (const auto& info : watcher.ListRooms()) {
      if (info.config().name() == name) return true;
    }
    return false;
  };
  // The empty room closes after room_idle_close_ms (300 ms) and is removed.
  const auto start = std::chrono::steady_clock::now();
  while (has("mine1") && Since(start) < Ms(10000)) std::this_thread::sleep_for(Ms(50));
  EXPECT_FALSE(has("mine1"));
  // Now the hoarder may create one again; when it disconnects, the room goes at once.
  rc.set_name("mine3");
  hoarder.Create(rc);
  EXPECT_TRUE(has("mine3"));
  hoarder.Goodbye();
  const auto gone = std::chrono::steady_clock::now();
  while (has("mine3") && Since(gone) < Ms(10000)) std::this_thread::sleep_for(Ms(20));
  EXPECT_FALSE(has("mine3"));
  watcher.Goodbye();
}

TEST(Hostile, StoppedDroneProcessIsEvictedAndItsDroneTakenOver) {
  // 200 ms per step: a good client on a loaded machine must not miss 3 in a row itself.
  auto config = nettest::Config({nettest::Room("r", 2, /*timeout_ms=*/200, /*max_steps=*/60)});
  config.evict_after_timeouts = 3;
  nettest::TestServer server(config);
  Client staller(Options("stopped"));  // claims drone 0 and never acts (like SIGSTOP)
  staller.Connect("127.0.0.1", server.port());
  staller.Join("r");
  staller.ClaimIds({0});
  Client good(Options("good"));
  good.Connect("127.0.0.1", server.port());
  const auto room = good.Join("r");
  good.ClaimIds({1});
  std::atomic<int> flown{-1};
  std::thread fly([&] { flown = nettest::Fly(good, room, 2); });
  bool evicted = false;
  const auto start = std::chrono::steady_clock::now();
  while (!evicted && Since(start) < Ms(30000)) {
    const auto error = AwaitError(staller, Ms(1000));
    if (error && error->code() == wire::EVICTED) evicted = true;
  }
  EXPECT_TRUE(evicted);
  // Another process takes the drone over and flies it.
  Client taker(Options("taker"));
  taker.Connect("127.0.0.1", server.port());
  const auto room_t = taker.Join("r");
  EXPECT_EQ(taker.ClaimIds({0}), std::vector<DroneId>{0});
  const int taken = nettest::Fly(taker, room_t, 1);
  fly.join();
  EXPECT_EQ(taken, 1);
  EXPECT_EQ(flown, 2);
}

TEST(Hostile, OnlyLearnersRelayPolicyUpdatesAndOnlyWithinTheSizeLimit) {
  auto config = nettest::Config({nettest::Room("r", 1)});
  config.max_policy_bytes = 1024;
  nettest::TestServer server(config);
  Client drone(Options("drone"));
  drone.Connect("127.0.0.1", server.port());
  const auto room = drone.Join("r");
  drone.Claim(1);
  int updates = 0;
  drone.on_policy_update = [&](const wire::PolicyUpdate&) { ++updates; };
  Client member(Options("member", wire::ROLE_DRONE));
  member.Connect("127.0.0.1", server.port());
  member.Join("r");
  member.SendPolicyUpdate("skylane.dqn.v1", 1, std::string(34, '\xff'));
  auto error = AwaitError(member);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::NOT_ALLOWED);
  Client learner(Options("learner", wire::ROLE_LEARNER));
  learner.Connect("127.0.0.1", server.port());
  learner.Join("r");
  learner.SendPolicyUpdate("skylane.blob.v1", 2, std::string(1025, 'w'));
  error = AwaitError(learner);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::NOT_ALLOWED);
  learner.SendPolicyUpdate("skylane.blob.v1", 3, std::string(1024, 'w'));  // at the limit: relayed
  EXPECT_EQ(nettest::Fly(drone, room, 3), 3);
  EXPECT_EQ(updates, 1);
}

TEST(Hostile, ClientThatDoesNotReadIsToldSlowConsumer) {
  auto config = nettest::Config({nettest::Room("r", 1)});
  config.drone_max_queued_bytes = 4096;
  nettest::TestServer server(config);
  Client deaf(Options("deaf"));
  deaf.Connect("127.0.0.1", server.port());
  deaf.Join("r");
  Client learner(Options("learner", wire::ROLE_LEARNER));
  learner.Connect("127.0.0.1", server.port());
  learner.Join("r");
  learner.SendPolicyUpdate("skylane.blob.v1", 1, std::string(8192, 'w'));  // > deaf's queue
  const auto error = AwaitError(deaf);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::SLOW_CONSUMER);
  EXPECT_TRUE(error->fatal());
  EXPECT_TRUE(ClosedByServer(deaf));
  EXPECT_EQ(nettest::GoodClientFlies(server.port(), "r", 1, 2), 2);
}

TEST(Hostile, ReleasingTheLastDroneAnswersAnEmptyClaimed) {
  nettest::TestServer server(nettest::Config({nettest::Room("r", 2)}));
  Client c(Options("c"));
  c.Connect("127.0.0.1", server.port());
  c.Join("r");
  c.ClaimIds({1});
  wire::Envelope env;
  env.mutable_release_drones()->add_drones(1);
  c.Send(env);
  std::optional<wire::Envelope> reply;
  const auto start = std::chrono::steady_clock::now();
  while (Since(start) < Ms(3000)) {
    reply = c.Receive(Ms(500));
    if (reply) break;
  }
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->body_case(), wire::Envelope::kClaimed);
  EXPECT_EQ(reply->claimed().drones_size(), 0);
}

TEST(Hostile, CreateRoomWithZeroDronesIsRefused) {
  nettest::TestServer server(nettest::Config({nettest::Room("r", 1)}));
  Client c(Options("c"));
  c.Connect("127.0.0.1", server.port());
  wire::RoomConfig rc;
  rc.set_name("zero");
  rc.set_map("near-grid9");
  try {
    c.Create(rc);
    FAIL() << "a room with num_drones 0 was created";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::BAD_ROOM_CONFIG);
  }
}

// A drone whose client died waits where it is; the other drones' search module sees it as an
// obstacle (DroneView.uncontrolled) and flies around it.
TEST(Hostile, OthersFlyAroundADroneWhoseClientWasKilled) {
  auto spec = nettest::Room("r", 3, /*timeout_ms=*/3000, /*max_steps=*/80);
  spec.map = "aoba18";
  nettest::TestServer server(nettest::Config({spec}));
  auto victim = std::make_unique<Client>(Options("victim"));
  victim->Connect("127.0.0.1", server.port());
  victim->Join("r");
  victim->ClaimIds({2});
  Client fleet(Options("fleet"));
  fleet.Connect("127.0.0.1", server.port());
  const auto room = fleet.Join("r");
  fleet.ClaimIds({0, 1});
  // The victim flies two steps and dies (socket closed, no goodbye).
  std::thread die([&] {
    SearchPolicy policy(std::make_shared<ShortestPaths>(room.graph));
    for (int i = 0; i < 2; ++i) {
      auto obs = victim->NextObservation();
      if (!obs) return;
      victim->Act(*obs, policy.Act(obs->view()));
    }
    victim->Close();
  });
  int collisions = 0;
  int uncontrolled_seen = 0;
  fleet.on_step_result = [&](const wire::StepResult& r) {
    collisions += r.collisions();
    for (const auto& e : r.events()) uncontrolled_seen += e.type() == wire::EVENT_UNCONTROLLED;
  };
  const int episodes = 40;
  EXPECT_EQ(nettest::Fly(fleet, room, episodes), episodes);
  die.join();
  EXPECT_GT(uncontrolled_seen, 0);
  EXPECT_EQ(collisions, 0);
  fleet.Goodbye();
}

}  // namespace
}  // namespace skylane
