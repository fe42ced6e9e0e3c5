#include "common/solver/optimal_solver.h"

#include <algorithm>
#include <chrono>
#include <queue>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/core/cpu_clock.h"
#include "common/solver/cbs_search.h"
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

namespace {

// Exact CBS: the space-time A* low level (its optimum is its drone's bound), best first on
// f = cost + h (the pairwise heuristic, at least the parent's f), then fewer conflicts, deeper,
// older; the joint A* takes over after options.cbs_nodes_before_joint nodes for a few drones.
class ExactOrdering : public cbs::CbsOrdering {
 public:
  ExactOrdering(bool use_joint, int64_t nodes_before_joint)
      : use_joint_(use_joint), nodes_before_joint_(nodes_before_joint) {}
  bool PlanDrone(const ShortestPaths& sp, NodeId start, NodeId goal, const cbs::AgentConstraints& c,
                 const cbs::ConflictTable& cat, bool vanish, cbs::LowLevelStats* low,
                 cbs::Plan* out, int* lower_bound) override {
    if (!cbs::PlanAgent(sp, start, goal, c, cat, vanish, low, out)) return false;
    *lower_bound = cbs::Arrival(*out);
    return true;
  }
  void BoundRoot(cbs::TreeNode& root, const std::vector<int>& /*bounds*/,
                 const cbs::PairwiseHeuristic::Value* h) override {
    root.bound = root.cost + (h ? h->h : 0);
  }
  void BoundChild(const cbs::TreeNode& parent, cbs::TreeNode& child,
                  const std::vector<int>& /*bounds*/,
                  const cbs::PairwiseHeuristic::Value* h) override {
    // The child's subtree is part of its parent's: the parent's f bounds it too.
    child.bound = child.cost + (h ? std::max(h->h, parent.bound - child.cost) : 0);
  }
  void Push(const cbs::ConstraintTree& tree, int id) override {
    const cbs::TreeNode& x = tree[id];
    open_.push(Item{x.bound, x.conflicts, x.depth, id});
  }
  bool empty() const override { return open_.empty(); }
  bool Stop(const cbs::ConstraintTree& /*tree*/, int64_t expanded) override {
    return use_joint_ && expanded >= nodes_before_joint_;
  }
  int Pop(const cbs::ConstraintTree& /*tree*/, int64_t /*expanded*/) override {
    const int id = open_.top().id;
    open_.pop();
    return id;
  }

 private:
  struct Item {
    int f, conflicts, depth, id;
  };
  struct Worse {
    bool operator()(const Item& a, const Item& b) const {
      if (a.f != b.f) return a.f > b.f;
      if (a.conflicts != b.conflicts) return a.conflicts > b.conflicts;
      if (a.depth != b.depth) return a.depth < b.depth;
      return a.id > b.id;
    }
  };
  bool use_joint_;
  int64_t nodes_before_joint_;
  std::priority_queue<Item, std::vector<Item>, Worse> open_;
};

}  // namespace

OptimalSolver::OptimalSolver(std::shared_ptr<const ShortestPaths> paths, SolverOptions options)
    : paths_(std::move(paths)), options_(options) {
  if (!paths_) throw std::invalid_argument("OptimalSolver needs shortest paths");
}

SolveResult OptimalSolver::Solve(const Task& task) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuMs();
  const Graph& g = paths_->graph();
  const std::string problem = ValidateTask(task, g.NumNodes());
  if (!problem.empty()) throw std::invalid_argument("OptimalSolver: invalid task: " + problem);
  const int n = task.NumDrones();
  const bool vanish = options_.vanish_at_goal;
  auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  // The time limit counts CPU time of the solving thread, so what is proven does not depend on
  // the machine's load.
  auto cpu_spent_ms = [cpu0] { return ThreadCpuMs() - cpu0; };
  cbs::CbsLimits limits;
  limits.vanish_at_goal = vanish;
  limits.max_high_nodes = options_.max_high_nodes;
  limits.max_low_expansions = options_.max_low_expansions;
  limits.time_limit_ms = options_.time_limit_ms;
  limits.spent_ms = cpu_spent_ms;
  limits.pairwise_heuristic = options_.pairwise_heuristic;
  limits.pair_max_nodes = options_.pair_max_nodes;
  limits.heuristic_share = options_.heuristic_share;
  ExactOrdering ordering(n <= options_.joint_max_drones, options_.cbs_nodes_before_joint);
  cbs::CbsOutcome cbs = cbs::SearchConstraintTree(*paths_, task, limits, ordering);

  SolveResult result;
  result.high_expanded = cbs.high_expanded;
  result.high_generated = cbs.high_generated;
  result.low_expansions = cbs.low.expansions;
  result.low_calls = cbs.low.calls;
  auto finish = [&](SolveStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.ms = elapsed_ms();
    result.cpu_ms = ThreadCpuMs() - cpu0;
    return result;
  };
  if (cbs.stopped) {
    // CBS handed over to the optimal joint-state A*.
    result.method = "joint-astar";
    const cbs::JointOutcome j = cbs::JointAStar(
        *paths_, task, vanish, options_.max_joint_states,
        [&] { return options_.time_limit_ms > 0.0 && cpu_spent_ms() > options_.time_limit_ms; });
    result.joint_expanded = j.expanded;
    if (j.solved) {
      result.cost = j.cost;
      result.paths = j.paths;
      return finish(SolveStatus::kSolved, "");
    }
    if (j.limit) return finish(SolveStatus::kLimit, "joint A* state or CPU-time limit reached");
    return finish(SolveStatus::kInfeasible, "joint A* exhausted every joint state");
  }
  result.cost = cbs.cost;
  result.paths = std::move(cbs.paths);
  return finish(cbs.status, std::move(cbs.message));
}

}  // namespace skylane
