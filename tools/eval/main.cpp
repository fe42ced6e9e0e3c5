// skylane-eval: runs a policy on seeded episodes or a scenario file, in process, and summarises
// goal rate, team cost, collisions and deadlocks (optionally against the optimal team cost).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "common/core/stats.h"
#include "common/drp/drp_map.h"
#include "common/drp/world_factory.h"
#include "common/maps/map_file.h"
#include "common/maps/scenario.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/episode_runner.h"
#include "common/replay/replay_writer.h"
#include "common/solver/optimal_solver.h"
#include "common/solver/optimum_comparison.h"
#include "lifelong_eval.h"
#include "policy_registry.h"
#include "solver_flags.h"

int main(int argc, char** argv) {
  using namespace skylane;
  using nlohmann::json;
  spdlog::set_default_logger(spdlog::stderr_color_mt("skylane-eval"));

  CLI::App app{"skylane-eval: evaluate a drone policy on seeded episodes or a scenario"};
  std::string map_arg, policy_name = "search", scenario_path, per_episode_path;
  int episodes = 100, drones = 3, max_steps = 0;
  uint64_t seed = 1;
  bool as_json = false, compare = false, stay_at_goal = false, quiet = false;
  std::string on_collision = "end_episode";
  std::string policy_help = "Policy:";
  for (const auto& e : eval::RegisteredPolicies())
    policy_help += " " + e.name + " (" + e.help + ")";
  std::vector<std::string> names;
  for (const auto& e : eval::RegisteredPolicies()) names.push_back(e.name);
  app.add_option("--map", map_arg, "Map file, or a shipped map name (aoba18)")->required();
  app.add_option("--policy", policy_name, policy_help)->check(CLI::IsMember(names));
  app.add_option("--episodes", episodes, "Seeded episodes to run")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "Seed of the task generator (episode k is task (seed, k))");
  app.add_option("--drones", drones, "Drones per seeded episode")->check(CLI::PositiveNumber);
  app.add_option("--scenario", scenario_path,
                 "Scenario file with fixed tasks (overrides "
                 "--episodes and --drones; its \"map\", when set, must name --map)")
      ->check(CLI::ExistingFile);
  app.add_option("--max-steps", max_steps, "Episode step limit (0 = DefaultMaxSteps of the map)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--stay-at-goal", stay_at_goal, "Drones park at their goal instead of vanishing");
  app.add_option("--on-collision", on_collision, "end_episode or remove_drones")
      ->check(CLI::IsMember({"end_episode", "remove_drones"}));
  std::string rules = "skylane";
  std::string drp_collision = "terminated";
  app.add_option("--rules", rules,
                 "skylane (docs/WORLD.md) or drp (the DRP environment's rules, docs/DRP.md; "
                 "--map may then be a map_NAME/ folder of node.csv and edge.csv)")
      ->check(CLI::IsMember({"skylane", "drp"}));
  app.add_option("--drp-collision", drp_collision, "drp rules: terminated or bounceback")
      ->check(CLI::IsMember({"terminated", "bounceback"}));
  app.add_flag("--json", as_json, "Print the summary as one JSON object on the last line");
  app.add_flag("--compare-optimal", compare,
               "Also solve every task optimally (limits: --solver-*, CPU time); report "
               "mean_optimal_cost and cost_ratio");
  app.add_flag("-q,--quiet", quiet, "No progress on stderr");
  std::string record_path;
  int record_max = 100;
  app.add_option("--record", record_path,
                 "Write a replay file (skylane.replay.v1, docs/REPLAY.md) of the episodes");
  app.add_option("--record-max", record_max, "Record at most the first N episodes (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--per-episode", per_episode_path,
                 "Write one JSON line per episode to FILE (task, cost, arrivals, collisions, "
                 "deadlock, solver status, lower bound)");
  eval::LifelongFlags lifelong;
  eval::AddLifelongOptions(app, &lifelong);
  for (const auto& e : eval::RegisteredPolicies()) {
    if (e.add_options) e.add_options(app);
  }
  CLI11_PARSE(app, argc, argv);

  try {
    const auto wall0 = std::chrono::steady_clock::now();
    const bool drp = ParseRuleSet(rules) == RuleSetKind::kDrp;
    const Map map = drp && std::filesystem::is_directory(map_arg)
                        ? LoadDrpMap(map_arg)
                        : LoadMap(ResolveMapPath(map_arg));
    auto paths = std::make_shared<const ShortestPaths>(map.graph);
    WorldConfig wc;
    DrpConfig drp_config;
    wc.vanish_at_goal = !stay_at_goal;
    wc.on_collision = ParseCollisionMode(on_collision);
    wc.max_steps = max_steps > 0 ? max_steps : DefaultMaxSteps(*paths);
    if (drp) {
      wc.rules = RuleSetKind::kDrp;
      wc.vanish_at_goal = false;  // DRP drones stay pinned at their goal
      drp_config.collision = ParseDrpCollision(drp_collision);
      wc.max_steps = max_steps > 0 ? max_steps : drp_config.time_limit;
    }

    if (lifelong.Lifelong()) {
      if (!scenario_path.empty() || compare) {
        throw std::invalid_argument("--mode lifelong takes no --scenario or --compare-optimal");
      }
      eval::LifelongRun run{&map,     paths,       wc,         policy_name,
                            episodes, drones,      seed,       per_episode_path,
                            quiet,    record_path, record_max, SKYLANE_VERSION};
      const json out = eval::RunLifelong(run, lifelong);
      if (as_json) {
        std::cout << out.dump() << "\n";
      } else {
        std::cout << "lifelong " << policy_name << " on " << map.name << ": " << drones
                  << " drones, " << out["deliveries"] << " deliveries in " << out["steps"]
                  << " steps (" << out["deliveries_per_1000_steps"] << " per 1,000), mean service "
                  << out["mean_service_steps"] << " steps, " << out["collisions"]
                  << " collisions\n";
      }
      return 0;
    }

    std::vector<Task> tasks;
    if (!scenario_path.empty()) {
      Scenario scenario = LoadScenario(scenario_path, map.graph->NumNodes());
      // A scenario names the map its tasks were written for: refuse to run it on another one.
      if (!scenario.map.empty() && scenario.map != map.name) {
        throw std::invalid_argument(scenario_path +
                                    ": \"map\": the scenario was written for map '" + scenario.map +
                                    "', but --map " + map_arg + " is map '" + map.name + "'");
      }
      tasks = std::move(scenario.episodes);
    } else {
      if (drones > map.graph->NumNodes()) {
        throw std::invalid_argument("--drones " + std::to_string(drones) + " exceeds the " +
                                    std::to_string(map.graph->NumNodes()) + " nodes of " +
                                    map.source);
      }
      for (int k = 0; k < episodes; ++k) {
        tasks.push_back(GenerateTask(map.graph->NumNodes(), drones, seed, k));
      }
    }

    const eval::PolicyEntry* entry = eval::FindPolicy(policy_name);
    eval::PolicyContext ctx{&map, paths, wc};
    std::unique_ptr<eval::EpisodePolicies> policies = entry->make(ctx);
    std::optional<OptimalSolver> solver;
    if (compare) {
      RequireSkylaneRules(wc.rules, "--compare-optimal (the exact CBS)");
      solver.emplace(paths, eval::SolverOptionsFromFlags(wc));
    }

    World world = MakeWorld(map.graph, wc, drp_config);
    std::optional<ReplayWriter> recorder;
    if (!record_path.empty()) {
      ReplayHeader header;
      header.map = map.name;
      header.world = wc;
      header.drp = drp_config;
      header.seed = seed;
      header.policy = policy_name;
      header.version = SKYLANE_VERSION;
      header.graph = map.graph;
      recorder.emplace(record_path, header);
    }
    MetricsAccumulator metrics;
    int unplayable = 0;
    std::ofstream per_episode;
    if (!per_episode_path.empty()) {
      per_episode.open(per_episode_path);
      if (!per_episode) throw std::runtime_error("--per-episode: cannot write " + per_episode_path);
    }
    long long bound_sum = 0;          // sum over episodes of the sum of shortest-path steps
    long long bound_all_arrived = 0;  // the same over episodes where every drone arrived
    std::vector<double> opt_ms, opt_cpu_ms, opt_nodes, policy_ms;
    OptimumComparison comparison;
    const int total = static_cast<int>(tasks.size());
    const int every = std::max(1, total / 20);
    for (int k = 0; k < total; ++k) {
      const Task& task = tasks[k];
      const auto t0 = std::chrono::steady_clock::now();
      EpisodeStats stats;
      const bool playable = policies->Begin(task);
      if (playable) {
        std::vector<Policy*> ps(task.NumDrones());
        for (int i = 0; i < task.NumDrones(); ++i) ps[i] = policies->ForDrone(i);
        EpisodeOptions options;
        const bool record = recorder && (record_max == 0 || k < record_max);
        if (record) {
          recorder->BeginEpisode(k, task);
          options.on_step = [&](const World& w, const std::vector<NodeId>& a, const StepResult& r) {
            recorder->Step(w, a, r);
          };
        }
        stats = RunEpisode(world, task, ps, options);
        if (record) recorder->EndEpisode(world);
      } else {
        ++unplayable;
        stats.drones = task.NumDrones();
        // no plan: no drone arrives; an unsolved task, not a deadlock; each drone is charged the
        // step limit
        stats.unsolved = true;
        stats.charged_cost = task.NumDrones() * wc.max_steps;
      }
      int bound = 0;  // the lower bound of the team cost: every drone flies a shortest path
      for (int i = 0; i < task.NumDrones(); ++i) {
        bound += paths->Distance(task.starts[i], task.goals[i]);
      }
      bound_sum += bound;
      if (stats.AllArrived()) bound_all_arrived += bound;
      policy_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      metrics.Add(stats);
      json line;
      if (per_episode.is_open()) {
        line = {{"episode", k},
                {"starts", task.starts},
                {"goals", task.goals},
                {"team_cost", stats.team_cost},
                {"charged_cost", stats.charged_cost},
                {"arrived", stats.arrived},
                {"drones", stats.drones},
                {"collisions", stats.collisions},
                {"deadlock", stats.Deadlock()},
                {"steps", stats.steps},
                {"planned", playable},
                {"lower_bound", bound}};
        policies->AddEpisodeInfo(line);
      }
      if (solver) {
        const SolveResult r = solver->Solve(task);
        if (per_episode.is_open()) {
          line["optimal_status"] = ToString(r.status);
          if (r.solved()) line["optimal_cost"] = r.cost;
        }
        opt_ms.push_back(r.ms);
        opt_cpu_ms.push_back(r.cpu_ms);
        opt_nodes.push_back(static_cast<double>(r.high_expanded));
        comparison.Add(stats, r.solved() ? r.cost : kUnsolvedCost);
        if (!r.solved()) {
          spdlog::warn("episode {}: optimal solver: {} ({})", k, ToString(r.status), r.message);
        }
      }
      if (per_episode.is_open()) per_episode << line.dump() << '\n';
      if (!quiet && total >= 50 && ((k + 1) % every == 0 || k + 1 == total)) {
        const EvalMetrics m = metrics.Summary();
        std::fprintf(stderr, "[skylane-eval] %d/%d episodes  goal_rate %.4f  collisions %.4f\n",
                     k + 1, total, m.goal_rate, m.collision_rate);
      }
    }
    if (recorder) {
      recorder->Close();
      if (!quiet) {
        std::fprintf(stderr, "[skylane-eval] recorded %d episodes in %s\n", recorder->episodes(),
                     record_path.c_str());
      }
    }
    const EvalMetrics m = metrics.Summary();
    json out;
    out["policy"] = policy_name;
    out["map"] = map.name;
    out["episodes"] = m.episodes;
    // drones per episode (seeded: --drones; a scenario: its largest fleet), and the total
    out["drones"] = m.max_drones;
    out["drones_per_episode_mean"] = m.DronesPerEpisodeMean();
    out["drone_episodes"] = m.drone_episodes;
    out["seed"] = scenario_path.empty() ? json(seed) : json(nullptr);  // a scenario has no seed
    out["scenario"] = scenario_path;
    out["max_steps"] = wc.max_steps;
    out["vanish_at_goal"] = wc.vanish_at_goal;
    out["rules"] = ToString(wc.rules);
    out["goal_rate"] = m.goal_rate;            // arrived drones / drone_episodes
    out["mean_team_cost"] = m.mean_team_cost;  // over complete episodes (every drone arrived)
    out["complete_episodes"] = m.all_arrived_episodes;
    out["all_arrived_episodes"] = m.all_arrived_episodes;
    // over all episodes, a drone that never arrives charged the step limit (the DRP rule)
    out["mean_team_cost_all_episodes"] = m.mean_charged_cost;
    // the episode outcomes: they sum to 1
    out["all_arrived_rate"] = m.all_arrived_rate;
    out["collision_rate"] = m.collision_rate;
    out["deadlock_rate"] = m.deadlock_rate;
    out["unsolved_rate"] = m.unsolved_rate;
    out["mean_steps"] = m.mean_steps;
    out["unplayable_episodes"] = unplayable;  // the policy found no plan: unsolved, no deadlock
    // the sum of shortest-path steps: no plan can cost less
    out["mean_lower_bound"] = total > 0 ? static_cast<double>(bound_sum) / total : 0.0;
    out["mean_lower_bound_all_arrived"] =
        m.all_arrived_episodes > 0
            ? json(static_cast<double>(bound_all_arrived) / m.all_arrived_episodes)
            : json(nullptr);
    out["cost_over_lower_bound"] =
        bound_all_arrived > 0 ? json(m.mean_team_cost * m.all_arrived_episodes / bound_all_arrived)
                              : json(nullptr);
    out["cost_over_lower_bound_all_episodes"] =
        bound_sum > 0 ? json(m.mean_charged_cost * m.episodes / bound_sum) : json(nullptr);
    out["median_episode_ms"] = Median(policy_ms);
    policies->AddStats(out);
    if (solver) {
      // null when nothing compares (no task solved, or none where every drone arrived)
      const auto or_null = [](std::optional<double> v) { return v ? json(*v) : json(nullptr); };
      out["optimal_solved"] = comparison.solved();
      out["mean_optimal_cost"] = or_null(comparison.MeanOptimalCostSolved());
      out["compared_episodes"] = comparison.compared();
      out["cost_ratio"] = or_null(comparison.CostRatio());
      out["optimal_median_ms"] = Median(opt_ms);
      out["optimal_p95_ms"] = Percentile(opt_ms, 0.95);
      out["optimal_max_ms"] =
          opt_ms.empty() ? 0.0 : *std::max_element(opt_ms.begin(), opt_ms.end());
      out["optimal_median_cpu_ms"] = Median(opt_cpu_ms);
      out["optimal_max_cpu_ms"] =
          opt_cpu_ms.empty() ? 0.0 : *std::max_element(opt_cpu_ms.begin(), opt_cpu_ms.end());
      out["optimal_time_limit_cpu_ms"] = solver->options().time_limit_ms;  // 0 = none
      out["optimal_node_limit"] = solver->options().max_high_nodes;
      out["optimal_median_high_nodes"] = Median(opt_nodes);
      out["optimal_max_high_nodes"] =
          opt_nodes.empty() ? 0.0 : *std::max_element(opt_nodes.begin(), opt_nodes.end());
    }
    out["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

    std::cout << "policy " << policy_name << " on " << map.name << " (" << map.graph->NumNodes()
              << " nodes), " << m.episodes << " episodes, " << m.max_drones
              << " drones per episode (" << m.drone_episodes << " drone-episodes)\n"
              << "  goal_rate      " << m.goal_rate << "\n"
              << "  mean_team_cost " << m.mean_team_cost << " (" << m.all_arrived_episodes
              << " episodes where every drone arrived); over all episodes " << m.mean_charged_cost
              << " (a drone that never arrives costs the step limit)\n"
              << "  collision_rate " << m.collision_rate << "\n"
              << "  deadlock_rate  " << m.deadlock_rate << "\n"
              << "  unsolved_rate  " << m.unsolved_rate << "\n";
    if (solver) {
      std::cout << "  optimal: solved " << comparison.solved() << "/" << total << ", mean cost "
                << out["mean_optimal_cost"].dump() << ", cost_ratio " << out["cost_ratio"].dump()
                << ", median " << out["optimal_median_ms"].get<double>() << " ms\n";
    }
    if (as_json) std::cout << out.dump() << std::endl;
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
