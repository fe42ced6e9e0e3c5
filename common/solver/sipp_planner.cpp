#include "common/solver/sipp_planner.h"

#include <algorithm>
#include <chrono>
#include <numeric>

#include "common/core/cpu_clock.h"
#include "common/core/rng.h"

namespace skylane {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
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
  return SippSearch(sp).Plan(table, start, goal, park_at_goal, horizon, max_expansions, out,
                             expansions);
}

SippSearch::SippSearch(const ShortestPaths& sp) : sp_(sp), seen_(sp.graph().NumNodes()) {}

int* SippSearch::SeenG(NodeId v, int lo) {
  for (Seen& s : seen_[v]) {
    if (s.lo == lo) return &s.g;
  }
  return nullptr;
}

void SippSearch::Reconstruct(int index, TimedPath* out) {
  std::vector<int>& chain = chain_;
  chain.clear();
  for (int i = index; i >= 0; i = states_[i].parent) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  out->states.clear();
  out->crashed = false;
  for (size_t j = 0; j + 1 < chain.size(); ++j) {
    const State& a = states_[chain[j]];
    const State& b = states_[chain[j + 1]];
    const int k = b.g - b.depart;
    while (static_cast<int>(out->states.size()) <= b.depart) {
      out->states.push_back(Position{a.v, kNoNode, 0, 0});
    }
    for (int p = 1; p < k; ++p) out->states.push_back(Position{a.v, b.v, p, k});
  }
  out->states.push_back(Position{states_[index].v, kNoNode, 0, 0});
}

bool SippSearch::Plan(const ReservationTable& table, NodeId start, NodeId goal, bool park_at_goal,
                      int horizon, int64_t max_expansions, TimedPath* out, int64_t* expansions) {
  const Graph& graph = sp_.graph();
  const std::span<const int> h = sp_.DistancesTo(goal);
  if (h[start] >= kUnreachable || h[start] > horizon) return false;
  const auto& busy0 = table.Busy(start);
  if (!busy0.empty() && busy0.front().lo == 0) return false;  // someone else is AT the start

  for (NodeId v : touched_) seen_[v].clear();
  touched_.clear();
  states_.clear();
  open_.clear();
  // the heap pops the smallest f first, then the latest g (deepest)
  auto later = [](const Open& a, const Open& b) { return a.f != b.f ? a.f > b.f : a.g < b.g; };
  states_.push_back({start, 0, busy0.empty() ? kForever : busy0.front().lo - 1, 0, 0, -1});
  seen_[start].push_back({0, 0});
  touched_.push_back(start);
  open_.push_back({h[start], 0, 0});
  int64_t expanded = 0;
  bool found = false;
  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), later);
    const Open top = open_.back();
    open_.pop_back();
    const State st = states_[top.index];
    if (*SeenG(st.v, st.lo) < st.g) continue;  // a stale entry
    if (st.v == goal) {
      Reconstruct(top.index, out);
      found = true;
      break;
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
        if (int* seen = SeenG(v, gap_lo)) {
          if (*seen <= g) continue;
          *seen = g;
        } else {
          if (seen_[v].empty()) touched_.push_back(v);
          seen_[v].push_back({gap_lo, g});
        }
        states_.push_back({v, gap_lo, gap_hi, g, s, top.index});
        open_.push_back({g + h[v], g, static_cast<int>(states_.size()) - 1});
        std::push_heap(open_.begin(), open_.end(), later);
      }
    }
  }
  if (expansions) *expansions += expanded;
  return found;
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
  SippSearch search(*paths_);
  auto shuffle = [&rng](std::vector<int>& v) {
    for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
      std::swap(v[i], v[rng.Uniform(static_cast<uint64_t>(i) + 1)]);
    }
  };
  auto plan_drone = [&](int d, int horizon, TimedPath* out) {
    return search.Plan(table, task.starts[d], task.goals[d], park, horizon,
                       options_.max_expansions_per_drone, out, &result.expansions);
  };
  auto out_of_budget = [&] { return ThreadCpuMs() - cpu0 >= options_.time_budget_ms; };

  // 1. The first plan: the cheaper of two orders, by decreasing shortest path (often better in
  // sparse fleets) and by increasing shortest path (often better in dense ones). When neither
  // plans every drone, other orders until one does, from the increasing one: alternately the
  // drone that found no path moved to the front and a random order.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist[a] > dist[b]; });
  std::vector<int> ascending(order.rbegin(), order.rend());
  std::vector<TimedPath> best(n), other(n);
  // Plans `o` from an empty table into `paths`; the position in `o` of the drone that found no
  // path, or -1.
  auto plan_order = [&](const std::vector<int>& o, std::vector<TimedPath>& paths) {
    ++result.attempts;
    table.Clear();
    for (int j = 0; j < n; ++j) {
      if (!plan_drone(o[j], options_.horizon, &paths[o[j]])) return j;
      table.Reserve(paths[o[j]], park);
    }
    return -1;
  };
  int failed = plan_order(order, best);
  bool solved = failed < 0;
  const int failed_ascending = n > 1 ? plan_order(ascending, other) : 0;
  if (n > 1 && failed_ascending < 0) {
    if (!solved || PathsCost(other) < PathsCost(best)) {
      best.swap(other);
      solved = true;
      failed = -1;
    } else {
      table.Clear();
      for (int d = 0; d < n; ++d) table.Reserve(best[d], park);
    }
  } else if (solved && n > 1) {
    table.Clear();
    for (int d = 0; d < n; ++d) table.Reserve(best[d], park);
  }
  if (!solved && n > 1) {  // the restarts start from the increasing order (fewer of them needed)
    order = ascending;
    failed = failed_ascending;
  }
  int iter = 0;
  while (!solved && iter < options_.max_iterations && !out_of_budget()) {
    if (failed > 0 && iter % 2 == 0) {
      std::rotate(order.begin(), order.begin() + failed, order.begin() + failed + 1);
    } else {
      shuffle(order);
    }
    ++iter;
    failed = plan_order(order, best);
    solved = failed < 0;
  }
  if (!solved) {
    result.ms = MsSince(t0);
    result.cpu_ms = ThreadCpuMs() - cpu0;
    return result;
  }
  int best_cost = PathsCost(best);
  result.first_cost = best_cost;
  result.first_ms = MsSince(t0);
  result.first_cpu_ms = ThreadCpuMs() - cpu0;

  // 2. Improve while the budget lasts. The table holds exactly the best plan's reservations.
  std::vector<int> delay(n);
  for (int d = 0; d < n; ++d) delay[d] = static_cast<int>(best[d].states.size()) - 1 - dist[d];
  int since_better = 0;  // iterations since the last better plan
  auto stop = [&] {
    return iter >= options_.max_iterations || best_cost == result.lower_bound ||
           since_better >= options_.patience || out_of_budget();
  };
  if (!options_.repair) {
    // random restarts only
    std::vector<TimedPath> paths(n);
    while (!stop()) {
      ++iter;
      ++since_better;
      shuffle(order);
      ++result.attempts;
      table.Clear();
      bool planned = true;
      int cost = 0;
      for (int j = 0; j < n && planned; ++j) {
        const int d = order[j];
        planned = plan_drone(d, options_.horizon, &paths[d]);
        if (planned) {
          table.Reserve(paths[d], park);
          cost += static_cast<int>(paths[d].states.size()) - 1;
        }
      }
      if (planned && cost < best_cost) {
        best.swap(paths);
        best_cost = cost;
        ++result.improvements;
        since_better = 0;
      }
    }
  } else {
    // Large-neighbourhood repair: a neighbourhood's reservations are taken out and its drones
    // replanned in random order against the rest; kept when the team cost drops, else the old
    // paths go back. A replanned drone may only arrive as late as still allows a cheaper total
    // (the others of the neighbourhood need at least their shortest paths), so a repair that
    // cannot win stops early.
    VisitIndex visits(graph.NumNodes(), n);
    for (int d = 0; d < n; ++d) visits.Set(d, best[d]);
    NeighbourhoodSelector selector(*paths_, task, options_.neighbourhood, options_.adaptive,
                                   options_.neighbourhood_kinds);
    std::vector<int> hood;
    std::vector<TimedPath> fresh;
    while (!stop()) {
      ++iter;
      ++since_better;
      ++result.repairs;
      const int64_t expansions_before = result.expansions;
      const NeighbourhoodKind kind = selector.Choose(best, delay, visits, rng, &hood);
      ++result.kind_repairs[static_cast<int>(kind)];
      shuffle(hood);
      const int m = static_cast<int>(hood.size());
      int old_cost = 0, rest = 0;
      for (int d : hood) {
        old_cost += static_cast<int>(best[d].states.size()) - 1;
        rest += dist[d];
        table.Unreserve(best[d], park);
      }
      if (static_cast<int>(fresh.size()) < m) fresh.resize(m);
      int new_cost = 0, planned = 0;
      for (; planned < m; ++planned) {
        const int d = hood[planned];
        rest -= dist[d];
        const int limit = std::min(options_.horizon, old_cost - 1 - new_cost - rest);
        if (limit < dist[d] || !plan_drone(d, limit, &fresh[planned])) break;
        table.Reserve(fresh[planned], park);
        new_cost += static_cast<int>(fresh[planned].states.size()) - 1;
      }
      if (planned == m) {  // cheaper by construction
        const int gain = old_cost - new_cost;
        for (int j = 0; j < m; ++j) {
          const int d = hood[j];
          best[d].states.swap(fresh[j].states);
          delay[d] = static_cast<int>(best[d].states.size()) - 1 - dist[d];
          visits.Set(d, best[d]);
        }
        best_cost -= gain;
        ++result.improvements;
        result.kind_gain[static_cast<int>(kind)] += gain;
        selector.Reward(kind, gain, result.expansions - expansions_before + m);
        since_better = 0;
        continue;
      }
      selector.Reward(kind, 0, result.expansions - expansions_before + m);
      for (int j = 0; j < planned; ++j) table.Unreserve(fresh[j], park);
      for (int d : hood) table.Reserve(best[d], park);
    }
  }
  result.status = PlannerStatus::kSolved;
  result.cost = best_cost;
  result.paths = std::move(best);
  result.ms = MsSince(t0);
  result.cpu_ms = ThreadCpuMs() - cpu0;
  return result;
}

}  // namespace skylane
