// The graceful drain (SIGTERM's path, Server::Drain): readiness goes false, new rooms and joins
// are refused with NOT_ALLOWED, the episode running when it began finishes (none is cut mid-step)
// and no new one starts, every client (flier, observer, one in no room) gets a Goodbye, and the
// event loop runs out of work; at the deadline the episodes still running are cut, and the
// clients are still told goodbye.
#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "client/client.h"
#include "http_test_support.h"
#include "loop_server.h"
#include "net_test_support.h"
#include "server/event_loop.h"
#include "server/server.h"

namespace skylane {
namespace {

namespace asio = boost::asio;
using namespace std::chrono_literals;
using E = wire::Envelope;

using DrainServer = servertest::LoopServer;

// Starts a drain of at most `limit` on the server's loop.
void Drain(DrainServer& s, std::chrono::milliseconds limit) {
  s.OnLoop([&] { s.server().Drain("test drain", limit); });
}

server::ServerConfig TwoRooms() {
  // Room a is flown by the test; room idle has nobody. Step timeouts far beyond the test's run:
  // a step waits for the flier, so the test decides when the episode moves on.
  auto a = nettest::Room("a", 2, /*timeout_ms=*/60000, /*max_steps=*/20);
  auto idle = nettest::Room("idle", 1, 60000, 20);
  return nettest::Config({a, idle});
}

// Everything one client received, in order, until the server closed the connection.
struct Transcript {
  std::vector<E> messages;
  bool Has(E::BodyCase c) const {
    for (const auto& m : messages) {
      if (m.body_case() == c) return true;
    }
    return false;
  }
};

void ReadToEnd(client::Client& c, Transcript& t, std::chrono::seconds limit = 30s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  try {
    while (std::chrono::steady_clock::now() < deadline) {
      auto env = c.Receive(500ms);
      if (env) t.messages.push_back(*env);
    }
  } catch (const client::ClientError&) {
  }
}

// The flier: claims both drones of room a and answers every observation with "wait" (the
// episode ends truncated at max_steps, never aborted) — until it is told to pause, at which point
// it keeps its unanswered observations.
class Flier {
 public:
  explicit Flier(uint16_t port) : c_(nettest::Options("flier")) {
    c_.Connect("127.0.0.1", port);
    c_.Join("a");
    E claim;
    claim.mutable_claim_drones()->set_count(2);
    c_.Send(claim);
  }
  // Flies until episode `episode` has taken `steps` steps, then stops answering.
  void FlyUntil(uint64_t episode, int steps) {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < deadline) {
      auto env = c_.Receive(500ms);
      if (!env) continue;
      t_.messages.push_back(*env);
      if (env->has_observation()) {
        pending_.push_back(env->observation());
        if (env->observation().episode() == episode && env->observation().step() == steps) return;
        Answer();
      }
    }
    FAIL() << "the room did not reach episode " << episode << " step " << steps;
  }
  // Answers what it holds (unless told not to), then flies on until the server closes the
  // connection.
  void FlyToEnd(bool answer_held = true) {
    if (answer_held) Answer();
    pending_.clear();
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    try {
      while (std::chrono::steady_clock::now() < deadline) {
        auto env = c_.Receive(500ms);
        if (!env) continue;
        t_.messages.push_back(*env);
        if (env->has_observation()) {
          pending_.push_back(env->observation());
          Answer();
        }
      }
    } catch (const client::ClientError&) {
    }
  }
  const Transcript& transcript() const { return t_; }

 private:
  void Answer() {
    for (const auto& o : pending_) {
      E act;
      auto* a = act.mutable_action();
      a->set_episode(o.episode());
      a->set_step(o.step());
      a->set_drone(o.drone());
      a->set_target(o.drones(o.drone()).node());  // wait (or fly on along an edge)
      c_.Send(act);
    }
    pending_.clear();
  }
  client::Client c_;
  Transcript t_;
  std::vector<wire::Observation> pending_;
};

// The message kinds after the last EpisodeEnd of episode `episode` (which must exist).
std::vector<E::BodyCase> After(const Transcript& t, uint64_t episode, bool& aborted) {
  int at = -1;
  for (int i = 0; i < static_cast<int>(t.messages.size()); ++i) {
    const auto& m = t.messages[i];
    if (m.has_episode_end() && m.episode_end().episode() == episode) {
      at = i;
      aborted = m.episode_end().aborted();
    }
  }
  std::vector<E::BodyCase> out;
  if (at < 0) return out;
  for (std::size_t i = at + 1; i < t.messages.size(); ++i) {
    if (!t.messages[i].has_error()) out.push_back(t.messages[i].body_case());
  }
  return out;
}

TEST(ServerDrain, RunningEpisodeFinishesNoNewOneStartsAndEveryClientGetsAGoodbye) {
  DrainServer s(TwoRooms());
  client::Client watcher(nettest::Options("watcher", wire::ROLE_OBSERVER));
  watcher.Connect("127.0.0.1", s.port());
  watcher.Join("a");
  client::Client lobby(nettest::Options("lobby"));
  lobby.Connect("127.0.0.1", s.port());
  Flier flier(s.port());
  // Mid-episode 1 (episode 0 finished): the step waits for the flier's two actions.
  flier.FlyUntil(1, 5);
  EXPECT_EQ(httptest::Get(s.http_port(), "/readyz").first, 200);

  Drain(s, 60s);
  // Not ready, still alive; the metrics say so.
  const auto ready = httptest::Get(s.http_port(), "/readyz");
  EXPECT_EQ(ready.first, 503);
  EXPECT_NE(ready.second.find("draining: yes"), std::string::npos) << ready.second;
  EXPECT_EQ(httptest::Get(s.http_port(), "/healthz").first, 200);
  EXPECT_NE(httptest::Get(s.http_port(), "/metrics").second.find("\nskylane_draining 1\n"),
            std::string::npos);
  // New joins and rooms are refused with a clear, non-fatal error.
  client::Client late(nettest::Options("late"));
  late.Connect("127.0.0.1", s.port());
  try {
    late.Join("a");
    ADD_FAILURE() << "a join while draining was accepted";
  } catch (const client::ClientError& e) {
    EXPECT_EQ(e.code(), wire::NOT_ALLOWED) << e.what();
    EXPECT_NE(std::string(e.what()).find("draining"), std::string::npos) << e.what();
  }
  wire::RoomConfig fresh;
  fresh.set_name("fresh");
  fresh.set_map("near-grid9");
  fresh.set_num_drones(1);
  try {
    late.Create(fresh);
    ADD_FAILURE() << "a CreateRoom while draining was accepted";
  } catch (const client::ClientError& e) {
    EXPECT_EQ(e.code(), wire::NOT_ALLOWED) << e.what();
  }
  // The idle room closes without waiting for anything; room a still runs its episode, waiting
  // for the flier. The idle room closes on its own event-loop thread, so the list may show it
  // open for a moment: ask again (bounded) until it shows closed. Room a cannot close before the
  // flier acts, so it must show open every time.
  bool idle_closed = false, a_closed = false;
  for (int attempt = 0; attempt < 200 && !idle_closed; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(50ms);
    const auto rooms = late.ListRooms();
    ASSERT_EQ(rooms.size(), 2u);
    for (const auto& r : rooms) {
      if (r.config().name() == "idle") {
        idle_closed = r.closed();
      } else {
        a_closed = a_closed || r.closed();
      }
    }
  }
  EXPECT_TRUE(idle_closed) << "the idle room was still open 10 s into the drain";
  EXPECT_FALSE(a_closed) << "room a closed before its episode ended";
  EXPECT_FALSE(s.StoppedWithin(0s));

  // The flier finishes episode 1; then the room closes and the server stops by itself.
  flier.FlyToEnd();
  Transcript watched, lobbied, latecomer;
  ReadToEnd(watcher, watched);
  ReadToEnd(lobby, lobbied);
  ReadToEnd(late, latecomer);
  ASSERT_TRUE(s.StoppedWithin(30s)) << "the drained server did not stop";

  for (const Transcript* t : std::vector<const Transcript*>{&flier.transcript(), &watched}) {
    bool aborted = true;
    const auto after = After(*t, 1, aborted);
    EXPECT_FALSE(aborted) << "episode 1 was cut";
    // RoomClosed, then Goodbye: no EpisodeStart of episode 2, nothing else.
    ASSERT_EQ(after.size(), 2u);
    EXPECT_EQ(after[0], E::kRoomClosed);
    EXPECT_EQ(after[1], E::kGoodbye);
    for (const auto& m : t->messages) {
      if (m.has_episode_end()) {
        EXPECT_FALSE(m.episode_end().aborted()) << m.DebugString();
      }
      if (m.has_episode_start()) {
        EXPECT_LE(m.episode_start().episode(), 1u);
      }
      if (m.has_goodbye()) {
        EXPECT_NE(m.goodbye().reason().find("test drain"), std::string::npos);
      }
    }
  }
  EXPECT_TRUE(lobbied.Has(E::kGoodbye));
  EXPECT_TRUE(latecomer.Has(E::kGoodbye));
  EXPECT_EQ(s.server().drain().episodes_finished(), 1u);
  EXPECT_EQ(s.server().drain().episodes_cut(), 0u);
  EXPECT_EQ(s.server().metrics().episodes_aborted(), 0u);
}

TEST(ServerDrain, DeadlineCutsTheEpisodesStillRunningAndStillSaysGoodbye) {
  DrainServer s(TwoRooms());
  Flier flier(s.port());
  flier.FlyUntil(0, 3);  // and never answers again: the step waits (60 s timeout)
  Drain(s, 300ms);
  ASSERT_TRUE(s.StoppedWithin(30s));
  flier.FlyToEnd(/*answer_held=*/false);  // reads the cut episode, the room's close, the goodbye
  bool aborted = false;
  const auto after = After(flier.transcript(), 0, aborted);
  EXPECT_TRUE(aborted);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0], E::kRoomClosed);
  EXPECT_EQ(after[1], E::kGoodbye);
  EXPECT_EQ(s.server().drain().episodes_finished(), 0u);
  EXPECT_EQ(s.server().drain().episodes_cut(), 1u);
}

TEST(ServerDrain, NoLimitMeansGoodbyeAtOnceCuttingTheEpisode) {
  DrainServer s(TwoRooms());
  Flier flier(s.port());
  flier.FlyUntil(0, 2);
  Drain(s, 0ms);
  ASSERT_TRUE(s.StoppedWithin(30s));
  flier.FlyToEnd(/*answer_held=*/false);  // (writing to the closed socket would reset it)
  EXPECT_TRUE(flier.transcript().Has(E::kGoodbye));
  EXPECT_EQ(s.server().drain().episodes_cut(), 1u);  // no drain: the old immediate shutdown
}

}  // namespace
}  // namespace skylane
