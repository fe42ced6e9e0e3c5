// skylane-eval end to end: runs the built binary (SKYLANE_BIN_DIR) on a scenario written to a
// temp dir and checks its JSON summary against the same episodes run by hand in process.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/core/task.h"
#include "common/lifelong/lifelong_rules.h"
#include "common/maps/map_file.h"
#include "common/maps/scenario.h"
#include "common/policy/episode_runner.h"
#include "common/policy/search_policy.h"
#include "common/solver/optimal_solver.h"

namespace skylane {
namespace {

namespace fs = std::filesystem;

struct EvalRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
  nlohmann::json LastJson() const {
    std::istringstream s(out);
    std::string line, last;
    while (std::getline(s, line)) {
      if (!line.empty()) last = line;
    }
    return nlohmann::json::parse(last);
  }
};

class EvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = std::string(SKYLANE_BIN_DIR) + "/skylane-eval";
    ASSERT_TRUE(fs::exists(bin_)) << bin_ << " missing: build the skylane-eval target";
    dir_ = fs::temp_directory_path() / ("skylane_eval_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  EvalRun Eval(const std::string& args) {
    const std::string err = (dir_ / "stderr.txt").string();
    const std::string cmd = bin_ + " " + args + " 2>" + err;
    EvalRun r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int status = pclose(p);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream e(err);
    r.err.assign(std::istreambuf_iterator<char>(e), {});
    return r;
  }

  std::string MapPath(const std::string& name) const {
    return std::string(SKYLANE_MAPS_DIR) + "/" + name + ".json";
  }

  std::string bin_;
  fs::path dir_;
};

TEST_F(EvalTest, JsonSummaryMatchesTheScenarioRunByHand) {
  // A small scenario with a changing fleet size, including a head-on pair.
  Scenario sc;
  sc.map = "near-grid9";
  sc.episodes = {Task{{0, 8}, {8, 0}}, Task{{0, 2, 6}, {8, 6, 2}}, Task{{1, 3}, {7, 5}},
                 Task{{4, 0, 8}, {0, 4, 1}}, Task{{2, 6, 3}, {6, 2, 5}}};
  const std::string file = (dir_ / "scenario.json").string();
  {
    std::ofstream f(file);
    f << SerializeScenario(sc);
  }
  const EvalRun r = Eval("--map " + MapPath("near-grid9") + " --scenario " + file +
                         " --policy search --json --compare-optimal");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  for (const char* key : {"goal_rate", "mean_team_cost", "collision_rate", "deadlock_rate",
                          "episodes", "mean_optimal_cost", "cost_ratio", "optimal_median_ms"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }

  // The same episodes by hand.
  const Map m = LoadMap(MapPath("near-grid9"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SearchPolicy policy(sp, {.rule = kDefaultSearchRule});  // what --policy search flies
  const OptimalSolver solver(sp);
  World w(m.graph, WorldConfig{.vanish_at_goal = true,
                               .on_collision = CollisionMode::kEndEpisode,
                               .max_steps = DefaultMaxSteps(*sp)});
  MetricsAccumulator acc;
  double opt_sum = 0, both_method = 0, both_opt = 0;
  for (const Task& t : sc.episodes) {
    std::vector<Policy*> ps(t.NumDrones(), &policy);
    const EpisodeStats s = RunEpisode(w, t, ps);
    acc.Add(s);
    const SolveResult o = solver.Solve(t);
    ASSERT_TRUE(o.solved());
    opt_sum += o.cost;
    if (s.AllArrived()) {
      both_method += s.team_cost;
      both_opt += o.cost;
    }
  }
  const EvalMetrics e = acc.Summary();
  EXPECT_EQ(j["episodes"].get<int>(), 5);
  // drones per episode is the largest fleet (3); the total over the 5 episodes is 13
  EXPECT_EQ(j["drones"].get<int>(), 3);
  EXPECT_EQ(j["drone_episodes"].get<int>(), 13);
  EXPECT_DOUBLE_EQ(j["drones_per_episode_mean"].get<double>(), 13.0 / 5);
  EXPECT_TRUE(j["seed"].is_null());  // a scenario has no seed
  EXPECT_EQ(j["complete_episodes"].get<int>(), e.all_arrived_episodes);
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), e.goal_rate);
  EXPECT_DOUBLE_EQ(j["mean_team_cost"].get<double>(), e.mean_team_cost);
  EXPECT_DOUBLE_EQ(j["collision_rate"].get<double>(), e.collision_rate);
  EXPECT_DOUBLE_EQ(j["deadlock_rate"].get<double>(), e.deadlock_rate);
  EXPECT_DOUBLE_EQ(j["mean_optimal_cost"].get<double>(), opt_sum / 5);
  EXPECT_DOUBLE_EQ(j["cost_ratio"].get<double>(), both_method / both_opt);
  EXPECT_GE(j["cost_ratio"].get<double>(), 1.0);  // nothing beats the optimum
  EXPECT_GT(e.mean_team_cost, 0.0);
}

TEST_F(EvalTest, SeededEpisodesMatchGenerateTask) {
  const EvalRun r = Eval("--map aoba18 --episodes 40 --seed 4 --drones 3 --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  const Map m = LoadMap(ResolveMapPath("aoba18"));
  auto sp = std::make_shared<const ShortestPaths>(m.graph);
  SearchPolicy policy(sp, {.rule = kDefaultSearchRule});  // what --policy search flies
  World w(m.graph, WorldConfig{.vanish_at_goal = true,
                               .on_collision = CollisionMode::kEndEpisode,
                               .max_steps = DefaultMaxSteps(*sp)});
  MetricsAccumulator acc;
  for (uint64_t k = 0; k < 40; ++k) {
    std::vector<Policy*> ps(3, &policy);
    acc.Add(RunEpisode(w, GenerateTask(m.graph->NumNodes(), 3, 4, k), ps));
  }
  EXPECT_EQ(j["episodes"].get<int>(), 40);
  EXPECT_EQ(j["drones"].get<int>(), 3);  // per episode, as --drones
  EXPECT_EQ(j["drone_episodes"].get<int>(), 120);
  EXPECT_EQ(j["seed"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), acc.Summary().goal_rate);
  EXPECT_DOUBLE_EQ(j["mean_team_cost"].get<double>(), acc.Summary().mean_team_cost);
  EXPECT_EQ(j["max_steps"].get<int>(), DefaultMaxSteps(*sp));
}

TEST_F(EvalTest, OptimalPolicyReplaysAtCostRatioOne) {
  const EvalRun r = Eval(
      "--map near-grid20 --policy optimal --episodes 30 --seed 2 --json "
      "--compare-optimal");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["collision_rate"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["cost_ratio"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["mean_team_cost"].get<double>(), j["mean_optimal_cost"].get<double>());
  EXPECT_EQ(j["solver_unsolved"].get<int>(), 0);
  EXPECT_TRUE(j.contains("solver_median_ms"));
}

// --policy best-response: A* (the default) and uniform-cost search reach the same team cost on
// the same tasks, A* expanding fewer states.
TEST_F(EvalTest, BestResponseAStarAndUniformCostAgree) {
  nlohmann::json j[2];
  for (const int astar : {0, 1}) {
    const EvalRun r = Eval(
        "--map aoba18 --policy best-response --drones 3 --episodes 20 --seed 4 --json "
        "--best-response-search " +
        std::string(astar ? "astar" : "uniform"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    j[astar] = r.LastJson();
    EXPECT_EQ(j[astar]["best_response_search"], astar ? "astar" : "uniform");
  }
  EXPECT_DOUBLE_EQ(j[0]["mean_team_cost"].get<double>(), j[1]["mean_team_cost"].get<double>());
  EXPECT_DOUBLE_EQ(j[0]["goal_rate"].get<double>(), j[1]["goal_rate"].get<double>());
  EXPECT_LT(j[1]["best_response_median_states"].get<double>(),
            j[0]["best_response_median_states"].get<double>());
  EXPECT_NE(Eval("--map aoba18 --policy best-response --best-response-search dfs").exit_code, 0);
}

std::vector<nlohmann::json> ReadLines(const std::string& file) {
  std::vector<nlohmann::json> lines;
  std::ifstream f(file);
  std::string line;
  while (std::getline(f, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

TEST_F(EvalTest, PlannerReplaysWithoutCollisionAndWritesOneLinePerEpisode) {
  const std::string file = (dir_ / "episodes.jsonl").string();
  const EvalRun r = Eval(
      "--map near-grid20 --policy planner --drones 8 --episodes 12 --seed 3 "
      "--planner-iterations 20 --json -q --per-episode " +
      file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["collision_rate"].get<double>(), 0.0);
  EXPECT_EQ(j["solver_unsolved"].get<int>(), 0);
  const auto lines = ReadLines(file);
  ASSERT_EQ(lines.size(), 12u);
  double bound = 0.0;
  for (const auto& l : lines) {
    EXPECT_EQ(l["solver_status"], "solved");
    EXPECT_EQ(l["team_cost"], l["plan_cost"]);  // the world replays the plan at its cost
    EXPECT_LE(l["plan_cost"].get<int>(), l["plan_first_cost"].get<int>());
    EXPECT_GE(l["team_cost"].get<int>(), l["lower_bound"].get<int>());
    EXPECT_EQ(l["starts"].size(), 8u);
    EXPECT_EQ(l["arrived"], 8);
    EXPECT_FALSE(l["deadlock"].get<bool>());
    bound += l["lower_bound"].get<int>();
  }
  EXPECT_DOUBLE_EQ(j["mean_lower_bound"].get<double>(), bound / 12);
  EXPECT_GE(j["cost_over_lower_bound"].get<double>(), 1.0);
}

TEST_F(EvalTest, ASolverThatGivesUpIsUnsolvedNotADeadlock) {
  const std::string file = (dir_ / "episodes.jsonl").string();
  // one CBS node and no joint A*: tasks with a conflict end at the limit
  const EvalRun r = Eval(
      "--map aoba43 --policy optimal --drones 10 --episodes 6 --seed 1 "
      "--solver-nodes 1 --solver-joint-drones 0 --json -q --per-episode " +
      file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  const int unsolved = j["unplayable_episodes"].get<int>();
  EXPECT_GT(unsolved, 0);
  EXPECT_EQ(j["solver_unsolved"].get<int>(), unsolved);
  EXPECT_DOUBLE_EQ(j["deadlock_rate"].get<double>(), 0.0);
  EXPECT_LT(j["goal_rate"].get<double>(), 1.0);
  int limits = 0;
  for (const auto& l : ReadLines(file)) {
    EXPECT_FALSE(l["deadlock"].get<bool>());
    if (l["solver_status"] == "limit") {
      ++limits;
      EXPECT_FALSE(l["planned"].get<bool>());
      EXPECT_EQ(l["arrived"], 0);
    }
  }
  EXPECT_EQ(limits, unsolved);
}

// Bounded CBS that hits its node limit before proving the weight flies the incumbent it holds:
// every task is flown, every drone arrives without a collision, each line reports the proven
// suboptimality (plan cost / proven bound) and the summary counts the unproven ones.
TEST_F(EvalTest, BoundedCbsFliesItsIncumbentWhenTheBoundIsNotProven) {
  const std::string file = (dir_ / "episodes.jsonl").string();
  const EvalRun r = Eval(
      "--map aoba43 --policy bounded-cbs --drones 10 --episodes 8 --seed 1 --focal-nodes 1 "
      "--focal-weight 1.0 --json -q --per-episode " +
      file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  EXPECT_EQ(j["solver_unsolved"].get<int>(), 0);
  EXPECT_EQ(j["focal_flown"].get<int>(), 8);
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["collision_rate"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["unsolved_rate"].get<double>(), 0.0);
  const int unproven = j["focal_unproven"].get<int>();
  EXPECT_GT(unproven, 0);
  EXPECT_EQ(j["focal_within_weight"].get<int>() + unproven, 8);
  int limits = 0;
  double worst = 0;
  for (const auto& l : ReadLines(file)) {
    EXPECT_TRUE(l["planned"].get<bool>());
    EXPECT_EQ(l["arrived"], 10);
    EXPECT_EQ(l["team_cost"], l["plan_cost"]);  // the world replays the plan at its cost
    const double proven = l["proven_suboptimality"].get<double>();
    EXPECT_DOUBLE_EQ(proven, l["plan_cost"].get<double>() / l["proven_bound"].get<int>());
    worst = std::max(worst, proven);
    if (l["solver_status"] == "limit") {
      ++limits;
      EXPECT_EQ(l["plan_method"], "incumbent");
      EXPECT_GT(proven, 1.0);
    }
  }
  EXPECT_EQ(limits, unproven);
  EXPECT_DOUBLE_EQ(j["focal_max_cost_over_proven_bound"].get<double>(), worst);
}

// The summary's episode outcomes partition the episodes (they sum to 1, unsolved tasks have a
// rate of their own), and the all-episode cost charges every drone that never arrived the step
// limit, on a run where some tasks are unsolved.
TEST_F(EvalTest, OutcomeRatesSumToOneAndUnsolvedTasksAreChargedTheStepLimit) {
  const std::string file = (dir_ / "episodes.jsonl").string();
  const EvalRun r = Eval(
      "--map aoba43 --policy optimal --drones 10 --episodes 8 --seed 1 "
      "--solver-nodes 1 --solver-joint-drones 0 --json -q --per-episode " +
      file);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  const int episodes = j["episodes"].get<int>();
  const int max_steps = j["max_steps"].get<int>();
  EXPECT_EQ(j["drones"].get<int>(), 10);
  EXPECT_EQ(j["drone_episodes"].get<int>(), 80);
  const double unsolved_rate = j["unsolved_rate"].get<double>();
  EXPECT_GT(unsolved_rate, 0.0);
  EXPECT_LT(unsolved_rate, 1.0);  // some tasks have a conflict-free root: flown
  EXPECT_DOUBLE_EQ(unsolved_rate, j["unplayable_episodes"].get<double>() / episodes);
  EXPECT_NEAR(j["all_arrived_rate"].get<double>() + j["collision_rate"].get<double>() +
                  j["deadlock_rate"].get<double>() + unsolved_rate,
              1.0, 1e-12);
  double charged = 0, bound = 0, arrived = 0, complete_cost = 0;
  int complete = 0;
  for (const auto& l : ReadLines(file)) {
    const int drones = l["drones"].get<int>();
    if (!l["planned"].get<bool>()) {
      EXPECT_EQ(l["plan_method"], "none");
      EXPECT_EQ(l["charged_cost"].get<int>(), drones * max_steps);
    } else {
      EXPECT_NE(l["plan_method"], "none");
    }
    if (l["arrived"] == drones) {
      EXPECT_EQ(l["charged_cost"], l["team_cost"]);
      complete_cost += l["team_cost"].get<int>();
      ++complete;
    }
    charged += l["charged_cost"].get<int>();
    bound += l["lower_bound"].get<int>();
    arrived += l["arrived"].get<int>();
  }
  EXPECT_DOUBLE_EQ(j["goal_rate"].get<double>(), arrived / 80);  // arrived / drone-episodes
  EXPECT_EQ(j["complete_episodes"].get<int>(), complete);
  EXPECT_DOUBLE_EQ(j["mean_team_cost"].get<double>(), complete_cost / complete);
  EXPECT_DOUBLE_EQ(j["mean_team_cost_all_episodes"].get<double>(), charged / episodes);
  EXPECT_DOUBLE_EQ(j["cost_over_lower_bound_all_episodes"].get<double>(), charged / bound);
  // charging the step limit can only raise the mean: it is above the complete-episode mean
  EXPECT_GT(j["mean_team_cost_all_episodes"].get<double>(), j["mean_team_cost"].get<double>());
}

TEST_F(EvalTest, ProgressGoesToStderrAndTheLastStdoutLineIsJson) {
  const EvalRun r = Eval("--map near-grid9 --episodes 60 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("60/60"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("[skylane-eval]"), std::string::npos);
  EXPECT_NO_THROW(r.LastJson());
}

TEST_F(EvalTest, PaperRuleIsSelectable) {
  const EvalRun r = Eval("--map near-grid9 --episodes 50 --search-rule paper --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(r.LastJson()["goal_rate"].get<double>(), 1.0);  // the literal rule gets stuck
}

TEST_F(EvalTest, BadInputFailsWithAMessage) {
  EXPECT_NE(Eval("--map near-grid9 --policy nope").exit_code, 0);
  const EvalRun missing = Eval("--map /nonexistent/map.json");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("/nonexistent/map.json"), std::string::npos) << missing.err;
  const EvalRun too_many = Eval("--map near-grid9 --drones 10");
  EXPECT_NE(too_many.exit_code, 0);
  EXPECT_NE(too_many.err.find("--drones"), std::string::npos) << too_many.err;
}

// The exact CBS, the best response and the skylane planners handle skylane's rules only: under
// --rules drp they are refused up front, naming themselves, before any episode runs; the search
// module runs there as before.
TEST_F(EvalTest, SkylaneOnlyMethodsRefuseTheDrpRules) {
  for (const std::string& args :
       {std::string("--policy search --compare-optimal"), std::string("--policy optimal"),
        std::string("--policy best-response"), std::string("--policy planner"),
        std::string("--policy bounded-cbs")}) {
    const EvalRun r = Eval("--map aoba43 --rules drp --drones 3 --episodes 2 " + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("handles skylane rules only, not drp rules"), std::string::npos)
        << args << ": " << r.err;
    EXPECT_EQ(r.out.find("episodes"), std::string::npos) << args << ": " << r.out;
  }
  const EvalRun search = Eval("--map aoba43 --rules drp --drones 3 --episodes 2 --json");
  EXPECT_EQ(search.exit_code, 0) << search.err;
  EXPECT_EQ(search.LastJson()["rules"], "drp");
}

// --mode lifelong with an orders file: the summary matches the same orders flown by hand in
// process (the search module's default rule, drones placed at task (seed, 0)'s starts), the
// free-flow ceiling delivers at least as much, and bad rows are refused naming line and field.
TEST_F(EvalTest, LifelongWithAnOrdersFileMatchesTheEpisodeFlownByHand) {
  const std::string orders = (dir_ / "orders.csv").string();
  {
    std::ofstream f(orders);
    f << "step,pickup,dropoff,deadline\n0,0,8,\n0,2,6,40\n5,4,1,\n12,7,3,\n30,8,0,60\n";
  }
  const EvalRun r = Eval(
      "--map near-grid9 --mode lifelong --drones 3 --episodes 1 --horizon 120 "
      "--orders " +
      orders + " --ceiling --seed 4 --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = r.LastJson();
  auto map = std::make_shared<Map>(LoadMap(MapPath("near-grid9")));
  auto paths = std::make_shared<const ShortestPaths>(map->graph);
  LifelongConfig lc;
  lc.orders = ReadOrders(orders, map->graph->NumNodes());
  WorldConfig wc;
  wc.max_steps = 120;
  World w = MakeLifelongWorld(paths, wc, lc);
  w.Reset(GenerateTask(map->graph->NumNodes(), 3, 4, 0));
  SearchConfig sc;
  sc.vanish_at_goal = false;
  SearchPolicy search(paths, sc);
  std::vector<NodeId> a(3);
  while (!w.done()) {
    for (DroneId i = 0; i < 3; ++i) a[i] = search.Act(Observe(w, i));
    w.Step(a);
  }
  const LifelongStats& s = LifelongOf(w)->stats();
  EXPECT_EQ(j["mode"], "lifelong");
  EXPECT_EQ(j["orders_released"], 5);
  EXPECT_EQ(j["deliveries"], s.delivered);
  EXPECT_EQ(j["collisions"], s.collisions);
  EXPECT_EQ(j["steps"], 120);
  double service = 0;
  for (int x : s.service_steps) service += x;
  EXPECT_DOUBLE_EQ(j["mean_service_steps"].get<double>(),
                   s.service_steps.empty() ? 0.0 : service / s.service_steps.size());
  EXPECT_GE(j["ceiling"]["deliveries"].get<int>(), j["deliveries"].get<int>());
  EXPECT_FALSE(j.contains("seed"));  // the orders come from the file, not a seeded stream
  {
    std::ofstream f(orders);
    f << "step,pickup,dropoff\n0,0,99\n";
  }
  const EvalRun bad = Eval("--map near-grid9 --mode lifelong --orders " + orders);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find(":2: dropoff: 99 is not a node"), std::string::npos) << bad.err;
  const EvalRun planner = Eval("--map near-grid9 --mode lifelong --policy planner");
  EXPECT_NE(planner.exit_code, 0);
  EXPECT_NE(planner.err.find("plans one-shot tasks"), std::string::npos) << planner.err;
}

TEST_F(EvalTest, AScenarioRunsOnlyOnTheMapItNames) {
  Scenario sc;
  sc.map = "near-grid9";
  sc.episodes = {Task{{0, 8}, {8, 0}}};
  const std::string file = (dir_ / "near-grid9-scenario.json").string();
  {
    std::ofstream f(file);
    f << SerializeScenario(sc);
  }
  const EvalRun wrong = Eval("--map near-grid20 --scenario " + file + " --json");
  EXPECT_NE(wrong.exit_code, 0);
  EXPECT_NE(wrong.err.find("near-grid9"), std::string::npos) << wrong.err;
  EXPECT_NE(wrong.err.find("near-grid20"), std::string::npos) << wrong.err;
  EXPECT_EQ(Eval("--map near-grid9 --scenario " + file + " --json").exit_code, 0);
}

// A deployed team trained with the rollout (skylane-learner --plan-depth 1) and flown with every
// default: the rollout models the other drones as the copies they are, so it has no collision on
// tasks where modelling them as search drones (the old default) collides. The learner's weights
// carry "plan_others": "network".
TEST_F(EvalTest, ADeployedTeamsRolloutModelsTheCopiesByDefault) {
  const fs::path run = dir_ / "run";
  const std::string learner = std::string(SKYLANE_BIN_DIR) + "/skylane-learner";
  ASSERT_EQ(std::system((learner +
                         " --local --map near-grid9 --drones 3 --rounds 2 --episodes-per-round "
                         "1500 --seed 5 --plan-depth 1 --no-optimal --out " +
                         run.string() + " >/dev/null 2>&1")
                            .c_str()),
            0);
  const std::string weights = (run / "marl-sa.weights").string();
  std::ifstream in(weights, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("\"plan_others\":\"network\""), std::string::npos);
  const std::string common = "--map near-grid9 --policy dqn --weights " + weights +
                             " --drones 3 --episodes 500 --seed 77 "
                             "--json -q";
  const nlohmann::json deployed = Eval(common).LastJson();
  const nlohmann::json copies = Eval(common + " --plan-others network").LastJson();
  const nlohmann::json as_search = Eval(common + " --plan-others search").LastJson();
  const nlohmann::json greedy = Eval(common + " --plan-depth 0").LastJson();
  EXPECT_EQ(deployed["collision_rate"].get<double>(), 0.0);
  EXPECT_EQ(deployed["mean_team_cost"], copies["mean_team_cost"]);
  EXPECT_GT(as_search["collision_rate"].get<double>(), 0.0);  // why the default changed
  EXPECT_LE(deployed["collision_rate"].get<double>(), greedy["collision_rate"].get<double>());
  EXPECT_LE(deployed["mean_team_cost"].get<double>(), greedy["mean_team_cost"].get<double>());
}

}  // namespace
}  // namespace skylane
