// Lifelong delivery: orders from a stream or a file, the nearest-idle assignment, the mode's
// episode (pick-up, drop-off, idle drones holding their node) and its metrics on hand-computed
// cases.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/core/rules.h"
#include "common/core/world.h"
#include "common/lifelong/assigner.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/lifelong/order.h"
#include "common/paths/shortest_paths.h"

namespace skylane {
namespace {

// 0 - 1 - 2 - 3 - 4, every edge one step.
std::shared_ptr<const ShortestPaths> Line5() {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 5; ++i) g->AddNode(Node{"", static_cast<double>(i), 0.0});
  for (int i = 0; i + 1 < 5; ++i) g->AddEdge(i, i + 1, 1.0);
  return std::make_shared<ShortestPaths>(g);
}

WorldConfig Horizon(int steps) {
  WorldConfig c;
  c.vanish_at_goal = false;
  c.max_steps = steps;
  return c;
}

// The next hop toward the drone's goal (its node when it has none).
std::vector<NodeId> TowardGoals(const World& w, const ShortestPaths& paths) {
  std::vector<NodeId> a;
  for (const DroneState& d : w.drones()) {
    if (!d.Active() || d.pos.node == d.goal) {
      a.push_back(d.pos.OnEdge() ? d.pos.next : d.pos.node);
    } else {
      a.push_back(paths.NextHop(d.pos.node, d.goal));
    }
  }
  return a;
}

TEST(Lifelong, OneDroneTwoOrdersByHand) {
  auto paths = Line5();
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 2, 3, -1}, Order{1, 1, 1, 0, 4}};
  World w = MakeLifelongWorld(paths, Horizon(10), lc);
  w.Reset(Task{{0}, {}});
  const LifelongRules& l = *LifelongOf(w);
  // Step 0: order 0 is given to the only drone, which flies to its pick-up.
  EXPECT_EQ(l.phase(0), OrderPhase::kToPickup);
  EXPECT_EQ(w.drones()[0].goal, 2);
  ASSERT_EQ(l.events().size(), 1u);
  EXPECT_EQ(l.events()[0].kind, OrderEvent::Kind::kAssigned);
  std::vector<std::vector<OrderEvent::Kind>> kinds;
  while (!w.done()) {
    w.Step(TowardGoals(w, *paths));
    std::vector<OrderEvent::Kind> k;
    for (const auto& e : l.events()) k.push_back(e.kind);
    kinds.push_back(k);
  }
  using K = OrderEvent::Kind;
  // 0->1 (1), ->2 picks up (2), ->3 delivers and takes order 1 (3), ->2 (4), ->1 picks up (5),
  // ->0 delivers (6), idle to the horizon.
  const std::vector<std::vector<K>> expected = {{},
                                                {K::kPickedUp},
                                                {K::kDelivered, K::kAssigned},
                                                {},
                                                {K::kPickedUp},
                                                {K::kDelivered},
                                                {},
                                                {},
                                                {},
                                                {}};
  EXPECT_EQ(kinds, expected);
  EXPECT_TRUE(w.truncated());
  EXPECT_FALSE(w.terminated());
  const LifelongStats& s = l.stats();
  EXPECT_EQ(s.released, 2);
  EXPECT_EQ(s.delivered, 2);
  EXPECT_EQ(s.service_steps, (std::vector<int>{3, 5}));  // 3 - 0, 6 - 1
  EXPECT_EQ(s.wait_steps, (std::vector<int>{2, 4}));     // 2 - 0, 5 - 1
  EXPECT_EQ(s.late, 1);                                  // order 1: deadline 4, delivered at 6
  EXPECT_EQ(l.DeadlineMisses(w.step()), 1);
  EXPECT_EQ(s.drone_steps, 10);
  EXPECT_EQ(s.idle_drone_steps, 4);  // steps 7..10 (in step 3 it delivered and took the next)
  EXPECT_EQ(s.longest_stuck, 0);
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(w.team_cost(), 6);  // active steps
}

TEST(Lifelong, AnIdleDroneHoldsItsNodeAndCollisionsAreReported) {
  auto paths = Line5();
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 3, 4, -1}};
  World w = MakeLifelongWorld(paths, Horizon(10), lc);
  w.Reset(Task{{0, 2}, {}});  // drone 1, at 2, is nearer the pick-up 3
  const LifelongRules& l = *LifelongOf(w);
  EXPECT_EQ(l.phase(1), OrderPhase::kToPickup);
  EXPECT_EQ(l.phase(0), OrderPhase::kIdle);
  EXPECT_TRUE(w.Occupies(w.drones()[0], 0));  // idle drones occupy their node
  // Drone 0 is idle: whatever it is sent, it holds node 0.
  w.Step({1, 3});
  EXPECT_EQ(w.drones()[0].pos.node, 0);
  EXPECT_EQ(l.events().size(), 1u);  // drone 1 picked up at 3
  // Drone 1 flies back onto idle drone 0's neighbour, then onto drone 0's node: a collision.
  w.Step({0, 2});
  w.Step({0, 1});
  const StepResult r = w.Step({0, 0});
  EXPECT_EQ(r.collisions, 1);
  EXPECT_EQ(l.stats().collisions, 1);
  EXPECT_TRUE(w.terminated());  // end_episode
}

TEST(Lifelong, WaitingOrdersGoToTheNearestIdleDrone) {
  auto paths = Line5();
  NearestIdleAssigner a(paths);
  const std::vector<Order> orders = {Order{0, 0, 4, 0, -1}, Order{1, 0, 0, 4, -1}};
  std::vector<std::pair<int, DroneId>> out;
  a.Assign({0, 1}, orders, {IdleDrone{0, 0}, IdleDrone{1, 3}, IdleDrone{2, 1}}, &out);
  // Oldest first: order 0 (pick-up 4) to drone 1 at 3; order 1 (pick-up 0) to drone 0 at 0.
  EXPECT_EQ(out, (std::vector<std::pair<int, DroneId>>{{0, 1}, {1, 0}}));
  EXPECT_THROW(MakeAssigner("hungarian?", paths), std::invalid_argument);
}

TEST(Lifelong, TheFreeFlowCeilingLetsDronesPassThrough) {
  auto paths = Line5();
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 4, 0, -1}, Order{1, 0, 0, 4, -1}};
  lc.collisions = false;
  World w = MakeLifelongWorld(paths, Horizon(10), lc);
  w.Reset(Task{{0, 4}, {}});
  // Drone 0 at 0 takes order 1 (pick-up 0) at once, drone 1 at 4 takes order 0 (pick-up 4) at
  // once, and they fly through each other.
  while (!w.done()) w.Step(TowardGoals(w, *paths));
  EXPECT_EQ(LifelongOf(w)->stats().delivered, 2);
  EXPECT_EQ(LifelongOf(w)->stats().collisions, 0);
  EXPECT_EQ(LifelongOf(w)->stats().service_steps, (std::vector<int>{4, 4}));
}

TEST(LifelongOrders, TheStreamIsReproducibleFromItsSeed) {
  OrderStreamConfig c;
  c.rate_per_1000_steps = 200;
  c.seed = 7;
  const auto a = GenerateOrders(50, c, 5000);
  const auto b = GenerateOrders(50, c, 5000);
  EXPECT_EQ(a, b);
  // About 200 per 1,000 steps: 1,000 expected in 5,000 steps (5 sigma is about 160).
  EXPECT_GT(a.size(), 840u);
  EXPECT_LT(a.size(), 1160u);
  for (const Order& o : a) {
    EXPECT_NE(o.pickup, o.dropoff);
    EXPECT_GE(o.pickup, 0);
    EXPECT_LT(o.dropoff, 50);
  }
  c.seed = 8;
  EXPECT_NE(GenerateOrders(50, c, 5000), a);
  c.depots = {3, 9};
  for (const Order& o : GenerateOrders(50, c, 2000)) EXPECT_TRUE(o.pickup == 3 || o.pickup == 9);
  c.rate_per_1000_steps = 0;
  EXPECT_THROW(GenerateOrders(50, c, 10), std::invalid_argument);
}

TEST(LifelongOrders, FilesAreParsedAndBadRowsNamed) {
  const auto csv = ParseOrders("step,pickup,dropoff,deadline\n0,1,2,\n3,4,0,9\n", "o.csv", 5);
  ASSERT_EQ(csv.size(), 2u);
  EXPECT_EQ(csv[1], (Order{1, 3, 4, 0, 9}));
  EXPECT_EQ(csv[0].deadline, -1);
  const auto jl = ParseOrders("{\"step\": 2, \"pickup\": 0, \"dropoff\": 1}\n", "o.jsonl", 5);
  ASSERT_EQ(jl.size(), 1u);
  EXPECT_EQ(jl[0], (Order{0, 2, 0, 1, -1}));
  auto error = [](const std::string& text) {
    try {
      ParseOrders(text, "o.csv", 5);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error("step,pickup,dropoff\n0,1,7\n"), "o.csv:2: dropoff: 7 is not a node (0..4)");
  EXPECT_EQ(error("step,pickup,dropoff\n0,x,1\n"), "o.csv:2: pickup: 'x' is not an integer");
  EXPECT_EQ(error("step,pickup,dropoff\n5,1,2\n1,1,2\n"),
            "o.csv:3: step: 1 is before the previous order's (orders are sorted by step)");
  EXPECT_EQ(error("step,pickup,dropoff\n0,2,2\n"), "o.csv:2: dropoff: equals the pickup 2");
  EXPECT_EQ(error("a,b\n"),
            "o.csv:1: expected the header step,pickup,dropoff[,deadline], got 'a,b'");
  EXPECT_NE(error("{\"step\": 0, \"pickup\": 1}\n").find("o.csv:1: dropoff: missing"),
            std::string::npos);
}

TEST(Lifelong, ACopiedWorldCarriesItsOrders) {
  auto paths = Line5();
  LifelongConfig lc;
  lc.stream.rate_per_1000_steps = 300;
  lc.stream.seed = 3;
  lc.collisions = false;  // two drones on a line would meet head-on
  World a = MakeLifelongWorld(paths, Horizon(200), lc);
  a.Reset(Task{{0, 4}, {}});
  World b = a;
  while (!b.done()) b.Step(TowardGoals(b, *paths));
  EXPECT_EQ(a.step(), 0);
  EXPECT_EQ(LifelongOf(a)->stats().delivered, 0);
  EXPECT_GT(LifelongOf(b)->stats().delivered, 0);
  World c = a;
  while (!c.done()) c.Step(TowardGoals(c, *paths));
  EXPECT_EQ(LifelongOf(c)->stats().service_steps, LifelongOf(b)->stats().service_steps);
}

TEST(Lifelong, RefusesWhatItCannotRun) {
  auto paths = Line5();
  WorldConfig vanish = Horizon(10);
  vanish.vanish_at_goal = true;
  EXPECT_THROW(LifelongRules(paths, vanish, LifelongConfig{}), std::invalid_argument);
  World w = MakeLifelongWorld(paths, Horizon(10), LifelongConfig{});
  EXPECT_THROW(w.Reset(Task{{0, 0}, {}}), std::invalid_argument);
  EXPECT_THROW(w.Reset(Task{{9}, {}}), std::invalid_argument);
  w.Reset(Task{{0}, {}});
  EXPECT_THROW(w.Reset(w.drones(), 3), std::logic_error);
}

TEST(Lifelong, IdleDronesMoveOnlyWhenIdleMovesIsSet) {
  auto paths = Line5();
  for (bool moves : {false, true}) {
    LifelongConfig lc;
    lc.orders = {Order{0, 1000, 0, 1, -1}};  // arrives after the horizon: the drone stays idle
    lc.idle_moves = moves;
    World w = MakeLifelongWorld(paths, Horizon(10), lc);
    w.Reset(Task{{2}, {}});
    std::vector<NodeId> legal;
    LegalActions(w, 0, &legal);
    EXPECT_EQ(legal.size(), moves ? 3u : 0u) << moves;  // else: no action (it is arrived)
    w.Step({3});
    const DroneState& d = w.drones()[0];
    EXPECT_EQ(d.pos.node, moves ? 3 : 2) << moves;
    EXPECT_EQ(d.status, DroneStatus::kArrived);  // idle again on arrival
    EXPECT_EQ(d.goal, d.pos.node);
    EXPECT_EQ(LifelongOf(w)->phase(0), OrderPhase::kIdle);
    EXPECT_EQ(LifelongOf(w)->stats().idle_drone_steps, 1);
    EXPECT_EQ(LifelongOf(w)->stats().delivered, 0);
  }
}

}  // namespace
}  // namespace skylane
