// The windowed planner of lifelong mode: its moves are legal and collision-free (checked by the
// independent path checker), it delivers where the fleet rule is blocked by an idle drone on a
// cut vertex, the step budget falls back and is counted, and a run is reproducible; the fleet
// rule's lifelong make-way (idle drones yield) on the same case.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/core/rules.h"
#include "common/core/task.h"
#include "common/core/world.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/maps/map_generator.h"
#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/fleet_step.h"
#include "common/solver/windowed_planner.h"

namespace skylane {
namespace {

// A cut vertex with a siding: 0 -(2 steps)- 1 -(3 steps)- 2, and 1 -(1 step)- 3.
std::shared_ptr<const ShortestPaths> Siding() {
  auto g = std::make_shared<Graph>(1.0);
  for (int i = 0; i < 4; ++i) g->AddNode(Node{"", static_cast<double>(i), 0.0});
  g->AddEdge(0, 1, 2.0);
  g->AddEdge(1, 2, 3.0);
  g->AddEdge(1, 3, 1.0);
  return std::make_shared<ShortestPaths>(g);
}

WorldConfig Horizon(int steps) {
  WorldConfig c;
  c.vanish_at_goal = false;
  c.max_steps = steps;
  return c;
}

// Drone 0 at node 0 takes the order 0 -> 2 (it stands on the pick-up); idle drone 1 stands on
// node 1, the cut vertex between them.
World BlockedCase(std::shared_ptr<const ShortestPaths> paths, bool idle_moves) {
  LifelongConfig lc;
  lc.orders = {Order{0, 0, 0, 2, -1}};
  lc.idle_moves = idle_moves;
  World w = MakeLifelongWorld(paths, Horizon(60), lc);
  w.Reset(Task{{0, 1}, {}});
  return w;
}

TEST(LifelongWindowed, FleetRuleIsBlockedByAnIdleDroneOnACutVertex) {
  auto paths = Siding();
  World w = BlockedCase(paths, /*idle_moves=*/false);
  FleetStep fleet(paths, /*vanish_at_goal=*/false);
  std::vector<NodeId> a;
  while (!w.done()) {
    fleet.Decide(w.drones(), &a);
    w.Step(a);
  }
  EXPECT_EQ(LifelongOf(w)->stats().delivered, 0);
  EXPECT_GE(LifelongOf(w)->stats().longest_stuck, 59);
}

TEST(LifelongWindowed, WindowedPlannerMakesWayAndDelivers) {
  auto paths = Siding();
  World w = BlockedCase(paths, /*idle_moves=*/true);
  WindowedOptions o;
  o.window = 12;
  o.replan = 3;
  o.step_budget_ms = 0;  // no CPU limit: the run does not depend on the machine
  WindowedPlanner planner(paths, o);
  std::vector<NodeId> a;
  int delivered_at = -1;
  while (!w.done()) {
    planner.Act(w, &a);
    w.Step(a);
    if (delivered_at < 0 && LifelongOf(w)->stats().delivered == 1) delivered_at = w.step();
  }
  const LifelongStats& s = LifelongOf(w)->stats();
  EXPECT_EQ(s.delivered, 1);
  EXPECT_EQ(s.collisions, 0);
  // 0 -> 1 -> 2 is 5 steps; the idle drone first steps into the siding at 3 (one step), so the
  // drone waits at most a couple of steps on the way.
  EXPECT_GE(delivered_at, 5);
  EXPECT_LE(delivered_at, 8);
  EXPECT_EQ(planner.stats().steps_on_fleet_rule, 0);
  EXPECT_EQ(w.drones()[1].pos.node, 3);  // it made way into the siding
}

TEST(LifelongWindowed, FleetRuleWithIdleYieldDeliversToo) {
  auto paths = Siding();
  World w = BlockedCase(paths, /*idle_moves=*/true);
  FleetStep fleet(paths, /*vanish_at_goal=*/false);
  fleet.set_idle_yield(true);
  std::vector<NodeId> a;
  while (!w.done()) {
    fleet.Decide(w.drones(), &a);
    w.Step(a);
  }
  EXPECT_EQ(LifelongOf(w)->stats().delivered, 1);
  EXPECT_EQ(LifelongOf(w)->stats().collisions, 0);
}

// A generated road map, a crowd of drones and a high order rate.
struct Crowd {
  std::shared_ptr<const ShortestPaths> paths;
  Task task;
  LifelongConfig lc;
};

Crowd MakeCrowd(int nodes, int drones, double rate, uint64_t seed) {
  GenerateOptions g;
  g.kind = MapKind::kRoad;
  g.nodes = nodes;
  g.seed = seed;
  Crowd c;
  c.paths = std::make_shared<ShortestPaths>(GenerateMap(g).graph);
  c.task = GenerateTask(nodes, drones, seed, 0);
  c.lc.stream.rate_per_1000_steps = rate;
  c.lc.stream.seed = seed;
  c.lc.idle_moves = true;
  return c;
}

struct Flown {
  std::vector<std::vector<NodeId>> actions;  // per step
  std::vector<TimedPath> trajectory;         // every drone's position at every step
  LifelongStats stats;
  WindowedStats planner;
  bool legal = true;
};

Flown Fly(const Crowd& c, const WindowedOptions& o, int steps) {
  World w = MakeLifelongWorld(c.paths, Horizon(steps), c.lc);
  w.Reset(c.task);
  WindowedPlanner planner(c.paths, o);
  Flown f;
  f.trajectory.resize(c.task.NumDrones());
  auto record = [&] {
    for (size_t i = 0; i < w.drones().size(); ++i) {
      f.trajectory[i].states.push_back(w.drones()[i].pos);
    }
  };
  record();
  std::vector<NodeId> a, legal;
  while (!w.done()) {
    planner.Act(w, &a);
    for (DroneId i = 0; i < static_cast<DroneId>(a.size()); ++i) {
      LegalActions(w, i, &legal);
      if (std::find(legal.begin(), legal.end(), a[i]) == legal.end()) f.legal = false;
    }
    f.actions.push_back(a);
    w.Step(a);
    record();
  }
  f.stats = LifelongOf(w)->stats();
  f.planner = planner.stats();
  return f;
}

WindowedOptions Deterministic() {
  WindowedOptions o;
  o.window = 40;
  o.replan = 5;
  o.step_budget_ms = 0;  // no CPU limit
  return o;
}

TEST(LifelongWindowed, MovesAreLegalAndCollisionFreeByThePathChecker) {
  const Crowd c = MakeCrowd(80, 20, 300.0, 7);
  const Flown f = Fly(c, Deterministic(), 800);
  EXPECT_TRUE(f.legal);
  EXPECT_EQ(f.stats.collisions, 0);
  EXPECT_GT(f.stats.delivered, 20);
  EXPECT_GT(f.planner.steps_on_plan, 700);  // planned, not the fleet rule's fallback
  // The independent checker: every move and duration legal, no vertex or head-on conflict over
  // the whole episode (no goals: lifelong drones keep flying).
  Task whole{c.task.starts, std::vector<NodeId>(c.task.NumDrones(), kNoNode)};
  CheckOptions opt;
  opt.vanish_at_goal = false;
  opt.require_arrival = false;
  const CheckResult r = CheckPaths(c.paths->graph(), whole, f.trajectory, opt);
  EXPECT_TRUE(r.ok) << r.Summary();
}

TEST(LifelongWindowed, ATinyBudgetFallsBackAndIsCounted) {
  const Crowd c = MakeCrowd(80, 20, 300.0, 7);
  WindowedOptions o = Deterministic();
  o.step_budget_expansions = 3;  // a node-count budget: no replan of 20 drones fits
  const Flown f = Fly(c, o, 300);
  const WindowedStats& s = f.planner;
  EXPECT_EQ(s.steps, 300);
  EXPECT_EQ(s.steps_on_plan + s.steps_on_last_plan + s.steps_on_fleet_rule, s.steps);
  EXPECT_GT(s.budget_exhausted, 0);
  EXPECT_GT(s.steps_on_fleet_rule, 0);
  EXPECT_EQ(f.stats.collisions, 0);
  EXPECT_TRUE(f.legal);
  // every step's search stopped at the budget (a check after each expansion)
  EXPECT_LE(s.expansions, 3 * s.steps);

  // A budget between the two: some replans fail and the last valid plan flies on.
  o.step_budget_expansions = 150;
  const Flown g = Fly(c, o, 300);
  EXPECT_GT(g.planner.budget_exhausted, 0);
  EXPECT_GT(g.planner.steps_on_last_plan, 0);
  EXPECT_EQ(g.planner.steps_on_plan + g.planner.steps_on_last_plan + g.planner.steps_on_fleet_rule,
            g.planner.steps);
  EXPECT_EQ(g.stats.collisions, 0);
}

TEST(LifelongWindowed, ARunIsReproducible) {
  const Crowd c = MakeCrowd(80, 20, 300.0, 11);
  WindowedOptions o = Deterministic();
  o.step_budget_expansions = 400;  // budgeted by node count: the same on any machine
  const Flown a = Fly(c, o, 400);
  const Flown b = Fly(c, o, 400);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.stats.delivered, b.stats.delivered);
  EXPECT_EQ(a.planner.expansions, b.planner.expansions);
  EXPECT_EQ(a.planner.steps_on_last_plan, b.planner.steps_on_last_plan);
  EXPECT_EQ(a.planner.steps_on_fleet_rule, b.planner.steps_on_fleet_rule);
}

TEST(LifelongWindowed, RefusesABadWindow) {
  WindowedOptions o;
  o.window = 4;
  o.replan = 5;
  EXPECT_THROW(WindowedPlanner(Siding(), o), std::invalid_argument);
}

// skylane-eval --policy windowed: the summary has the planning CPU per step and the fallback
// counts; a one-shot run and a recorded one are refused.
struct EvalRun {
  int code = -1;
  std::string out;
};
EvalRun Eval(const std::string& args) {
  const std::string cmd = std::string(SKYLANE_BIN_DIR) + "/skylane-eval " + args + " 2>&1";
  EvalRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(LifelongWindowedEval, TheSummaryCarriesPlanningTimeAndFallbackCounts) {
  const EvalRun r = Eval(
      "--map near-grid9 --mode lifelong --policy windowed --drones 3 --episodes 2 --horizon 200 "
      "--order-rate 100 --window 20 --replan 4 --step-budget-ms 0 --json -q");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out.substr(r.out.rfind("\n{") + 1));
  EXPECT_EQ(j["policy"], "windowed");
  EXPECT_EQ(j["make_way"], true);
  EXPECT_EQ(j["collisions"], 0);
  EXPECT_GT(j["deliveries"].get<int>(), 0);
  const double mean = j["plan_cpu_ms_mean"], p99 = j["plan_cpu_ms_p99"], max = j["plan_cpu_ms_max"];
  EXPECT_GT(mean, 0.0);
  EXPECT_LE(p99, max);
  const nlohmann::json& w = j["windowed"];
  EXPECT_EQ(w["steps"], 400);
  EXPECT_EQ(w["steps_on_plan"].get<int>() + w["steps_on_last_plan"].get<int>() +
                w["steps_on_fleet_rule"].get<int>(),
            400);
  EXPECT_EQ(w["window"], 20);
  EXPECT_EQ(w["replan"], 4);
  EXPECT_GT(w["replans"].get<int>(), 0);

  const EvalRun one_shot = Eval("--map near-grid9 --policy windowed --episodes 1");
  EXPECT_NE(one_shot.code, 0);
  EXPECT_NE(one_shot.out.find("runs --mode lifelong only"), std::string::npos) << one_shot.out;
  const EvalRun recorded =
      Eval("--map near-grid9 --mode lifelong --policy windowed --horizon 10 --record /dev/null");
  EXPECT_NE(recorded.code, 0);
  EXPECT_NE(recorded.out.find("--make-way"), std::string::npos) << recorded.out;
}

}  // namespace
}  // namespace skylane
