#include "common/solver/best_response.h"

#include <algorithm>
#include <functional>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "common/core/rules.h"

namespace skylane {
namespace {

// Every drone's position and status: what the others' policies and the rules depend on.
std::string StateKey(const World& w) {
  std::string key;
  key.reserve(w.drones().size() * 13);
  for (const DroneState& d : w.drones()) {
    const int32_t v[3] = {d.pos.node, d.pos.next, d.pos.progress};
    key.append(reinterpret_cast<const char*>(v), sizeof v);
    key.push_back(static_cast<char>(d.status));
  }
  return key;
}

struct SearchNode {
  World world;
  int64_t parent = -1;
  NodeId action = kNoNode;  // the free drone's action that led here
};

}  // namespace

BestResponseResult SolveBestResponse(const World& world, DroneId free,
                                     std::span<Policy* const> policies, int64_t max_expanded,
                                     const ShortestPaths* paths) {
  RequireSkylaneRules(world.rule_set().kind(), "SolveBestResponse (the exact best response)");
  const int n = world.NumDrones();
  if (free < 0 || free >= n) throw std::invalid_argument("SolveBestResponse: bad free drone");
  if (static_cast<int>(policies.size()) != n) {
    throw std::invalid_argument("SolveBestResponse: one policy slot per drone expected");
  }
  for (int i = 0; i < n; ++i) {
    if (i != free && policies[i] == nullptr) {
      throw std::invalid_argument("SolveBestResponse: drone " + std::to_string(i) +
                                  " has no policy");
    }
  }
  BestResponseResult out;
  std::vector<SearchNode> nodes;
  if (paths != nullptr && paths->graph().NumNodes() != world.graph().NumNodes()) {
    throw std::invalid_argument("SolveBestResponse: shortest paths of another map");
  }
  std::unordered_map<std::string, int64_t> best;  // key -> team cost at which it was queued
  // (team cost + bound, bound, node index): among equal totals the state nearer its end first
  // (without paths the bound is 0: uniform-cost search, FIFO among ties).
  using Entry = std::tuple<int, int, int64_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  nodes.push_back(SearchNode{world, -1, kNoNode});
  best.emplace(StateKey(world), world.team_cost());
  const int h0 = RemainingCostBound(world, paths);
  if (h0 >= kUnreachable) return out;
  open.emplace(world.team_cost() + h0, h0, 0);
  const Graph& g = world.graph();
  std::vector<NodeId> actions(n, kNoNode);
  std::vector<NodeId> choices;
  while (!open.empty()) {
    const auto [total, bound, index] = open.top();
    open.pop();
    if (total - bound > best[StateKey(nodes[index].world)])
      continue;  // a cheaper copy was expanded
    if (out.expanded >= max_expanded) {
      out.limit_hit = true;
      return out;
    }
    ++out.expanded;
    const World w = nodes[index].world;  // a copy: nodes grows below
    for (int i = 0; i < n; ++i) {
      const DroneState& d = w.drones()[i];
      actions[i] = i == free || !d.Active() ? IdleAction(d) : policies[i]->Act(Observe(w, i));
    }
    const DroneState& me = w.drones()[free];
    LegalActions(g, me, &choices);
    if (choices.empty()) {
      choices.push_back(IdleAction(me));  // not active: no choice
    } else {
      // Waiting first, then the neighbours by id: ties between equal costs break toward waiting.
      std::stable_partition(choices.begin(), choices.end(),
                            [&](NodeId a) { return a == me.pos.node; });
    }
    for (NodeId a : choices) {
      World next = w;
      actions[free] = a;
      const StepResult r = next.Step(actions);
      if (r.collisions > 0 || r.truncated) continue;
      if (r.terminated) {
        // Every drone arrived (no collision): the first goal popped is the cheapest, but a goal
        // is found at expansion of its parent, so keep the best and finish at the frontier.
        if (!out.solved || next.team_cost() < out.team_cost) {
          out.solved = true;
          out.team_cost = next.team_cost();
          out.actions.clear();
          out.actions.push_back(a);
          for (int64_t k = index; nodes[k].parent >= 0; k = nodes[k].parent) {
            out.actions.push_back(nodes[k].action);
          }
          std::reverse(out.actions.begin(), out.actions.end());
        }
        continue;
      }
      std::string key = StateKey(next);
      const int c = next.team_cost();
      auto it = best.find(key);
      if (it != best.end() && it->second <= c) continue;
      const int h = RemainingCostBound(next, paths);
      if (h >= kUnreachable) continue;
      best[std::move(key)] = c;
      nodes.push_back(SearchNode{std::move(next), index, a});
      open.emplace(c + h, h, static_cast<int64_t>(nodes.size()) - 1);
    }
    // Totals only grow (the bound is consistent): once the frontier's least total is not below
    // the best finish, no cheaper finish remains.
    if (out.solved && (open.empty() || std::get<0>(open.top()) >= out.team_cost)) return out;
  }
  return out;
}

}  // namespace skylane
