// skylane-eval --mode lifelong: orders keep arriving for a horizon of steps; the summary is
// throughput, service time, planning CPU per step and the free-flow ceiling (docs/LIFELONG.md).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/core/world_config.h"
#include "common/maps/map.h"
#include "common/paths/shortest_paths.h"
#include "policy_registry.h"

namespace skylane::eval {

struct LifelongFlags {
  std::string mode = "one-shot";  // or "lifelong"
  int horizon = 10000;
  double order_rate = 50.0;  // per 1,000 steps
  std::string orders_file;
  std::vector<int> depots;
  int deadline_steps = 0;
  std::string assigner = "nearest";
  bool ceiling = false;
  // --make-way: idle drones move out of the way (auto: on for --policy windowed, off otherwise)
  std::string make_way = "auto";
  // --policy windowed (the windowed planner, common/solver/windowed_planner.h)
  int window = 60;
  int replan = 10;
  double step_budget_ms = 500.0;
  int64_t step_budget_expansions = 0;
  std::string windowed_priority = "oldest";
  bool Lifelong() const { return mode == "lifelong"; }
  bool MakeWay(const std::string& policy) const {
    return make_way == "on" || (make_way == "auto" && policy == "windowed");
  }
};

// Adds --mode, --horizon, --order-rate, --orders, --depots, --deadline, --assigner, --ceiling,
// --make-way, --window, --replan, --step-budget-ms, --step-budget-expansions.
void AddLifelongOptions(CLI::App& app, LifelongFlags* flags);

struct LifelongRun {
  const Map* map = nullptr;
  std::shared_ptr<const ShortestPaths> paths;
  WorldConfig world;  // rules skylane; max_steps is replaced by the horizon
  std::string policy_name;
  int episodes = 1;
  int drones = 3;
  uint64_t seed = 1;
  std::string per_episode_path;
  bool quiet = false;
  std::string record_path;  // a replay file of the first record_max episodes (0: all)
  int record_max = 100;
  std::string version;  // skylane's, for the replay header
};

// Runs the episodes (episode k: drones placed as task (seed, k)'s starts, orders from the stream
// seeded (seed, k), or the file) and returns the JSON summary. Throws on bad flags.
nlohmann::json RunLifelong(const LifelongRun& run, const LifelongFlags& flags);

}  // namespace skylane::eval
