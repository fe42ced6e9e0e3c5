// Tests of the world rules (docs/WORLD.md), one rule per test, on tiny hand-made maps.
#include "common/core/world.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/core/task.h"

namespace skylane {
namespace {

// A path 0-1-2-...-(n-1) with unit-step edges (step_length 1, cost 1).
std::shared_ptr<Graph> Line(int n, double cost = 1.0) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < n; ++i) g->AddNode(Node{std::to_string(i), double(i), 0});
  for (int i = 0; i + 1 < n; ++i) g->AddEdge(i, i + 1, cost);
  return g;
}

bool HasEvent(const StepResult& r, EventType t, DroneId d) {
  for (const auto& e : r.events) {
    if (e.type == t && (e.drone == d || e.other == d)) return true;
  }
  return false;
}

TEST(StepsFor, CeilWithFloorOfOne) {
  EXPECT_EQ(StepsFor(0.3, 1.0), 1);
  EXPECT_EQ(StepsFor(10.0, 5.0), 2);
  EXPECT_EQ(StepsFor(10.0001, 5.0), 3);
  EXPECT_EQ(StepsFor(4.9, 5.0), 1);
  EXPECT_EQ(StepsFor(0.1 + 0.2, 0.1), 3);  // 3.0000000000000004 is 3 steps, not 4
}

TEST(StepsFor, RefusesCostsBeyondTheEdgeLimitBeforeConversion) {
  EXPECT_EQ(StepsFor(kMaxEdgeSteps, 1.0), kMaxEdgeSteps);
  for (double cost : {1e300, 4.67e9, 2e9, 5e8, kMaxEdgeSteps + 1.0}) {
    try {
      StepsFor(cost, 1.0);
      ADD_FAILURE() << cost;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("limit of 100000 steps per edge"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(StepsFor(std::nan(""), 1.0), std::invalid_argument);
  EXPECT_THROW(StepsFor(1.0, 0.0), std::invalid_argument);
}

TEST(Graph, EdgeStepLimitsHoldWhenTheStepLengthChanges) {
  Graph g(1.0);
  g.AddNode({});
  g.AddNode({});
  EXPECT_THROW(g.AddEdge(0, 1, 5e8), std::invalid_argument);
  g.AddEdge(0, 1, 1000.0);
  EXPECT_EQ(g.TotalSteps(), 1000);
  EXPECT_THROW(g.SetStepLength(1e-3), std::invalid_argument);  // 1e6 steps
  EXPECT_EQ(g.edge(0).steps, 1000);                            // unchanged after the throw
  EXPECT_DOUBLE_EQ(g.step_length(), 1.0);
  g.SetStepLength(10.0);
  EXPECT_EQ(g.edge(0).steps, 100);
  EXPECT_EQ(g.TotalSteps(), 100);
}

TEST(World, MaxStepsIsBounded) {
  auto g = std::make_shared<Graph>(1.0);
  g->AddNode({});
  g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  EXPECT_THROW(World(g, WorldConfig{.vanish_at_goal = true,
                                    .on_collision = CollisionMode::kEndEpisode,
                                    .max_steps = kMaxEpisodeSteps + 1}),
               std::invalid_argument);
  EXPECT_NO_THROW(World(g, WorldConfig{.vanish_at_goal = true,
                                       .on_collision = CollisionMode::kEndEpisode,
                                       .max_steps = kMaxEpisodeSteps}));
}

TEST(World, VertexCollisionWhenTwoDronesEndAtOneNode) {
  World w(Line(3));
  w.Reset(Task{{0, 2}, {2, 0}});
  const StepResult r = w.Step({1, 1});
  ASSERT_EQ(r.collisions, 1);
  EXPECT_EQ(r.events[0].type, EventType::kVertexCollision);
  EXPECT_EQ(r.events[0].node, 1);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.drones()[0].status, DroneStatus::kCrashed);
  EXPECT_DOUBLE_EQ(r.team_reward, -2.0 - 1.0);
}

TEST(World, HeadOnOnALongEdge) {
  auto g = std::make_shared<Graph>(1.0);
  g->AddNode({});
  g->AddNode({});
  g->AddEdge(0, 1, 4.0);  // 4 steps
  World w(g);
  w.Reset(Task{{0, 1}, {1, 0}});
  const StepResult r = w.Step({1, 0});
  EXPECT_EQ(r.collisions, 1);
  EXPECT_EQ(r.events[0].type, EventType::kEdgeCollision);
}

TEST(World, HeadOnWhenOneEntersWhileTheOtherIsMidEdge) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 3; ++i) g->AddNode({});
  g->AddEdge(0, 1, 3.0);
  g->AddEdge(1, 2, 1.0);
  World w(g);
  w.Reset(Task{{0, 2}, {2, 0}});
  StepResult r = w.Step({1, 2});  // drone 0 enters 0->1 (3 steps), drone 1 waits at 2
  EXPECT_EQ(r.collisions, 0);
  r = w.Step({kNoNode, 1});  // drone 1 to node 1 (1 step)
  EXPECT_EQ(r.collisions, 0);
  r = w.Step({kNoNode, 0});  // drone 0 finishes 0->1 while drone 1 starts 1->0: both on the edge
  ASSERT_EQ(r.collisions, 1);
  EXPECT_EQ(r.events[0].type, EventType::kEdgeCollision);
}

TEST(World, OneStepSwapIsAHeadOnCollision) {
  World w(Line(2));
  w.Reset(Task{{0, 1}, {1, 0}});
  const StepResult r = w.Step({1, 0});
  ASSERT_EQ(r.collisions, 1);
  EXPECT_EQ(r.events[0].type, EventType::kEdgeCollision);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.arrived(), 0);  // crashed drones do not arrive
}

TEST(World, SameDirectionOnOneEdgeNeverCollides) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 2, 3.0);
  g->AddEdge(2, 3, 1.0);
  World w(g);
  w.Reset(Task{{1, 0}, {3, 2}});
  int collisions = 0;
  collisions += w.Step({2, 1}).collisions;        // 0 enters 1->2; 1 reaches 1
  collisions += w.Step({kNoNode, 2}).collisions;  // 1 enters 1->2 behind 0
  collisions += w.Step({kNoNode, kNoNode}).collisions;
  StepResult r = w.Step({3, kNoNode});  // 0 reached 2 last step; now to 3. 1 reaches 2 (goal)
  collisions += r.collisions;
  EXPECT_EQ(collisions, 0);
  EXPECT_TRUE(w.done());
  EXPECT_EQ(w.arrived(), 2);
}

TEST(World, MultiStepEdgeTakesKSteps) {
  auto g = std::make_shared<Graph>(5.0);
  g->AddNode({});
  g->AddNode({});
  g->AddEdge(0, 1, 12.0);  // ceil(12/5) = 3 steps
  World w(g);
  w.Reset(Task{{0}, {1}});
  StepResult r = w.Step({1});
  EXPECT_TRUE(w.drones()[0].pos.OnEdge());
  EXPECT_EQ(w.drones()[0].pos.progress, 1);
  EXPECT_EQ(w.drones()[0].pos.edge_steps, 3);
  r = w.Step({0});  // ignored: on an edge it can only go forward
  EXPECT_EQ(w.drones()[0].pos.progress, 2);
  r = w.Step({0});
  EXPECT_FALSE(w.drones()[0].pos.OnEdge());
  EXPECT_EQ(w.drones()[0].pos.node, 1);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.team_cost(), 3);
}

TEST(World, DroneOnEdgeIgnoresItsAction) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 3; ++i) g->AddNode({});
  g->AddEdge(0, 1, 2.0);
  g->AddEdge(0, 2, 1.0);
  World w(g);
  w.Reset(Task{{0}, {1}});
  w.Step({1});
  const StepResult r = w.Step({2});  // would be a neighbour of 0, but the drone is on 0->1
  EXPECT_TRUE(r.events.size() == 1 && r.events[0].type == EventType::kArrived);
  EXPECT_EQ(w.drones()[0].pos.node, 1);
}

TEST(World, NonNeighbourActionWaitsAndOutOfRangeIsFlagged) {
  World w(Line(4));
  w.Reset(Task{{0}, {3}});
  StepResult r = w.Step({2});  // not adjacent to 0: wait, no event
  EXPECT_EQ(w.drones()[0].pos.node, 0);
  EXPECT_TRUE(r.events.empty());
  r = w.Step({0});  // itself: wait
  EXPECT_EQ(w.drones()[0].pos.node, 0);
  r = w.Step({17});  // out of range: wait and flagged
  EXPECT_EQ(w.drones()[0].pos.node, 0);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].type, EventType::kInvalidAction);
  EXPECT_EQ(r.events[0].node, 17);
  r = w.Step({-5});
  EXPECT_EQ(r.events.at(0).type, EventType::kInvalidAction);
  EXPECT_EQ(w.drones()[0].cost, 4);  // waiting costs one per step
}

TEST(World, VanishAtGoalFreesTheNode) {
  World w(Line(3));
  w.Reset(Task{{0, 2}, {1, 0}});
  StepResult r = w.Step({1, 2});  // drone 0 arrives at 1 and vanishes; drone 1 waits
  EXPECT_TRUE(HasEvent(r, EventType::kArrived, 0));
  r = w.Step({kNoNode, 1});  // drone 1 flies through node 1: free
  EXPECT_EQ(r.collisions, 0);
  r = w.Step({kNoNode, 0});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.arrived(), 2);
}

TEST(World, StayAtGoalBlocksTheNode) {
  World w(Line(3), WorldConfig{.vanish_at_goal = false});
  w.Reset(Task{{0, 2}, {1, 0}});
  w.Step({1, 2});
  const StepResult r = w.Step({kNoNode, 1});  // drone 1 enters the parked drone's node
  EXPECT_EQ(r.collisions, 1);
  EXPECT_EQ(w.drones()[0].status, DroneStatus::kArrived);  // the parked drone keeps its arrival
  EXPECT_EQ(w.drones()[1].status, DroneStatus::kCrashed);
}

TEST(World, RemoveDronesModeGoesOn) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 5; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 2, 1.0);
  g->AddEdge(3, 4, 1.0);
  g->AddEdge(2, 3, 1.0);
  World w(g, WorldConfig{.on_collision = CollisionMode::kRemoveDrones});
  w.Reset(Task{{0, 2, 3}, {2, 0, 4}});
  StepResult r = w.Step({1, 1, 4});  // 0 and 1 collide at node 1; drone 2 arrives at 4
  EXPECT_EQ(r.collisions, 1);
  EXPECT_TRUE(r.terminated);  // nobody is left active
  EXPECT_EQ(w.arrived(), 1);
  w.Reset(Task{{0, 2, 4}, {2, 0, 3}});
  r = w.Step({1, 1, 4});  // collision; drone 2 waits at 4 and goes on
  EXPECT_FALSE(r.terminated);
  EXPECT_FALSE(w.done());
  r = w.Step({0, 0, 3});
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.drones()[2].status, DroneStatus::kArrived);
  // The removed drones do not block node 1 anymore and pay nothing more.
  EXPECT_EQ(w.drones()[0].cost, 1);
}

TEST(World, TruncationAtMaxSteps) {
  World w(Line(3), WorldConfig{.max_steps = 3});
  w.Reset(Task{{0}, {2}});
  EXPECT_FALSE(w.Step({0}).truncated);
  EXPECT_FALSE(w.Step({0}).truncated);
  const StepResult r = w.Step({0});
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_THROW(w.Step({0}), std::logic_error);
}

TEST(World, RewardsAndTeamCostOfAScriptedEpisode) {
  // A line 0-1-2-3 with a 2-step spur 1-4: A flies 0->3, B waits at 4 and then flies 4->1->0.
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 5; ++i) g->AddNode({});
  g->AddEdge(0, 1, 1.0);
  g->AddEdge(1, 2, 1.0);
  g->AddEdge(2, 3, 1.0);
  g->AddEdge(1, 4, 2.0);  // 2 steps
  World w(g);
  w.Reset(Task{{0, 4}, {3, 0}});
  double team = 0;
  std::vector<double> per(2, 0);
  auto step = [&](std::vector<NodeId> a) {
    StepResult r = w.Step(a);
    team += r.team_reward;
    for (int i = 0; i < 2; ++i) per[i] += r.rewards[i];
    return r;
  };
  step({1, 4});  // A at 1; B waits at 4
  step({2, 4});  // A at 2; B waits
  step({3, 1});  // A arrives at 3 (+1); B enters 4->1
  EXPECT_EQ(w.NumActive(), 1);
  step({kNoNode, kNoNode});           // B reaches 1
  StepResult r = step({kNoNode, 0});  // B arrives at 0
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(w.drones()[0].cost, 3);
  EXPECT_EQ(w.drones()[1].cost, 5);
  EXPECT_EQ(w.team_cost(), 8);
  EXPECT_DOUBLE_EQ(team, -8.0 + 2.0);
  EXPECT_DOUBLE_EQ(per[0], -3.0 + 1.0);
  EXPECT_DOUBLE_EQ(per[1], -5.0 + 1.0);
}

TEST(World, NumberOfDronesMayChangeBetweenEpisodes) {
  World w(Line(6));
  w.Reset(Task{{0, 5}, {1, 4}});
  EXPECT_EQ(w.NumDrones(), 2);
  w.Reset(Task{{0, 2, 5}, {1, 3, 4}});
  EXPECT_EQ(w.NumDrones(), 3);
  EXPECT_THROW(w.Step({1, 3}), std::invalid_argument);
  w.Step({1, 3, 4});
  EXPECT_TRUE(w.done());
}

TEST(World, InvalidTasksAreRejected) {
  World w(Line(3));
  EXPECT_THROW(w.Reset(Task{{0, 0}, {1, 2}}), std::invalid_argument);  // shared start
  EXPECT_THROW(w.Reset(Task{{0, 1}, {2, 2}}), std::invalid_argument);  // shared goal
  EXPECT_THROW(w.Reset(Task{{0}, {0}}), std::invalid_argument);        // start == goal
  EXPECT_THROW(w.Reset(Task{{0}, {9}}), std::invalid_argument);        // unknown node
  EXPECT_THROW(w.Reset(Task{{0, 1}, {2}}), std::invalid_argument);     // size mismatch
}

TEST(Task, ReproducibleFromSeedAndEpisodeAlone) {
  const Task a = GenerateTask(43, 3, 7, 1234);
  // Drawing other episodes in between changes nothing.
  for (int k = 0; k < 100; ++k) GenerateTask(43, 3, 7, k);
  EXPECT_EQ(GenerateTask(43, 3, 7, 1234), a);
  EXPECT_NE(GenerateTask(43, 3, 7, 1235), a);
  EXPECT_NE(GenerateTask(43, 3, 8, 1234), a);
}

TEST(Task, GeneratedTasksAreValid) {
  for (int nodes : {2, 3, 9, 43}) {
    for (int drones = 1; drones <= std::min(nodes, 5); ++drones) {
      for (uint64_t k = 0; k < 200; ++k) {
        const Task t = GenerateTask(nodes, drones, 42, k);
        ASSERT_EQ(ValidateTask(t, nodes), "")
            << nodes << " nodes, " << drones << " drones, k=" << k;
      }
    }
  }
  EXPECT_THROW(GenerateTask(3, 4, 1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace skylane

namespace skylane {
namespace {

// Reset(drones, step) puts a second world in the first one's mid-episode state (a drone halfway
// along a 4-step edge, another waiting): from there both step alike, collision included.
TEST(World, ResetFromAStateContinuesLikeTheWorldItCopies) {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 3; ++i) g->AddNode({});
  g->AddEdge(0, 1, 4.0);  // 4 steps
  g->AddEdge(1, 2, 1.0);
  WorldConfig wc;
  wc.max_steps = 50;
  World a(g, wc);
  a.Reset(Task{{0, 2}, {2, 0}});
  a.Step({1, 2});
  a.Step({1, 2});
  ASSERT_TRUE(a.drones()[0].pos.OnEdge());
  World b(g, wc);
  b.Reset(a.drones(), a.step());
  EXPECT_EQ(b.step(), a.step());
  EXPECT_FALSE(b.done());
  EXPECT_EQ(b.task(), (Task{{0, 2}, {2, 0}}));
  for (int t = 0; t < 3 && !a.done(); ++t) {
    const std::vector<NodeId> actions = {1, t < 1 ? 2 : 1};  // drone 1 then flies into node 1
    const StepResult ra = a.Step(actions);
    const StepResult rb = b.Step(actions);
    EXPECT_EQ(ra.collisions, rb.collisions) << t;
    EXPECT_EQ(ra.team_reward, rb.team_reward) << t;
    EXPECT_EQ(a.drones().size(), b.drones().size());
    for (size_t i = 0; i < a.drones().size(); ++i) {
      EXPECT_EQ(a.drones()[i].pos, b.drones()[i].pos) << t;
      EXPECT_EQ(a.drones()[i].status, b.drones()[i].status) << t;
    }
    EXPECT_EQ(a.done(), b.done()) << t;
  }
  std::vector<DroneState> off = a.drones();
  off[0].pos.node = 7;
  EXPECT_THROW(b.Reset(off, 0), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
