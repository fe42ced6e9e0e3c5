#include "common/solver/focal_cbs.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <set>
#include <stdexcept>
#include <tuple>

#include "common/solver/cbs_conflict.h"
#include "common/solver/cbs_constraint.h"
#include "common/solver/cbs_heuristic.h"
#include "common/solver/cbs_plan.h"
#include "common/solver/cbs_timeline.h"
#include "common/solver/conflict_table.h"
#include "common/solver/focal_astar.h"
#include "common/solver/sipp_planner.h"
#include "common/solver/space_time_astar.h"

namespace skylane {

namespace {

struct FocalNode {
  int parent = -1;
  cbs::Constraint constraint;  // added by this node (none at the root)
  cbs::Plan plan;              // the replanned path of constraint.agent
  int plan_bound = 0;          // its low-level lower bound
  int cost = 0;
  int bound_sum = 0;  // sum of the drones' low-level lower bounds
  // No plan below this node costs less: bound_sum (each drone's bound raised to its exact
  // optimum where the heuristic computed it) plus the pairwise heuristic, at least the parent's.
  int bound = 0;
  int conflicts = 0;
  int depth = 0;
};

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

FocalCbs::FocalCbs(std::shared_ptr<const ShortestPaths> paths, FocalOptions options)
    : paths_(std::move(paths)), options_(options) {
  if (!paths_) throw std::invalid_argument("FocalCbs needs shortest paths");
  if (!(options_.weight >= 1.0) || !std::isfinite(options_.weight)) {
    throw std::invalid_argument("FocalOptions.weight must be a finite number >= 1, got " +
                                std::to_string(options_.weight));
  }
}

FocalResult FocalCbs::Solve(const Task& task) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuMs();
  const Graph& g = paths_->graph();
  const std::string problem = ValidateTask(task, g.NumNodes());
  if (!problem.empty()) throw std::invalid_argument("FocalCbs: invalid task: " + problem);
  const int n = task.NumDrones();
  const bool vanish = options_.vanish_at_goal;
  FocalResult result;
  cbs::LowLevelStats low;
  low.budget = options_.max_low_expansions;
  auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  const double w = options_.weight;
  auto finish = [&](SolveStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.low_expansions = low.expansions;
    result.ms = elapsed_ms();
    result.cpu_ms = ThreadCpuMs() - cpu0;
    return result;
  };

  // The incumbent: the fleet planner's plan, if it finds one.
  PlannerResult incumbent;
  if (options_.incumbent_ms > 0.0) {
    PlannerOptions po;
    po.vanish_at_goal = vanish;
    po.horizon = options_.horizon;
    po.time_budget_ms = options_.incumbent_ms;
    incumbent = SippPlanner(paths_, po).Plan(task);
    if (incumbent.solved()) result.incumbent_cost = incumbent.cost;
  }
  auto take_incumbent = [&]() {
    result.cost = incumbent.cost;
    result.paths = incumbent.paths;
    result.method = "incumbent";
    return finish(SolveStatus::kSolved, "");
  };
  auto incumbent_proven = [&](int lower) {
    return incumbent.solved() &&
           static_cast<double>(incumbent.cost) <= options_.weight * lower + 1e-9;
  };

  std::deque<FocalNode> nodes;  // plans stay put while children are added
  cbs::PairwiseHeuristic heuristic(*paths_, task, vanish, &low, options_.heuristic_share,
                                   options_.pair_max_nodes);
  const bool use_h = options_.pairwise_heuristic && n > 1;
  // A node's bound from its drones' low-level bounds and the heuristic; false: no solution below.
  auto node_bound = [&](const std::vector<std::vector<cbs::Constraint>>& cs,
                        const std::vector<cbs::Timeline>& tls, const std::vector<int>& lbs,
                        int* out) {
    int sum = 0;
    for (int b : lbs) sum += b;
    *out = sum;
    if (!use_h) return true;
    const cbs::PairwiseHeuristic::Value v = heuristic.Evaluate(cs, tls);
    if (v.infeasible) return false;
    sum = v.h;
    for (int i = 0; i < n; ++i) sum += std::max(lbs[i], v.individual[i]);
    *out = sum;
    return true;
  };
  std::vector<cbs::Plan> root_plans(n);
  std::vector<int> root_bounds(n, 0);
  {
    cbs::AgentConstraints none;
    none.num_nodes = g.NumNodes();
    std::vector<cbs::Timeline> planned;
    for (int i = 0; i < n; ++i) {
      const cbs::ConflictTable cat(g.NumNodes(), planned, vanish);
      if (!cbs::PlanAgentFocal(*paths_, task.starts[i], task.goals[i], none, cat, vanish, w, &low,
                               &root_plans[i], &root_bounds[i])) {
        if (low.expansions > low.budget) return finish(SolveStatus::kLimit, "low-level budget");
        return finish(SolveStatus::kInfeasible,
                      "drone " + std::to_string(i) + " cannot reach its goal");
      }
      planned.push_back(cbs::MakeTimeline(root_plans[i], task.starts[i], task.goals[i]));
    }
  }
  auto plans_of = [&](int id, std::vector<int>* bounds) {
    std::vector<const cbs::Plan*> plans(n, nullptr);
    *bounds = root_bounds;
    for (int x = id; x > 0; x = nodes[x].parent) {
      const DroneId a = nodes[x].constraint.agent;
      if (!plans[a]) {
        plans[a] = &nodes[x].plan;
        (*bounds)[a] = nodes[x].plan_bound;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!plans[i]) plans[i] = &root_plans[i];
    }
    return plans;
  };
  auto timelines_of = [&](const std::vector<const cbs::Plan*>& plans) {
    std::vector<cbs::Timeline> tls;
    tls.reserve(n);
    for (int i = 0; i < n; ++i)
      tls.push_back(cbs::MakeTimeline(*plans[i], task.starts[i], task.goals[i]));
    return tls;
  };
  // open: every unexpanded node by (bound, id); focal: those with cost <= weight * (smallest
  // open bound), by (conflicts, cost, deeper first, id).
  std::set<std::pair<int, int>> open;
  std::set<std::tuple<int, int, int, int>> focal;
  auto focal_key = [&](int id) {
    const FocalNode& x = nodes[id];
    return std::make_tuple(x.conflicts, x.cost, -x.depth, id);
  };
  auto within = [&](int cost, int bound) {
    return static_cast<double>(cost) <= w * static_cast<double>(bound) + 1e-9;
  };
  int bound = 0;  // smallest bound in open
  auto add = [&](int id) {
    open.emplace(nodes[id].bound, id);
    if (within(nodes[id].cost, bound)) focal.insert(focal_key(id));
  };
  {
    FocalNode root;
    for (const cbs::Plan& p : root_plans) root.cost += cbs::Arrival(p);
    for (int b : root_bounds) root.bound_sum += b;
    std::vector<const cbs::Plan*> plans(n);
    for (int i = 0; i < n; ++i) plans[i] = &root_plans[i];
    cbs::FoundConflict fc;
    const std::vector<cbs::Timeline> tls = timelines_of(plans);
    root.conflicts = cbs::FindConflicts(tls, vanish, &fc);
    root.bound = root.bound_sum;
    if (root.conflicts > 0 &&
        !node_bound(std::vector<std::vector<cbs::Constraint>>(n), tls, root_bounds, &root.bound)) {
      return finish(SolveStatus::kInfeasible, "two drones cannot both reach their goals");
    }
    nodes.push_back(std::move(root));
    bound = nodes[0].bound;
    add(0);
    result.high_generated = 1;
  }
  result.lower_bound = bound;
  while (!open.empty()) {
    // Raise the bound to the smallest open bound and let the nodes it admits into focal (open
    // is sorted by bound, not cost, so every node is checked; this happens rarely).
    const int new_bound = open.begin()->first;
    if (new_bound > bound) {
      bound = new_bound;
      for (const auto& [b, id] : open) {
        if (within(nodes[id].cost, bound)) focal.insert(focal_key(id));
      }
    }
    result.lower_bound = bound;
    if (incumbent_proven(bound)) return take_incumbent();
    if (result.high_expanded >= options_.max_high_nodes) {
      return finish(SolveStatus::kLimit,
                    "node limit " + std::to_string(options_.max_high_nodes) + " reached");
    }
    if (options_.time_limit_ms > 0.0 && ThreadCpuMs() - cpu0 > options_.time_limit_ms) {
      return finish(SolveStatus::kLimit, "time limit reached");
    }
    // With an incumbent the search only has to raise the bound: every other expansion takes the
    // node with the smallest bound (best-first on the bound), the rest come from focal.
    int id;
    if (incumbent.solved() && result.high_expanded % 2 == 1) {
      id = open.begin()->second;
      focal.erase(focal_key(id));
    } else {
      id = std::get<3>(*focal.begin());
      focal.erase(focal.begin());
    }
    open.erase({nodes[id].bound, id});
    ++result.high_expanded;
    std::vector<int> bounds;
    const std::vector<const cbs::Plan*> plans = plans_of(id, &bounds);
    const std::vector<cbs::Timeline> tls = timelines_of(plans);
    cbs::FoundConflict fc;
    if (cbs::FindConflicts(tls, vanish, &fc) == 0) {
      if (incumbent.solved() && incumbent.cost < nodes[id].cost) return take_incumbent();
      result.cost = nodes[id].cost;
      for (int i = 0; i < n; ++i) {
        result.paths.push_back(cbs::ToTimedPath(*plans[i], task.starts[i]));
      }
      return finish(SolveStatus::kSolved, "");
    }
    std::vector<std::vector<cbs::Constraint>> node_constraints;
    if (use_h) {
      // Split the earliest conflict of the most dependent pair (the heuristic's largest weight).
      node_constraints = cbs::ConstraintsOf(nodes, id, n);
      const cbs::PairwiseHeuristic::Value v = heuristic.Evaluate(node_constraints, tls);
      int best_a = fc.a, best_b = fc.b, best_w = -1;
      for (const auto& [a, b, w] : v.weights) {
        if (w > best_w) best_a = a, best_b = b, best_w = w;
      }
      if (best_a != fc.a || best_b != fc.b) {
        int ignored = 0;
        for (const cbs::FoundConflict& pc : cbs::ConflictsPerPair(tls, vanish, &ignored)) {
          if (pc.a == best_a && pc.b == best_b) fc = pc;
        }
      }
    }
    const std::array<cbs::Constraint, 2> children = cbs::SplitConflict(g, fc);
    for (const cbs::Constraint& c : children) {
      const DroneId a = c.agent;
      cbs::AgentConstraints ac;
      ac.num_nodes = g.NumNodes();
      ac.Add(c, task.goals[a]);
      for (int x = id; x > 0; x = nodes[x].parent) {
        if (nodes[x].constraint.agent == a) ac.Add(nodes[x].constraint, task.goals[a]);
      }
      FocalNode child;
      std::vector<cbs::Timeline> others;
      for (int i = 0; i < n; ++i) {
        if (i != a) others.push_back(tls[i]);
      }
      const cbs::ConflictTable cat(g.NumNodes(), others, vanish);
      if (!cbs::PlanAgentFocal(*paths_, task.starts[a], task.goals[a], ac, cat, vanish, w, &low,
                               &child.plan, &child.plan_bound)) {
        if (low.expansions > low.budget) {
          return finish(SolveStatus::kLimit, "low-level expansion limit reached");
        }
        continue;  // this branch has no solution
      }
      child.parent = id;
      child.constraint = c;
      child.depth = nodes[id].depth + 1;
      child.cost = nodes[id].cost - cbs::Arrival(*plans[a]) + cbs::Arrival(child.plan);
      // A constraint only removes paths: the drone's bound cannot drop below its parent's.
      child.plan_bound = std::max(child.plan_bound, bounds[a]);
      child.bound_sum = nodes[id].bound_sum - bounds[a] + child.plan_bound;
      std::vector<cbs::Timeline> child_tls = tls;
      child_tls[a] = cbs::MakeTimeline(child.plan, task.starts[a], task.goals[a]);
      cbs::FoundConflict ignored;
      child.conflicts = cbs::FindConflicts(child_tls, vanish, &ignored);
      child.bound = child.bound_sum;
      if (use_h && child.conflicts > 0) {
        std::vector<std::vector<cbs::Constraint>> cs = node_constraints;
        cs[a].push_back(c);
        std::vector<int> lbs = bounds;
        lbs[a] = child.plan_bound;
        if (!node_bound(cs, child_tls, lbs, &child.bound)) continue;  // no solution below
      }
      // The child's subtree is part of its parent's: the parent's bound holds for it too.
      child.bound = std::max(child.bound, nodes[id].bound);
      nodes.push_back(std::move(child));
      add(static_cast<int>(nodes.size()) - 1);
      ++result.high_generated;
    }
    if (focal.empty() && !open.empty()) {
      // Every node within the bound was expanded: raise the bound to the smallest open one.
      bound = open.begin()->first;
      for (const auto& [b, x] : open) {
        if (within(nodes[x].cost, bound)) focal.insert(focal_key(x));
      }
      // (Never empty: the node with the smallest bound costs at most weight times it.)
    }
  }
  return finish(SolveStatus::kInfeasible, "every branch of the constraint tree is infeasible");
}

}  // namespace skylane
