// The one source of the world's rules (common/core/rules.h) against the places that use it: on
// random world states of the shipped maps, the legal actions, their mask, the wire observation's
// mask, the encoder's valid set,
// what World::Step does with legal and illegal requests, and node occupancy must all agree.
#include "common/core/rules.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <tuple>

#include "common/core/rng.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/features/encoder.h"
#include "common/maps/map_file.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"
#include "common/policy/search_policy.h"
#include "proto/messages.h"

namespace skylane {
namespace {

// Flies `world` one step with random actions: mostly legal ones, sometimes any node id.
void RandomStep(World& world, Rng& rng) {
  std::vector<NodeId> actions(world.NumDrones());
  for (int i = 0; i < world.NumDrones(); ++i) {
    const std::vector<NodeId> legal = LegalActions(world.graph(), world.drones()[i]);
    if (legal.empty() || rng.Bernoulli(0.1)) {
      actions[i] = static_cast<NodeId>(rng.Uniform(world.graph().NumNodes()));
    } else {
      actions[i] = legal[rng.Uniform(legal.size())];
    }
  }
  world.Step(actions);
}

// The state after drone i requests `action` while every other drone idles.
DroneState StepOne(const World& world, int i, NodeId action) {
  World copy = world;
  std::vector<NodeId> actions(world.NumDrones());
  for (int j = 0; j < world.NumDrones(); ++j) actions[j] = IdleAction(world.drones()[j]);
  actions[i] = action;
  copy.Step(actions);
  return copy.drones()[i];
}

void CheckState(const World& world, const Encoder& neighbors, const Encoder& unblocked) {
  const Graph& g = world.graph();
  for (int i = 0; i < world.NumDrones(); ++i) {
    const DroneState& d = world.drones()[i];
    const std::vector<NodeId> legal = LegalActions(g, d);
    ASSERT_TRUE(std::is_sorted(legal.begin(), legal.end()));
    ASSERT_EQ(std::adjacent_find(legal.begin(), legal.end()), legal.end()) << "duplicates";
    ASSERT_EQ(legal.empty(), !d.Active());
    if (d.Active() && d.pos.OnEdge()) {
      ASSERT_EQ(legal, std::vector<NodeId>{d.pos.next});
    }

    // The mask over node ids (what the wire's Observation.action_mask carries) is the same set.
    const std::vector<bool> mask = LegalActionMask(g, d);
    ASSERT_EQ(static_cast<int>(mask.size()), g.NumNodes());
    for (NodeId a = 0; a < g.NumNodes(); ++a) {
      const bool in = std::binary_search(legal.begin(), legal.end(), a);
      ASSERT_EQ(mask[a], in) << "node " << a;
      ASSERT_EQ(IsLegalAction(g, d, a), in) << "node " << a;
    }

    // The wire: the Observation a drone receives carries the same mask.
    const wire::Envelope env =
        wire::ObservationMessage("r", 1, world, i, std::vector<bool>(world.NumDrones(), true));
    ASSERT_EQ(env.observation().action_mask_size(), g.NumNodes());
    for (NodeId a = 0; a < g.NumNodes(); ++a) ASSERT_EQ(env.observation().action_mask(a), mask[a]);

    // The learner's valid set: equal under the neighbours mask, a subset when unblocked.
    SparseVector tau;
    std::vector<int> valid;
    neighbors.Encode(Observe(world, i), &tau, &valid);
    ASSERT_EQ(std::vector<NodeId>(valid.begin(), valid.end()), legal);
    unblocked.Encode(Observe(world, i), &tau, &valid);
    for (int a : valid) ASSERT_TRUE(std::binary_search(legal.begin(), legal.end(), a));
    if (d.Active() && !d.pos.OnEdge()) {
      ASSERT_TRUE(std::find(valid.begin(), valid.end(), d.pos.node) != valid.end())
          << "waiting is never masked";
    }

    if (!d.Active()) continue;
    ASSERT_TRUE(IsLegalAction(g, d, IdleAction(d)));
    if (world.done()) continue;
    // World::Step flies exactly what AppliedAction says, for legal and illegal requests alike.
    for (NodeId a : {legal.front(), legal.back(), static_cast<NodeId>(g.NumNodes() - 1),
                     static_cast<NodeId>(0)}) {
      const NodeId target = AppliedAction(g, d, a);
      ASSERT_EQ(IsLegalAction(g, d, a), target == a);
      const DroneState after = StepOne(world, i, a);
      if (d.pos.OnEdge()) {
        ASSERT_EQ(after.pos.next == kNoNode ? after.pos.node : after.pos.next, d.pos.next);
      } else if (target == d.pos.node) {
        ASSERT_FALSE(after.pos.OnEdge());
        ASSERT_EQ(after.pos.node, d.pos.node) << "a wait or an illegal request stays";
      } else {
        const NodeId reached = after.pos.OnEdge() ? after.pos.next : after.pos.node;
        ASSERT_EQ(reached, target);
      }
    }
  }
  // Occupancy: the world's own test is the rule's.
  for (const DroneState& d : world.drones()) {
    for (NodeId n = 0; n < g.NumNodes(); ++n) {
      ASSERT_EQ(world.Occupies(d, n), OccupiesNode(d, n, world.config().vanish_at_goal));
    }
  }
}

class RulesAgree : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(RulesAgree, OnRandomWorldStates) {
  const auto [map_name, vanish] = GetParam();
  const Map map = LoadMap(ResolveMapPath(map_name));
  auto paths = std::make_shared<const ShortestPaths>(map.graph);
  SearchConfig sc;
  sc.vanish_at_goal = vanish;
  auto search = std::make_shared<const SearchPolicy>(paths, sc);
  const Encoder neighbors(search, ActionMask::kNeighbors, true);
  const Encoder unblocked(search, ActionMask::kUnblocked, true);
  WorldConfig wc;
  wc.vanish_at_goal = vanish;
  wc.max_steps = 60;
  wc.on_collision = CollisionMode::kRemoveDrones;
  World world(map.graph, wc);
  Rng rng(17);
  int states = 0;
  for (int episode = 0; episode < 20; ++episode) {
    world.Reset(GenerateTask(map.graph->NumNodes(), 4, 23, episode));
    while (!world.done()) {
      CheckState(world, neighbors, unblocked);
      if (HasFatalFailure()) return;
      ++states;
      RandomStep(world, rng);
    }
    CheckState(world, neighbors, unblocked);
  }
  EXPECT_GT(states, 200);
}

INSTANTIATE_TEST_SUITE_P(ShippedMaps, RulesAgree,
                         ::testing::Combine(::testing::Values(std::string("near-grid9"),
                                                              std::string("aoba18")),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           std::string name = std::get<0>(info.param) +
                                              (std::get<1>(info.param) ? "_vanish" : "_stay");
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Rules, HandMadeStates) {
  Graph g(1.0);
  for (int i = 0; i < 4; ++i) g.AddNode({});
  g.AddEdge(2, 0, 1.0);
  g.AddEdge(2, 3, 2.0);
  DroneState d;
  d.pos.node = 2;
  EXPECT_EQ(LegalActions(g, d), (std::vector<NodeId>{0, 2, 3}));  // the node sorted in
  EXPECT_EQ(AppliedAction(g, d, 1), 2) << "not a neighbour: wait";
  EXPECT_EQ(AppliedAction(g, d, 99), 2) << "out of range: wait";
  d.pos = Position{2, 3, 1, 2};
  EXPECT_EQ(LegalActions(g, d), (std::vector<NodeId>{3}));
  EXPECT_EQ(IdleAction(d), 3);
  EXPECT_FALSE(OccupiesNode(d, 2, false)) << "a drone on an edge blocks no node";
  d.pos = Position{1, kNoNode, 0, 0};
  d.status = DroneStatus::kArrived;
  EXPECT_TRUE(LegalActions(g, d).empty());
  EXPECT_EQ(IdleAction(d), 1);
  EXPECT_TRUE(OccupiesNode(d, 1, false)) << "parked at its goal";
  EXPECT_FALSE(OccupiesNode(d, 1, true)) << "vanished";
  d.status = DroneStatus::kCrashed;
  EXPECT_FALSE(OccupiesNode(d, 1, false));
}

}  // namespace
}  // namespace skylane
