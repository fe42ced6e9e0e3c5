// The optimal solver under DRP rules against an exhaustive search through the rules themselves.
#include "common/drp/drp_optimal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "common/drp/drp_episode.h"
#include "common/drp/drp_group_search.h"
#include "common/drp/drp_map.h"
#include "common/drp/drp_planner.h"
#include "common/drp/drp_space_time.h"
#include "common/drp/drp_subset_bound.h"

namespace skylane {
namespace {

const std::string kMaps = std::string(SKYLANE_SOURCE_DIR) + "/maps/drp";

// A plus-shaped map: node 0 at the centre, arms 1..4 at distance 10 (two steps each), and a
// spur 5 beyond arm 1 (a dead end to step aside into).
std::shared_ptr<const Graph> Plus() {
  auto g = std::make_shared<Graph>(5.0);
  g->AddNode(Node{"", 0, 0});
  g->AddNode(Node{"", 10, 0});
  g->AddNode(Node{"", -10, 0});
  g->AddNode(Node{"", 0, 10});
  g->AddNode(Node{"", 0, -10});
  g->AddNode(Node{"", 17, 0});
  for (NodeId v = 1; v <= 4; ++v) g->AddEdge(0, v, 10.0);
  g->AddEdge(1, 5, 7.0);
  return g;
}

// The optimal cost by exhaustive search over every joint available action, stepping the DRP
// episode itself (independent of the solver's places and flights); states with the same points
// and targets after the same step are merged, keeping the cheaper arrivals so far. -1: none.
int BruteForce(const std::shared_ptr<const Graph>& graph, const std::vector<NodeId>& starts,
               const std::vector<NodeId>& goals, int limit) {
  DrpConfig config;
  config.time_limit = limit;
  DrpEpisode first(graph, config);
  first.Reset(starts, goals);
  const int n = static_cast<int>(starts.size());
  auto key = [&](const DrpEpisode& e) {
    std::vector<double> k;
    for (const DrpDrone& d : e.drones()) {
      k.push_back(d.x);
      k.push_back(d.y);
      k.push_back(d.at == kNoNode ? d.target : -1);
    }
    return k;
  };
  int best = std::numeric_limits<int>::max();
  std::map<std::vector<double>, std::pair<int, DrpEpisode>> layer;
  layer.emplace(key(first), std::make_pair(0, first));
  std::vector<std::vector<NodeId>> avail(n);
  std::vector<NodeId> actions(n);
  while (!layer.empty()) {
    std::map<std::vector<double>, std::pair<int, DrpEpisode>> next;
    for (const auto& [k, entry] : layer) {
      const DrpEpisode& e = entry.second;
      for (int i = 0; i < n; ++i) e.AvailActions(i, &avail[i]);
      std::vector<size_t> pick(n, 0);
      while (true) {
        for (int i = 0; i < n; ++i) actions[i] = avail[i][pick[i]];
        DrpEpisode f = e;
        f.Step(actions.data());
        if (!f.collided()) {
          int arrived = 0, cost = 0;
          for (const DrpDrone& d : f.drones()) {
            arrived += d.arrival_step > 0 ? d.arrival_step : 0;
            cost += d.arrival_step > 0 ? d.arrival_step : limit;
          }
          if (f.done()) {
            best = std::min(best, cost);
          } else {
            auto [it, fresh] = next.try_emplace(key(f), arrived, f);
            if (!fresh && arrived < it->second.first) it->second = {arrived, f};
          }
        }
        int i = 0;
        while (i < n && ++pick[i] == avail[i].size()) pick[i++] = 0;
        if (i == n) break;
      }
    }
    layer = std::move(next);
  }
  return best == std::numeric_limits<int>::max() ? -1 : best;
}

// Flies the plan through the DRP episode: no collision, and the cost it claims.
int Fly(const std::shared_ptr<const Graph>& graph, const std::vector<NodeId>& starts,
        const std::vector<NodeId>& goals, int limit, const DrpPlan& plan) {
  DrpConfig config;
  config.time_limit = limit;
  DrpEpisode e(graph, config);
  e.Reset(starts, goals);
  for (const auto& a : plan.actions) {
    if (e.done()) break;
    e.Step(a.data());
    EXPECT_FALSE(e.collided()) << "step " << e.step();
  }
  while (!e.done()) e.Step(goals.data());  // drones that never arrive: wherever they are
  int cost = 0;
  for (const DrpDrone& d : e.drones()) cost += d.arrival_step > 0 ? d.arrival_step : limit;
  return cost;
}

struct Case {
  std::vector<NodeId> starts, goals;
};

TEST(DrpOptimal, MatchesTheExhaustiveSearchOnTinyProblems) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  constexpr int kLimit = 14;
  const std::vector<Case> cases = {
      {{1, 2}, {2, 1}},        // a head-on swap through the centre
      {{1, 3}, {3, 1}},        // a swap around the corner
      {{1, 2}, {0, 4}},        // one parks on the centre the other must cross
      {{5, 2}, {2, 5}},        // a swap along the whole line
      {{1, 2, 3}, {2, 3, 1}},  // a rotation of three
      {{1, 2, 3}, {2, 1, 0}},  // a swap and a drone parking on the crossing
      {{5, 3, 4}, {2, 4, 3}},  // two crossings
  };
  for (const Case& c : cases) {
    const int brute = BruteForce(graph, c.starts, c.goals, kLimit);
    DrpOptimalOptions o;
    o.time_limit = kLimit;
    o.time_budget_seconds = 0;
    o.max_nodes = 200000;
    const DrpOptimalResult r = SolveDrpOptimal(places, c.starts, c.goals, o);
    ASSERT_TRUE(r.proven) << "starts " << c.starts[0] << "," << c.starts[1];
    ASSERT_GE(brute, 0);
    EXPECT_EQ(r.lower_bound, brute) << "starts " << c.starts[0] << "," << c.starts[1];
    ASSERT_FALSE(r.plan.actions.empty());
    EXPECT_EQ(r.plan.cost, brute);
    EXPECT_EQ(Fly(graph, c.starts, c.goals, kLimit, r.plan), brute);
    // The planner never beats the optimum; with it as the incumbent the search proves its bound.
    DrpPlannerOptions po;
    po.time_limit = kLimit;
    const DrpPlan plan = PlanPrioritized(places, c.starts, c.goals, po);
    if (!plan.actions.empty()) {
      EXPECT_GE(plan.cost, brute);
      EXPECT_EQ(Fly(graph, c.starts, c.goals, kLimit, plan), plan.cost);
      o.incumbent = plan.cost;
      const DrpOptimalResult with = SolveDrpOptimal(places, c.starts, c.goals, o);
      EXPECT_TRUE(with.proven);
      EXPECT_EQ(with.lower_bound, brute);
    }
  }
}

TEST(DrpOptimal, MatchesTheExhaustiveSearchWhenSomeDroneCannotArriveInTime) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  const std::vector<Case> cases = {
      {{5, 2}, {2, 5}}, {{1, 2, 3}, {2, 1, 0}}, {{5, 3, 4}, {2, 4, 3}}};
  for (int limit : {5, 7, 9}) {
    for (const Case& c : cases) {
      const int brute = BruteForce(graph, c.starts, c.goals, limit);
      DrpOptimalOptions o;
      o.time_limit = limit;
      o.time_budget_seconds = 0;
      o.max_nodes = 200000;
      const DrpOptimalResult r = SolveDrpOptimal(places, c.starts, c.goals, o);
      ASSERT_TRUE(r.proven);
      ASSERT_GE(brute, 0);
      EXPECT_EQ(r.lower_bound, brute)
          << "limit " << limit << " starts " << c.starts[0] << " " << c.starts[1] << " goals "
          << c.goals[0] << " " << c.goals[1] << " n " << c.starts.size();
      EXPECT_EQ(Fly(graph, c.starts, c.goals, limit, r.plan), brute);
      EXPECT_LE(DrpPairwiseBound(places, c.starts, c.goals, o), brute);
    }
  }
}

TEST(DrpOptimal, ABudgetLeavesAProvenLowerBound) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  DrpOptimalOptions o;
  o.time_limit = 14;
  o.time_budget_seconds = 0;
  o.max_nodes = 0;  // the root only
  const std::vector<NodeId> starts = {1, 2, 3, 4}, goals = {2, 1, 4, 3};
  const DrpOptimalResult r = SolveDrpOptimal(places, starts, goals, o);
  EXPECT_FALSE(r.proven);
  EXPECT_TRUE(r.plan.actions.empty());
  EXPECT_EQ(r.lower_bound, DrpLowerBound(flights, starts, goals));
  o.max_nodes = 200000;
  const DrpOptimalResult full = SolveDrpOptimal(places, starts, goals, o);
  ASSERT_TRUE(full.proven);
  EXPECT_LE(r.lower_bound, full.lower_bound);
  EXPECT_GT(full.lower_bound, r.lower_bound);  // the two swaps cost waits
}

TEST(DrpOptimal, ThePairwiseBoundLiesBetweenTheFlightsAloneAndTheOptimum) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  DrpOptimalOptions o;
  o.time_limit = 14;
  o.time_budget_seconds = 0;
  o.max_nodes = 200000;
  const std::vector<Case> cases = {
      {{1, 2}, {2, 1}}, {{1, 2, 3}, {2, 1, 0}}, {{5, 3, 4}, {2, 4, 3}}};
  for (const Case& c : cases) {
    const int bound = DrpPairwiseBound(places, c.starts, c.goals, o);
    const int brute = BruteForce(graph, c.starts, c.goals, 14);
    EXPECT_GT(bound, DrpLowerBound(flights, c.starts, c.goals));  // each case has a blocked pair
    EXPECT_LE(bound, brute);
    if (c.starts.size() == 2) {
      EXPECT_EQ(bound, brute);
    }
  }
}

// The optimal cost of two drones by exhaustive joint search over their places (every joint move,
// layer by layer to the time limit, merging equal place pairs with the cheaper arrivals so far).
int ExhaustivePair(const DrpPlaces& pl, NodeId sa, NodeId sb, NodeId ga, NodeId gb, int limit) {
  const int np = pl.size();
  const double speed = pl.flights().speed();
  auto successors = [&](int p, NodeId g, std::vector<int>* out) {
    out->assign(1, p);
    if (pl.node(p) == g) return;  // pinned
    if (pl.node(p) == kNoNode) {
      out->push_back(pl.next(p));
    } else {
      for (int q : pl.first(pl.node(p))) out->push_back(q);
    }
  };
  std::vector<int> layer(static_cast<size_t>(np) * np, -1), next;
  layer[static_cast<size_t>(sa) * np + sb] = 0;
  int best = std::numeric_limits<int>::max();
  std::vector<int> as, bs;
  for (int t = 1; t <= limit; ++t) {
    next.assign(layer.size(), -1);
    for (size_t s = 0; s < layer.size(); ++s) {
      if (layer[s] < 0) continue;
      const int a = static_cast<int>(s / np), b = static_cast<int>(s % np);
      successors(a, ga, &as);
      successors(b, gb, &bs);
      for (int qa : as) {
        for (int qb : bs) {
          const DrpPoint &x = pl.point(qa), &y = pl.point(qb);
          if (DrpDistance(x.x, x.y, y.x, y.y) < speed) continue;
          const bool at_a = pl.node(qa) == ga, at_b = pl.node(qb) == gb;
          const int cost =
              layer[s] + (at_a && pl.node(a) != ga ? t : 0) + (at_b && pl.node(b) != gb ? t : 0);
          if (at_a && at_b) {
            best = std::min(best, cost);
          } else if (t == limit) {
            best = std::min(best, cost + (at_a ? 0 : limit) + (at_b ? 0 : limit));
          } else {
            int& v = next[static_cast<size_t>(qa) * np + qb];
            if (v < 0 || cost < v) v = cost;
          }
        }
      }
    }
    layer.swap(next);
  }
  return best;
}

TEST(DrpOptimal, PairsOfAChallengeProblemAgreeWithAnExhaustiveJointSearch) {
  // Problem 19 (map_aoba01, 8 drones): pairs that block each other. Where the search proves a
  // pair's optimum it equals the exhaustive one; its bound never exceeds it.
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  const Map m = LoadDrpMapNamed(kMaps, "map_aoba01");
  const DrpFlights flights(m.graph, 5.0);
  const DrpPlaces places(flights);
  const auto& p = j["instances"][18];
  ASSERT_EQ(p["id"], 19);
  const auto starts = p["start"].get<std::vector<NodeId>>();
  const auto goals = p["goal"].get<std::vector<NodeId>>();
  int proven = 0;
  for (auto [a, b] : {std::pair{1, 2}, {3, 6}, {4, 6}}) {
    DrpOptimalOptions o;
    o.time_budget_seconds = 0;
    o.max_nodes = 20000;
    const DrpOptimalResult r =
        SolveDrpOptimal(places, {starts[a], starts[b]}, {goals[a], goals[b]}, o);
    const int exhaustive = ExhaustivePair(places, starts[a], starts[b], goals[a], goals[b], 100);
    EXPECT_GT(exhaustive, flights.Steps(starts[a], goals[a]) + flights.Steps(starts[b], goals[b]));
    EXPECT_LE(r.lower_bound, exhaustive) << "pair " << a << ", " << b;
    if (r.proven) {
      EXPECT_EQ(r.lower_bound, exhaustive) << "pair " << a << ", " << b;
      ++proven;
    }
  }
  EXPECT_GE(proven, 2);
}

TEST(DrpOptimal, ProvesTheSmallChallengeProblems) {
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  const Map m = LoadDrpMapNamed(kMaps, "map_3x3");
  const DrpFlights flights(m.graph, 5.0);
  const DrpPlaces places(flights);
  int problems = 0;
  for (const auto& p : j["instances"]) {
    if (p["map"] != "map_3x3") continue;
    const auto starts = p["start"].get<std::vector<NodeId>>();
    const auto goals = p["goal"].get<std::vector<NodeId>>();
    DrpOptimalOptions o;
    o.time_budget_seconds = 0;
    o.max_nodes = 100000;
    const DrpOptimalResult r = SolveDrpOptimal(places, starts, goals, o);
    ASSERT_TRUE(r.proven) << "problem " << p["id"];
    ASSERT_FALSE(r.plan.actions.empty());
    EXPECT_GE(r.lower_bound, DrpLowerBound(flights, starts, goals));
    EXPECT_EQ(Fly(m.graph, starts, goals, 100, r.plan), r.lower_bound) << "problem " << p["id"];
    ++problems;
  }
  EXPECT_EQ(problems, 10);
}

// The group search's tracks as a plan (the actions to the last arrival, or to the limit).
DrpPlan PlanOf(const DrpPlaces& places, const std::vector<DrpTrack>& tracks, int limit) {
  DrpPlan plan;
  int last = 0;
  for (const DrpTrack& t : tracks) {
    plan.arrival.push_back(t.arrival);
    plan.cost += t.arrival > 0 ? t.arrival : limit;
    last = std::max(last, t.arrival > 0 ? t.arrival : limit);
  }
  plan.actions = DrpActions(places, tracks, last);
  return plan;
}

TEST(DrpGroupSearch, MatchesTheExhaustiveSearchOnTinyProblems) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  const DrpGroupSearch search(places);
  const std::vector<Case> cases = {
      {{1, 2}, {2, 1}},       {{1, 3}, {3, 1}},
      {{1, 2}, {0, 4}},       {{5, 2}, {2, 5}},
      {{1, 2, 3}, {2, 3, 1}}, {{1, 2, 3}, {2, 1, 0}},
      {{5, 3, 4}, {2, 4, 3}}, {{1, 2, 3, 4}, {2, 1, 4, 3}},
  };
  int capped = 0, stopped = 0;
  for (int limit : {5, 7, 9, 14}) {
    for (const Case& c : cases) {
      if (c.starts.size() == 4 && limit != 9) continue;  // the exhaustive search is slow there
      const int brute = BruteForce(graph, c.starts, c.goals, limit);
      ASSERT_GE(brute, 0);
      DrpGroupOptions o;
      o.time_limit = limit;
      const DrpGroupResult r = search.Solve(c.starts, c.goals, o);
      ASSERT_TRUE(r.proven);
      EXPECT_EQ(r.lower_bound, brute)
          << "limit " << limit << " starts " << c.starts[0] << " " << c.starts[1] << " goals "
          << c.goals[0] << " " << c.goals[1] << " n " << c.starts.size();
      ASSERT_EQ(r.tracks.size(), c.starts.size());
      const DrpPlan plan = PlanOf(places, r.tracks, limit);
      EXPECT_EQ(plan.cost, brute);
      EXPECT_EQ(Fly(graph, c.starts, c.goals, limit, plan), brute);
      for (const DrpTrack& t : r.tracks) capped += t.arrival == 0 ? 1 : 0;
      // Told a cost it can reach, it proves that nothing is cheaper, or finds the optimum.
      o.upper_bound = brute + 1;
      EXPECT_EQ(search.Solve(c.starts, c.goals, o).lower_bound, brute);
      o.upper_bound = brute;
      const DrpGroupResult none = search.Solve(c.starts, c.goals, o);
      EXPECT_TRUE(none.proven);
      EXPECT_TRUE(none.tracks.empty());
      EXPECT_EQ(none.lower_bound, brute);
      // Stopped early, it still bounds the optimum from below.
      o.upper_bound = 0;
      o.max_labels = 3;
      const DrpGroupResult early = search.Solve(c.starts, c.goals, o);
      EXPECT_LE(early.lower_bound, brute);
      if (early.proven) {
        EXPECT_EQ(early.lower_bound, brute);
      }
      stopped += early.proven ? 0 : 1;
    }
  }
  EXPECT_GT(capped, 0);   // some cases have a drone that cannot arrive in time
  EXPECT_GT(stopped, 0);  // and the label budget stops some searches
}

TEST(DrpGroupSearch, AgreesWithAnExhaustiveJointSearchOnPairsOfAChallengeProblem) {
  // Problem 19 (map_aoba01, 8 drones): ten pairs, against the joint search over places.
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  const Map m = LoadDrpMapNamed(kMaps, "map_aoba01");
  const DrpFlights flights(m.graph, 5.0);
  const DrpPlaces places(flights);
  const DrpGroupSearch search(places);
  const auto& p = j["instances"][18];
  ASSERT_EQ(p["id"], 19);
  const auto starts = p["start"].get<std::vector<NodeId>>();
  const auto goals = p["goal"].get<std::vector<NodeId>>();
  int blocked = 0;
  // The blocked pairs among drones 1, 3, 4 and 6 and four free ones.
  for (auto [a, b] :
       {std::pair{1, 3}, {1, 4}, {1, 6}, {3, 4}, {3, 6}, {4, 6}, {0, 1}, {0, 5}, {1, 2}, {2, 5}}) {
    const DrpGroupResult r = search.Solve({starts[a], starts[b]}, {goals[a], goals[b]});
    ASSERT_TRUE(r.proven);
    EXPECT_EQ(r.lower_bound, ExhaustivePair(places, starts[a], starts[b], goals[a], goals[b], 100))
        << "pair " << a << ", " << b;
    blocked +=
        r.lower_bound > flights.Steps(starts[a], goals[a]) + flights.Steps(starts[b], goals[b]) ? 1
                                                                                                : 0;
  }
  EXPECT_GE(blocked, 5);
}

TEST(DrpGroupSearch, SolvesAFourDroneChallengeProblemNoWorseThanThePlanner) {
  std::ifstream in(kMaps + "/problems.json");
  const auto j = nlohmann::json::parse(in);
  const Map m = LoadDrpMapNamed(kMaps, "map_aoba01");
  const DrpFlights flights(m.graph, 5.0);
  const DrpPlaces places(flights);
  const DrpGroupSearch search(places);
  const auto& p = j["instances"][10];
  ASSERT_EQ(p["id"], 11);
  const auto starts = p["start"].get<std::vector<NodeId>>();
  const auto goals = p["goal"].get<std::vector<NodeId>>();
  const DrpGroupResult r = search.Solve(starts, goals);
  ASSERT_TRUE(r.proven);
  const DrpPlan plan = PlanOf(places, r.tracks, 100);
  EXPECT_EQ(Fly(m.graph, starts, goals, 100, plan), r.lower_bound);
  const DrpPlan planner = PlanPrioritized(places, starts, goals);
  EXPECT_LE(r.lower_bound, planner.cost);
  DrpOptimalOptions o;
  o.time_budget_seconds = 0;
  o.max_nodes = 2000;
  EXPECT_GE(r.lower_bound, SolveDrpOptimal(places, starts, goals, o).lower_bound);
  EXPECT_GT(r.lower_bound, DrpLowerBound(flights, starts, goals) + 20);  // corridors cost waits
}

TEST(DrpFractionalPacking, TakesTheBestFractionalWeights) {
  std::vector<double> w;
  // Three pairs of a triangle: half of each (1.5), more than any one of them.
  EXPECT_NEAR(DrpFractionalPacking(3, {{0, 1}, {1, 2}, {0, 2}}, {1, 1, 1}, &w), 1.5, 1e-9);
  for (double x : w) EXPECT_NEAR(x, 0.5, 1e-9);
  // Disjoint sets add up; a set overlapping both is worth less than the two.
  EXPECT_NEAR(DrpFractionalPacking(4, {{0, 1}, {2, 3}, {1, 2}}, {3, 4, 5}, &w), 7, 1e-9);
  // A triple against its pairs.
  EXPECT_NEAR(DrpFractionalPacking(3, {{0, 1, 2}, {0, 1}, {1, 2}}, {10, 4, 4}, &w), 10, 1e-9);
  EXPECT_NEAR(DrpFractionalPacking(3, {{0, 1, 2}, {0, 1}, {1, 2}}, {5, 4, 4}, &w), 5, 1e-9);
  EXPECT_NEAR(DrpFractionalPacking(2, {}, {}, &w), 0, 1e-12);
  // The weights returned are feasible: no drone covered more than once.
  DrpFractionalPacking(5, {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 0}, {0, 2, 4}}, {2, 3, 2, 3, 2, 4},
                       &w);
  std::vector<double> cover(5, 0);
  const std::vector<std::vector<int>> sets = {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 0}, {0, 2, 4}};
  for (size_t k = 0; k < sets.size(); ++k) {
    EXPECT_GE(w[k], 0);
    for (int i : sets[k]) cover[i] += w[k];
  }
  for (double c : cover) EXPECT_LE(c, 1.0);
}

TEST(DrpSubsetBound, NeverExceedsTheOptimumAndGrowsWithTheSubsets) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  const DrpGroupSearch search(places);
  const std::vector<Case> cases = {{{1, 2, 3}, {2, 3, 1}},       {{1, 2, 3}, {2, 1, 0}},
                                   {{5, 3, 4}, {2, 4, 3}},       {{1, 2, 3, 4}, {2, 1, 4, 3}},
                                   {{5, 2, 3, 4}, {2, 5, 4, 3}}, {{1, 2, 3, 4}, {3, 4, 1, 2}}};
  int tighter = 0;
  for (int limit : {7, 9}) {
    for (const Case& c : cases) {
      const int n = static_cast<int>(c.starts.size());
      const int brute = BruteForce(graph, c.starts, c.goals, limit);
      ASSERT_GE(brute, 0);
      int previous = 0;
      for (int group = 2; group <= n; ++group) {
        DrpSubsetBoundOptions o;
        o.time_limit = limit;
        o.max_group = group;
        const DrpSubsetBound b = ComputeDrpSubsetBound(search, c.starts, c.goals, o);
        EXPECT_LE(b.bound, brute) << "limit " << limit << " group " << group;
        EXPECT_GE(b.bound, previous);
        if (group == 2) {
          DrpOptimalOptions po;
          po.time_limit = limit;
          po.time_budget_seconds = 0;
          po.max_nodes = 200000;
          EXPECT_GE(b.bound, DrpPairwiseBound(places, c.starts, c.goals, po));
        }
        if (group == n) {
          EXPECT_EQ(b.bound, brute);  // the whole problem is one of the subsets
        }
        tighter += group > 2 && b.bound > previous ? 1 : 0;
        previous = b.bound;
      }
    }
  }
  EXPECT_GT(tighter, 0);  // triples or quadruples see more than the pairs
}

TEST(DrpProof, ProvesTheOptimumOfTinyProblemsWithOrWithoutAnIncumbent) {
  const auto graph = Plus();
  const DrpFlights flights(graph, 5.0);
  const DrpPlaces places(flights);
  const std::vector<Case> cases = {{{1, 2, 3}, {2, 3, 1}},
                                   {{1, 2, 3}, {2, 1, 0}},
                                   {{5, 3, 4}, {2, 4, 3}},
                                   {{1, 2, 3, 4}, {2, 1, 4, 3}}};
  for (int limit : {7, 9}) {
    for (const Case& c : cases) {
      const int brute = BruteForce(graph, c.starts, c.goals, limit);
      DrpPlannerOptions po;
      po.time_limit = limit;
      const DrpPlan planner = PlanPrioritized(places, c.starts, c.goals, po);
      DrpProofOptions o;
      o.time_limit = limit;
      for (const DrpPlan& incumbent : {planner, DrpPlan{}}) {
        const DrpProof proof = ProveDrpPlan(places, c.starts, c.goals, incumbent, o);
        EXPECT_TRUE(proof.proven);
        EXPECT_EQ(proof.lower_bound, brute) << "limit " << limit << " starts " << c.starts[0];
        ASSERT_FALSE(proof.plan.actions.empty());
        EXPECT_EQ(proof.plan.cost, brute);
        EXPECT_EQ(Fly(graph, c.starts, c.goals, limit, proof.plan), brute);
      }
    }
  }
}

}  // namespace
}  // namespace skylane
