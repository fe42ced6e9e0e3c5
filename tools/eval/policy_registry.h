// The named drone policies skylane-eval can run; each policy file registers itself at start-up.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/core/task.h"
#include "common/core/world.h"
#include "common/maps/map.h"
#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"

namespace skylane::eval {

// What a policy may use to build itself: the map, its shortest paths and the world's rules.
struct PolicyContext {
  const Map* map = nullptr;
  std::shared_ptr<const ShortestPaths> paths;
  WorldConfig world;
  // Lifelong episodes (skylane-eval --mode lifelong): the search policy flies the fleet rule
  // without the gridlock repair there (its figures are the learner's lifelong baseline's).
  bool lifelong = false;
};

// The policies of all drones for a run. Begin is called before every episode.
class EpisodePolicies {
 public:
  virtual ~EpisodePolicies() = default;
  // False when this method cannot play the task (e.g. a planner found no plan within its limit);
  // the episode then counts as failed: no drone arrives.
  virtual bool Begin(const Task& task) { return true; }
  virtual Policy* ForDrone(DroneId drone) = 0;
  // Extra fields for the JSON summary (e.g. planner statistics).
  virtual void AddStats(nlohmann::json& out) const {}
  // Extra fields for the last episode's line of --per-episode (e.g. "solver_status", the plan's
  // cost, a proven bound); called after the episode.
  virtual void AddEpisodeInfo(nlohmann::json& line) const {}
};

struct PolicyEntry {
  std::string name;  // the value of --policy
  std::string help;
  // Adds this policy's own flags (e.g. --weights FILE) to the app; may be empty. Flags are shared
  // by every policy, so name them so they cannot clash.
  std::function<void(CLI::App&)> add_options;
  std::function<std::unique_ptr<EpisodePolicies>(const PolicyContext&)> make;
};

// Call from a namespace-scope initialiser in the policy's own .cpp file in tools/eval/:
//   const bool kRegistered = skylane::eval::RegisterPolicy({"dqn", "...", add, make});
// Throws std::logic_error on a duplicate name.
bool RegisterPolicy(PolicyEntry entry);
const std::vector<PolicyEntry>& RegisteredPolicies();  // sorted by name
const PolicyEntry* FindPolicy(const std::string& name);

// One policy object serving every drone (for stateless rules such as the search module).
class SharedPolicy : public EpisodePolicies {
 public:
  explicit SharedPolicy(std::unique_ptr<Policy> policy) : policy_(std::move(policy)) {}
  Policy* ForDrone(DroneId) override { return policy_.get(); }

 private:
  std::unique_ptr<Policy> policy_;
};

}  // namespace skylane::eval
