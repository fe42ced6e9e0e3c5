// The DRP rule set: continuous flight, rounding, waits, pinned goals, collisions, observations.
#include "common/drp/drp_episode.h"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "common/core/rules.h"
#include "common/core/world.h"
#include "common/drp/world_factory.h"
#include "drp_line.h"

namespace skylane {
namespace {

TEST(DrpEpisode, FliesFiveUnitsAStepAndArrivesExactly) {
  DrpEpisode e(Line({{0, 0}, {12, 0}}), DrpConfig{});
  e.Reset({0}, {1});
  const NodeId go = 1;
  e.Step(&go);
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 5.0);
  EXPECT_EQ(e.drones()[0].at, kNoNode);
  EXPECT_EQ(e.rewards()[0], -5.0);  // move: -1 x speed
  e.Step(&go);
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 10.0);
  EXPECT_FALSE(e.done());
  e.Step(&go);  // 2 units left: arrives, the rest of the step is lost
  EXPECT_EQ(e.drones()[0].at, 1);
  EXPECT_EQ(e.rewards()[0], 100.0);
  EXPECT_DOUBLE_EQ(e.drones()[0].distance, 12.0);
  EXPECT_EQ(e.drones()[0].arrival_step, 3);
  EXPECT_TRUE(e.done());
  EXPECT_EQ(e.outcome(), DrpOutcome::kGoal);
  EXPECT_THROW(e.Step(&go), std::logic_error);
}

TEST(DrpEpisode, UnavailableActionsWaitAlsoMidEdge) {
  DrpEpisode e(Line({{0, 0}, {20, 0}, {40, 0}}), DrpConfig{});
  e.Reset({0}, {2});
  NodeId a = 0;  // its own node: wait
  e.Step(&a);
  EXPECT_EQ(e.rewards()[0], -50.0);  // wait: -10 x speed
  EXPECT_EQ(e.drones()[0].wait, 1.0);
  a = 2;  // not a neighbour of node 0: wait
  e.Step(&a);
  EXPECT_EQ(e.drones()[0].wait, 2.0);
  a = 1;
  e.Step(&a);
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 5.0);
  std::vector<NodeId> avail;
  e.AvailActions(0, &avail);
  EXPECT_EQ(avail, std::vector<NodeId>{1});  // on an edge: only its far end
  a = 0;                                     // unavailable on the edge: waits in the middle of it
  e.Step(&a);
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 5.0);
  EXPECT_EQ(e.rewards()[0], -50.0);
  EXPECT_EQ(e.drones()[0].wait, 3.0);
}

TEST(DrpEpisode, RoundingCanLandOnANodeWithoutArriving) {
  // Node 1 is 5.006 away: the 5-unit move rounds to (3.01, 4.0), exactly node 1's point.
  DrpEpisode e(Line({{0, 0}, {3.01, 4.0}, {3.01, 20.0}}), DrpConfig{});
  e.Reset({0}, {2});
  const NodeId go = 1;
  e.Step(&go);
  const DrpDrone& d = e.drones()[0];
  EXPECT_EQ(d.at, 1);                 // its point alone says it is AT node 1
  EXPECT_EQ(d.start, 0);              // but the move was no arrival: start stays
  EXPECT_DOUBLE_EQ(d.distance, 5.0);  // a full 5-unit move, not 5.006
  // ... and the reference's one-hot is the edge's (no arrival wrote it): get_pos_list says "e"
  // with current_start 0 and current_goal 1, as the reference does.
  const DrpPlace p = e.Place(0);
  EXPECT_TRUE(p.on_edge);
  EXPECT_EQ(p.edge_a, 0);
  EXPECT_EQ(p.edge_b, 1);
  EXPECT_EQ(p.current_start, 0);
  EXPECT_EQ(p.current_goal, 1);
  std::vector<NodeId> avail;
  e.AvailActions(0, &avail);
  EXPECT_EQ(avail, (std::vector<NodeId>{1, 0, 2}));  // node 1 and its neighbours
}

// Case D of docs/DRP.md: after such a landing the drone turns back. Its 5-unit move toward node 0
// (5.006 away) rounds onto node 0 again, with rate round(0 / (0 + 5.006), 2) = 0; the reference
// writes r at the target and then 1 - r at current_start, the same entry: 1.0 at node 0 alone,
// so get_pos_list says "n" at 0, while current_goal stays 0 (no arrival cleared it).
TEST(DrpEpisode, TurningBackAfterALandingWritesOneMinusRateOnCurrentStart) {
  DrpEpisode e(Line({{0, 0}, {3.01, 4.0}, {3.01, 20.0}}), DrpConfig{});
  e.Reset({0}, {2});
  NodeId go = 1;
  e.Step(&go);
  go = 0;
  e.Step(&go);
  const DrpDrone& d = e.drones()[0];
  EXPECT_EQ(d.x, 0.0);
  EXPECT_EQ(d.y, 0.0);
  EXPECT_EQ(d.start, 0);
  EXPECT_EQ(d.current_goal, 0);
  EXPECT_EQ(e.rewards()[0], -5.0);  // a move
  const DrpPlace p = e.Place(0);
  EXPECT_FALSE(p.on_edge);
  EXPECT_EQ(p.node, 0);
  std::vector<double> obs;
  e.Observation(0, &obs);
  EXPECT_EQ(obs, (std::vector<double>{1.0, 0.0, 0.0, 0.0, 0.0, 1.0}));
}

TEST(DrpEpisode, ObservationUsesTheReferenceRateQuirk) {
  DrpEpisode e(Line({{0, 0}, {12, 0}}), DrpConfig{});
  e.Reset({0}, {1});
  const NodeId go = 1;
  e.Step(&go);
  std::vector<double> obs;
  e.Observation(0, &obs);
  // r = round(d_s / (d_s + d_g), 2) with d_s = 5 after the move, d_g = 12 before it: 0.29.
  ASSERT_EQ(obs.size(), 4u);
  EXPECT_DOUBLE_EQ(obs[1], 0.29);
  EXPECT_DOUBLE_EQ(obs[0], 1.0 - 0.29);
  EXPECT_EQ(obs[3], 1.0);  // the goal half
}

TEST(DrpEpisode, CloserThanTheSpeedCollidesAndEndsTheEpisode) {
  DrpEpisode e(Line({{0, 0}, {20, 0}}), DrpConfig{});
  e.Reset({0, 1}, {1, 0});
  std::vector<NodeId> a = {1, 0};
  e.Step(a.data());  // 5 and 15: 10 apart
  EXPECT_FALSE(e.collided());
  e.Step(a.data());  // both would be at 10: collision, moves not applied
  EXPECT_TRUE(e.collided());
  EXPECT_TRUE(e.done());
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 5.0);
  EXPECT_DOUBLE_EQ(e.drones()[1].x, 15.0);
  EXPECT_EQ(e.rewards(), (std::vector<double>{-50.0, -50.0}));
  EXPECT_DOUBLE_EQ(e.drones()[0].distance, 10.0);  // the rejected move still counts
  EXPECT_EQ(e.outcome(), DrpOutcome::kCollision);
}

TEST(DrpEpisode, BouncebackRejectsTheMovesAndClearsEveryDoneFlag) {
  DrpConfig config;
  config.collision = DrpCollision::kBounceback;
  DrpEpisode e(Line({{0, 0}, {4, 0}, {30, 0}}), config);
  e.Reset({1, 2}, {0, 1});
  std::vector<NodeId> a = {0, 1};
  e.Step(a.data());  // drone 0 reaches its goal (4 away); drone 1 flies to 25
  EXPECT_TRUE(e.drones()[0].done);
  for (int k = 0; k < 3; ++k) e.Step(a.data());  // drone 1 at 20, 15, 10
  EXPECT_FALSE(e.collided());
  e.Step(a.data());  // drone 1 would be at 5: 5 from drone 0 is not closer than 5
  EXPECT_FALSE(e.collided());
  e.Step(a.data());  // it would be on node 1 at 4, 4 from the parked drone 0: collision
  EXPECT_TRUE(e.collided());
  EXPECT_FALSE(e.done());
  EXPECT_FALSE(e.drones()[0].done);  // the parked drone is never done again
  EXPECT_DOUBLE_EQ(e.drones()[1].x, 5.0);
  EXPECT_EQ(e.rewards()[0], -50.0);  // parked drones get the collision reward too
  while (!e.done()) e.Step(a.data());
  EXPECT_EQ(e.step(), 100);  // runs to the step limit
  EXPECT_TRUE(e.timeup());
  EXPECT_EQ(e.outcome(), DrpOutcome::kCollision);
}

// The log's result is decided by the last step alone: a bounceback episode whose collisions
// stopped before the step limit ends `timeup`.
TEST(DrpEpisode, BouncebackWhoseCollisionsStoppedEndsTimeup) {
  DrpConfig config;
  config.collision = DrpCollision::kBounceback;
  DrpEpisode e(Line({{0, 0}, {4, 0}, {30, 0}}), config);
  e.Reset({1, 2}, {0, 1});
  std::vector<NodeId> a = {0, 1};
  for (int k = 0; k < 6; ++k) e.Step(a.data());  // the sixth step collides (as above)
  ASSERT_TRUE(e.collided());
  a = {0, 2};  // drone 1, mid-edge toward node 1, asks for node 2: it waits there
  while (!e.done()) {
    e.Step(a.data());
    EXPECT_FALSE(e.collided());
    EXPECT_FALSE(e.goal());
  }
  EXPECT_EQ(e.step(), 100);
  EXPECT_EQ(e.collisions(), 1);
  EXPECT_EQ(e.outcome(), DrpOutcome::kTimeup);
  EXPECT_STREQ(ToString(e.outcome()), "timeup");
}

// info.goal needs every done flag: once a bounceback collision cleared a parked drone's flag,
// it never holds again, even when every drone ends on its goal.
TEST(DrpEpisode, GoalNeedsEveryDoneFlagNotOnlyEveryDroneAtItsGoal) {
  auto g = std::make_shared<Graph>(5.0);
  for (auto [x, y] : std::vector<std::pair<double, double>>{{0, 0}, {0, -4}, {8, 0}, {30, 0}}) {
    g->AddNode(Node{"", x, y});
  }
  g->AddEdge(1, 0, 4.0);   // D - A
  g->AddEdge(0, 2, 8.0);   // A - B
  g->AddEdge(2, 3, 22.0);  // B - C
  DrpConfig config;
  config.collision = DrpCollision::kBounceback;
  DrpEpisode e(g, config);
  e.Reset({1, 2}, {0, 3});
  std::vector<NodeId> a = {0, 2};
  e.Step(a.data());  // drone 0 parks at A; drone 1 waits at B, 8 away
  ASSERT_TRUE(e.drones()[0].done);
  a = {0, 0};
  e.Step(a.data());  // drone 1 would be 3 from A: collision, drone 0's flag cleared
  ASSERT_TRUE(e.collided());
  EXPECT_FALSE(e.drones()[0].done);
  a = {0, 3};
  for (int k = 0; k < 5; ++k) e.Step(a.data());  // 22 units to C: 5 steps
  EXPECT_EQ(e.drones()[1].arrival_step, 7);
  EXPECT_TRUE(e.AllReached());
  EXPECT_FALSE(e.goal());
  EXPECT_FALSE(e.done());
  while (!e.done()) e.Step(a.data());
  EXPECT_EQ(e.step(), 100);
  EXPECT_FALSE(e.goal());
  EXPECT_EQ(e.outcome(), DrpOutcome::kTimeup);  // the last step: no goal, no collision

  WorldConfig wc;
  wc.rules = RuleSetKind::kDrp;
  DrpConfig bounce;
  bounce.collision = DrpCollision::kBounceback;
  World w = MakeWorld(g, wc, bounce);
  w.Reset(Task{{1, 2}, {0, 3}});
  w.Step({0, 2});
  w.Step({0, 0});
  StepResult r;
  while (!w.done()) r = w.Step({0, 3});
  EXPECT_FALSE(r.terminated);  // the step limit ended it, not the goal
  EXPECT_TRUE(r.truncated);
}

// A drone placed on its goal at reset is pinned by its point (it has not arrived: no +100, no
// done flag); the reference's reward() pays it 0 per step, as a parked drone.
TEST(DrpEpisode, ADroneStartingOnItsGoalIsPinned) {
  DrpConfig config;
  config.time_limit = 3;
  DrpEpisode e(Line({{0, 0}, {12, 0}}), config);
  e.Reset({0}, {0});
  EXPECT_TRUE(e.Pinned(0));
  std::vector<NodeId> avail;
  e.AvailActions(0, &avail);
  EXPECT_EQ(avail, std::vector<NodeId>{0});
  EXPECT_FALSE(e.IsAvailable(0, 1));
  const NodeId leave = 1;
  e.Step(&leave);  // asks to leave: it stays
  EXPECT_EQ(e.drones()[0].at, 0);
  EXPECT_DOUBLE_EQ(e.drones()[0].x, 0.0);
  EXPECT_EQ(e.rewards()[0], 0.0);
  EXPECT_EQ(e.drones()[0].wait, 1.0);
  EXPECT_FALSE(e.drones()[0].reached);
  EXPECT_FALSE(e.drones()[0].done);
  e.Step(&leave);
  e.Step(&leave);
  EXPECT_TRUE(e.done());
  EXPECT_EQ(e.outcome(), DrpOutcome::kTimeup);

  WorldConfig wc;
  wc.rules = RuleSetKind::kDrp;
  World w = MakeWorld(Line({{0, 0}, {12, 0}}), wc);
  w.Reset(Task{{0}, {0}});
  std::vector<NodeId> legal;
  LegalActions(w, 0, &legal);
  EXPECT_EQ(legal, std::vector<NodeId>{0});
}

TEST(DrpEpisode, ParkedDronesStayPinned) {
  DrpEpisode e(Line({{0, 0}, {4, 0}, {30, 0}}), DrpConfig{});
  e.Reset({1, 2}, {0, 1});
  std::vector<NodeId> a = {0, 2};
  e.Step(a.data());
  std::vector<NodeId> avail;
  e.AvailActions(0, &avail);
  EXPECT_EQ(avail, std::vector<NodeId>{0});
  a = {1, 2};  // asks to leave: it stays, rewarded 0
  e.Step(a.data());
  EXPECT_EQ(e.drones()[0].at, 0);
  EXPECT_EQ(e.rewards()[0], 0.0);
}

TEST(DrpEpisode, RejectsBadTasks) {
  DrpEpisode e(Line({{0, 0}, {12, 0}}), DrpConfig{});
  EXPECT_THROW(e.Reset({0, 1}, {1}), std::invalid_argument);
  EXPECT_THROW(e.Reset({0}, {7}), std::invalid_argument);
  EXPECT_THROW(DrpEpisode(nullptr, DrpConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
