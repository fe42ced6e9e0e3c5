// Scoring a policy on the DRP challenge's problems with the challenge's own rule.
#pragma once

#include <string>
#include <vector>

#include "common/core/types.h"

namespace skylane::drp {

struct Problem {
  int id = 0;
  std::string map;
  std::vector<NodeId> starts;
  std::vector<NodeId> goals;
};

// The problems of a challenge file ({"instances": [{"id", "map", "drones", "start", "goal"}]}).
// Throws std::runtime_error naming the file, the problem and the value.
std::vector<Problem> ReadProblems(const std::string& path);

struct ScoreOptions {
  std::string policy = "planner";  // planner | optimal | search | random | dqn
  // dqn: a weights file trained with skylane-learner --rules drp (every problem), or a folder
  // holding MAP-DRONESd.weights or MAP.weights per problem (the first that exists).
  std::string weights;
  std::string maps_dir;
  int episodes = 10;
  uint64_t seed = 1;  // random: the action stream; planner: the shuffled priority orders
  int planner_orders = 400;
  int planner_iterations = 3000;       // rounds of large-neighbourhood search
  double planner_temperature = 0;      // > 0: simulated annealing in those rounds
  double time_budget_seconds = 0;      // > 0: the planner's budget per problem (0: none)
  double optimal_budget_seconds = 10;  // optimal: the search's budget per problem
};

// One problem's line of the challenge's score file, plus what skylane adds.
struct ProblemScore {
  Problem problem;
  double runtime = 0;        // mean seconds per episode (policy and environment)
  double distance = 0;       // mean over episodes of the drones' summed distance_from_start
  double time_step = 0;      // mean termination step
  double goal_rate = 0;      // mean fraction of drones standing on their goal at the end
  int goal_count = 0;        // episodes in which every drone ended on its goal
  double subtotal_cost = 0;  // mean over episodes of the sum of arrival steps (100: never)
  int lower_bound = 0;       // sum of the drones' fewest steps, collisions ignored
  int collision_episodes = 0;
  // optimal: a proven lower bound on the problem's optimal cost, and whether the plan flown is
  // proven optimal (then optimum_bound is its cost). -1 for the other policies.
  int optimum_bound = -1;
  bool proven = false;
  std::vector<std::vector<NodeId>> actions;  // the first episode's joint actions per step
};

struct Score {
  std::vector<ProblemScore> problems;
  double final_cost = 0;
  int lower_bound = 0;
  int optimum_bound = -1;  // optimal: the sum of the proven lower bounds
  int proven = 0;          // optimal: problems whose plan is proven optimal
};

Score RunScore(const std::vector<Problem>& problems, const ScoreOptions& options);

}  // namespace skylane::drp
