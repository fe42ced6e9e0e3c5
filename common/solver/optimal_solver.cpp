#include "common/solver/optimal_solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <deque>
#include <functional>
#include <queue>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "common/solver/cbs_conflict.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_heuristic.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/cbs_timeline.h"
#include "common/solver/conflict_table.h"
#include "common/solver/joint_astar.h"
#include "common/solver/space_time_astar.h"

namespace skylane {

const char* ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kSolved:
      return "solved";
    case SolveStatus::kLimit:
      return "limit";
    case SolveStatus::kInfeasible:
      return "infeasible";
  }
  return "?";
}

using namespace cbs;  // the solver's parts (common/solver/cbs_*.h and friends)

namespace {

struct HighNode {
  int parent = -1;
  Constraint constraint;  // the constraint added by this node (none at the root)
  Plan plan;              // the replanned path of constraint.agent
  int cost = 0;
  int h = 0;  // admissible estimate of the cost still to add (the pairwise heuristic)
  int conflicts = 0;
  int depth = 0;
};

}  // namespace

OptimalSolver::OptimalSolver(std::shared_ptr<const ShortestPaths> paths, SolverOptions options)
    : paths_(std::move(paths)), options_(options) {
  if (!paths_) throw std::invalid_argument("OptimalSolver needs shortest paths");
}

SolveResult OptimalSolver::Solve(const Task& task) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto thread_cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
  };
  const double cpu0 = thread_cpu_ms();
  const Graph& g = paths_->graph();
  const std::string problem = ValidateTask(task, g.NumNodes());
  if (!problem.empty()) throw std::invalid_argument("OptimalSolver: invalid task: " + problem);
  const int n = task.NumDrones();
  const bool vanish = options_.vanish_at_goal;
  SolveResult result;
  LowLevelStats low;
  low.budget = options_.max_low_expansions;
  auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  auto finish = [&](SolveStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.low_expansions = low.expansions;
    result.low_calls = low.calls;
    result.ms = elapsed_ms();
    result.cpu_ms = thread_cpu_ms() - cpu0;
    return result;
  };

  const bool use_joint = n <= options_.joint_max_drones;
  auto joint_fallback = [&]() {
    result.method = "joint-astar";
    const JointOutcome j = JointAStar(*paths_, task, vanish, options_.max_joint_states, [&] {
      return options_.time_limit_ms > 0.0 && elapsed_ms() > options_.time_limit_ms;
    });
    result.joint_expanded = j.expanded;
    if (j.solved) {
      result.cost = j.cost;
      result.paths = j.paths;
      return finish(SolveStatus::kSolved, "");
    }
    if (j.limit) return finish(SolveStatus::kLimit, "joint A* state or time limit reached");
    return finish(SolveStatus::kInfeasible, "joint A* exhausted every joint state");
  };
  std::deque<HighNode> nodes;  // a deque: plans stay put while children are added
  std::vector<Plan> root_plans(n);
  {
    AgentConstraints none;
    none.num_nodes = g.NumNodes();
    std::vector<Timeline> planned;
    for (int i = 0; i < n; ++i) {
      const ConflictTable cat(g.NumNodes(), planned, vanish);
      if (!PlanAgent(*paths_, task.starts[i], task.goals[i], none, cat, vanish, &low,
                     &root_plans[i])) {
        if (low.expansions > low.budget) return finish(SolveStatus::kLimit, "low-level budget");
        return finish(SolveStatus::kInfeasible,
                      "drone " + std::to_string(i) + " cannot reach its goal");
      }
      planned.push_back(MakeTimeline(root_plans[i], task.starts[i], task.goals[i]));
    }
  }
  auto plans_of = [&](int id) {
    std::vector<const Plan*> plans(n, nullptr);
    for (int x = id; x > 0; x = nodes[x].parent) {
      const DroneId a = nodes[x].constraint.agent;
      if (!plans[a]) plans[a] = &nodes[x].plan;
    }
    for (int i = 0; i < n; ++i) {
      if (!plans[i]) plans[i] = &root_plans[i];
    }
    return plans;
  };
  auto timelines_of = [&](const std::vector<const Plan*>& plans) {
    std::vector<Timeline> tls;
    tls.reserve(n);
    for (int i = 0; i < n; ++i)
      tls.push_back(MakeTimeline(*plans[i], task.starts[i], task.goals[i]));
    return tls;
  };
  // The pairwise dependency heuristic (or none): h and which conflict to split.
  PairwiseHeuristic heuristic(*paths_, task, vanish, &low, options_.heuristic_share,
                              options_.pair_max_nodes);
  const bool use_h = options_.pairwise_heuristic && n > 1;
  auto constraints_of = [&](int id) { return ConstraintsOf(nodes, id, n); };
  struct OpenItem {
    int cost, conflicts, depth, id;  // cost: the node's f = cost + h
  };
  auto worse = [](const OpenItem& a, const OpenItem& b) {
    if (a.cost != b.cost) return a.cost > b.cost;
    if (a.conflicts != b.conflicts) return a.conflicts > b.conflicts;
    if (a.depth != b.depth) return a.depth < b.depth;
    return a.id > b.id;
  };
  std::priority_queue<OpenItem, std::vector<OpenItem>, decltype(worse)> open(worse);
  {
    HighNode root;
    for (const Plan& p : root_plans) root.cost += Arrival(p);
    std::vector<const Plan*> plans(n);
    for (int i = 0; i < n; ++i) plans[i] = &root_plans[i];
    FoundConflict fc;
    const std::vector<Timeline> tls = timelines_of(plans);
    root.conflicts = FindConflicts(tls, vanish, &fc);
    if (use_h && root.conflicts > 0) {
      const PairwiseHeuristic::Value v =
          heuristic.Evaluate(std::vector<std::vector<Constraint>>(n), tls);
      if (v.infeasible) {
        return finish(SolveStatus::kInfeasible, "two drones cannot both reach their goals");
      }
      root.h = v.h;
    }
    nodes.push_back(std::move(root));
    open.push(OpenItem{nodes[0].cost + nodes[0].h, nodes[0].conflicts, 0, 0});
    result.high_generated = 1;
  }
  while (!open.empty()) {
    const OpenItem item = open.top();
    open.pop();
    if (use_joint && result.high_expanded >= options_.cbs_nodes_before_joint) {
      return joint_fallback();
    }
    if (result.high_expanded >= options_.max_high_nodes) {
      return finish(SolveStatus::kLimit,
                    "node limit " + std::to_string(options_.max_high_nodes) + " reached");
    }
    if (options_.time_limit_ms > 0.0 && elapsed_ms() > options_.time_limit_ms) {
      return finish(SolveStatus::kLimit, "time limit reached");
    }
    ++result.high_expanded;
    const std::vector<const Plan*> plans = plans_of(item.id);
    FoundConflict fc;
    const std::vector<Timeline> tls = timelines_of(plans);
    const int count = FindConflicts(tls, vanish, &fc);
    if (count == 0) {
      result.cost = nodes[item.id].cost;
      result.paths.clear();
      for (int i = 0; i < n; ++i) result.paths.push_back(ToTimedPath(*plans[i], task.starts[i]));
      return finish(SolveStatus::kSolved, "");
    }
    std::vector<std::vector<Constraint>> node_constraints;
    if (use_h) {
      // Split the earliest conflict of the most dependent pair (the heuristic's largest weight).
      node_constraints = constraints_of(item.id);
      const PairwiseHeuristic::Value v = heuristic.Evaluate(node_constraints, tls);
      int best_a = fc.a, best_b = fc.b, best_w = -1;
      for (const auto& [a, b, w] : v.weights) {
        if (w > best_w) best_a = a, best_b = b, best_w = w;
      }
      if (best_a != fc.a || best_b != fc.b) {
        int ignored = 0;
        for (const FoundConflict& pc : ConflictsPerPair(tls, vanish, &ignored)) {
          if (pc.a == best_a && pc.b == best_b) fc = pc;
        }
      }
    }
    const std::array<Constraint, 2> children = SplitConflict(g, fc);
    for (const Constraint& c : children) {
      const DroneId a = c.agent;
      AgentConstraints ac;
      ac.num_nodes = g.NumNodes();
      ac.Add(c, task.goals[a]);
      for (int x = item.id; x > 0; x = nodes[x].parent) {
        if (nodes[x].constraint.agent == a) ac.Add(nodes[x].constraint, task.goals[a]);
      }
      HighNode child;
      std::vector<Timeline> others;
      for (int i = 0; i < n; ++i) {
        if (i != a) others.push_back(tls[i]);
      }
      const ConflictTable cat(g.NumNodes(), others, vanish);
      if (!PlanAgent(*paths_, task.starts[a], task.goals[a], ac, cat, vanish, &low, &child.plan)) {
        if (low.expansions > low.budget) {
          return finish(SolveStatus::kLimit, "low-level expansion limit reached");
        }
        continue;  // this branch has no solution
      }
      child.parent = item.id;
      child.constraint = c;
      child.depth = nodes[item.id].depth + 1;
      child.cost = nodes[item.id].cost - Arrival(*plans[a]) + Arrival(child.plan);
      std::vector<const Plan*> child_plans = plans;
      child_plans[a] = &child.plan;
      FoundConflict ignored;
      std::vector<Timeline> child_tls = tls;
      child_tls[a] = MakeTimeline(child.plan, task.starts[a], task.goals[a]);
      child.conflicts = FindConflicts(child_tls, vanish, &ignored);
      if (use_h && child.conflicts > 0) {
        std::vector<std::vector<Constraint>> cs = node_constraints;
        cs[a].push_back(c);
        const PairwiseHeuristic::Value v = heuristic.Evaluate(cs, child_tls);
        if (v.infeasible) continue;  // no solution below this node
        // The child's subtree is part of its parent's: the parent's f bounds it too.
        child.h = std::max(v.h, item.cost - child.cost);
      }
      nodes.push_back(std::move(child));
      const int id = static_cast<int>(nodes.size()) - 1;
      open.push(OpenItem{nodes[id].cost + nodes[id].h, nodes[id].conflicts, nodes[id].depth, id});
      ++result.high_generated;
    }
  }
  return finish(SolveStatus::kInfeasible, "every branch of the constraint tree is infeasible");
}

}  // namespace skylane
