// A seeded networked room produces the same tasks, actions and transcript hash as an in-process
// World driven by the same policy; policy updates are relayed and reported.
#include <gtest/gtest.h>

#include <thread>

#include "client/client.h"
#include "common/core/task.h"
#include "common/features/encoder.h"
#include "common/learn/dqn.h"
#include "common/learn/dqn_format.h"
#include "common/learn/dqn_metadata.h"
#include "common/maps/map_file.h"
#include "common/policy/policy_registry.h"
#include "net_test_support.h"
#include "proto/wire.h"
#include "server/server.h"

namespace skylane {
namespace {

using nettest::Options;

struct EpisodeRecord {
  Task task;
  std::vector<std::vector<NodeId>> actions;
  wire::TranscriptHash wire_hash;  // recomputed from the StepResults received
  uint64_t server_hash = 0;        // the server's, from EpisodeEnd
  int steps = 0;
  bool aborted = false;
};

// Flies every drone of `room` with the search module for `episodes` episodes and records them.
std::vector<EpisodeRecord> FlyAndRecord(uint16_t port, const std::string& room, int drones,
                                        int episodes) {
  client::Client c(Options("recorder"));
  c.Connect("127.0.0.1", port);
  const auto handle = c.Join(room);
  std::vector<EpisodeRecord> records;
  c.on_episode_start = [&](const wire::EpisodeStart& s) {
    records.emplace_back();
    records.back().task.starts.assign(s.starts().begin(), s.starts().end());
    records.back().task.goals.assign(s.goals().begin(), s.goals().end());
  };
  c.on_step_result = [&](const wire::StepResult& r) {
    records.back().actions.emplace_back(r.actions().begin(), r.actions().end());
    records.back().wire_hash.Add(wire::FromWire(r));
  };
  c.on_episode_end = [&](const wire::EpisodeEnd& e) {
    records.back().server_hash = e.transcript_hash();
    records.back().steps = e.steps();
    records.back().aborted = e.aborted();
  };
  c.Claim(drones);
  SearchConfig sc;
  sc.vanish_at_goal = handle.info.config().vanish_at_goal();
  SearchPolicy policy(std::make_shared<ShortestPaths>(handle.graph), sc);
  while (static_cast<int>(records.size()) <= episodes) {
    auto obs = c.NextObservation();
    if (!obs) break;
    if (static_cast<int>(records.size()) > episodes) break;
    c.Act(*obs, policy.Act(obs->view()));
  }
  c.Goodbye();
  records.resize(std::min<std::size_t>(records.size(), episodes));
  return records;
}

void ExpectSameAsInProcess(const server::RoomSpec& spec, int episodes) {
  nettest::TestServer server(nettest::Config({spec}));
  const auto records = FlyAndRecord(server.port(), spec.name, spec.num_drones, episodes);
  ASSERT_EQ(static_cast<int>(records.size()), episodes);

  const Map map = LoadMap(ResolveMapPath(spec.map));
  World world(map.graph, WorldConfig{.vanish_at_goal = spec.vanish_at_goal,
                                     .on_collision = spec.on_collision,
                                     .max_steps = spec.max_steps});
  auto paths = std::make_shared<ShortestPaths>(map.graph);
  SearchConfig sc;
  sc.vanish_at_goal = spec.vanish_at_goal;
  SearchPolicy policy(paths, sc);
  for (int k = 0; k < episodes; ++k) {
    const auto& rec = records[k];
    ASSERT_FALSE(rec.aborted);
    const Task task = GenerateTask(map.graph->NumNodes(), spec.num_drones, spec.seed, k);
    ASSERT_EQ(rec.task, task) << "episode " << k;
    world.Reset(task);
    wire::TranscriptHash local;
    int t = 0;
    while (!world.done()) {
      std::vector<NodeId> actions(world.NumDrones());
      for (DroneId d = 0; d < world.NumDrones(); ++d) {
        const auto& s = world.drones()[d];
        actions[d] = s.Active() ? policy.Act(Observe(world, d)) : s.pos.node;
        if (!s.Active() || s.pos.OnEdge()) actions[d] = s.pos.node;  // ignored by the world
      }
      ASSERT_LT(t, static_cast<int>(rec.actions.size())) << "episode " << k;
      // Same decisions where they matter: active drones at a node.
      for (DroneId d = 0; d < world.NumDrones(); ++d) {
        const auto& s = world.drones()[d];
        if (s.Active() && !s.pos.OnEdge()) {
          ASSERT_EQ(rec.actions[t][d], actions[d]) << "episode " << k << " step " << t;
        }
      }
      local.Add(world.Step(rec.actions[t]));
      ++t;
    }
    EXPECT_EQ(t, rec.steps) << "episode " << k;
    EXPECT_EQ(local.value(), rec.server_hash) << "episode " << k;
    EXPECT_EQ(rec.wire_hash.value(), rec.server_hash) << "episode " << k;
  }
}

TEST(NetTranscript, SeededRoomMatchesInProcessWorld) {
  auto spec = nettest::Room("t", 3, 3000, 80);
  spec.seed = 2024;
  ExpectSameAsInProcess(spec, 12);
}

TEST(NetTranscript, ParkAtGoalAndRemoveDronesOnRoadMap) {
  auto spec = nettest::Room("t2", 4, 3000, 300);
  spec.map = "aoba18";
  spec.seed = 5;
  spec.vanish_at_goal = false;
  spec.on_collision = CollisionMode::kRemoveDrones;
  ExpectSameAsInProcess(spec, 6);
}

TEST(NetTranscript, HashDiffersWhenTheTranscriptDiffers) {
  StepResult a;
  a.step = 1;
  a.events.push_back(Event{EventType::kArrived, 0, kNoDrone, 3, kNoNode});
  StepResult b = a;
  b.events[0].node = 4;
  wire::TranscriptHash ha, hb, hc;
  ha.Add(a);
  hb.Add(b);
  hc.Add(a);
  EXPECT_NE(ha.value(), hb.value());
  EXPECT_EQ(ha.value(), hc.value());
}

// The agent loop of docs/PROTOCOL.md §8, verbatim apart from the port and the episode count.
TEST(NetAgentLoop, TenLineAgentFliesEpisodes) {
  nettest::TestServer server(nettest::Config({nettest::Room("default", 1)}));
  int episodes = 0;
  {
    skylane::client::Client c("my-agent");
    c.Connect("127.0.0.1", server.port());
    auto room = c.Join("default");
    c.Claim(1);
    skylane::SearchPolicy policy(std::make_shared<skylane::ShortestPaths>(room.graph));
    c.on_episode_end = [&](const wire::EpisodeEnd& e) { episodes += e.arrived(); };
    while (auto obs = c.NextObservation()) {
      c.Act(*obs, policy.Act(obs->view()));
      if (episodes >= 3) break;
    }
  }
  EXPECT_EQ(episodes, 3);  // alone on the map, the search drone always arrives
}

TEST(NetPolicyRelay, UpdateIsRelayedAndTheHeldVersionReported) {
  nettest::TestServer server(nettest::Config({nettest::Room("r", 1)}));
  client::Client learner(Options("learner", wire::ROLE_LEARNER));
  learner.Connect("127.0.0.1", server.port());
  learner.Join("r");
  client::Client drone(Options("drone"));
  drone.Connect("127.0.0.1", server.port());
  const auto room = drone.Join("r");

  PolicyRegistry registry;
  RegisterBuiltinPolicies(registry);
  const PolicyContext context{std::make_shared<ShortestPaths>(room.graph), true, 1};
  std::unique_ptr<Policy> policy = MakeSearchPolicy(context);
  std::optional<wire::PolicyUpdate> received;
  std::size_t largest = 0;
  int updates = 0;  // touched by the flying thread only
  drone.on_policy_update = [&](const wire::PolicyUpdate& u) {
    ++updates;
    received = u;
    largest = std::max(largest, u.data().size());
    try {
      policy = registry.Make(u.format(), u.data(), context);
      drone.ReportPolicy(u.format(), u.version(), true);
    } catch (const std::invalid_argument& e) {
      drone.ReportPolicy(kSearchPolicyFormat, 0, false, e.what());
    }
  };
  drone.Claim(1);
  learner.SendPolicyUpdate(kSearchPolicyFormat, 7, "paper");
  learner.SendPolicyUpdate("skylane.unknown.v1", 8, std::string("\x00\x01", 2));
  learner.SendPolicyUpdate("skylane.blob.v1", 9, std::string(3u << 20, 'w'));  // 3 MiB relayed
  std::vector<wire::PolicyReport> reports;
  // The drone flies; the learner listens.
  std::thread fly([&] {
    SearchPolicy search(std::make_shared<ShortestPaths>(room.graph));
    while (updates < 3) {
      auto obs = drone.NextObservation();
      if (!obs) break;
      drone.Act(*obs, search.Act(obs->view()));
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (reports.size() < 3 && std::chrono::steady_clock::now() < deadline) {
    auto env = learner.Receive(std::chrono::milliseconds(200));
    if (env && env->has_policy_report()) reports.push_back(env->policy_report());
  }
  fly.join();
  ASSERT_TRUE(received.has_value());
  ASSERT_EQ(reports.size(), 3u);
  EXPECT_EQ(largest, 3u << 20);
  EXPECT_EQ(received->from(), "learner");
  EXPECT_EQ(reports[0].version(), 7u);
  EXPECT_TRUE(reports[0].accepted());
  EXPECT_EQ(reports[0].from(), "drone");
  EXPECT_FALSE(reports[1].accepted());
  EXPECT_NE(reports[1].detail().find("unknown policy format"), std::string::npos);
  EXPECT_EQ(policy->name(), "search-paper");
}

// The hook skylane-drone uses for relayed weights: a frozen DQN from the learner's bytes.
TEST(NetPolicyRelay, RegistryBuildsTheFrozenDqnFromWeightBytes) {
  const Map map = LoadMap(ResolveMapPath("near-grid9"));
  auto paths = std::make_shared<ShortestPaths>(map.graph);
  auto encoder =
      std::make_shared<Encoder>(std::make_shared<SearchPolicy>(paths), ActionMask::kNeighbors);
  const int n = map.graph->NumNodes();
  DqnConfig config = DqnConfig::Default(n);
  Dqn dqn(encoder->size(), n, config);
  const std::string bytes = SerializeNetwork(
      dqn.net(), PolicyMetadataJson(*encoder, config.input_skip, config.skip_offset));
  PolicyRegistry registry;
  RegisterBuiltinPolicies(registry);
  const PolicyContext context{paths, true, 2};
  auto policy = registry.Make(kDqnWeightsFormat, bytes, context);
  EXPECT_EQ(policy->name(), "dqn");
  World world(map.graph, WorldConfig{});
  world.Reset(GenerateTask(n, 2, 1, 0));
  const NodeId a = policy->Act(Observe(world, 0));
  EXPECT_TRUE(a == world.drones()[0].pos.node ||
              map.graph->Adjacent(world.drones()[0].pos.node, a));
  EXPECT_ANY_THROW(registry.Make(kDqnWeightsFormat, "not weights", context));
  EXPECT_THROW(registry.Make("skylane.nope", "", context), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
