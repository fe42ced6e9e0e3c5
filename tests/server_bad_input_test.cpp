// Bad input to skylane-server: each case gets a clear error on the wire and in the log, and a
// well-behaved client in the same room still completes its episodes afterwards.
#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <thread>

#include "client/client.h"
#include "common/core/rng.h"
#include "net_test_support.h"
#include "proto/frame_codec.h"
#include "proto/wire.h"
#include "server/server.h"

namespace skylane {
namespace {

using client::Client;
using client::ClientError;
using nettest::AwaitError;
using nettest::ClosedByServer;
using nettest::GoodClientFlies;
using nettest::Options;

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    log_ = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(512);
    spdlog::default_logger()->sinks().push_back(log_);
    spdlog::set_level(spdlog::level::info);
  }
  void TearDown() override {
    server_.reset();  // joins the server thread before the sink goes away
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), log_), sinks.end());
  }
  void Start(std::vector<server::RoomSpec> rooms = {nettest::Room("r", 2)}) {
    server_ = std::make_unique<nettest::TestServer>(nettest::Config(std::move(rooms)));
  }
  uint16_t port() const { return server_->port(); }
  bool LogContains(const std::string& text) const {
    for (const auto& line : log_->last_formatted()) {
      if (line.find(text) != std::string::npos) return true;
    }
    return false;
  }
  // After the bad input: the room still works for a good client flying every drone.
  void ExpectRoomStillWorks(int drones = 2, int episodes = 3) {
    EXPECT_EQ(GoodClientFlies(port(), "r", drones, episodes), episodes);
  }
  Client Raw() {
    Client c(Options("bad"));
    c.ConnectRaw("127.0.0.1", port());
    return c;
  }

  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> log_;
  std::unique_ptr<nettest::TestServer> server_;
};

wire::Envelope HelloEnvelope(uint32_t major) {
  wire::Envelope env;
  env.mutable_hello()->set_protocol_major(major);
  env.mutable_hello()->set_client_name("bad");
  return env;
}

TEST_F(BadInput, RandomGarbageBytes) {
  Start();
  Client bad = Raw();
  Rng rng(42);
  std::string garbage(256, '\0');
  for (auto& c : garbage) c = static_cast<char>(rng.Uniform(256));
  garbage[0] = static_cast<char>(0xA7);  // a huge announced length
  bad.SendRaw(garbage);
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::FRAME_TOO_LARGE);
  EXPECT_TRUE(error->fatal());
  EXPECT_NE(error->message().find("exceeds the limit"), std::string::npos) << error->message();
  EXPECT_TRUE(ClosedByServer(bad));
  EXPECT_TRUE(LogContains("FRAME_TOO_LARGE"));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, GarbageThatFitsTheLimitIsAMalformedFrame) {
  Start();
  Client bad = Raw();
  Rng rng(7);
  std::string payload(40, '\0');
  for (auto& c : payload) c = static_cast<char>(rng.Uniform(256));
  payload[0] = static_cast<char>(0xFF);  // field 31, wire type 7: never a valid Envelope
  bad.SendRaw(EncodeFrame(payload));
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::MALFORMED_FRAME);
  EXPECT_TRUE(ClosedByServer(bad));  // before the handshake: fatal
  EXPECT_TRUE(LogContains("MALFORMED_FRAME"));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, LengthPrefixAboveTheLimit) {
  Start();
  Client bad = Raw();
  bad.SendRaw(std::string("\x7f\xff\xff\xff", 4));
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::FRAME_TOO_LARGE);
  EXPECT_NE(error->message().find("2147483647"), std::string::npos) << error->message();
  EXPECT_TRUE(ClosedByServer(bad));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, FrameCutOffMidway) {
  Start();
  Client bad = Raw();
  std::string hello;
  HelloEnvelope(wire::kProtocolMajor).SerializeToString(&hello);
  const std::string frame = EncodeFrame(hello);
  bad.SendRaw(frame.substr(0, frame.size() - 3));
  bad.ShutdownSend();
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::MALFORMED_FRAME);
  EXPECT_NE(error->message().find("incomplete frame"), std::string::npos) << error->message();
  EXPECT_TRUE(LogContains("incomplete frame"));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, InvalidMessageAfterHandshakeIsNotFatal) {
  Start();
  Client bad(Options("bad"));
  bad.Connect("127.0.0.1", port());
  bad.SendRaw(EncodeFrame(std::string("\xff\xff\xff\xff", 4)));
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::MALFORMED_FRAME);
  EXPECT_FALSE(error->fatal());
  // An empty Envelope (no message set) is refused the same way.
  bad.SendRaw(EncodeFrame(""));
  const auto empty = AwaitError(bad);
  ASSERT_TRUE(empty.has_value());
  EXPECT_EQ(empty->code(), wire::MALFORMED_FRAME);
  EXPECT_NE(empty->message().find("no message set"), std::string::npos);
  // The connection still works.
  EXPECT_EQ(bad.ListRooms().size(), 1u);
  ExpectRoomStillWorks();
}

TEST_F(BadInput, WrongProtocolVersion) {
  Start();
  Client bad = Raw();
  bad.Send(HelloEnvelope(wire::kProtocolMajor + 98));
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::VERSION_MISMATCH);
  EXPECT_TRUE(error->fatal());
  EXPECT_NE(error->message().find("protocol major 99"), std::string::npos) << error->message();
  EXPECT_TRUE(ClosedByServer(bad));
  EXPECT_TRUE(LogContains("VERSION_MISMATCH"));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, NoHandshakeBeforeOtherMessages) {
  Start();
  Client bad = Raw();
  wire::Envelope join;
  join.mutable_join_room()->set_room("r");
  bad.Send(join);
  const auto error = AwaitError(bad);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::HANDSHAKE_REQUIRED);
  EXPECT_NE(error->message().find("join_room"), std::string::npos) << error->message();
  EXPECT_TRUE(ClosedByServer(bad));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, UnknownRoom) {
  Start();
  Client bad(Options("bad"));
  bad.Connect("127.0.0.1", port());
  try {
    bad.Join("no-such-room");
    FAIL() << "joining an unknown room succeeded";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.kind(), client::ErrorKind::kServer);
    EXPECT_EQ(e.code(), wire::UNKNOWN_ROOM);
    EXPECT_NE(std::string(e.what()).find("no-such-room"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("open rooms: r"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(LogContains("UNKNOWN_ROOM"));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, ClaimingATakenDrone) {
  Start();
  Client a(Options("a"));
  a.Connect("127.0.0.1", port());
  const auto room_a = a.Join("r");
  ASSERT_EQ(a.ClaimIds({0}), std::vector<DroneId>{0});
  Client b(Options("b"));
  b.Connect("127.0.0.1", port());
  const auto room_b = b.Join("r");
  try {
    b.ClaimIds({0});
    FAIL() << "claimed a taken drone";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::DRONE_TAKEN);
    EXPECT_NE(std::string(e.what()).find("controlled by"), std::string::npos) << e.what();
  }
  try {
    b.Claim(2);  // only one is free
    FAIL() << "claimed more drones than are free";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::DRONE_TAKEN);
  }
  try {
    b.ClaimIds({5});
    FAIL() << "claimed a drone out of range";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::DRONE_OUT_OF_RANGE);
  }
  ASSERT_EQ(b.ClaimIds({1}), std::vector<DroneId>{1});
  int done_a = 0;
  std::thread ta([&] { done_a = nettest::Fly(a, room_a, 3); });
  const int done_b = nettest::Fly(b, room_b, 3);
  ta.join();
  EXPECT_EQ(done_a, 3);
  EXPECT_EQ(done_b, 3);
}

// The first observation of a client flying both drones of room r.
struct Flying {
  Client client{Options("flyer")};
  client::RoomHandle room;
  std::optional<client::DroneObservation> obs;
  explicit Flying(uint16_t port) {
    client.Connect("127.0.0.1", port);
    room = client.Join("r");
    client.Claim(2);
    obs = client.NextObservation();
  }
};

TEST_F(BadInput, ActionForADroneYouDoNotControl) {
  Start();
  Client a(Options("a"));
  a.Connect("127.0.0.1", port());
  const auto room = a.Join("r");
  a.ClaimIds({0});
  Client b(Options("b"));
  b.Connect("127.0.0.1", port());
  b.Join("r");
  b.ClaimIds({1});
  auto obs_b = b.NextObservation();
  ASSERT_TRUE(obs_b.has_value());
  client::DroneObservation forged = *obs_b;
  forged.drone = 0;
  b.Act(forged, forged.drones[0].pos.node);
  const auto error = AwaitError(b);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::NOT_YOUR_DRONE);
  EXPECT_TRUE(LogContains("NOT_YOUR_DRONE"));
  b.Goodbye();  // drone 1 now waits (uncontrolled); a keeps flying drone 0
  EXPECT_EQ(nettest::Fly(a, room, 3), 3);
}

TEST_F(BadInput, ActionForAPastOrFutureStep) {
  Start();
  Flying f(port());
  ASSERT_TRUE(f.obs.has_value());
  for (int step : {f.obs->step + 1, f.obs->step + 7, f.obs->step - 1}) {
    auto wrong = *f.obs;
    wrong.step = step;
    f.client.Act(wrong, wrong.drones[wrong.drone].pos.node);
    const auto error = AwaitError(f.client);
    ASSERT_TRUE(error.has_value());
    EXPECT_EQ(error->code(), wire::STALE_ACTION);
    EXPECT_NE(error->message().find("ignored"), std::string::npos) << error->message();
  }
  auto wrong_episode = *f.obs;
  wrong_episode.episode += 3;
  f.client.Act(wrong_episode, 0);
  const auto error = AwaitError(f.client);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::STALE_ACTION);
  // The step did not advance; the real action is still accepted. Duplicates are refused.
  f.client.Act(*f.obs, f.obs->drones[f.obs->drone].pos.node);
  f.client.Act(*f.obs, f.obs->drones[f.obs->drone].pos.node);
  const auto dup = AwaitError(f.client);
  ASSERT_TRUE(dup.has_value());
  EXPECT_EQ(dup->code(), wire::DUPLICATE_ACTION);
  EXPECT_EQ(nettest::Fly(f.client, f.room, 3), 3);
}

TEST_F(BadInput, OutOfRangeNodeWaitsAndIsReported) {
  Start();
  Flying f(port());
  ASSERT_TRUE(f.obs.has_value());
  const DroneId d = f.obs->drone;
  const NodeId before = f.obs->drones[d].pos.node;
  std::optional<wire::StepResult> result;
  f.client.on_step_result = [&](const wire::StepResult& r) { result = r; };
  f.client.Act(*f.obs, 9999);
  // The other drone acts normally.
  auto other = f.client.NextObservation();
  ASSERT_TRUE(other.has_value());
  ASSERT_NE(other->drone, d);
  f.client.Act(*other, other->drones[other->drone].pos.node);
  auto next = f.client.NextObservation();
  ASSERT_TRUE(next.has_value());
  ASSERT_TRUE(result.has_value());
  bool invalid_event = false;
  for (const auto& e : result->events()) {
    if (e.type() == wire::EVENT_INVALID_ACTION && e.drone() == d && e.node() == 9999) {
      invalid_event = true;
    }
  }
  EXPECT_TRUE(invalid_event);
  EXPECT_EQ(result->drones(d).node(), before);  // it waited
  EXPECT_EQ(result->drones(d).kind(), wire::AT_NODE);
  bool error_seen = false;
  for (const auto& e : f.client.errors()) error_seen |= e.code() == wire::INVALID_NODE;
  EXPECT_TRUE(error_seen);
  EXPECT_TRUE(LogContains("out-of-range node 9999"));
  f.client.on_step_result = nullptr;
  // Finish: answer the pending observation, then fly.
  SearchPolicy policy(std::make_shared<ShortestPaths>(f.room.graph));
  f.client.Act(*next, policy.Act(next->view()));
  EXPECT_EQ(nettest::Fly(f.client, f.room, 3), 3);
}

TEST_F(BadInput, StallingClientTimesOutAndItsDroneWaits) {
  Start({nettest::Room("r", 2, /*timeout_ms=*/40, /*max_steps=*/15)});
  Client staller(Options("staller"));
  staller.Connect("127.0.0.1", port());
  staller.Join("r");
  staller.ClaimIds({0});
  Client good(Options("good"));
  good.Connect("127.0.0.1", port());
  const auto room = good.Join("r");
  good.ClaimIds({1});
  int timeouts = 0;
  good.on_step_result = [&](const wire::StepResult& r) {
    for (const auto& e : r.events()) timeouts += e.type() == wire::EVENT_TIMEOUT && e.drone() == 0;
  };
  EXPECT_EQ(nettest::Fly(good, room, 2), 2);
  EXPECT_GT(timeouts, 0);
  const auto warning = AwaitError(staller);  // the staller is told
  ASSERT_TRUE(warning.has_value());
  EXPECT_EQ(warning->code(), wire::STEP_TIMEOUT);
  EXPECT_FALSE(warning->fatal());
  EXPECT_TRUE(LogContains("timed out"));
}

TEST_F(BadInput, ClientVanishesMidEpisode) {
  Start();
  auto vanisher = std::make_unique<Client>(Options("vanisher"));
  vanisher->Connect("127.0.0.1", port());
  const auto room_v = vanisher->Join("r");
  vanisher->ClaimIds({0});
  Client good(Options("good"));
  good.Connect("127.0.0.1", port());
  const auto room = good.Join("r");
  good.ClaimIds({1});
  // The vanisher acts twice, then its socket closes without a goodbye.
  SearchPolicy policy(std::make_shared<ShortestPaths>(room_v.graph));
  std::thread t([&] {
    for (int i = 0; i < 2; ++i) {
      auto obs = vanisher->NextObservation();
      if (!obs) return;
      vanisher->Act(*obs, policy.Act(obs->view()));
    }
    vanisher->Close();
  });
  int uncontrolled = 0;
  good.on_step_result = [&](const wire::StepResult& r) {
    for (const auto& e : r.events()) {
      uncontrolled += e.type() == wire::EVENT_UNCONTROLLED && e.drone() == 0;
    }
  };
  EXPECT_EQ(nettest::Fly(good, room, 3), 3);
  t.join();
  EXPECT_GT(uncontrolled, 0);
  EXPECT_TRUE(LogContains("released 1 drone(s)"));
  // The freed drone can be claimed again.
  Client again(Options("again"));
  again.Connect("127.0.0.1", port());
  again.Join("r");
  EXPECT_EQ(again.ClaimIds({0}), std::vector<DroneId>{0});
}

TEST_F(BadInput, MessagesOutsideARoomAndObserverClaims) {
  Start();
  Client c(Options("lost"));
  c.Connect("127.0.0.1", port());
  c.Send([] {
    wire::Envelope env;
    env.mutable_action()->set_drone(0);
    return env;
  }());
  const auto error = AwaitError(c);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::NOT_IN_ROOM);
  Client watcher(Options("watcher", wire::ROLE_OBSERVER));
  watcher.Connect("127.0.0.1", port());
  watcher.Join("r");
  try {
    watcher.Claim(1);
    FAIL() << "an observer claimed a drone";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::UNEXPECTED_MESSAGE);
  }
  ExpectRoomStillWorks();
}

TEST_F(BadInput, BadRoomConfigsAreRefused) {
  Start();
  Client c(Options("creator"));
  c.Connect("127.0.0.1", port());
  wire::RoomConfig config;
  config.set_name("r");
  try {
    c.Create(config);
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::ROOM_EXISTS);
  }
  config.set_name("new");
  config.set_map("atlantis");
  try {
    c.Create(config);
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::BAD_ROOM_CONFIG);
    EXPECT_NE(std::string(e.what()).find("atlantis"), std::string::npos);
  }
  config.set_map("near-grid9");
  config.set_num_drones(10);  // 9 nodes
  try {
    c.Create(config);
    FAIL();
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::BAD_ROOM_CONFIG);
  }
  ExpectRoomStillWorks();
}

TEST_F(BadInput, SilentClientHitsTheHandshakeTimeout) {
  auto config = nettest::Config({nettest::Room("r", 2)});
  config.handshake_timeout_ms = 100;
  server_ = std::make_unique<nettest::TestServer>(config);
  Client silent = Raw();
  const auto error = AwaitError(silent);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code(), wire::HANDSHAKE_TIMEOUT);
  EXPECT_TRUE(error->fatal());
  EXPECT_TRUE(ClosedByServer(silent));
  ExpectRoomStillWorks();
}

TEST_F(BadInput, ConnectionLimit) {
  auto config = nettest::Config({nettest::Room("r", 2)});
  config.max_connections = 1;
  server_ = std::make_unique<nettest::TestServer>(config);
  Client first(Options("first"));
  first.Connect("127.0.0.1", port());
  Client second(Options("second"));
  try {
    second.Connect("127.0.0.1", port());
    FAIL() << "the connection limit was not enforced";
  } catch (const ClientError& e) {
    EXPECT_EQ(e.code(), wire::TOO_MANY_CONNECTIONS);
  }
  first.Goodbye();
}

}  // namespace
}  // namespace skylane
