// The CBS low levels' one space-time A* (common/solver/space_time_search.h) and its open-list
// seam: what the search tells an open list, what it does with the answers, and the two open
// lists behind PlanAgent and PlanAgentFocal.
#include "common/solver/space_time_search.h"

#include <gtest/gtest.h>

#include <deque>
#include <map>
#include <memory>
#include <vector>

#include "common/core/graph.h"
#include "common/paths/shortest_paths.h"
#include "common/solver/focal_astar.h"
#include "common/solver/space_time_astar.h"
#include "graph_fixtures.h"

namespace skylane::cbs {
namespace {

using testing_fixtures::MakeGraph;

// First in, first out, closing what it expands; records every call.
struct FifoOpen {
  struct Pushed {
    int64_t key;
    int f, t;
    NodeId v;
    int conflicts;
    bool fresh;
  };
  std::deque<std::pair<int64_t, int>> queue;  // (key, conflicts when pushed)
  std::vector<Pushed> pushes;
  int pops = 0, stale = 0, expanded = 0;
  bool empty() const { return queue.empty(); }
  void Push(int64_t key, int f, int t, NodeId v, int conflicts, bool fresh) {
    pushes.push_back({key, f, t, v, conflicts, fresh});
    queue.emplace_back(key, conflicts);
  }
  bool Pop(StateLabels& labels, int64_t* key, int* conflicts) {
    ++pops;
    const auto [k, c] = queue.front();
    queue.pop_front();
    StateLabel& label = labels.at(k);
    if (label.closed || label.conflicts != c) {
      ++stale;
      return false;
    }
    label.closed = true;
    *key = k;
    *conflicts = c;
    return true;
  }
  void Expanded(const StateLabels& /*labels*/) { ++expanded; }
};

// The plan is a chain of waits and whole edge flights from (start, 0) to the goal.
void ExpectWellFormed(const Graph& g, const Plan& plan, NodeId start, NodeId goal) {
  ASSERT_FALSE(plan.empty());
  EXPECT_EQ(plan.front().from, start);
  EXPECT_EQ(plan.front().start, 0);
  EXPECT_EQ(plan.back().to, goal);
  for (size_t i = 0; i < plan.size(); ++i) {
    const Move& m = plan[i];
    if (m.from == m.to) {
      EXPECT_EQ(m.end, m.start + 1) << "move " << i;
    } else {
      EXPECT_EQ(m.end, m.start + g.Steps(m.from, m.to)) << "move " << i;
    }
    if (i > 0) {
      EXPECT_EQ(m.from, plan[i - 1].to) << "move " << i;
      EXPECT_EQ(m.start, plan[i - 1].end) << "move " << i;
    }
  }
}

TEST(SpaceTimeSearch, TellsTheOpenListEachStateWithItsFAndCountsOnlyRealExpansions) {
  // 0-1-2-3 (1 step each) with a 2-step shortcut 0-3; node 1 is forbidden at t = 1.
  auto g = MakeGraph(4, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {0, 3, 2.0}});
  const ShortestPaths sp(g);
  AgentConstraints c;
  c.num_nodes = 4;
  c.Add(Constraint{true, 0, 1, kNoNode, 1, 1}, 3);
  // Another drone sits on node 3 at t = 2: the shortcut arrives into it (a conflict).
  std::vector<Timeline> others{MakeTimeline(Plan{Move{2, 3, 0, 1}, Move{3, 3, 1, 2}}, 2, 3)};
  const ConflictTable cat(4, others, false);
  LowLevelStats stats;
  stats.budget = 1000;
  FifoOpen open;
  Plan plan;
  ASSERT_TRUE(SpaceTimeSearch(sp, 0, 3, c, cat, true, open, &stats, &plan));
  ExpectWellFormed(*g, plan, 0, 3);
  EXPECT_EQ(stats.calls, 1);
  // Every pop that was not stale is one expansion; every expansion but the last (the goal) is
  // followed by Expanded.
  EXPECT_EQ(stats.expansions, open.pops - open.stale);
  EXPECT_EQ(open.expanded, stats.expansions - 1);
  const std::span<const int> h = sp.DistancesTo(3);
  std::map<int64_t, int> best;  // key -> fewest conflicts pushed so far
  for (const FifoOpen::Pushed& p : open.pushes) {
    EXPECT_EQ(p.key, static_cast<int64_t>(p.t) * 4 + p.v);
    EXPECT_EQ(p.f, p.t + h[p.v]);
    EXPECT_FALSE(p.v == 1 && p.t == 1) << "a constrained state was relaxed";
    const auto it = best.find(p.key);
    EXPECT_EQ(p.fresh, it == best.end());
    if (it != best.end()) {
      EXPECT_LT(p.conflicts, it->second) << "a state pushed again without fewer conflicts";
    }
    best[p.key] = p.conflicts;
  }
  EXPECT_EQ(open.pushes.front().key, 0);  // the start, (0, 0)
  EXPECT_TRUE(open.pushes.front().fresh);
}

TEST(SpaceTimeSearch, StopsAtTheBudgetAndReportsAnUnreachableGoal) {
  auto g = MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {4, 5, 1.0}});
  const ShortestPaths sp(g);
  AgentConstraints none;
  none.num_nodes = 6;
  const ConflictTable cat(6, {}, true);
  Plan plan;
  {
    // Past t = 0 nothing constrains the drone (no constraint, no other plan): its second
    // expansion already ends the search, so a budget of one expansion is too small.
    LowLevelStats stats;
    stats.budget = 1;
    FifoOpen open;
    EXPECT_FALSE(SpaceTimeSearch(sp, 0, 3, none, cat, true, open, &stats, &plan));
    EXPECT_EQ(stats.expansions, 2);  // the one that passed the budget is counted
    stats = LowLevelStats{};
    stats.budget = 2;
    FifoOpen enough;
    EXPECT_TRUE(SpaceTimeSearch(sp, 0, 3, none, cat, true, enough, &stats, &plan));
    // First in, first out: the wait (0, 1) comes before the flight to (1, 1), so the plan is
    // one wait and then the shortest path (PlanAgent's open list would not wait).
    EXPECT_EQ(Arrival(plan), 4);
    EXPECT_EQ(plan.front().to, 0);
  }
  {
    LowLevelStats stats;
    stats.budget = 1000;
    FifoOpen open;
    EXPECT_FALSE(SpaceTimeSearch(sp, 0, 5, none, cat, true, open, &stats, &plan));
    EXPECT_EQ(stats.calls, 1);
    EXPECT_EQ(stats.expansions, 0);
    EXPECT_TRUE(open.pushes.empty());  // an unreachable goal is refused before the start
  }
}

TEST(SpaceTimeSearch, PastTheLastConstraintTheRestIsAShortestPath) {
  // A line 0-1-2-3-4-5: with node 1 blocked at t = 1 the drone waits once, and the search stops
  // expanding once t passes the constraint: BuildPlan finishes the path.
  auto g = MakeGraph(6, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 3, 1.0}, {3, 4, 1.0}, {4, 5, 1.0}});
  const ShortestPaths sp(g);
  AgentConstraints c;
  c.num_nodes = 6;
  c.Add(Constraint{true, 0, 1, kNoNode, 1, 1}, 5);
  const ConflictTable cat(6, {}, true);
  LowLevelStats stats;
  stats.budget = 1000;
  Plan plan;
  ASSERT_TRUE(PlanAgent(sp, 0, 5, c, cat, true, &stats, &plan));
  ExpectWellFormed(*g, plan, 0, 5);
  EXPECT_EQ(Arrival(plan), 6);
  EXPECT_LT(stats.expansions, 6);  // not every state up to the goal was expanded
}

TEST(SpaceTimeSearch, FocalWithWeightOneCostsWhatExactCostsAndBoundsIt) {
  // A 3x3 grid with a second drone's plan crossing the middle.
  auto g = MakeGraph(9, {{0, 1, 1.0},
                         {1, 2, 1.0},
                         {3, 4, 1.0},
                         {4, 5, 1.0},
                         {6, 7, 1.0},
                         {7, 8, 1.0},
                         {0, 3, 1.0},
                         {3, 6, 1.0},
                         {1, 4, 1.0},
                         {4, 7, 1.0},
                         {2, 5, 1.0},
                         {5, 8, 1.0}});
  const ShortestPaths sp(g);
  const std::vector<Timeline> others{MakeTimeline(Plan{Move{1, 4, 0, 1}, Move{4, 7, 1, 2}}, 1, 7)};
  const ConflictTable cat(9, others, true);
  for (const auto& [start, goal] : std::vector<std::pair<NodeId, NodeId>>{{3, 5}, {0, 8}, {6, 2}}) {
    for (int blocked_t = 1; blocked_t <= 3; ++blocked_t) {
      AgentConstraints c;
      c.num_nodes = 9;
      c.Add(Constraint{true, 0, 4, kNoNode, blocked_t, blocked_t}, goal);
      LowLevelStats exact_stats, focal_stats;
      exact_stats.budget = focal_stats.budget = 100000;
      Plan exact, focal;
      int bound = -1;
      ASSERT_TRUE(PlanAgent(sp, start, goal, c, cat, true, &exact_stats, &exact));
      ASSERT_TRUE(PlanAgentFocal(sp, start, goal, c, cat, true, 1.0, &focal_stats, &focal, &bound));
      ExpectWellFormed(*g, exact, start, goal);
      ExpectWellFormed(*g, focal, start, goal);
      EXPECT_EQ(Arrival(focal), Arrival(exact)) << start << "->" << goal << " t " << blocked_t;
      EXPECT_LE(bound, Arrival(exact));
      // Weight 2: at most twice the best, and the bound still at most the best.
      Plan loose;
      int loose_bound = -1;
      LowLevelStats loose_stats;
      loose_stats.budget = 100000;
      ASSERT_TRUE(
          PlanAgentFocal(sp, start, goal, c, cat, true, 2.0, &loose_stats, &loose, &loose_bound));
      ExpectWellFormed(*g, loose, start, goal);
      EXPECT_LE(Arrival(loose), 2 * Arrival(exact));
      EXPECT_LE(loose_bound, Arrival(exact));
    }
  }
}

}  // namespace
}  // namespace skylane::cbs
