#include "common/solver/windowed_planner.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/core/cpu_clock.h"

namespace skylane {
namespace {

constexpr int kBig = 1 << 28;  // "for ever" of a fixed obstacle (no plan reaches it)

Position At(NodeId v) { return Position{v, kNoNode, 0, 0}; }

}  // namespace

WindowedPlanner::WindowedPlanner(std::shared_ptr<const ShortestPaths> paths,
                                 WindowedOptions options)
    : paths_(std::move(paths)), options_(options), fleet_(paths_, /*vanish_at_goal=*/false) {
  if (options_.window < 1 || options_.replan < 1 || options_.replan > options_.window) {
    throw std::invalid_argument("windowed_planner: window " + std::to_string(options_.window) +
                                ", replan " + std::to_string(options_.replan) +
                                ": need 1 <= replan <= window");
  }
  if (options_.step_budget_ms < 0 || options_.step_budget_expansions < 0) {
    throw std::invalid_argument("windowed_planner: a step budget is negative");
  }
  fleet_.set_idle_yield(options_.make_way);
  const Graph& g = paths_->graph();
  busy_.resize(g.NumNodes());
  flights_.resize(2 * static_cast<size_t>(g.NumEdges()));
  seen_.resize(g.NumNodes());
  goal_count_.assign(g.NumNodes(), 0);
  ban_.assign(g.NumNodes(), 0);
}

void WindowedPlanner::Reset() {
  stats_ = WindowedStats{};
  reserve_ms_ = 0.0;
  plan_.clear();
  park_until_.clear();
  has_plan_ = false;
  plan_start_ = full_plan_start_ = 0;
  goal_key_.clear();
  last_key_.clear();
  assigned_at_.clear();
}

NodeId WindowedPlanner::GoalKey(const DroneState& d) const {
  if (d.status == DroneStatus::kCrashed) return kNoNode - 1;
  return d.status == DroneStatus::kArrived ? kNoNode : d.goal;
}

bool WindowedPlanner::OutOfBudget() {
  if (budget_out_) return true;
  if (options_.step_budget_expansions > 0 && step_expansions_ >= options_.step_budget_expansions) {
    budget_out_ = true;
  } else if (options_.step_budget_ms > 0 &&
             ThreadCpuMs() - cpu0_ >=
                 options_.step_budget_ms - std::min(reserve_ms_, options_.step_budget_ms / 4)) {
    budget_out_ = true;
  }
  return budget_out_;
}

void WindowedPlanner::ClearTable() {
  for (NodeId v : touched_nodes_) busy_[v].clear();
  for (int f : touched_flights_) flights_[f].clear();
  touched_nodes_.clear();
  touched_flights_.clear();
}

void WindowedPlanner::AddBusy(NodeId v, Interval b) {
  auto& list = busy_[v];
  if (list.empty()) touched_nodes_.push_back(v);
  auto it = std::upper_bound(list.begin(), list.end(), b.lo,
                             [](int lo, const Interval& x) { return lo < x.lo; });
  list.insert(it, b);
}

void WindowedPlanner::RemoveBusy(NodeId v, Interval b) {
  auto& list = busy_[v];
  for (auto it = list.begin(); it != list.end(); ++it) {
    if (it->lo == b.lo && it->hi == b.hi) {
      list.erase(it);
      return;
    }
  }
}

int WindowedPlanner::FlightIndex(NodeId from, NodeId to) const {
  const Graph& g = paths_->graph();
  const EdgeId e = g.FindEdge(from, to);
  return 2 * e + (g.edge(e).u == from ? 0 : 1);
}

void WindowedPlanner::ReservePath(const TimedPath& p, int from, int park_until) {
  const auto& s = p.states;
  const int last = static_cast<int>(s.size()) - 1;
  if (from >= last) {
    AddBusy(s[last].node, Interval{0, std::max(0, park_until)});
    return;
  }
  // runs AT nodes
  for (int j = from; j <= last;) {
    if (s[j].OnEdge()) {
      ++j;
      continue;
    }
    int e = j;
    while (e + 1 <= last && !s[e + 1].OnEdge() && s[e + 1].node == s[j].node) ++e;
    const int hi = e == last ? std::max(e - from, park_until) : e - from;
    AddBusy(s[j].node, Interval{j - from, hi});
    j = e + 1;
  }
  // flights: the step j -> j+1 on a directed edge
  auto edge_of = [&](int j, NodeId* a, NodeId* b) {
    if (s[j + 1].OnEdge()) {
      *a = s[j + 1].node;
      *b = s[j + 1].next;
    } else if (s[j].OnEdge()) {
      *a = s[j].node;
      *b = s[j].next;
    } else if (s[j].node != s[j + 1].node) {
      *a = s[j].node;
      *b = s[j + 1].node;
    } else {
      return false;
    }
    return true;
  };
  for (int j = from; j < last;) {
    NodeId a, b;
    if (!edge_of(j, &a, &b)) {
      ++j;
      continue;
    }
    int e = j;
    NodeId a2, b2;
    // one flight: consecutive steps on the same directed edge, ending when it is AT b
    while (e + 1 < last && edge_of(e + 1, &a2, &b2) && a2 == a && b2 == b) ++e;
    const int index = FlightIndex(a, b);
    if (flights_[index].empty()) touched_flights_.push_back(index);
    flights_[index].push_back(Interval{j - from, e - from});
    j = e + 1;
  }
}

int WindowedPlanner::EarliestDeparture(NodeId from, NodeId to, int k, int lo, int hi) const {
  const auto& opposite = flights_[FlightIndex(to, from)];
  int s = lo;
  bool moved = true;
  while (moved && s <= hi) {
    moved = false;
    for (const Interval& f : opposite) {
      if (f.lo <= s + k - 1 && f.hi >= s) {
        s = f.hi + 1;
        moved = true;
      }
    }
  }
  return s <= hi ? s : -1;
}

WindowedPlanner::Outcome WindowedPlanner::PlanDrone(const DroneState& d, bool idle, int wend,
                                                    TimedPath* out, int* park_until) {
  if (!idle) return Search(d, false, false, wend, out, park_until);
  // An idle drone keeps off the busy drones' goals (a drone in a dead end that is some drone's
  // pick-up would otherwise hold it for ever) and off the nodes it is told to flee (see
  // FullReplan); when it cannot, anywhere it can wait will do.
  Outcome o = Search(d, true, true, wend, out, park_until);
  if (o == Outcome::kInfeasible && ban_active_) o = Search(d, true, false, wend, out, park_until);
  if (o == Outcome::kInfeasible && ban_active_) {
    ban_active_ = false;
    o = Search(d, true, false, wend, out, park_until);
  }
  return o;
}

void WindowedPlanner::CountGoals(const std::vector<DroneState>& drones) {
  for (NodeId v : counted_goals_) goal_count_[v] = 0;
  counted_goals_.clear();
  for (const DroneState& d : drones) {
    if (d.status != DroneStatus::kActive || d.goal == kNoNode) continue;
    if (goal_count_[d.goal]++ == 0) counted_goals_.push_back(d.goal);
  }
}

WindowedPlanner::Outcome WindowedPlanner::Search(const DroneState& d, bool idle, bool avoid_goals,
                                                 int wend, TimedPath* out, int* park_until) {
  if (OutOfBudget()) return Outcome::kBudget;  // many searches expand next to nothing
  const Graph& graph = paths_->graph();
  // the committed part: the rest of a flight
  std::vector<Position> prefix;
  NodeId s0 = d.pos.node;
  int r = 0;
  if (d.pos.OnEdge()) {
    r = d.pos.edge_steps - d.pos.progress;
    for (int j = 0; j < r; ++j) {
      prefix.push_back(Position{d.pos.node, d.pos.next, d.pos.progress + j, d.pos.edge_steps});
    }
    s0 = d.pos.next;
  }
  const NodeId goal = idle ? kNoNode : d.goal;
  std::span<const int> h;
  if (!idle) h = paths_->DistancesTo(goal);
  auto hv = [&](NodeId v) { return idle ? 0 : h[v]; };

  for (NodeId v : seen_touched_) seen_[v].clear();
  seen_touched_.clear();
  states_.clear();
  open_.clear();
  auto later = [](const Open& a, const Open& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.index > b.index;
  };
  auto seen_g = [&](NodeId v, int lo) -> int* {
    for (auto& [l, g] : seen_[v]) {
      if (l == lo) return &g;
    }
    return nullptr;
  };
  auto push = [&](const State& st) {
    if (int* g = seen_g(st.v, st.lo)) {
      if (*g <= st.g) return;
      *g = st.g;
    } else {
      if (seen_[st.v].empty()) seen_touched_.push_back(st.v);
      seen_[st.v].push_back({st.lo, st.g});
    }
    states_.push_back(st);
    open_.push_back({st.g + hv(st.v), st.g, static_cast<int>(states_.size()) - 1});
    std::push_heap(open_.begin(), open_.end(), later);
  };
  // the safe interval of s0 that holds r
  {
    const auto& busy = busy_[s0];
    int lo = 0, hi = kBig;
    for (const Interval& b : busy) {
      if (b.hi < r) {
        lo = b.hi + 1;
        continue;
      }
      if (b.lo <= r) return Outcome::kInfeasible;  // someone else holds the start
      hi = b.lo - 1;
      break;
    }
    push(State{s0, lo, hi, r, r, -1});
  }
  int64_t expanded = 0;
  int found = -1;
  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), later);
    const Open top = open_.back();
    open_.pop_back();
    const State st = states_[top.index];
    if (int* g = seen_g(st.v, st.lo); g && *g < st.g && st.depart != st.g) continue;  // stale
    const bool parks = st.hi >= kBig;  // it can wait there for ever
    if ((idle && parks && !(avoid_goals && goal_count_[st.v] > 0) &&
         !(ban_active_ && ban_[st.v] == ban_stamp_)) ||
        (!idle && st.v == goal && parks) || (!idle && st.g >= wend && parks)) {
      found = top.index;
      break;
    }
    ++expanded;
    ++step_expansions_;
    ++stats_.expansions;
    if (expanded > options_.max_expansions_per_drone) break;
    if (options_.step_budget_expansions > 0 &&
        step_expansions_ >= options_.step_budget_expansions) {
      budget_out_ = true;
      return Outcome::kBudget;
    }
    if (step_expansions_ % kBudgetCheckEvery == 0 && OutOfBudget()) return Outcome::kBudget;
    if (!idle && st.g < wend && st.hi >= kBig) {
      // wait here until the window ends
      states_.push_back(State{st.v, st.lo, st.hi, wend, wend, top.index});
      open_.push_back({wend + hv(st.v), wend, static_cast<int>(states_.size()) - 1});
      std::push_heap(open_.begin(), open_.end(), later);
    }
    // no waiting past the window's end (a state there moves on at once, to a node where it can
    // wait for ever)
    const int dep_hi = std::min(st.hi, std::max(wend - 1, st.g));
    if (st.g > dep_hi) continue;
    for (const Neighbor& nb : graph.Neighbors(st.v)) {
      const NodeId v = nb.node;
      const int k = nb.steps;
      const int arrive_lo = st.g + k;
      const auto& busy = busy_[v];
      const int n = static_cast<int>(busy.size());
      int i = static_cast<int>(std::upper_bound(busy.begin(), busy.end(), arrive_lo,
                                                [](int t, const Interval& b) { return t < b.lo; }) -
                               busy.begin());
      for (; i <= n; ++i) {
        const int gap_lo = i == 0 ? 0 : busy[i - 1].hi + 1;
        const int gap_hi = i == n ? kBig : busy[i].lo - 1;
        if (gap_lo > dep_hi + k) break;
        if (gap_lo > gap_hi || gap_hi < arrive_lo) continue;
        const int s_lo = std::max(st.g, gap_lo - k);
        const int s_hi = std::min(dep_hi, gap_hi - k);
        if (s_lo > s_hi) continue;
        const int s = EarliestDeparture(st.v, v, k, s_lo, s_hi);
        if (s < 0) continue;
        push(State{v, gap_lo, gap_hi, s + k, s, top.index});
      }
    }
  }
  if (found < 0) return Outcome::kInfeasible;
  // the path: the committed prefix, then the chain of states
  std::vector<int> chain;
  for (int i = found; i >= 0; i = states_[i].parent) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  out->crashed = false;
  out->states = std::move(prefix);
  auto& ps = out->states;
  auto pad = [&ps](NodeId v, int upto) {
    while (static_cast<int>(ps.size()) <= upto) ps.push_back(At(v));
  };
  pad(s0, r);
  for (size_t j = 1; j < chain.size(); ++j) {
    const State& a = states_[chain[j - 1]];
    const State& b = states_[chain[j]];
    if (b.v == a.v && b.depart == b.g) {  // a wait in place
      pad(a.v, b.g);
      continue;
    }
    pad(a.v, b.depart);
    const int k = b.g - b.depart;
    for (int p = 1; p < k; ++p) ps.push_back(Position{a.v, b.v, p, k});
    ps.push_back(At(b.v));
  }
  // Every plan ends where the drone can wait for ever: after it, the drone holds that node (so a
  // plan stays collision-free until it is replaced, however late that is).
  *park_until = kBig;
  return Outcome::kPlanned;
}

void WindowedPlanner::HoldStart(const DroneState& d) {
  if (!d.pos.OnEdge()) {
    AddBusy(d.pos.node, Interval{0, 0});
    return;
  }
  // the rest of its flight, and the node it arrives at
  TimedPath prefix;
  const int r = d.pos.edge_steps - d.pos.progress;
  for (int j = 0; j < r; ++j) {
    prefix.states.push_back(Position{d.pos.node, d.pos.next, d.pos.progress + j, d.pos.edge_steps});
  }
  prefix.states.push_back(At(d.pos.next));
  ReservePath(prefix, 0, r);
}

void WindowedPlanner::ReleaseStart(const DroneState& d) {
  if (!d.pos.OnEdge()) {
    RemoveBusy(d.pos.node, Interval{0, 0});
    return;
  }
  const int r = d.pos.edge_steps - d.pos.progress;
  RemoveBusy(d.pos.next, Interval{r, r});  // its flight stays reserved (it is committed)
}

WindowedPlanner::Outcome WindowedPlanner::FullReplan(const std::vector<DroneState>& drones, int t) {
  const int n = static_cast<int>(drones.size());
  CountGoals(drones);
  std::vector<int> order;
  std::vector<int> fixed;  // idle drones held as obstacles (make_way off)
  for (int i = 0; i < n; ++i) {
    const DroneState& d = drones[i];
    if (d.status == DroneStatus::kActive) order.push_back(i);
  }
  std::vector<int> key(n, 0);
  for (int i : order) key[i] = PriorityKey(drones[i], i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  for (int i = 0; i < n; ++i) {
    if (drones[i].status != DroneStatus::kArrived) continue;
    (options_.make_way ? order : fixed).push_back(i);
  }
  std::vector<TimedPath> paths(n);
  std::vector<int> park(n, 0);
  std::vector<std::vector<NodeId>> flee(n);  // per idle drone: nodes it may not wait at
  const int wend = options_.window;
  for (int attempt = 0; attempt <= options_.restarts; ++attempt) {
    if (attempt > 0) ++stats_.restarts;
    ClearTable();
    for (int i : fixed) AddBusy(drones[i].pos.node, Interval{0, kBig});
    // every drone's start (the end of its flight) is held until it is planned
    for (int i : order) HoldStart(drones[i]);
    int failed = -1;
    for (size_t j = 0; j < order.size(); ++j) {
      const int i = order[j];
      ReleaseStart(drones[i]);
      ban_active_ = false;
      if (!flee[i].empty()) {  // it blocked a drone before: it may not wait where they flew
        if (++ban_stamp_ == 0) {
          std::fill(ban_.begin(), ban_.end(), 0);
          ban_stamp_ = 1;
        }
        for (NodeId v : flee[i]) ban_[v] = ban_stamp_;
        ban_active_ = true;
      }
      const Outcome o = PlanDrone(drones[i], drones[i].status == DroneStatus::kArrived, wend,
                                  &paths[i], &park[i]);
      if (o == Outcome::kBudget) return o;
      if (o == Outcome::kInfeasible) {
        failed = static_cast<int>(j);
        break;
      }
      ReservePath(paths[i], 0, park[i]);
    }
    if (failed < 0) {
      for (int i : fixed) {
        paths[i].states.assign(1, drones[i].pos);
        park[i] = kBig;
      }
      for (int i = 0; i < n; ++i) {
        if (drones[i].status == DroneStatus::kCrashed) paths[i].states.assign(1, drones[i].pos);
      }
      plan_ = std::move(paths);
      park_until_.assign(n, 0);
      for (int i = 0; i < n; ++i) park_until_[i] = park[i] >= kBig ? kBig : t + park[i];
      plan_start_ = full_plan_start_ = t;
      has_plan_ = true;
      return Outcome::kPlanned;
    }
    if (OutOfBudget()) return Outcome::kBudget;
    // An idle drone that found no place to wait is in the way of the drones planned before it:
    // it goes first next time, and flees the nodes their paths used (so that it leaves their way
    // rather than holding it for the window).
    const int blocker = order[failed];
    if (drones[blocker].status == DroneStatus::kArrived && flee[blocker].empty()) {
      for (int j = 0; j < failed; ++j) {
        for (const Position& p : paths[order[j]].states) {
          if (!p.OnEdge()) flee[blocker].push_back(p.node);
        }
      }
    }
    std::rotate(order.begin(), order.begin() + failed, order.begin() + failed + 1);
  }
  return Outcome::kInfeasible;
}

WindowedPlanner::Outcome WindowedPlanner::PartialReplan(const std::vector<DroneState>& drones,
                                                        int t, const std::vector<int>& changed) {
  const int n = static_cast<int>(drones.size());
  const int dt = t - plan_start_;
  const int wend = std::max(1, full_plan_start_ + options_.window - t);
  CountGoals(drones);
  std::vector<char> is_changed(n, 0);
  for (int i : changed) is_changed[i] = 1;
  ClearTable();
  for (int i = 0; i < n; ++i) {
    if (is_changed[i] || drones[i].status == DroneStatus::kCrashed) continue;
    const int park = park_until_[i] >= kBig ? kBig : park_until_[i] - t;
    ReservePath(plan_[i], dt, park);
  }
  std::vector<int> order = changed;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const bool ia = drones[a].status == DroneStatus::kArrived;
    const bool ib = drones[b].status == DroneStatus::kArrived;
    if (ia != ib) return ib;  // busy drones first
    return PriorityKey(drones[a], a) < PriorityKey(drones[b], b);
  });
  for (int i : order) {
    if (drones[i].status != DroneStatus::kCrashed) HoldStart(drones[i]);
  }
  std::vector<TimedPath> fresh(order.size());
  std::vector<int> park(order.size());
  for (size_t j = 0; j < order.size(); ++j) {
    const DroneState& d = drones[order[j]];
    if (d.status != DroneStatus::kCrashed) ReleaseStart(d);
    if (d.status == DroneStatus::kCrashed) {
      fresh[j].states.assign(1, d.pos);
      park[j] = 0;
      continue;
    }
    const bool idle = d.status == DroneStatus::kArrived;
    if (idle && !options_.make_way) {
      fresh[j].states.assign(1, d.pos);
      park[j] = kBig;
      AddBusy(d.pos.node, Interval{0, kBig});
      continue;
    }
    ban_active_ = false;
    const Outcome o = PlanDrone(d, idle, wend, &fresh[j], &park[j]);
    if (o != Outcome::kPlanned) return o;
    ReservePath(fresh[j], 0, park[j]);
  }
  for (int i = 0; i < n; ++i) {
    if (is_changed[i]) continue;
    auto& s = plan_[i].states;
    const int cut = std::min(dt, static_cast<int>(s.size()) - 1);
    s.erase(s.begin(), s.begin() + cut);
  }
  for (size_t j = 0; j < order.size(); ++j) {
    const int i = order[j];
    plan_[i] = std::move(fresh[j]);
    park_until_[i] = park[j] >= kBig ? kBig : t + park[j];
  }
  plan_start_ = t;
  return Outcome::kPlanned;
}

int WindowedPlanner::PriorityKey(const DroneState& d, int i) const {
  if (options_.priority == WindowedPriority::kOldestOrder) return assigned_at_[i];
  if (!d.pos.OnEdge()) return paths_->Distance(d.pos.node, d.goal);
  return d.pos.edge_steps - d.pos.progress + paths_->Distance(d.pos.next, d.goal);
}

bool WindowedPlanner::Followed(const std::vector<DroneState>& drones, int t) const {
  if (!has_plan_ || plan_.size() != drones.size()) return false;
  const int idx = t - plan_start_;
  if (idx < 0) return false;
  for (size_t i = 0; i < drones.size(); ++i) {
    if (drones[i].status == DroneStatus::kCrashed) continue;
    const auto& s = plan_[i].states;
    if (s.empty() || s[std::min<size_t>(idx, s.size() - 1)] != drones[i].pos) return false;
  }
  return true;
}

void WindowedPlanner::PlanActions(const std::vector<DroneState>& drones, int t,
                                  std::vector<NodeId>* actions) const {
  const int idx = t - plan_start_;
  for (size_t i = 0; i < drones.size(); ++i) {
    const DroneState& d = drones[i];
    if (d.pos.OnEdge()) {
      (*actions)[i] = d.pos.next;
      continue;
    }
    const auto& s = plan_[i].states;
    if (d.status == DroneStatus::kCrashed || s.empty()) {
      (*actions)[i] = d.pos.node;
      continue;
    }
    const Position& next = s[std::min<size_t>(idx + 1, s.size() - 1)];
    (*actions)[i] = next.OnEdge() ? next.next : next.node;
  }
}

void WindowedPlanner::Act(const World& world, std::vector<NodeId>* actions) {
  cpu0_ = ThreadCpuMs();
  step_expansions_ = 0;
  budget_out_ = false;
  ++stats_.steps;
  const std::vector<DroneState>& drones = world.drones();
  const int n = static_cast<int>(drones.size());
  const int t = world.step();
  actions->assign(n, kNoNode);
  if (static_cast<int>(assigned_at_.size()) != n) {
    assigned_at_.assign(n, t);
    goal_key_.assign(n, kNoNode - 2);  // nothing matches: the first step plans everyone
    has_plan_ = false;
  }
  if (static_cast<int>(last_key_.size()) != n) last_key_.assign(n, kNoNode);
  std::vector<int> changed;
  for (int i = 0; i < n; ++i) {
    const NodeId key = GoalKey(drones[i]);
    if (last_key_[i] == kNoNode && key != kNoNode) assigned_at_[i] = t;  // a new order
    last_key_[i] = key;
    if (key != goal_key_[i]) changed.push_back(i);
  }
  const bool followed = Followed(drones, t);
  const bool full_due = !has_plan_ || !followed || t - full_plan_start_ >= options_.replan;
  Outcome outcome = Outcome::kInfeasible;
  bool tried = false;
  if (!full_due && !changed.empty()) {
    ++stats_.partial_replans;
    tried = true;
    outcome = PartialReplan(drones, t, changed);
  }
  if (full_due || (tried && outcome == Outcome::kInfeasible)) {
    ++stats_.replans;
    tried = true;
    outcome = OutOfBudget() ? Outcome::kBudget : FullReplan(drones, t);
  }
  bool due = tried;
  if (tried) {
    if (outcome == Outcome::kPlanned) {
      ++stats_.plans;
      for (int i = 0; i < n; ++i) goal_key_[i] = GoalKey(drones[i]);
      due = false;
    } else if (outcome == Outcome::kBudget) {
      ++stats_.budget_exhausted;
    } else {
      ++stats_.infeasible;
    }
  }
  // A plan whose replan failed flies on while some drone still moves on it; once every drone
  // waits at its plan's end (all AT nodes, nothing committed) the fleet rule is the better
  // fallback: it moves them, where the stale plan would hold everyone still.
  // What follows the search (the one-step check, the fleet rule) is kept inside the budget: the
  // search stops that much earlier (the most it has cost so far).
  const double post0 = ThreadCpuMs();
  auto account = [&] { reserve_ms_ = std::max(reserve_ms_, ThreadCpuMs() - post0); };
  bool usable = has_plan_ && Followed(drones, t);
  if (usable && due) {
    size_t longest = 0;
    for (const TimedPath& p : plan_) longest = std::max(longest, p.states.size());
    if (t - plan_start_ + 1 >= static_cast<int>(longest)) usable = false;
  }
  if (usable) {
    PlanActions(drones, t, actions);
    World probe(world);
    if (probe.Step(*actions).collisions == 0) {
      ++(due ? stats_.steps_on_last_plan : stats_.steps_on_plan);
      account();
      return;
    }
    ++stats_.unsafe;
  }
  has_plan_ = false;
  fleet_.Decide(drones, actions);
  ++stats_.steps_on_fleet_rule;
  account();
}

}  // namespace skylane
