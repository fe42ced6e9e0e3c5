#include "common/solver/sipp_planner.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "common/core/rng.h"

namespace skylane {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of the calling thread: the budget's clock (robust on a machine shared with others).
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// A SIPP state: AT node v somewhere in its safe interval [lo, hi], reached at time g (the
// earliest known), having left the parent state's node at time depart.
struct SippState {
  NodeId v = kNoNode;
  int lo = 0;
  int hi = 0;
  int g = 0;
  int depart = 0;
  int parent = -1;
};

struct OpenEntry {
  int f;
  int g;
  int index;
  // priority_queue pops the largest: smallest f first, then the latest g (deepest).
  bool operator<(const OpenEntry& o) const { return f != o.f ? f > o.f : g < o.g; }
};

uint64_t Key(NodeId v, int lo) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(v)) << 32) | static_cast<uint32_t>(lo);
}

void Reconstruct(const std::vector<SippState>& states, int index, TimedPath* out) {
  std::vector<int> chain;
  for (int i = index; i >= 0; i = states[i].parent) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  out->states.clear();
  out->crashed = false;
  for (size_t j = 0; j + 1 < chain.size(); ++j) {
    const SippState& a = states[chain[j]];
    const SippState& b = states[chain[j + 1]];
    const int k = b.g - b.depart;
    while (static_cast<int>(out->states.size()) <= b.depart) {
      out->states.push_back(Position{a.v, kNoNode, 0, 0});
    }
    for (int p = 1; p < k; ++p) out->states.push_back(Position{a.v, b.v, p, k});
  }
  out->states.push_back(Position{states[index].v, kNoNode, 0, 0});
}

}  // namespace

const char* ToString(PlannerStatus s) {
  switch (s) {
    case PlannerStatus::kSolved:
      return "solved";
    case PlannerStatus::kLimit:
      return "limit";
  }
  return "?";
}

bool PlanDroneSipp(const ShortestPaths& sp, const ReservationTable& table, NodeId start,
                   NodeId goal, bool park_at_goal, int horizon, int64_t max_expansions,
                   TimedPath* out, int64_t* expansions) {
  const Graph& graph = sp.graph();
  const std::span<const int> h = sp.DistancesTo(goal);
  if (h[start] >= kUnreachable || h[start] > horizon) return false;
  const auto& busy0 = table.Busy(start);
  if (!busy0.empty() && busy0.front().lo == 0) return false;  // someone else is AT the start

  std::vector<SippState> states;
  std::priority_queue<OpenEntry> open;
  std::unordered_map<uint64_t, int> best;
  states.push_back({start, 0, busy0.empty() ? kForever : busy0.front().lo - 1, 0, 0, -1});
  best[Key(start, 0)] = 0;
  open.push({h[start], 0, 0});
  int64_t expanded = 0;
  while (!open.empty()) {
    const OpenEntry top = open.top();
    open.pop();
    const SippState st = states[top.index];
    if (best[Key(st.v, st.lo)] < st.g) continue;  // a stale entry
    if (st.v == goal) {
      Reconstruct(states, top.index, out);
      if (expansions) *expansions += expanded;
      return true;
    }
    if (++expanded > max_expansions) break;
    for (const Neighbor& nb : graph.Neighbors(st.v)) {
      const NodeId v = nb.node;
      const int k = nb.steps;
      if (h[v] >= kUnreachable) continue;
      const int dep_hi = std::min(st.hi, horizon - k - h[v]);  // still able to arrive in time
      if (st.g > dep_hi) continue;
      const int arrive_lo = st.g + k;
      const auto& busy = table.Busy(v);
      const int n = static_cast<int>(busy.size());
      // the first gap (safe interval) of v that ends at or after arrive_lo
      int i =
          static_cast<int>(std::upper_bound(busy.begin(), busy.end(), arrive_lo,
                                            [](int t, const TimeInterval& b) { return t < b.lo; }) -
                           busy.begin());
      for (; i <= n; ++i) {
        if (i > 0 && busy[i - 1].hi >= kForever) break;
        const int gap_lo = i == 0 ? 0 : busy[i - 1].hi + 1;
        const int gap_hi = i == n ? kForever : busy[i].lo - 1;
        if (gap_lo > dep_hi + k) break;
        if (gap_lo > gap_hi) continue;
        if (v == goal && park_at_goal && gap_hi != kForever) continue;  // cannot park there
        const int s_lo = std::max(st.g, gap_lo - k);
        const int s_hi = std::min(dep_hi, gap_hi - k);
        if (s_lo > s_hi) continue;
        const int s = table.EarliestDeparture(st.v, v, nb.edge, k, s_lo, s_hi);
        if (s < 0) continue;
        const int g = s + k;
        auto [it, inserted] = best.try_emplace(Key(v, gap_lo), g);
        if (!inserted) {
          if (it->second <= g) continue;
          it->second = g;
        }
        states.push_back({v, gap_lo, gap_hi, g, s, top.index});
        open.push({g + h[v], g, static_cast<int>(states.size()) - 1});
      }
    }
  }
  if (expansions) *expansions += expanded;
  return false;
}

SippPlanner::SippPlanner(std::shared_ptr<const ShortestPaths> paths, PlannerOptions options)
    : paths_(std::move(paths)), options_(options) {}

PlannerResult SippPlanner::Plan(const Task& task) const {
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuMs();
  const Graph& graph = paths_->graph();
  const int n = task.NumDrones();
  const bool park = !options_.vanish_at_goal;
  PlannerResult result;
  std::vector<int> dist(n);
  for (int i = 0; i < n; ++i) {
    dist[i] = paths_->Distance(task.starts[i], task.goals[i]);
    if (dist[i] >= kUnreachable) {
      result.ms = MsSince(t0);
      return result;  // a drone cannot reach its goal at all
    }
    result.lower_bound += dist[i];
  }
  Rng rng(MixSeed(options_.seed, static_cast<uint64_t>(n)));
  ReservationTable table(graph);
  auto shuffle = [&rng](std::vector<int>& v) {
    for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
      std::swap(v[i], v[rng.Uniform(static_cast<uint64_t>(i) + 1)]);
    }
  };
  // Plans `order` one by one against the table; false as soon as one drone finds no path (its
  // position in `order` goes to `failed`).
  int failed = -1;
  auto plan_in_order = [&](const std::vector<int>& order, std::vector<TimedPath>& paths) {
    for (size_t j = 0; j < order.size(); ++j) {
      const int d = order[j];
      if (!PlanDroneSipp(*paths_, table, task.starts[d], task.goals[d], park, options_.horizon,
                         options_.max_expansions_per_drone, &paths[d], &result.expansions)) {
        failed = static_cast<int>(j);
        return false;
      }
      table.Reserve(paths[d], park);
    }
    return true;
  };
  std::vector<TimedPath> best;
  int best_cost = 0;
  int since_better = 0;  // iterations since the last better plan
  auto accept = [&](std::vector<TimedPath>& paths) {
    const int cost = PathsCost(paths);
    if (!best.empty() && cost >= best_cost) return;
    since_better = 0;
    if (best.empty()) {
      result.first_cost = cost;
      result.first_ms = MsSince(t0);
      result.first_cpu_ms = ThreadCpuMs() - cpu0;
    } else {
      ++result.improvements;
    }
    best = paths;
    best_cost = cost;
  };

  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist[a] > dist[b]; });
  std::vector<TimedPath> paths(n);
  bool table_is_best = false;              // the table holds exactly the best plan's reservations
  std::vector<std::vector<int>> visitors;  // per node: the drones whose best path visits it
  std::vector<char> chosen(n, 0), near_mark(n, 0);
  ++result.attempts;
  if (plan_in_order(order, paths)) accept(paths);

  for (int iter = 0; iter < options_.max_iterations; ++iter) {
    if (!best.empty() && best_cost == result.lower_bound) break;  // optimal
    if (!best.empty() && since_better >= options_.patience) break;
    if (ThreadCpuMs() - cpu0 >= options_.time_budget_ms) break;
    if (!best.empty()) ++since_better;
    if (best.empty() || !options_.repair) {
      if (best.empty() && failed > 0 && iter % 2 == 0) {
        // the drone that found no path goes first, the others keep their order
        std::rotate(order.begin(), order.begin() + failed, order.begin() + failed + 1);
      } else {
        shuffle(order);
      }
      ++result.attempts;
      table_is_best = false;
      table.Clear();
      if (plan_in_order(order, paths)) accept(paths);
      continue;
    }
    // Repair: one delayed drone, drones that visit nodes of its path, random others. The table
    // holds the best plan's reservations; only the neighbourhood's are taken out and put back.
    ++result.repairs;
    if (!table_is_best) {
      table.Clear();
      for (int d = 0; d < n; ++d) table.Reserve(best[d], park);
      visitors.assign(graph.NumNodes(), {});
      for (int d = 0; d < n; ++d) {
        for (const Position& p : best[d].states) {
          if (visitors[p.node].empty() || visitors[p.node].back() != d) {
            visitors[p.node].push_back(d);
          }
        }
      }
      table_is_best = true;
    }
    std::vector<int> delayed;
    for (int i = 0; i < n; ++i) {
      if (static_cast<int>(best[i].states.size()) - 1 > dist[i]) delayed.push_back(i);
    }
    const int size = std::min(n, std::max(1, options_.neighbourhood));
    std::fill(chosen.begin(), chosen.end(), 0);
    std::vector<int> hood;
    auto add = [&](int d) {
      if (!chosen[d] && static_cast<int>(hood.size()) < size) {
        chosen[d] = 1;
        hood.push_back(d);
      }
    };
    if (!delayed.empty()) {
      const int a = delayed[rng.Uniform(delayed.size())];
      add(a);
      std::vector<int> near;
      for (const Position& p : best[a].states) {
        for (int d : visitors[p.node]) {
          if (d != a && !near_mark[d]) {
            near_mark[d] = 1;
            near.push_back(d);
          }
        }
      }
      for (int d : near) near_mark[d] = 0;
      shuffle(near);
      for (int d : near) add(d);
    }
    while (static_cast<int>(hood.size()) < size) add(static_cast<int>(rng.Uniform(n)));
    for (int d : hood) table.Unreserve(best[d], park);
    paths = best;
    shuffle(hood);
    failed = -1;
    const bool planned = plan_in_order(hood, paths);
    const int before = best_cost;
    if (planned) accept(paths);
    if (planned && best_cost < before) {
      table_is_best = false;  // rebuilt (with the visitors) before the next repair
      continue;
    }
    // Rejected: take the neighbourhood's new reservations out, put the best plan's back.
    const int reserved = planned ? static_cast<int>(hood.size()) : failed;
    for (int j = 0; j < reserved; ++j) table.Unreserve(paths[hood[j]], park);
    for (int d : hood) table.Reserve(best[d], park);
  }
  if (!best.empty()) {
    result.status = PlannerStatus::kSolved;
    result.paths = std::move(best);
    result.cost = best_cost;
  }
  result.ms = MsSince(t0);
  result.cpu_ms = ThreadCpuMs() - cpu0;
  return result;
}

}  // namespace skylane
