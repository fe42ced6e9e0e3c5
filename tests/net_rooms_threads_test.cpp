// Rooms across cores: several rooms flown at once on a server whose event loop runs on several
// threads (each room on its own strand) give, episode for episode, the same transcript hashes as
// the same rooms on the single loop, while other clients cross between the lobby and the rooms;
// a session handed from the lobby to a room (and back) handles the frames that came in the same
// read as its JoinRoom or LeaveRoom on its new owner, in order.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "net_test_support.h"
#include "proto/messages.h"
#include "proto/wire.h"
#include "server/server.h"

namespace skylane {
namespace {

using nettest::Options;
using E = wire::Envelope;

// What one room's flier saw: the server's transcript hash and length of each finished episode.
struct RoomRun {
  std::vector<uint64_t> hashes;
  std::vector<int> steps;
  std::string error;
};

constexpr int kRooms = 4;
constexpr int kEpisodes = 8;

std::vector<server::RoomSpec> Rooms() {
  std::vector<server::RoomSpec> specs;
  for (int i = 0; i < kRooms; ++i) {
    auto spec = nettest::Room("t" + std::to_string(i), 3, /*timeout_ms=*/20000, /*max_steps=*/80);
    spec.seed = 100 + 7 * static_cast<uint64_t>(i);
    if (i % 2 == 1) spec.map = "aoba43";
    if (i == 3) spec.vanish_at_goal = true;
    specs.push_back(spec);
  }
  specs.push_back(nettest::Room("spare", 2, /*timeout_ms=*/20000));  // joined and left
  return specs;
}

// Flies all 3 drones of `room` with the search module for kEpisodes finished episodes.
RoomRun FlyRoom(uint16_t port, const std::string& room) {
  RoomRun run;
  try {
    client::Client c(Options("flier-" + room));
    c.Connect("127.0.0.1", port);
    const auto handle = c.Join(room);
    c.on_episode_end = [&](const wire::EpisodeEnd& e) {
      if (e.aborted()) return;
      run.hashes.push_back(e.transcript_hash());
      run.steps.push_back(e.steps());
    };
    c.Claim(3);
    SearchConfig sc;
    sc.vanish_at_goal = handle.info.config().vanish_at_goal();
    SearchPolicy policy(std::make_shared<ShortestPaths>(handle.graph), sc);
    while (static_cast<int>(run.hashes.size()) < kEpisodes) {
      auto obs = c.NextObservation();
      if (!obs) break;
      c.Act(*obs, policy.Act(obs->view()));
    }
    c.Goodbye();
  } catch (const std::exception& e) {
    run.error = e.what();
  }
  return run;
}

// Reads until a message of `body` arrives; false when the connection ends or 20 s pass.
bool AwaitBody(client::Client& c, E::BodyCase body, E* out = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    auto env = c.Receive(std::chrono::milliseconds(1000));
    if (!env) continue;
    if (env->body_case() == body) {
      if (out != nullptr) *out = *env;
      return true;
    }
  }
  return false;
}

// While the fliers fly: a client that joins the spare room, asks for the room list inside it,
// leaves, and joins again, over and over (sessions handed between the lobby and a room).
int Churn(uint16_t port, const std::atomic<bool>& stop) {
  int rounds = 0;
  client::Client c(Options("churn", wire::ROLE_OBSERVER));
  c.Connect("127.0.0.1", port);
  while (!stop && rounds < 200) {
    c.Join("spare");
    EXPECT_EQ(static_cast<int>(c.ListRooms().size()), kRooms + 1);
    E leave;
    leave.mutable_leave_room();
    c.Send(leave);
    if (!AwaitBody(c, E::kRoomLeft)) break;
    ++rounds;
  }
  c.Goodbye();
  return rounds;
}

std::vector<RoomRun> FlyAllAtOnce(unsigned io_threads) {
  nettest::TestServer server(nettest::Config(Rooms()), io_threads);
  std::vector<RoomRun> runs(kRooms);
  std::atomic<bool> stop{false};
  int churned = 0;
  std::thread churn([&] { churned = Churn(server.port(), stop); });
  std::vector<std::thread> fliers;
  for (int i = 0; i < kRooms; ++i) {
    fliers.emplace_back([&, i] { runs[i] = FlyRoom(server.port(), "t" + std::to_string(i)); });
  }
  for (auto& t : fliers) t.join();
  stop = true;
  churn.join();
  EXPECT_GT(churned, 0) << "the churning client never crossed into the spare room and back";
  return runs;
}

TEST(NetRoomsThreads, RoomsAtOnceOnSeveralThreadsGiveTheSingleLoopsTranscripts) {
  const auto single = FlyAllAtOnce(1);
  // More threads than rooms need on this machine's cores: rooms step at once wherever the OS
  // runs them.
  const auto multi = FlyAllAtOnce(4);
  for (int i = 0; i < kRooms; ++i) {
    SCOPED_TRACE("room t" + std::to_string(i));
    EXPECT_EQ(single[i].error, "");
    EXPECT_EQ(multi[i].error, "");
    ASSERT_EQ(static_cast<int>(single[i].hashes.size()), kEpisodes);
    ASSERT_EQ(static_cast<int>(multi[i].hashes.size()), kEpisodes);
    EXPECT_EQ(multi[i].hashes, single[i].hashes);
    EXPECT_EQ(multi[i].steps, single[i].steps);
  }
  // Different rooms fly different episodes (the comparison is not of one repeated transcript).
  EXPECT_NE(single[0].hashes, single[1].hashes);
}

// The frames behind a JoinRoom in the same read wait for the hand-over to the room's strand and
// are then handled there in order; the same behind a LeaveRoom, back in the lobby.
TEST(NetRoomsThreads, FramesInTheSameReadAsAJoinOrLeaveFollowTheSession) {
  nettest::TestServer server(nettest::Config(Rooms()), 4);
  client::Client c(Options("pipelined"));
  c.ConnectRaw("127.0.0.1", server.port());
  auto frame = [](const E& env) { return *wire::MakeFrame(env); };
  E hello;
  hello.mutable_hello()->set_protocol_major(wire::kProtocolMajor);
  hello.mutable_hello()->set_protocol_minor(wire::kProtocolMinor);
  hello.mutable_hello()->set_client_name("pipelined");
  E join_spare, join_t0, claim, list, leave;
  join_spare.mutable_join_room()->set_room("spare");
  join_t0.mutable_join_room()->set_room("t0");
  claim.mutable_claim_drones()->set_count(1);
  list.mutable_list_rooms();
  leave.mutable_leave_room();
  for (int round = 0; round < 20; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    // Into a room with a claim and a room list behind the join: all answered, in order.
    std::string bytes = round == 0 ? frame(hello) : "";
    bytes += frame(join_spare) + frame(claim) + frame(list);
    c.SendRaw(bytes);
    std::vector<E::BodyCase> answers;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (answers.size() < 3 && std::chrono::steady_clock::now() < deadline) {
      auto env = c.Receive(std::chrono::milliseconds(1000));
      if (!env) continue;
      const auto b = env->body_case();
      if (b == E::kRoomJoined || b == E::kClaimed || b == E::kRoomList) answers.push_back(b);
      ASSERT_NE(b, E::kError) << env->error().message();
    }
    ASSERT_EQ(answers, (std::vector<E::BodyCase>{E::kRoomJoined, E::kClaimed, E::kRoomList}));
    // Out of it and into another room in one write: the join behind the leave is the lobby's.
    c.SendRaw(frame(leave) + frame(join_t0) + frame(leave));
    answers.clear();
    while (answers.size() < 3 && std::chrono::steady_clock::now() < deadline) {
      auto env = c.Receive(std::chrono::milliseconds(1000));
      if (!env) continue;
      const auto b = env->body_case();
      if (b == E::kRoomLeft || b == E::kRoomJoined) answers.push_back(b);
      ASSERT_NE(b, E::kError) << env->error().message();
    }
    ASSERT_EQ(answers, (std::vector<E::BodyCase>{E::kRoomLeft, E::kRoomJoined, E::kRoomLeft}));
  }
}

}  // namespace
}  // namespace skylane
