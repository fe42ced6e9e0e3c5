// skylane-drp: the DRP environment's rules in C++: replay recordings of the reference, score the
// challenge's problems, time the stepping.
#include <CLI/CLI.hpp>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "actions_check.h"
#include "bench.h"
#include "python_policy.h"
#include "recording.h"
#include "replay.h"
#include "score.h"

namespace {

constexpr double kPublicBest = 12785.8;  // the one public scored entry (a WQMIX learner)

nlohmann::json ScoreJson(const skylane::drp::Score& s, const skylane::drp::ScoreOptions& o) {
  nlohmann::json problems = nlohmann::json::array();
  for (const auto& p : s.problems) {
    problems.push_back({{"instance_id", p.problem.id},
                        {"map", p.problem.map},
                        {"drones", p.problem.starts.size()},
                        {"runtime", p.runtime},
                        {"distance", p.distance},
                        {"time_step", p.time_step},
                        {"goal_rate", p.goal_rate},
                        {"goal_count", p.goal_count},
                        {"subtotal_cost", p.subtotal_cost},
                        {"lower_bound", p.lower_bound},
                        {"collision_episodes", p.collision_episodes}});
    if (p.optimum_bound >= 0) {
      problems.back()["optimum_bound"] = p.optimum_bound;
      problems.back()["proven_optimal"] = p.proven;
    }
  }
  nlohmann::json out = {{"policy", o.policy},
                        {"episodes", o.episodes},
                        {"Score", problems},
                        {"final cost", s.final_cost},
                        {"lower_bound", s.lower_bound},
                        {"ratio", s.lower_bound > 0 ? s.final_cost / s.lower_bound : 0.0},
                        {"public_best", kPublicBest}};
  if (s.optimum_bound >= 0) {
    out["optimum_bound"] = s.optimum_bound;
    out["proven_optimal"] = s.proven;
  }
  return out;
}

void PrintScore(const skylane::drp::Score& s, const skylane::drp::ScoreOptions& o) {
  std::cout << "policy " << o.policy << ", " << o.episodes << " episodes per problem\n";
  std::cout << " id  map           drones  cost     bound  goal_rate  collisions  time_step  "
               "runtime_ms\n";
  int collisions = 0;
  for (const auto& p : s.problems) {
    collisions += p.collision_episodes;
    std::cout << std::setw(3) << p.problem.id << "  " << std::left << std::setw(13) << p.problem.map
              << std::right << std::setw(7) << p.problem.starts.size() << std::fixed
              << std::setprecision(1) << std::setw(8) << p.subtotal_cost << std::setw(8)
              << p.lower_bound << std::setprecision(3) << std::setw(10) << p.goal_rate
              << std::setw(12) << p.collision_episodes << std::setprecision(1) << std::setw(11)
              << p.time_step << std::setprecision(3) << std::setw(12) << p.runtime * 1e3 << "\n";
  }
  std::cout << std::setprecision(1) << "final cost " << s.final_cost << ", lower bound "
            << s.lower_bound << ", ratio " << std::setprecision(4)
            << (s.lower_bound > 0 ? s.final_cost / s.lower_bound : 0.0) << ", episodes with a "
            << "collision " << collisions << " (public best " << std::setprecision(1) << kPublicBest
            << ")\n";
  if (s.optimum_bound >= 0) {
    std::cout << "optimal: " << s.proven << " of " << s.problems.size()
              << " problems proven optimal; proven lower bound on the optimum " << s.optimum_bound
              << "\n";
    for (const auto& p : s.problems) {
      if (!p.proven) {
        std::cout << "  problem " << p.problem.id << ": not proven, optimum in [" << p.optimum_bound
                  << ", " << p.subtotal_cost << "]\n";
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"skylane-drp: the DRP environment's rules (docs/DRP.md): replay, score, bench"};
  app.require_subcommand(1);

  auto* replay = app.add_subcommand(
      "replay", "Replay recorded episodes (JSON lines, .gz or plain) and compare every field");
  std::string recording;
  const std::string shipped_maps = std::string(SKYLANE_MAPS_DIR) + "/drp";
  std::string maps_dir = shipped_maps;
  double tolerance = 1e-6;
  replay->add_option("file", recording, "the recording (FILE.jsonl or FILE.jsonl.gz)")->required();
  replay->add_option("--maps", maps_dir, "folder holding map_NAME/{node,edge}.csv folders")
      ->capture_default_str();
  replay->add_option("--tolerance", tolerance, "largest difference of two equal floats")
      ->capture_default_str();

  auto* score = app.add_subcommand("score", "Score a policy on the challenge's problems");
  skylane::drp::ScoreOptions so;
  skylane::drp::BenchOptions bo;
  std::string problems_path = shipped_maps + "/problems.json";
  so.maps_dir = shipped_maps;
  bo.maps_dir = shipped_maps;
  std::string actions_out;
  bool json_out = false;
  score
      ->add_option("--policy", so.policy,
                   "planner | optimal | search | random | dqn (--weights) | FILE.py (a "
                   "submission defining policy(obs, env), run through the Python drop-in "
                   "skylane.drp)")
      ->capture_default_str();
  score->add_option("--weights", so.weights,
                    "dqn: weights trained with skylane-learner --rules drp, or a folder of "
                    "MAP-DRONESd.weights / MAP.weights (the deployed team flies it greedily)");
  score->add_option("--problems", problems_path, "the problems file (the challenge's 30)")
      ->capture_default_str();
  score->add_option("--maps", so.maps_dir, "folder holding map_NAME/{node,edge}.csv folders")
      ->capture_default_str();
  score->add_option("--episodes", so.episodes, "episodes per problem")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  score->add_option("--seed", so.seed, "seed of the random policy / the planner's shuffles")
      ->capture_default_str();
  score->add_option("--planner-orders", so.planner_orders, "planner: priority orders to try")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  score
      ->add_option("--planner-iterations", so.planner_iterations,
                   "planner: rounds of large-neighbourhood search after the orders")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  score
      ->add_option("--planner-temperature", so.planner_temperature,
                   "planner: > 0 takes worse LNS rounds with probability exp(-d/T), T falling "
                   "to 0 (the best plan seen is kept)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  score
      ->add_option("--time-budget", so.time_budget_seconds,
                   "seconds of planning per problem (0: no limit; then the plan depends on the "
                   "seed alone)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  score
      ->add_option(
          "--optimal-budget", so.optimal_budget_seconds,
          "optimal: CPU seconds per problem for the whole proof (joint search, subset bound, "
          "conflict-based search; after the planner)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  score->add_flag("--json", json_out, "print the score as JSON (the challenge's fields)");
  score->add_option("--actions-out", actions_out,
                    "write every problem's joint actions per step (first episode) as JSON");

  auto* check = app.add_subcommand(
      "check-actions", "Replay a --actions-out file through the DRP world: collisions and cost");
  std::string actions_file;
  check->add_option("file", actions_file, "the joint actions (skylane-drp score --actions-out)")
      ->required();
  check->add_option("--problems", problems_path, "the problems file (the challenge's 30)")
      ->capture_default_str();
  check->add_option("--maps", maps_dir, "folder holding map_NAME/{node,edge}.csv folders")
      ->capture_default_str();

  auto* bench = app.add_subcommand("bench", "Steps per second with random available actions");
  bench->add_option("--maps", bo.maps_dir, "folder holding map_NAME/{node,edge}.csv folders")
      ->capture_default_str();
  bench->add_option("--map", bo.map, "map folder name")->capture_default_str();
  bench->add_option("--drones", bo.drones, "drones")->capture_default_str();
  bench->add_option("--steps", bo.steps, "steps to time")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bench->add_option("--seed", bo.seed, "seed of tasks and actions")->capture_default_str();
  bench->add_flag("--world", bo.through_world,
                  "step through World::Step (rules = drp) instead of the DRP episode itself");

  CLI11_PARSE(app, argc, argv);
  try {
    if (replay->parsed()) {
      const auto lines = skylane::drp::ReadJsonLines(recording);
      const auto report = skylane::drp::Replay(lines, maps_dir, tolerance);
      if (!report.first_difference.empty()) {
        std::cout << report.identical << "/" << report.episodes
                  << " episodes identical before the first difference\n"
                  << "first difference: " << report.first_difference << "\n";
        return 1;
      }
      std::cout << report.identical << "/" << report.episodes << " episodes identical ("
                << report.steps << " steps)\n";
      return report.episodes > 0 ? 0 : 1;
    }
    if (score->parsed()) {
      const auto problems = skylane::drp::ReadProblems(problems_path);
      const auto s =
          skylane::drp::IsPythonPolicy(so.policy)
              ? skylane::drp::RunPythonScore(problems, problems_path, so, !actions_out.empty())
              : skylane::drp::RunScore(problems, so);
      if (json_out) {
        std::cout << ScoreJson(s, so).dump(1) << "\n";
      } else {
        PrintScore(s, so);
      }
      if (!actions_out.empty()) {
        nlohmann::json out = {{"problems", nlohmann::json::array()}};
        for (const auto& p : s.problems) {
          out["problems"].push_back({{"id", p.problem.id}, {"actions", p.actions}});
        }
        std::ofstream f(actions_out);
        if (!f) throw std::runtime_error(actions_out + ": cannot write");
        f << out.dump() << "\n";
      }
      return 0;
    }
    if (check->parsed()) {
      const auto problems = skylane::drp::ReadProblems(problems_path);
      const auto c = skylane::drp::CheckActions(actions_file, problems, maps_dir);
      std::cout << c.problems << " problems replayed: " << c.collisions << " with a collision, "
                << c.all_arrived << " with every drone arrived, final cost " << std::fixed
                << std::setprecision(1) << c.final_cost << "\n";
      if (!c.first_collision.empty()) std::cout << "first collision: " << c.first_collision << "\n";
      return c.collisions == 0 && c.problems > 0 ? 0 : 1;
    }
    if (bench->parsed()) {
      const auto r = skylane::drp::RunBench(bo);
      std::cout << std::fixed << std::setprecision(0) << bo.map << ", " << bo.drones
                << " drones, random available actions, "
                << (bo.through_world ? "World::Step" : "DrpEpisode::Step") << ": " << r.steps
                << " steps in " << std::setprecision(3) << r.cpu_seconds << " s of CPU ("
                << r.seconds << " s wall) = " << std::setprecision(2) << r.steps_per_second / 1e6
                << " M steps per CPU second (" << r.episodes << " episodes)\n";
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "skylane-drp: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
