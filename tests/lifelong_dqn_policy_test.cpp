// LifelongDqnPolicy and LifelongWeightsFromBytes on hand-written weights (a network whose
// Q-values are its output biases) and hand-written metadata: the shield refuses a learned move
// that collides in the look-ahead and flies the next best or the fleet rule's move; the
// deviation margin and the shield's look-ahead come from the metadata; bad metadata and a network
// of the wrong size are refused naming the file, the entry and the value; a world that is not
// in lifelong mode is a logic error.
#include "common/learn/lifelong_dqn_policy.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/core/world.h"
#include "common/learn/dqn.h"
#include "common/learn/lifelong_dqn_weights.h"
#include "common/learn/mlp.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/paths/shortest_paths.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

constexpr const char* kFile = "hand.weights";

// A star: 0-1 (1 step), 0-2 (1), 0-3 (2). From 0 toward 1 the slots are waiting (0), then 1
// (1 + 0), 2 (1 + 2), 3 (2 + 3): slot s is node s. The longest edge is 2 steps: the shield's
// default look-ahead is 4.
std::shared_ptr<const ShortestPaths> Star() {
  return std::make_shared<ShortestPaths>(
      testing_fixtures::MakeGraph(4, {{0, 1, 1}, {0, 2, 1}, {0, 3, 2}}));
}

// Drone 0 at node 0 is given the one order (pick-up 1, drop-off 3: it is the nearest); the other
// drones stand idle at `idle` (holding their nodes).
World StarWorld(const std::shared_ptr<const ShortestPaths>& paths, std::vector<NodeId> idle) {
  WorldConfig wc;
  wc.vanish_at_goal = false;
  wc.max_steps = 30;
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 1, 3, -1}};
  World w = MakeLifelongWorld(paths, wc, lc);
  std::vector<NodeId> starts = {0};
  starts.insert(starts.end(), idle.begin(), idle.end());
  w.Reset(Task{starts, {}});
  return w;
}

nlohmann::json GoodMetadata() {
  return {{"encoder", "lifelong-v1"}, {"num_nodes", 4},    {"hops", 2},
          {"search_rule", "fleet"},   {"input_skip", 0.0}, {"skip_offset", 0}};
}

// A network of the lifelong encoder's shape on `paths` (plus `extra_inputs`) whose Q-values are
// `q` whatever its input: every weight zero, the output biases q.
std::string Bytes(const std::shared_ptr<const ShortestPaths>& paths, const std::vector<float>& q,
                  const nlohmann::json& metadata, int extra_inputs = 0) {
  const LifelongEncoder enc(paths, 2);
  Mlp net({enc.size() + extra_inputs, 4, enc.slots()}, 1);
  for (MlpLayer& l : net.layers()) {
    l.w.setZero();
    l.b.setZero();
  }
  for (size_t s = 0; s < q.size(); ++s) net.layers().back().b[static_cast<int>(s)] = q[s];
  return SerializeNetwork(net, metadata.dump());
}

SearchConfig FleetRule() {
  SearchConfig sc;
  sc.rule = SearchRule::kFleet;
  return sc;
}

// Drone 0's greedy move in `world` under the network of `q` and `metadata`.
struct Flown {
  NodeId node = kNoNode;
  LifelongDqnCounts counts;
  NodeId rule = kNoNode;  // the fleet rule's move
};
Flown Fly(const std::shared_ptr<const ShortestPaths>& paths, const World& world,
          const std::vector<float>& q, const nlohmann::json& metadata) {
  const LifelongDqnWeights w = LifelongWeightsFromBytes(Bytes(paths, q, metadata), paths, kFile);
  LifelongDqnPolicy policy(paths, w, FleetRule());
  const Dqn net = LifelongActingDqn(w, policy.encoder());
  policy.Begin(world.NumDrones());
  policy.Observe(world);
  Flown f;
  f.rule = policy.predicted()[0];
  f.node = policy.Greedy(world, 0, net, &f.counts);
  return f;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(LifelongDqnPolicy, TheSlotsAreTheStarsNodes) {
  auto paths = Star();
  World world = StarWorld(paths, {2});
  LifelongDqnPolicy policy(paths, 2, FleetRule(), 0);
  policy.Begin(2);
  policy.Observe(world);
  ASSERT_TRUE(policy.Encode(world, 0));
  EXPECT_EQ(policy.slot_nodes(), (std::vector<NodeId>{0, 1, 2, 3}));
  EXPECT_EQ(policy.valid(), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(policy.predicted()[0], 1);    // the fleet rule flies to the pick-up
  EXPECT_FALSE(policy.Encode(world, 1));  // idle: no decision
}

TEST(LifelongDqnPolicy, AMoveIntoAHeldNodeIsRefusedAndTheNextBestFlown) {
  auto paths = Star();
  World world = StarWorld(paths, {2});  // drone 1 holds node 2
  // Best: node 2 (collides with drone 1), then node 3 (safe), then waiting, the fleet rule's last.
  const Flown f = Fly(paths, world, {1, 0, 3, 2}, GoodMetadata());
  EXPECT_EQ(f.node, 3);
  EXPECT_EQ(f.counts.decisions, 1);
  EXPECT_EQ(f.counts.refused, 1);
  EXPECT_EQ(f.counts.deviations, 1);
  // With nothing at node 2 the network's best is flown.
  World open = StarWorld(paths, {});
  const Flown g = Fly(paths, open, {1, 0, 3, 2}, GoodMetadata());
  EXPECT_EQ(g.node, 2);
  EXPECT_EQ(g.counts.refused, 0);
}

TEST(LifelongDqnPolicy, WhenEveryBetterMoveIsRefusedTheFleetRulesIsFlown) {
  auto paths = Star();
  World world = StarWorld(paths, {2, 3});  // nodes 2 and 3 held
  const Flown f = Fly(paths, world, {-1, 0, 3, 2}, GoodMetadata());
  EXPECT_EQ(f.node, f.rule);
  EXPECT_EQ(f.node, 1);
  EXPECT_EQ(f.counts.refused, 2);
  EXPECT_EQ(f.counts.deviations, 0);

  // Shield without Q-values: the fleet rule's move at once after a refusal.
  const LifelongDqnWeights w =
      LifelongWeightsFromBytes(Bytes(paths, {0, 0, 0, 0}, GoodMetadata()), paths, kFile);
  LifelongDqnPolicy policy(paths, w, FleetRule());
  policy.Begin(3);
  policy.Observe(world);
  ASSERT_TRUE(policy.Encode(world, 0));
  const LifelongMove m = policy.Shield(world, 0, 2, nullptr);
  EXPECT_EQ(m.node, 1);
  EXPECT_EQ(m.refused, 1);
  EXPECT_FALSE(m.deviates);
}

TEST(LifelongDqnPolicy, TheDeviationMarginFromTheMetadataKeepsTheFleetRulesMove) {
  auto paths = Star();
  World world = StarWorld(paths, {2});
  const std::vector<float> q = {-1, 0, -1, 0.5f};  // node 3 is 0.5 above the fleet rule's node 1
  const Flown none = Fly(paths, world, q, GoodMetadata());
  EXPECT_EQ(none.node, 3);
  EXPECT_EQ(none.counts.deviations, 1);
  nlohmann::json small = GoodMetadata();
  small["deviation_margin"] = 0.25;
  EXPECT_EQ(Fly(paths, world, q, small).node, 3);
  nlohmann::json large = GoodMetadata();
  large["deviation_margin"] = 1.0;
  const Flown kept = Fly(paths, world, q, large);
  EXPECT_EQ(kept.node, 1);
  EXPECT_EQ(kept.counts.deviations, 0);

  const LifelongDqnWeights w = LifelongWeightsFromBytes(Bytes(paths, q, large), paths, kFile);
  EXPECT_EQ(w.deviation_margin, 1.0);
  EXPECT_EQ(LifelongDqnPolicy(paths, w, FleetRule()).deviation_margin(), 1.0);
  EXPECT_EQ(
      LifelongWeightsFromBytes(Bytes(paths, q, GoodMetadata()), paths, kFile).deviation_margin,
      0.0);
}

TEST(LifelongDqnPolicy, TheShieldLookaheadComesFromTheMetadata) {
  auto paths = Star();
  const std::vector<float> q = {0, 0, 0, 0};
  const LifelongDqnWeights absent =
      LifelongWeightsFromBytes(Bytes(paths, q, GoodMetadata()), paths, kFile);
  EXPECT_EQ(absent.shield_lookahead, 0);
  EXPECT_EQ(LifelongDqnPolicy(paths, absent, FleetRule()).shield_horizon(), 4);  // 2 + 2
  nlohmann::json m = GoodMetadata();
  m["shield_lookahead"] = 7;
  const LifelongDqnWeights given = LifelongWeightsFromBytes(Bytes(paths, q, m), paths, kFile);
  EXPECT_EQ(given.shield_lookahead, 7);
  EXPECT_EQ(LifelongDqnPolicy(paths, given, FleetRule()).shield_horizon(), 7);
}

TEST(LifelongDqnPolicy, ANetworkOfAnotherInputSizeIsRefused) {
  auto paths = Star();
  const LifelongEncoder enc(paths, 2);
  const std::string e = ErrorOf([&] {
    LifelongWeightsFromBytes(Bytes(paths, {0, 0, 0, 0}, GoodMetadata(), 3), paths, kFile);
  });
  EXPECT_NE(e.find(kFile), std::string::npos) << e;
  EXPECT_NE(e.find("has " + std::to_string(enc.size() + 3) + " inputs"), std::string::npos) << e;
  EXPECT_NE(e.find("has " + std::to_string(enc.size()) + " and 4"), std::string::npos) << e;
}

TEST(LifelongDqnPolicy, BadMetadataIsRefusedNamingTheFileTheEntryAndTheValue) {
  auto paths = Star();
  const auto refusal = [&](const std::function<void(nlohmann::json*)>& edit) {
    nlohmann::json m = GoodMetadata();
    edit(&m);
    return ErrorOf([&] { LifelongWeightsFromBytes(Bytes(paths, {0, 0, 0, 0}, m), paths, kFile); });
  };
  struct Case {
    std::function<void(nlohmann::json*)> edit;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json* m) { m->erase("num_nodes"); }, {"no \"num_nodes\"", "4 nodes"}},
      {[](nlohmann::json* m) { (*m)["num_nodes"] = 9; },
       {"map of 9 nodes", "\"num_nodes\"", "this map has 4"}},
      {[](nlohmann::json* m) { (*m)["num_nodes"] = "four"; }, {"\"num_nodes\"", "got \"four\""}},
      {[](nlohmann::json* m) { (*m)["search_rule"] = "sideways"; },
       {"\"search_rule\"", "got \"sideways\""}},
      {[](nlohmann::json* m) { (*m)["search_rule"] = 7; }, {"\"search_rule\"", "got 7"}},
      {[](nlohmann::json* m) { (*m)["hops"] = -1; }, {"\"hops\"", "got -1"}},
      {[](nlohmann::json* m) { (*m)["shield_lookahead"] = 5000; },
       {"\"shield_lookahead\"", "got 5000"}},
      {[](nlohmann::json* m) { (*m)["shield_lookahead"] = 2.5; },
       {"\"shield_lookahead\"", "got 2.5"}},
      {[](nlohmann::json* m) { (*m)["deviation_margin"] = -1; },
       {"\"deviation_margin\"", ">= 0", "got -1"}},
      {[](nlohmann::json* m) { (*m)["deviation_margin"] = "big"; },
       {"\"deviation_margin\"", "got \"big\""}},
      {[](nlohmann::json* m) { (*m)["input_skip"] = "x"; }, {"\"input_skip\"", "got \"x\""}},
      {[](nlohmann::json* m) { (*m)["skip_offset"] = -2; }, {"\"skip_offset\"", "got -2"}},
      {[](nlohmann::json* m) { (*m)["encoder"] = "tau-v1"; }, {"'tau-v1'", "lifelong-v1"}},
  };
  for (const Case& c : cases) {
    const std::string e = refusal(c.edit);
    EXPECT_EQ(e.rfind(std::string(kFile) + ": ", 0), 0u) << e;
    for (const std::string& w : c.words) EXPECT_NE(e.find(w), std::string::npos) << w << ": " << e;
  }
}

TEST(LifelongDqnPolicy, ABadDeviationMarginIsRefusedByThePolicy) {
  auto paths = Star();
  EXPECT_THROW(LifelongDqnPolicy(paths, 2, FleetRule(), 0, -0.5), std::invalid_argument);
}

TEST(LifelongDqnPolicy, AWorldNotInLifelongModeIsALogicError) {
  auto paths = Star();
  World world(paths->graph_ptr());
  world.Reset(Task{{0, 2}, {1, 3}});
  LifelongDqnPolicy policy(paths, 2, FleetRule(), 0);
  policy.Begin(2);
  const std::string e = ErrorOf([&] { policy.Observe(world); });
  EXPECT_NE(e.find("not in lifelong mode"), std::string::npos) << e;
  EXPECT_THROW(policy.Observe(world), std::logic_error);
  EXPECT_THROW(policy.Encode(world, 0), std::logic_error);
}

}  // namespace
}  // namespace skylane
