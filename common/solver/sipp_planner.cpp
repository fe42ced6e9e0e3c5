#include "common/solver/sipp_planner.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <thread>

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

namespace {

void Shuffle(std::vector<int>& v, Rng& rng) {
  for (int i = static_cast<int>(v.size()) - 1; i > 0; --i) {
    std::swap(v[i], v[rng.Uniform(static_cast<uint64_t>(i) + 1)]);
  }
}

int PathCost(const TimedPath& p) { return static_cast<int>(p.states.size()) - 1; }

// What one repair needs besides the plan it repairs.
struct RepairSetting {
  const Task& task;
  const std::vector<int>& dist;  // shortest path per drone
  bool park;
  int horizon;
  int64_t max_expansions;
};

// A plan under repair: the paths, their delays, reservations and visit index, kept in step.
struct RepairState {
  RepairState(ReservationTable& tab, SippSearch& srch, const Graph& graph, const ShortestPaths& sp,
              const Task& task, const PlannerOptions& o)
      : table(tab),
        search(srch),
        visits(graph.NumNodes(), task.NumDrones()),
        selector(sp, task, o.neighbourhood, o.adaptive, o.neighbourhood_kinds) {}
  std::vector<TimedPath> plan;
  std::vector<int> delay;
  int cost = 0;
  ReservationTable& table;
  SippSearch& search;
  VisitIndex visits;
  NeighbourhoodSelector selector;
  std::vector<int> hood;
  std::vector<TimedPath> fresh;
};

// One large-neighbourhood repair of `st`: a neighbourhood's reservations are taken out and its
// drones replanned in random order against the rest; kept when the team cost drops, else the old
// paths go back. A replanned drone may only arrive as late as still allows a cheaper total (the
// others of the neighbourhood need at least their shortest paths), so a repair that cannot win
// stops early. Returns the cost removed (0: rejected); `changed` gets the drones of a kept one.
int RepairOnce(const RepairSetting& set, RepairState& st, Rng& rng, PlannerResult& stats,
               std::vector<int>* changed) {
  ++stats.repairs;
  const int64_t expansions_before = stats.expansions;
  std::vector<int>& hood = st.hood;
  const NeighbourhoodKind kind = st.selector.Choose(st.plan, st.delay, st.visits, rng, &hood);
  ++stats.kind_repairs[static_cast<int>(kind)];
  Shuffle(hood, rng);
  const int m = static_cast<int>(hood.size());
  int old_cost = 0, rest = 0;
  for (int d : hood) {
    old_cost += PathCost(st.plan[d]);
    rest += set.dist[d];
    st.table.Unreserve(st.plan[d], set.park);
  }
  if (static_cast<int>(st.fresh.size()) < m) st.fresh.resize(m);
  int new_cost = 0, planned = 0;
  for (; planned < m; ++planned) {
    const int d = hood[planned];
    rest -= set.dist[d];
    const int limit = std::min(set.horizon, old_cost - 1 - new_cost - rest);
    if (limit < set.dist[d] ||
        !st.search.Plan(st.table, set.task.starts[d], set.task.goals[d], set.park, limit,
                        set.max_expansions, &st.fresh[planned], &stats.expansions)) {
      break;
    }
    st.table.Reserve(st.fresh[planned], set.park);
    new_cost += PathCost(st.fresh[planned]);
  }
  if (planned == m) {  // cheaper by construction
    const int gain = old_cost - new_cost;
    for (int j = 0; j < m; ++j) {
      const int d = hood[j];
      st.plan[d].states.swap(st.fresh[j].states);
      st.delay[d] = PathCost(st.plan[d]) - set.dist[d];
      st.visits.Set(d, st.plan[d]);
      if (changed) changed->push_back(d);
    }
    st.cost -= gain;
    ++stats.improvements;
    stats.kind_gain[static_cast<int>(kind)] += gain;
    st.selector.Reward(kind, gain, stats.expansions - expansions_before + m);
    return gain;
  }
  st.selector.Reward(kind, 0, stats.expansions - expansions_before + m);
  for (int j = 0; j < planned; ++j) st.table.Unreserve(st.fresh[j], set.park);
  for (int d : hood) st.table.Reserve(st.plan[d], set.park);
  return 0;
}

// One thread of the parallel repair: its copy of the plan, its random stream, what it changed
// in the current round and its counters.
struct RepairThread {
  RepairThread(const Graph& graph, const ShortestPaths& sp, const Task& task,
               const PlannerOptions& o, uint64_t seed)
      : table(graph),
        search(sp),
        state(table, search, graph, sp, task, o),
        rng(seed),
        is_changed(task.NumDrones(), 0) {}
  ReservationTable table;
  SippSearch search;
  RepairState state;
  Rng rng;
  bool started = false;
  std::vector<int> changed;  // drones whose path this round's kept repairs replaced (distinct)
  std::vector<char> is_changed;
  std::vector<int> touched;  // scratch of the synchronisation
  PlannerResult stats;       // repairs, improvements, kinds, expansions
  double cpu_ms = 0.0;       // CPU time of this thread's rounds
  int round_repairs = 0;
};

// Runs fn(t) for t = 0..threads-1, t = 0 on the calling thread, the others each on a thread of
// their own, and waits for all.
template <typename Fn>
void RunThreads(int threads, const Fn& fn) {
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back([&fn, t] { fn(t); });
  fn(0);
  for (std::thread& th : pool) th.join();
}

}  // namespace

PlannerResult SippPlanner::Plan(const Task& task) const {
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuMs();
  const Graph& graph = paths_->graph();
  const int n = task.NumDrones();
  const bool park = !options_.vanish_at_goal;
  const int threads = std::max(1, options_.threads);
  PlannerResult result;
  result.threads = threads;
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
  auto plan_drone = [&](int d, int horizon, TimedPath* out) {
    return search.Plan(table, task.starts[d], task.goals[d], park, horizon,
                       options_.max_expansions_per_drone, out, &result.expansions);
  };
  // CPU time of the threads other than this one (the first plan's second order, repair threads)
  double other_cpu_ms = 0.0;
  auto cpu_used = [&] { return ThreadCpuMs() - cpu0 + other_cpu_ms; };
  auto out_of_budget = [&] { return cpu_used() >= options_.time_budget_ms; };

  // 1. The first plan: the cheaper of two orders, by decreasing shortest path (often better in
  // sparse fleets) and by increasing shortest path (often better in dense ones); the increasing
  // one only when the decreasing one failed or left at least as much budget as it took (always
  // with threads > 1: planned side by side). When neither plans every drone, other orders until one does, from the
  // increasing one: alternately the drone that found no path moved to the front and a random
  // order.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist[a] > dist[b]; });
  std::vector<int> ascending(order.rbegin(), order.rend());
  std::vector<TimedPath> best(n), other(n);
  // Plans `o` from an empty `tab` into `paths`; the position in `o` of the drone that found no
  // path, or -1.
  auto plan_order_with = [&](ReservationTable& tab, SippSearch& srch, const std::vector<int>& o,
                             std::vector<TimedPath>& paths, int64_t* expansions) {
    tab.Clear();
    for (int j = 0; j < n; ++j) {
      const int d = o[j];
      if (!srch.Plan(tab, task.starts[d], task.goals[d], park, options_.horizon,
                     options_.max_expansions_per_drone, &paths[d], expansions)) {
        return j;
      }
      tab.Reserve(paths[d], park);
    }
    return -1;
  };
  auto plan_order = [&](const std::vector<int>& o, std::vector<TimedPath>& paths) {
    ++result.attempts;
    return plan_order_with(table, search, o, paths, &result.expansions);
  };
  int failed = 0, failed_ascending = 0;
  if (threads > 1 && n > 1) {
    ReservationTable table2(graph);
    SippSearch search2(*paths_);
    int64_t expansions2 = 0;
    double cpu2 = 0.0;
    result.attempts += 2;
    RunThreads(2, [&](int t) {
      if (t == 0) {
        failed = plan_order_with(table, search, order, best, &result.expansions);
      } else {
        const double c0 = ThreadCpuMs();
        failed_ascending = plan_order_with(table2, search2, ascending, other, &expansions2);
        cpu2 = ThreadCpuMs() - c0;
      }
    });
    result.expansions += expansions2;
    other_cpu_ms += cpu2;
  } else {
    failed = plan_order(order, best);
    failed_ascending = 0;
    if (n > 1 && (failed >= 0 || 2.0 * cpu_used() <= options_.time_budget_ms)) {
      failed_ascending = plan_order(ascending, other);
    } else if (n > 1) {
      failed_ascending = -2;  // not planned
    }
  }
  bool solved = failed < 0;
  auto reserve_best = [&] {
    table.Clear();
    for (int d = 0; d < n; ++d) table.Reserve(best[d], park);
  };
  // The table holds the last order planned by this thread: the decreasing one with threads > 1
  // or when the increasing one was skipped, else the increasing one.
  const bool table_has_ascending = threads == 1 && failed_ascending != -2;
  if (n > 1 && failed_ascending == -1) {
    if (!solved || PathsCost(other) < PathsCost(best)) {
      best.swap(other);
      solved = true;
      failed = -1;
      if (!table_has_ascending) reserve_best();
    } else if (table_has_ascending) {
      reserve_best();
    }
  } else if (solved && table_has_ascending) {
    reserve_best();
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
      Shuffle(order, rng);
    }
    ++iter;
    failed = plan_order(order, best);
    solved = failed < 0;
  }
  if (!solved) {
    result.ms = MsSince(t0);
    result.cpu_ms = cpu_used();
    return result;
  }
  int best_cost = PathsCost(best);
  result.first_cost = best_cost;
  result.first_ms = MsSince(t0);
  result.first_cpu_ms = cpu_used();

  // 2. Improve while the budget lasts. The table holds exactly the best plan's reservations.
  std::vector<int> delay(n);
  for (int d = 0; d < n; ++d) delay[d] = PathCost(best[d]) - dist[d];
  int since_better = 0;  // iterations since the last better plan
  auto stop = [&] {
    return iter >= options_.max_iterations || best_cost == result.lower_bound ||
           since_better >= options_.patience || out_of_budget();
  };
  const RepairSetting setting{task, dist, park, options_.horizon,
                              options_.max_expansions_per_drone};
  if (!options_.repair) {
    // random restarts only
    std::vector<TimedPath> paths(n);
    while (!stop()) {
      ++iter;
      ++since_better;
      Shuffle(order, rng);
      ++result.attempts;
      table.Clear();
      bool planned = true;
      int cost = 0;
      for (int j = 0; j < n && planned; ++j) {
        const int d = order[j];
        planned = plan_drone(d, options_.horizon, &paths[d]);
        if (planned) {
          table.Reserve(paths[d], park);
          cost += PathCost(paths[d]);
        }
      }
      if (planned && cost < best_cost) {
        best.swap(paths);
        best_cost = cost;
        ++result.improvements;
        since_better = 0;
      }
    }
  } else if (threads == 1) {
    RepairState st(table, search, graph, *paths_, task, options_);
    st.plan.swap(best);
    st.delay.swap(delay);
    st.cost = best_cost;
    for (int d = 0; d < n; ++d) st.visits.Set(d, st.plan[d]);
    while (!stop()) {
      ++iter;
      ++since_better;
      if (RepairOnce(setting, st, rng, result, nullptr) > 0) {
        best_cost = st.cost;
        since_better = 0;
      }
    }
    best.swap(st.plan);
  } else {
    // Parallel repair in deterministic rounds (see the header).
    const uint64_t base_seed = MixSeed(options_.seed, static_cast<uint64_t>(n));
    std::vector<std::unique_ptr<RepairThread>> workers;
    for (int t = 0; t < threads; ++t) {
      workers.push_back(std::make_unique<RepairThread>(
          graph, *paths_, task, options_, MixSeed(base_seed, static_cast<uint64_t>(t) + 1)));
    }
    std::vector<int> merged;  // drones the last merge replaced
    std::vector<char> in_merged(n, 0);
    std::vector<int> taken;
    while (!stop()) {
      ++result.rounds;
      const int remaining = options_.max_iterations - iter;
      RunThreads(threads, [&](int t) {
        RepairThread& w = *workers[t];
        const double c0 = ThreadCpuMs();
        RepairState& st = w.state;
        if (!w.started) {  // a copy of the first plan
          w.started = true;
          st.plan = best;
          st.delay = delay;
          st.cost = best_cost;
          for (int d = 0; d < n; ++d) {
            st.table.Reserve(st.plan[d], park);
            st.visits.Set(d, st.plan[d]);
          }
        } else {  // bring the copy up to the merged plan: its own changes and the merged ones
          w.touched.clear();
          for (int d : w.changed) w.touched.push_back(d);
          for (int d : merged) {
            if (!w.is_changed[d]) w.touched.push_back(d);
          }
          for (int d : w.touched) st.table.Unreserve(st.plan[d], park);
          for (int d : w.touched) {
            st.plan[d].states = best[d].states;
            st.delay[d] = delay[d];
            st.table.Reserve(st.plan[d], park);
            st.visits.Set(d, st.plan[d]);
          }
          st.cost = best_cost;
        }
        for (int d : w.changed) w.is_changed[d] = 0;
        w.changed.clear();
        w.round_repairs = 0;
        const int cap = remaining / threads + (t < remaining % threads ? 1 : 0);
        const int64_t e0 = w.stats.expansions;
        std::vector<int> kept;
        while (w.round_repairs < cap && st.cost > result.lower_bound &&
               (w.round_repairs == 0 || w.stats.expansions - e0 < options_.round_expansions)) {
          ++w.round_repairs;
          kept.clear();
          if (RepairOnce(setting, st, w.rng, w.stats, &kept) > 0) {
            for (int d : kept) {
              if (!w.is_changed[d]) {
                w.is_changed[d] = 1;
                w.changed.push_back(d);
              }
            }
          }
        }
        const double used = ThreadCpuMs() - c0;
        w.cpu_ms += used;
      });
      for (int t = 1; t < threads; ++t) other_cpu_ms += workers[t]->cpu_ms;
      for (int t = 1; t < threads; ++t) workers[t]->cpu_ms = 0.0;
      // merge in thread order
      for (int d : merged) in_merged[d] = 0;
      merged.clear();
      bool better = false;
      int repairs = 0;
      for (int t = 0; t < threads; ++t) {
        RepairThread& w = *workers[t];
        repairs += w.round_repairs;
        if (w.changed.empty()) continue;
        bool clash = false;
        for (int d : w.changed) clash = clash || in_merged[d];
        if (clash) continue;
        int old_cost = 0, new_cost = 0;
        for (int d : w.changed) {
          old_cost += PathCost(best[d]);
          new_cost += PathCost(w.state.plan[d]);
          table.Unreserve(best[d], park);
        }
        taken.clear();
        bool free = new_cost < old_cost;
        for (int d : w.changed) {
          if (!free) break;
          free = table.PathFree(w.state.plan[d], park);
          if (free) {
            table.Reserve(w.state.plan[d], park);
            taken.push_back(d);
          }
        }
        if (!free) {
          for (int d : taken) table.Unreserve(w.state.plan[d], park);
          for (int d : w.changed) table.Reserve(best[d], park);
          continue;
        }
        for (int d : w.changed) {
          best[d].states = w.state.plan[d].states;
          delay[d] = PathCost(best[d]) - dist[d];
          in_merged[d] = 1;
          merged.push_back(d);
        }
        best_cost -= old_cost - new_cost;
        ++result.merged;
        better = true;
      }
      iter += repairs;
      since_better = better ? 0 : since_better + repairs;
      if (repairs == 0) break;  // nothing left to do (iteration limit or every copy optimal)
    }
    for (const auto& w : workers) {
      result.repairs += w->stats.repairs;
      result.improvements += w->stats.improvements;
      result.expansions += w->stats.expansions;
      for (int k = 0; k < kNumNeighbourhoodKinds; ++k) {
        result.kind_repairs[k] += w->stats.kind_repairs[k];
        result.kind_gain[k] += w->stats.kind_gain[k];
      }
    }
  }
  result.status = PlannerStatus::kSolved;
  result.cost = best_cost;
  result.paths = std::move(best);
  result.ms = MsSince(t0);
  result.cpu_ms = cpu_used();
  return result;
}

}  // namespace skylane
