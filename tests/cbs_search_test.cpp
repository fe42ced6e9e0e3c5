// The one CBS high-level loop (common/solver/cbs_search.h) and its ordering seam: the order in
// which it calls an ordering, what it does with the answers (stop, limits, pruning), and that
// any node order still ends in conflict-free plans.
#include "common/solver/cbs_search.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/paths/path_checker.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/optimal_solver.h"
#include "common/solver/space_time_astar.h"
#include "graph_fixtures.h"

namespace skylane::cbs {
namespace {

using testing_fixtures::MakeGraph;

// Breadth first (nodes in the order they were made), the exact low level; logs every call.
class FifoOrdering : public CbsOrdering {
 public:
  explicit FifoOrdering(int64_t stop_after = -1) : stop_after_(stop_after) {}
  bool PlanDrone(const ShortestPaths& sp, NodeId start, NodeId goal, const AgentConstraints& c,
                 const ConflictTable& cat, bool vanish, LowLevelStats* low, Plan* out,
                 int* lower_bound) override {
    log.push_back("plan");
    if (!PlanAgent(sp, start, goal, c, cat, vanish, low, out)) return false;
    *lower_bound = Arrival(*out);
    return true;
  }
  void BoundRoot(TreeNode& root, const std::vector<int>& bounds,
                 const PairwiseHeuristic::Value* h) override {
    log.push_back("root");
    int sum = 0;
    for (int b : bounds) sum += b;
    EXPECT_EQ(sum, root.cost);  // the exact low level: each bound is the drone's arrival
    root_had_h = h != nullptr;
    root.bound = root.cost;
  }
  void BoundChild(const TreeNode& parent, TreeNode& child, const std::vector<int>& bounds,
                  const PairwiseHeuristic::Value* /*h*/) override {
    log.push_back("child");
    EXPECT_EQ(child.depth, parent.depth + 1);
    int sum = 0;
    for (int b : bounds) sum += b;
    EXPECT_EQ(sum, child.cost);  // the child's bounds: its own plan's in its drone's place
    child.bound = child.cost;
  }
  void Push(const ConstraintTree& tree, int id) override {
    log.push_back("push " + std::to_string(id));
    EXPECT_EQ(id, static_cast<int>(tree.size()) - 1);
    queue_.push_back(id);
  }
  bool empty() const override { return queue_.empty(); }
  bool Stop(const ConstraintTree& /*tree*/, int64_t expanded) override {
    log.push_back("stop?");
    return stop_after_ >= 0 && expanded >= stop_after_;
  }
  int Pop(const ConstraintTree& /*tree*/, int64_t /*expanded*/) override {
    log.push_back("pop");
    const int id = queue_.front();
    queue_.pop_front();
    return id;
  }
  void Expanded(const ConstraintTree& /*tree*/) override { log.push_back("expanded"); }

  std::vector<std::string> log;
  bool root_had_h = false;

 private:
  int64_t stop_after_;
  std::deque<int> queue_;
};

// 0-1-2-3-4 with a siding 2-5; two drones face each other (they must use the siding).
struct Corridor {
  std::shared_ptr<Graph> g =
      MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {3, 4, 1.0}, {2, 5, 1.0}});
  ShortestPaths sp{g};
  Task task{{0, 4}, {4, 0}};
};

CbsLimits Limits(bool heuristic) {
  CbsLimits l;
  l.max_high_nodes = 10000;
  l.max_low_expansions = 1000000;
  l.pairwise_heuristic = heuristic;
  return l;
}

TEST(CbsSearch, CallsTheOrderingInTheDocumentedOrder) {
  Corridor c;
  FifoOrdering o;
  const CbsOutcome r = SearchConstraintTree(c.sp, c.task, Limits(false), o);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
  EXPECT_FALSE(o.root_had_h);  // no heuristic asked for
  ASSERT_GE(o.log.size(), 5u);
  EXPECT_EQ(std::vector<std::string>(o.log.begin(), o.log.begin() + 5),
            (std::vector<std::string>{"plan", "plan", "root", "push 0", "stop?"}));
  // Then, per expansion: stop?, pop, per child plan [child, push], expanded; the last
  // expansion (the answer) ends right after its pop.
  int pops = 0, pushes = 1, expanded = 0;
  for (size_t i = 4; i < o.log.size(); ++i) {
    const std::string& e = o.log[i];
    if (e == "stop?") {
      EXPECT_EQ(o.log.at(i + 1), "pop");
    } else if (e == "pop") {
      ++pops;
    } else if (e == "child") {
      EXPECT_EQ(o.log.at(i - 1), "plan");
      EXPECT_EQ(o.log.at(i + 1).rfind("push ", 0), 0u);
    } else if (e.rfind("push ", 0) == 0) {
      EXPECT_EQ(e, "push " + std::to_string(pushes));  // children numbered as made
      ++pushes;
    } else if (e == "expanded") {
      ++expanded;
    }
  }
  EXPECT_EQ(o.log.back(), "pop");
  EXPECT_EQ(pops, r.high_expanded);
  EXPECT_EQ(pushes, r.high_generated);
  EXPECT_EQ(expanded, r.high_expanded - 1);
  EXPECT_EQ(r.low.calls, std::count(o.log.begin(), o.log.end(), "plan"));
}

TEST(CbsSearch, AnyNodeOrderEndsInConflictFreePlansNoCheaperThanTheOptimum) {
  Corridor c;
  for (bool heuristic : {false, true}) {
    FifoOrdering o;
    const CbsOutcome r = SearchConstraintTree(c.sp, c.task, Limits(heuristic), o);
    ASSERT_EQ(r.status, SolveStatus::kSolved) << r.message;
    EXPECT_EQ(o.root_had_h, heuristic);  // the root's plans conflict
    ASSERT_EQ(r.paths.size(), 2u);
    const CheckResult check = CheckPaths(*c.g, c.task, r.paths);
    EXPECT_TRUE(check.ok) << check.Summary();
    EXPECT_EQ(r.cost, PathsCost(r.paths));
    const SolveResult exact =
        OptimalSolver(std::make_shared<const ShortestPaths>(c.g)).Solve(c.task);
    ASSERT_TRUE(exact.solved());
    EXPECT_GE(r.cost, exact.cost);
  }
}

TEST(CbsSearch, TheOrderingsStopEndsTheSearchBeforeTheNextExpansion) {
  Corridor c;
  FifoOrdering o(/*stop_after=*/1);  // after the root, whose plans conflict
  const CbsOutcome r = SearchConstraintTree(c.sp, c.task, Limits(false), o);
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.status, SolveStatus::kLimit);
  EXPECT_EQ(r.high_expanded, 1);
  EXPECT_TRUE(r.paths.empty());
  EXPECT_EQ(o.log.back(), "stop?");
}

TEST(CbsSearch, NodeLimitAndUnreachableGoal) {
  Corridor c;
  CbsLimits l = Limits(false);
  l.max_high_nodes = 1;
  FifoOrdering limited;
  const CbsOutcome r = SearchConstraintTree(c.sp, c.task, l, limited);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.status, SolveStatus::kLimit);
  EXPECT_EQ(r.message, "node limit 1 reached");
  EXPECT_EQ(r.high_expanded, 1);

  // Drone 1's goal is on another component: found while planning the root.
  auto g = MakeGraph(4, {{0, 1, 1.0}, {2, 3, 1.0}});
  const ShortestPaths sp(g);
  FifoOrdering o;
  const CbsOutcome u = SearchConstraintTree(sp, Task{{0, 1}, {1, 3}}, Limits(true), o);
  EXPECT_EQ(u.status, SolveStatus::kInfeasible);
  EXPECT_EQ(u.message, "drone 1 cannot reach its goal");
  EXPECT_EQ(u.high_generated, 0);
  EXPECT_EQ(o.log, (std::vector<std::string>{"plan", "plan"}));
}

TEST(CbsSearch, TheTimeLimitReadsTheGivenClock) {
  Corridor c;
  CbsLimits l = Limits(false);
  l.time_limit_ms = 5.0;
  int reads = 0;
  l.spent_ms = [&reads] { return ++reads > 1 ? 10.0 : 0.0; };  // time runs out after one node
  FifoOrdering o;
  const CbsOutcome r = SearchConstraintTree(c.sp, c.task, l, o);
  EXPECT_EQ(r.status, SolveStatus::kLimit);
  EXPECT_EQ(r.message, "time limit reached");
  EXPECT_EQ(r.high_expanded, 1);
}

}  // namespace
}  // namespace skylane::cbs
