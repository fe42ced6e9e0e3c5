#include "common/solver/cbs_search.h"

#include <algorithm>
#include <array>
#include <optional>
#include <utility>

#include "common/solver/cbs_conflict.h"
#include "common/solver/cbs_timeline.h"

namespace skylane::cbs {

CbsOutcome SearchConstraintTree(const ShortestPaths& sp, const Task& task, const CbsLimits& limits,
                                CbsOrdering& ordering) {
  const Graph& g = sp.graph();
  const int n = task.NumDrones();
  const bool vanish = limits.vanish_at_goal;
  CbsOutcome out;
  LowLevelStats low;
  low.budget = limits.max_low_expansions;
  auto end = [&](SolveStatus status, std::string message) {
    out.status = status;
    out.message = std::move(message);
    out.low = low;
    return out;
  };
  ConstraintTree tree;
  std::vector<Plan> root_plans(n);
  std::vector<int> root_bounds(n, 0);
  {
    AgentConstraints none;
    none.num_nodes = g.NumNodes();
    std::vector<Timeline> planned;
    for (int i = 0; i < n; ++i) {
      const ConflictTable cat(g.NumNodes(), planned, vanish);
      if (!ordering.PlanDrone(sp, task.starts[i], task.goals[i], none, cat, vanish, &low,
                              &root_plans[i], &root_bounds[i])) {
        if (low.expansions > low.budget) return end(SolveStatus::kLimit, "low-level budget");
        return end(SolveStatus::kInfeasible,
                   "drone " + std::to_string(i) + " cannot reach its goal");
      }
      planned.push_back(MakeTimeline(root_plans[i], task.starts[i], task.goals[i]));
    }
  }
  // A node's plans (and each drone's lower bound): the latest along its parent chain.
  auto plans_of = [&](int id, std::vector<int>* bounds) {
    std::vector<const Plan*> plans(n, nullptr);
    *bounds = root_bounds;
    for (int x = id; x > 0; x = tree[x].parent) {
      const DroneId a = tree[x].constraint.agent;
      if (!plans[a]) {
        plans[a] = &tree[x].plan;
        (*bounds)[a] = tree[x].plan_bound;
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!plans[i]) plans[i] = &root_plans[i];
    }
    return plans;
  };
  auto timelines_of = [&](const std::vector<const Plan*>& plans) {
    std::vector<Timeline> tls;
    tls.reserve(n);
    for (int i = 0; i < n; ++i) {
      tls.push_back(MakeTimeline(*plans[i], task.starts[i], task.goals[i]));
    }
    return tls;
  };
  PairwiseHeuristic heuristic(sp, task, vanish, &low, limits.heuristic_share,
                              limits.pair_max_nodes);
  const bool use_h = limits.pairwise_heuristic && n > 1;
  auto value = [](const std::optional<PairwiseHeuristic::Value>& v) { return v ? &*v : nullptr; };
  {
    TreeNode root;
    for (const Plan& p : root_plans) root.cost += Arrival(p);
    std::vector<const Plan*> plans(n);
    for (int i = 0; i < n; ++i) plans[i] = &root_plans[i];
    FoundConflict fc;
    const std::vector<Timeline> tls = timelines_of(plans);
    root.conflicts = FindConflicts(tls, vanish, &fc);
    std::optional<PairwiseHeuristic::Value> v;
    if (use_h && root.conflicts > 0) {
      v = heuristic.Evaluate(std::vector<std::vector<Constraint>>(n), tls);
      if (v->infeasible) {
        return end(SolveStatus::kInfeasible, "two drones cannot both reach their goals");
      }
    }
    ordering.BoundRoot(root, root_bounds, value(v));
    tree.push_back(std::move(root));
    ordering.Push(tree, 0);
    out.high_generated = 1;
  }
  while (!ordering.empty()) {
    if (ordering.Stop(tree, out.high_expanded)) {
      out.stopped = true;
      return end(SolveStatus::kLimit, "stopped");
    }
    if (out.high_expanded >= limits.max_high_nodes) {
      return end(SolveStatus::kLimit,
                 "node limit " + std::to_string(limits.max_high_nodes) + " reached");
    }
    if (limits.time_limit_ms > 0.0 && limits.spent_ms() > limits.time_limit_ms) {
      return end(SolveStatus::kLimit, "time limit reached");
    }
    const int id = ordering.Pop(tree, out.high_expanded);
    ++out.high_expanded;
    std::vector<int> bounds;
    const std::vector<const Plan*> plans = plans_of(id, &bounds);
    const std::vector<Timeline> tls = timelines_of(plans);
    FoundConflict fc;
    if (FindConflicts(tls, vanish, &fc) == 0) {
      out.cost = tree[id].cost;
      for (int i = 0; i < n; ++i) out.paths.push_back(ToTimedPath(*plans[i], task.starts[i]));
      return end(SolveStatus::kSolved, "");
    }
    std::vector<std::vector<Constraint>> node_constraints;
    if (use_h) {
      // Split the earliest conflict of the most dependent pair (the heuristic's largest weight).
      node_constraints = ConstraintsOf(tree, id, n);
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
      for (int x = id; x > 0; x = tree[x].parent) {
        if (tree[x].constraint.agent == a) ac.Add(tree[x].constraint, task.goals[a]);
      }
      TreeNode child;
      std::vector<Timeline> others;
      for (int i = 0; i < n; ++i) {
        if (i != a) others.push_back(tls[i]);
      }
      const ConflictTable cat(g.NumNodes(), others, vanish);
      if (!ordering.PlanDrone(sp, task.starts[a], task.goals[a], ac, cat, vanish, &low, &child.plan,
                              &child.plan_bound)) {
        if (low.expansions > low.budget) {
          return end(SolveStatus::kLimit, "low-level expansion limit reached");
        }
        continue;  // this branch has no solution
      }
      child.parent = id;
      child.constraint = c;
      child.depth = tree[id].depth + 1;
      child.cost = tree[id].cost - Arrival(*plans[a]) + Arrival(child.plan);
      // A constraint only removes paths: the drone's bound cannot drop below its parent's.
      child.plan_bound = std::max(child.plan_bound, bounds[a]);
      std::vector<Timeline> child_tls = tls;
      child_tls[a] = MakeTimeline(child.plan, task.starts[a], task.goals[a]);
      FoundConflict ignored;
      child.conflicts = FindConflicts(child_tls, vanish, &ignored);
      std::vector<int> child_bounds = bounds;
      child_bounds[a] = child.plan_bound;
      std::optional<PairwiseHeuristic::Value> v;
      if (use_h && child.conflicts > 0) {
        std::vector<std::vector<Constraint>> cs = node_constraints;
        cs[a].push_back(c);
        v = heuristic.Evaluate(cs, child_tls);
        if (v->infeasible) continue;  // no solution below this node
      }
      ordering.BoundChild(tree[id], child, child_bounds, value(v));
      tree.push_back(std::move(child));
      ordering.Push(tree, static_cast<int>(tree.size()) - 1);
      ++out.high_generated;
    }
    ordering.Expanded(tree);
  }
  return end(SolveStatus::kInfeasible, "every branch of the constraint tree is infeasible");
}

}  // namespace skylane::cbs
