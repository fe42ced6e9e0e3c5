#include "common/solver/focal_cbs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

#include "common/core/cpu_clock.h"
#include "common/solver/cbs_search.h"
#include "common/solver/focal_astar.h"
#include "common/solver/sipp_planner.h"

namespace skylane {

namespace {

// Focal CBS: the focal space-time A* low level; open holds every unexpanded node by (bound, id),
// focal those with cost <= weight * (smallest open bound) by (conflicts, cost, deeper first, id),
// and the next node comes from focal, or with an incumbent every other time the smallest bound.
// The search stops once the incumbent is proven within the weight of the smallest open bound.
class FocalOrdering : public cbs::CbsOrdering {
 public:
  FocalOrdering(double weight, const PlannerResult& incumbent)
      : w_(weight), incumbent_(incumbent) {}
  bool PlanDrone(const ShortestPaths& sp, NodeId start, NodeId goal, const cbs::AgentConstraints& c,
                 const cbs::ConflictTable& cat, bool vanish, cbs::LowLevelStats* low,
                 cbs::Plan* out, int* lower_bound) override {
    return cbs::PlanAgentFocal(sp, start, goal, c, cat, vanish, w_, low, out, lower_bound);
  }
  // No plan below a node costs less than the sum of its drones' low-level bounds (each raised to
  // its exact optimum where the heuristic computed it) plus the pairwise heuristic.
  void BoundRoot(cbs::TreeNode& root, const std::vector<int>& bounds,
                 const cbs::PairwiseHeuristic::Value* h) override {
    root.bound = NodeBound(bounds, h);
    bound_ = root.bound;
    lower_bound_ = bound_;
  }
  void BoundChild(const cbs::TreeNode& parent, cbs::TreeNode& child, const std::vector<int>& bounds,
                  const cbs::PairwiseHeuristic::Value* h) override {
    // The child's subtree is part of its parent's: the parent's bound holds for it too.
    child.bound = std::max(NodeBound(bounds, h), parent.bound);
  }
  void Push(const cbs::ConstraintTree& tree, int id) override {
    open_.emplace(tree[id].bound, id);
    if (Within(tree[id].cost, bound_)) focal_.insert(FocalKey(tree, id));
  }
  bool empty() const override { return open_.empty(); }
  bool Stop(const cbs::ConstraintTree& tree, int64_t /*expanded*/) override {
    // Raise the bound to the smallest open bound and let the nodes it admits into focal (open
    // is sorted by bound, not cost, so every node is checked; this happens rarely).
    if (open_.begin()->first > bound_) Raise(tree);
    lower_bound_ = bound_;
    return incumbent_.solved() && static_cast<double>(incumbent_.cost) <= w_ * lower_bound_ + 1e-9;
  }
  int Pop(const cbs::ConstraintTree& tree, int64_t expanded) override {
    // With an incumbent the search only has to raise the bound: every other expansion takes the
    // node with the smallest bound (best-first on the bound), the rest come from focal.
    int id;
    if (incumbent_.solved() && expanded % 2 == 1) {
      id = open_.begin()->second;
      focal_.erase(FocalKey(tree, id));
    } else {
      id = std::get<3>(*focal_.begin());
      focal_.erase(focal_.begin());
    }
    open_.erase({tree[id].bound, id});
    return id;
  }
  void Expanded(const cbs::ConstraintTree& tree) override {
    // Every node within the bound was expanded: raise the bound to the smallest open one.
    // (Focal is never empty after: the node with the smallest bound costs at most w times it.)
    if (focal_.empty() && !open_.empty()) Raise(tree);
  }
  // The smallest open bound when the search last chose a node: a proven lower bound.
  int lower_bound() const { return lower_bound_; }

 private:
  static int NodeBound(const std::vector<int>& bounds, const cbs::PairwiseHeuristic::Value* h) {
    int sum = 0;
    if (!h) {
      for (int b : bounds) sum += b;
      return sum;
    }
    sum = h->h;
    for (size_t i = 0; i < bounds.size(); ++i) sum += std::max(bounds[i], h->individual[i]);
    return sum;
  }
  bool Within(int cost, int bound) const {
    return static_cast<double>(cost) <= w_ * static_cast<double>(bound) + 1e-9;
  }
  static std::tuple<int, int, int, int> FocalKey(const cbs::ConstraintTree& tree, int id) {
    const cbs::TreeNode& x = tree[id];
    return std::make_tuple(x.conflicts, x.cost, -x.depth, id);
  }
  void Raise(const cbs::ConstraintTree& tree) {
    bound_ = open_.begin()->first;
    for (const auto& [b, id] : open_) {
      if (Within(tree[id].cost, bound_)) focal_.insert(FocalKey(tree, id));
    }
  }
  double w_;
  const PlannerResult& incumbent_;
  int bound_ = 0;        // smallest bound in open (raised as the search goes)
  int lower_bound_ = 0;  // the bound when the search last chose a node
  std::set<std::pair<int, int>> open_;
  std::set<std::tuple<int, int, int, int>> focal_;
};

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
  const bool vanish = options_.vanish_at_goal;
  FocalResult result;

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

  cbs::CbsLimits limits;
  limits.vanish_at_goal = vanish;
  limits.max_high_nodes = options_.max_high_nodes;
  limits.max_low_expansions = options_.max_low_expansions;
  limits.time_limit_ms = options_.time_limit_ms;
  limits.spent_ms = [cpu0] { return ThreadCpuMs() - cpu0; };
  limits.pairwise_heuristic = options_.pairwise_heuristic;
  limits.pair_max_nodes = options_.pair_max_nodes;
  limits.heuristic_share = options_.heuristic_share;
  FocalOrdering ordering(options_.weight, incumbent);
  cbs::CbsOutcome cbs = cbs::SearchConstraintTree(*paths_, task, limits, ordering);

  result.lower_bound = ordering.lower_bound();
  result.high_expanded = cbs.high_expanded;
  result.high_generated = cbs.high_generated;
  result.low_expansions = cbs.low.expansions;
  if (cbs.stopped ||
      (cbs.status == SolveStatus::kSolved && incumbent.solved() && incumbent.cost < cbs.cost)) {
    // The incumbent, proven within the weight of the bound, or cheaper than the search's plan.
    result.status = SolveStatus::kSolved;
    result.cost = incumbent.cost;
    result.paths = incumbent.paths;
    result.method = "incumbent";
  } else if (cbs.status == SolveStatus::kSolved) {
    result.status = cbs.status;
    result.cost = cbs.cost;
    result.paths = std::move(cbs.paths);
  } else {
    // Not proven within the limits: fly the best collision-free plan there is, the incumbent
    // (planned now with the fallback budget if there was none), its bound unproven.
    result.status = cbs.status;
    result.message = std::move(cbs.message);
    if (!incumbent.solved() && cbs.status == SolveStatus::kLimit && options_.fallback_ms > 0.0) {
      PlannerOptions po;
      po.vanish_at_goal = vanish;
      po.horizon = options_.horizon;
      po.time_budget_ms = options_.fallback_ms;
      incumbent = SippPlanner(paths_, po).Plan(task);
      if (incumbent.solved()) result.incumbent_cost = incumbent.cost;
    }
    if (incumbent.solved()) {
      result.cost = incumbent.cost;
      result.paths = incumbent.paths;
      result.method = "incumbent";
      // A fallback plan may turn out within the weight of the bound reached: then it is proven.
      if (static_cast<double>(incumbent.cost) <= options_.weight * result.lower_bound + 1e-9) {
        result.status = SolveStatus::kSolved;
        result.message.clear();
      }
    } else {
      result.method = "none";  // nothing to fly
    }
  }
  result.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  result.cpu_ms = ThreadCpuMs() - cpu0;
  return result;
}

}  // namespace skylane
