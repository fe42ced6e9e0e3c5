// The search module: coll(V) values on hand-made situations, the priority rule, corridor
// passing, and collision-free, high-goal-rate episodes on the shipped maps.
#include "common/policy/search_policy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/maps/map_file.h"
#include "common/paths/path_checker.h"
#include "common/policy/episode_runner.h"
#include "graph_fixtures.h"

namespace skylane {
namespace {

std::shared_ptr<const ShortestPaths> Paths(std::shared_ptr<Graph> g) {
  return std::make_shared<const ShortestPaths>(std::move(g));
}

using testing_fixtures::MakeGraph;

DroneState At(NodeId node, NodeId goal) {
  DroneState d;
  d.pos = Position{node, kNoNode, 0, 0};
  d.start = node;
  d.goal = goal;
  return d;
}

DroneState OnEdge(NodeId from, NodeId to, int progress, int k, NodeId goal) {
  DroneState d;
  d.pos = Position{from, to, progress, k};
  d.start = from;
  d.goal = goal;
  return d;
}

Observation Obs(const std::vector<DroneState>& drones, DroneId self) {
  return Observation{self, 0, std::span<const DroneState>(drones)};
}

// 0 -1- 1 -1- 3 and 0 -3- 2 -1- 3 (numbers are steps); 4 hangs off 1.
std::shared_ptr<Graph> Diamond() {
  return MakeGraph(5, {{0, 1, 1.0}, {1, 3, 1.0}, {0, 2, 3.0}, {2, 3, 1.0}, {1, 4, 1.0}});
}

TEST(SearchPolicy, CollOnPathNeighbourDetourWaitAndNonAdjacent) {
  for (SearchRule rule : {SearchRule::kPaper, SearchRule::kImproved}) {
    SearchPolicy p(Paths(Diamond()), SearchConfig{0.0, true, rule});
    EXPECT_DOUBLE_EQ(p.beta(), 7.0);  // 2 * longest edge (3 steps) + 1
    const std::vector<DroneState> drones{At(0, 3)};
    const std::vector<double> vc = p.Coll(Obs(drones, 0));
    ASSERT_EQ(vc.size(), 5u);
    EXPECT_DOUBLE_EQ(vc[1], 0.0);                     // on the shortest path 0-1-3
    EXPECT_DOUBLE_EQ(vc[2], -(3.0 + 1.0 - 2.0) / 7);  // detour: extra = k + d(2,3) - d(0,3)
    EXPECT_DOUBLE_EQ(vc[0], -1.0 / 7);                // waiting: extra = 1
    EXPECT_DOUBLE_EQ(vc[3], -1.0);                    // not adjacent
    EXPECT_DOUBLE_EQ(vc[4], -1.0);
    EXPECT_EQ(p.Act(Obs(drones, 0)), 1);
  }
}

TEST(SearchPolicy, ExplicitBetaScalesThePenalty) {
  SearchPolicy p(Paths(Diamond()), SearchConfig{10.0, true, SearchRule::kImproved});
  const std::vector<DroneState> drones{At(0, 3)};
  const std::vector<double> vc = p.Coll(Obs(drones, 0));
  EXPECT_DOUBLE_EQ(vc[2], -0.2);
  EXPECT_DOUBLE_EQ(vc[0], -0.1);
}

TEST(SearchPolicy, BlockedByADroneOnTheNearestEdge) {
  // Drone 1 flies 1 -> 0 (toward drone 0's node) on a 2-step edge.
  auto g = MakeGraph(4, {{0, 1, 2.0}, {1, 3, 1.0}, {0, 2, 2.0}, {2, 3, 2.0}});
  for (SearchRule rule : {SearchRule::kPaper, SearchRule::kImproved}) {
    SearchPolicy p(Paths(g), SearchConfig{0.0, true, rule});
    const std::vector<DroneState> drones{At(0, 3), OnEdge(1, 0, 1, 2, 2)};
    const std::vector<double> vc = p.Coll(Obs(drones, 0));
    EXPECT_DOUBLE_EQ(vc[1], -1.0) << ToString(rule);  // head-on: blocked
    EXPECT_LT(vc[2], 0.0);
    EXPECT_GT(vc[2], -1.0);
    // The detour (extra 1) ties with waiting (extra 1): the paper rule takes the lower id (wait),
    // the improved rule prefers moving.
    EXPECT_EQ(p.Act(Obs(drones, 0)), rule == SearchRule::kPaper ? 0 : 2) << ToString(rule);
  }
}

TEST(SearchPolicy, BlockedByADroneAtTheNeighbour) {
  // Drone 1 sits at 1 (goal 2, 2 steps away: a priority tie, so drone 0 decides first).
  const std::vector<DroneState> drones{At(0, 3), At(1, 2)};
  SearchPolicy paper(Paths(Diamond()), SearchConfig{0.0, true, SearchRule::kPaper});
  EXPECT_DOUBLE_EQ(paper.Coll(Obs(drones, 0))[1], -1.0);
  EXPECT_EQ(paper.Act(Obs(drones, 0)), 0);
  // A drone that stays (parked at its goal, stay-at-goal mode) blocks under both rules.
  std::vector<DroneState> parked{At(0, 3), At(1, 1)};
  parked[1].status = DroneStatus::kArrived;
  for (SearchRule rule : {SearchRule::kPaper, SearchRule::kImproved}) {
    SearchPolicy p(Paths(Diamond()), SearchConfig{0.0, false, rule});
    EXPECT_DOUBLE_EQ(p.Coll(Obs(parked, 0))[1], -1.0) << ToString(rule);
  }
}

TEST(SearchPolicy, ImprovedRuleFollowsADroneThatLeaves) {
  // Drone 1 at 1 heads to 4 (1 step, higher priority) and leaves 1 this step: drone 0 may follow.
  const std::vector<DroneState> drones{At(0, 3), At(1, 4)};
  SearchPolicy p(Paths(Diamond()), {});
  EXPECT_EQ(p.Act(Obs(drones, 1)), 4);
  const std::vector<double> vc = p.Coll(Obs(drones, 0));
  EXPECT_DOUBLE_EQ(vc[1], 0.0);
  EXPECT_EQ(p.Act(Obs(drones, 0)), 1);
}

TEST(SearchPolicy, BlockedByAHigherPriorityDroneEnteringTheNode) {
  // Star around 1: 0-1, 4-1, 1-3 (all 1 step), plus 3-2. Drone 0: 0 -> 2 (3 steps);
  // drone 1: 4 -> 3 (2 steps, higher priority). Both want node 1 now.
  auto g = MakeGraph(5, {{0, 1, 1.0}, {4, 1, 1.0}, {1, 3, 1.0}, {3, 2, 1.0}});
  for (SearchRule rule : {SearchRule::kPaper, SearchRule::kImproved}) {
    SearchPolicy p(Paths(g), SearchConfig{0.0, true, rule});
    const std::vector<DroneState> drones{At(0, 2), At(4, 3)};
    EXPECT_LT(p.Priority(Obs(drones, 0), 1), p.Priority(Obs(drones, 0), 0));
    const std::vector<double> low = p.Coll(Obs(drones, 0));
    const std::vector<double> high = p.Coll(Obs(drones, 1));
    EXPECT_DOUBLE_EQ(low[1], -1.0) << ToString(rule);
    EXPECT_DOUBLE_EQ(high[1], 0.0) << ToString(rule);
    EXPECT_EQ(p.Act(Obs(drones, 1)), 1);
    EXPECT_EQ(p.Act(Obs(drones, 0)), 0);  // waits: its only neighbour is taken
    EXPECT_DOUBLE_EQ(low[0], -1.0 / p.beta());
  }
}

TEST(SearchPolicy, PriorityIsFewerRemainingStepsThenLowerId) {
  auto g = MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {3, 4, 1.0}, {4, 5, 1.0}});
  SearchPolicy p(Paths(g), {});
  const std::vector<DroneState> drones{At(0, 3), At(5, 2), At(2, 4)};
  const Observation o = Obs(drones, 0);
  EXPECT_EQ(p.Priority(o, 0).remaining, 3);
  EXPECT_EQ(p.Priority(o, 1).remaining, 3);
  EXPECT_LT(p.Priority(o, 0), p.Priority(o, 1));  // tie on steps: lower id first
  EXPECT_LT(p.Priority(o, 2), p.Priority(o, 0));
}

TEST(SearchPolicy, WaitsWhenEveryNeighbourIsBlocked) {
  // Drone 0 at 0; its neighbours 1 and 2 are both held by drones.
  auto g = MakeGraph(4, {{0, 1, 1.0}, {0, 2, 1.0}, {1, 3, 1.0}, {2, 3, 1.0}});
  for (SearchRule rule : {SearchRule::kPaper, SearchRule::kImproved}) {
    SearchPolicy p(Paths(g), SearchConfig{0.0, true, rule});
    // The blockers want node 0 themselves, so they stay put this step.
    const std::vector<DroneState> parked{At(0, 3), At(1, 0), At(2, 0)};
    const std::vector<double> vc = p.Coll(Obs(parked, 0));
    EXPECT_DOUBLE_EQ(vc[1], -1.0);
    EXPECT_DOUBLE_EQ(vc[2], -1.0);
    EXPECT_EQ(p.Act(Obs(parked, 0)), 0) << ToString(rule);
  }
}

TEST(SearchPolicy, CollOfADroneOnAnEdgeOrInactive) {
  SearchPolicy p(Paths(Diamond()), {});
  std::vector<DroneState> drones{OnEdge(0, 2, 1, 3, 3), At(4, 0)};
  std::vector<double> vc = p.Coll(Obs(drones, 0));
  for (NodeId v = 0; v < 5; ++v) EXPECT_DOUBLE_EQ(vc[v], v == 2 ? 0.0 : -1.0);
  EXPECT_EQ(p.Act(Obs(drones, 0)), 2);
  drones[1].status = DroneStatus::kArrived;
  vc = p.Coll(Obs(drones, 1));
  for (double x : vc) EXPECT_DOUBLE_EQ(x, -1.0);
}

TEST(SearchPolicy, ActIsTheJointDecisionAndCollStaysInRange) {
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SearchPolicy p(sp, {});
  World w(m.graph, WorldConfig{true, CollisionMode::kEndEpisode, DefaultMaxSteps(*sp)});
  for (uint64_t ep = 0; ep < 20; ++ep) {
    w.Reset(GenerateTask(m.graph->NumNodes(), 3, 11, ep));
    while (!w.done()) {
      std::vector<NodeId> actions(3);
      const std::vector<NodeId> joint = p.JointActions(Observe(w, 0));
      for (DroneId i = 0; i < 3; ++i) {
        const Observation o = Observe(w, i);
        actions[i] = p.Act(o);
        if (w.drones()[i].Active() && !w.drones()[i].pos.OnEdge()) {
          EXPECT_EQ(actions[i], joint[i]);
          const std::vector<double> vc = p.Coll(o);
          for (double x : vc) {
            EXPECT_GE(x, -1.0);
            EXPECT_LE(x, 0.0);
            EXPECT_FALSE(std::signbit(x) && x == 0.0);  // no -0.0
          }
          const NodeId hop = sp->NextHop(w.drones()[i].pos.node, w.drones()[i].goal);
          EXPECT_TRUE(vc[hop] == 0.0 || vc[hop] == -1.0);  // on-path: 0 unless blocked
          EXPECT_GT(vc[actions[i]], -1.0 - 1e-12);
        }
      }
      w.Step(actions);
    }
  }
}

// Runs two search drones facing each other on a corridor with a siding.
EpisodeStats RunCorridor(double step_length_scale, SearchRule rule, PathRecorder* rec) {
  // Corridor 0-1-2-3-4, siding 2-5. Edges take `scale` steps each.
  auto g = MakeGraph(6, {{0, 1, step_length_scale},
                         {1, 2, step_length_scale},
                         {2, 3, step_length_scale},
                         {3, 4, step_length_scale},
                         {2, 5, step_length_scale}});
  auto sp = std::make_shared<const ShortestPaths>(g);
  SearchPolicy p(sp, SearchConfig{0.0, true, rule});
  World w(g, WorldConfig{true, CollisionMode::kEndEpisode, 200});
  std::vector<Policy*> ps{&p, &p};
  EpisodeOptions opt;
  opt.recorder = rec;
  return RunEpisode(w, Task{{0, 4}, {4, 0}}, ps, opt);
}

TEST(SearchPolicy, FacingDronesOnACorridorWithASidingPassWithoutCollision) {
  for (double k : {1.0, 2.0, 3.0}) {
    PathRecorder rec;
    const EpisodeStats s = RunCorridor(k, SearchRule::kImproved, &rec);
    EXPECT_FALSE(s.collision) << "k=" << k;
    EXPECT_EQ(s.arrived, 2) << "k=" << k;
    auto g = MakeGraph(6, {{0, 1, k}, {1, 2, k}, {2, 3, k}, {3, 4, k}, {2, 5, k}});
    const CheckResult c = CheckPaths(*g, Task{{0, 4}, {4, 0}}, rec.paths());
    EXPECT_TRUE(c.ok) << c.Summary();
    EXPECT_EQ(PathsCost(rec.paths()), s.team_cost);
  }
}

TEST(SearchPolicy, PaperRuleDeadlocksOnTheCorridorTheImprovedRuleSolves) {
  const EpisodeStats paper = RunCorridor(1.0, SearchRule::kPaper, nullptr);
  EXPECT_FALSE(paper.AllArrived());
  EXPECT_TRUE(RunCorridor(1.0, SearchRule::kImproved, nullptr).AllArrived());
}

TEST(SearchPolicy, NoCollisionsAndHighGoalRateOnTheShippedMaps) {
  for (const char* name : {"near-grid9", "aoba18", "near-grid20", "aoba43"}) {
    const Map m = LoadMap(ResolveMapPath(name));
    auto sp = std::make_shared<const ShortestPaths>(m.graph);
    SearchPolicy p(sp, {});
    World w(m.graph, WorldConfig{true, CollisionMode::kEndEpisode, DefaultMaxSteps(*sp)});
    MetricsAccumulator acc;
    for (uint64_t ep = 0; ep < 200; ++ep) {
      std::vector<Policy*> ps(3, &p);
      acc.Add(RunEpisode(w, GenerateTask(m.graph->NumNodes(), 3, 5, ep), ps));
    }
    const EvalMetrics r = acc.Summary();
    EXPECT_EQ(r.collision_rate, 0.0) << name;
    EXPECT_GE(r.goal_rate, 0.98) << name;
  }
}

TEST(SearchPolicy, StayAtGoalModeTreatsParkedDronesAsObstacles) {
  // 0-1-2 with 1-3: drone 1 parks at 1; drone 0 (0 -> 2) must not fly into it.
  auto g = MakeGraph(4, {{0, 1, 1.0}, {1, 2, 1.0}, {1, 3, 1.0}});
  SearchPolicy p(Paths(g), SearchConfig{0.0, false, SearchRule::kImproved});
  std::vector<DroneState> drones{At(0, 2), At(1, 1)};
  drones[1].status = DroneStatus::kArrived;
  EXPECT_DOUBLE_EQ(p.Coll(Obs(drones, 0))[1], -1.0);
  SearchPolicy vanish(Paths(g), SearchConfig{0.0, true, SearchRule::kImproved});
  EXPECT_DOUBLE_EQ(vanish.Coll(Obs(drones, 0))[1], 0.0);
}

TEST(SearchPolicy, StayAtGoalModeRoutesAroundParkedDrones) {
  // 0-1-2 and a longer way 0-3-4-5-2. Drone 1 is parked at 1 for good (stay-at-goal).
  auto g =
      MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {0, 3, 1.0}, {3, 4, 1.0}, {4, 5, 1.0}, {5, 2, 1.0}});
  std::vector<DroneState> drones{At(0, 2), At(1, 1)};
  drones[1].status = DroneStatus::kArrived;
  SearchPolicy stay(Paths(g), SearchConfig{0.0, false, SearchRule::kImproved});
  const std::vector<double> vc = stay.Coll(Obs(drones, 0));
  EXPECT_DOUBLE_EQ(vc[1], -1.0);                // blocked by the parked drone
  EXPECT_DOUBLE_EQ(vc[3], -2.0 / stay.beta());  // coll(V) keeps the map's distances
  EXPECT_EQ(stay.Act(Obs(drones, 0)), 3);       // but the decision goes around
  SearchPolicy paper(Paths(g), SearchConfig{0.0, false, SearchRule::kPaper});
  EXPECT_EQ(paper.Act(Obs(drones, 0)), 0);  // the literal rule waits forever
}

// The fleet rule (priority inheritance over reservations).

TEST(SearchPolicy, FleetRuleParsesAndKeepsTheImprovedColl) {
  EXPECT_EQ(ParseSearchRule("fleet"), SearchRule::kFleet);
  EXPECT_STREQ(ToString(SearchRule::kFleet), "fleet");
  EXPECT_THROW(ParseSearchRule("pibt"), std::invalid_argument);
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SearchPolicy fleet(sp, SearchConfig{0.0, true, SearchRule::kFleet});
  SearchPolicy improved(sp, SearchConfig{0.0, true, SearchRule::kImproved});
  EXPECT_EQ(fleet.name(), "search-fleet");
  World w(m.graph, WorldConfig{true, CollisionMode::kEndEpisode, DefaultMaxSteps(*sp)});
  for (uint64_t ep = 0; ep < 10; ++ep) {
    w.Reset(GenerateTask(m.graph->NumNodes(), 4, 3, ep));
    while (!w.done()) {
      const std::vector<NodeId> joint = fleet.JointActions(Observe(w, 0));
      std::vector<NodeId> actions(4);
      for (DroneId i = 0; i < 4; ++i) {
        actions[i] = fleet.Act(Observe(w, i));
        if (w.drones()[i].Active()) {
          EXPECT_EQ(actions[i], joint[i]);
        }
        EXPECT_EQ(fleet.Coll(Observe(w, i)), improved.Coll(Observe(w, i)));
      }
      w.Step(actions);
    }
  }
}

TEST(SearchPolicy, FleetRulePassesOnACorridorWithASiding) {
  for (double k : {1.0, 2.0, 3.0}) {
    PathRecorder rec;
    const EpisodeStats s = RunCorridor(k, SearchRule::kFleet, &rec);
    EXPECT_FALSE(s.collision) << "k=" << k;
    EXPECT_EQ(s.arrived, 2) << "k=" << k;
    auto g = MakeGraph(6, {{0, 1, k}, {1, 2, k}, {2, 3, k}, {3, 4, k}, {2, 5, k}});
    const CheckResult c = CheckPaths(*g, Task{{0, 4}, {4, 0}}, rec.paths());
    EXPECT_TRUE(c.ok) << c.Summary();
  }
}

TEST(SearchPolicy, FleetRuleResolvesTheAoba18Standoff) {
  // Under the improved rule none of these three drones arrives within the episode's 352 steps;
  // the optimum is 126.
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  const Task task{{10, 2, 9}, {9, 14, 4}};
  for (SearchRule rule : {SearchRule::kImproved, SearchRule::kFleet}) {
    SearchPolicy p(sp, SearchConfig{0.0, true, rule});
    World w(m.graph, WorldConfig{true, CollisionMode::kEndEpisode, DefaultMaxSteps(*sp)});
    std::vector<Policy*> ps(3, &p);
    PathRecorder rec;
    EpisodeOptions opt;
    opt.recorder = &rec;
    const EpisodeStats s = RunEpisode(w, task, ps, opt);
    EXPECT_FALSE(s.collision) << ToString(rule);
    if (rule == SearchRule::kImproved) {
      EXPECT_EQ(s.arrived, 0);
      continue;
    }
    EXPECT_EQ(s.arrived, 3);
    const CheckResult c = CheckPaths(*m.graph, task, rec.paths());
    EXPECT_TRUE(c.ok) << c.Summary();
    EXPECT_GE(s.team_cost, 126);
  }
}

TEST(SearchPolicy, FleetRuleIsCollisionFreeWithTenDronesOnTheShippedMaps) {
  for (const char* name : {"near-grid9", "aoba18", "near-grid20", "aoba43"}) {
    const Map m = LoadMap(ResolveMapPath(name));
    auto sp = std::make_shared<const ShortestPaths>(m.graph);
    SearchPolicy p(sp, SearchConfig{0.0, true, SearchRule::kFleet});
    World w(m.graph, WorldConfig{true, CollisionMode::kEndEpisode, DefaultMaxSteps(*sp)});
    MetricsAccumulator acc;
    const int drones = m.graph->NumNodes() >= 20 ? 10 : 5;
    for (uint64_t ep = 0; ep < 50; ++ep) {
      std::vector<Policy*> ps(drones, &p);
      acc.Add(RunEpisode(w, GenerateTask(m.graph->NumNodes(), drones, 7, ep), ps));
    }
    const EvalMetrics r = acc.Summary();
    EXPECT_EQ(r.collision_rate, 0.0) << name;
    EXPECT_GE(r.goal_rate, 0.9) << name;
  }
}

}  // namespace
}  // namespace skylane
