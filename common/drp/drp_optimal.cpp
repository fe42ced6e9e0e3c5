#include "common/drp/drp_optimal.h"

#include <algorithm>
#include <array>
#include <limits>
#include <memory>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>

#include "common/core/cpu_clock.h"
#include "common/drp/drp_group_search.h"

namespace skylane {
namespace {

// A constraint: drone `drone` may not be at `place` (with `near`: at any place closer than the
// collision distance to it) after any step of step..last; chained to its parent's.
struct Constraint {
  int drone = 0;
  int place = 0;
  int step = 0;
  int last = 0;
  bool near = false;
  std::shared_ptr<const Constraint> parent;
};

struct CbsNode {
  std::vector<std::shared_ptr<const DrpTrack>> tracks;
  std::shared_ptr<const Constraint> constraints;
  int cost = 0;
  int conflicts = 0;  // colliding (pair, step)s: the tie-break
};

int TrackCost(const DrpTrack& t, int horizon) { return t.arrival > 0 ? t.arrival : horizon; }

int LastStep(const std::vector<std::shared_ptr<const DrpTrack>>& tracks, int horizon) {
  int last = 0;
  for (const auto& t : tracks) last = std::max(last, TrackCost(*t, horizon));
  return last;
}

// The colliding (pair, step)s up to the episode's last step, and the first one.
int CountConflicts(const DrpPlaces& places, const std::vector<std::shared_ptr<const DrpTrack>>& tr,
                   int horizon, DrpTrackConflict* first,
                   std::vector<DrpTrackConflict>* pairs = nullptr) {
  const int n = static_cast<int>(tr.size());
  const int last = LastStep(tr, horizon);
  int count = 0;
  *first = {};
  std::vector<char> seen;
  if (pairs != nullptr) {
    pairs->clear();
    seen.assign(static_cast<size_t>(n) * n, 0);
  }
  for (int t = 1; t <= last; ++t) {
    for (int a = 0; a < n; ++a) {
      const DrpPoint& pa = places.point(tr[a]->places[t]);
      for (int b = a + 1; b < n; ++b) {
        const DrpPoint& pb = places.point(tr[b]->places[t]);
        if (DrpCollide(pa.x, pa.y, pb.x, pb.y)) {
          if (count++ == 0) *first = {t, a, b};
          if (pairs != nullptr && !seen[static_cast<size_t>(a) * n + b]) {
            seen[static_cast<size_t>(a) * n + b] = 1;
            pairs->push_back({t, a, b});
          }
        }
      }
    }
  }
  return count;
}

}  // namespace

DrpOptimalResult SolveDrpOptimal(const DrpPlaces& places, const std::vector<NodeId>& starts,
                                 const std::vector<NodeId>& goals,
                                 const DrpOptimalOptions& options) {
  const int n = static_cast<int>(starts.size());
  if (goals.size() != starts.size()) throw std::invalid_argument("starts and goals differ");
  for (size_t i = 0; i < starts.size(); ++i) {
    if (!places.flights().graph().ValidNode(starts[i]) ||
        !places.flights().graph().ValidNode(goals[i])) {
      throw std::invalid_argument("drone " + std::to_string(i) + ": start or goal is not a node");
    }
  }
  const double cpu0 = ThreadCpuMs();
  const int horizon = options.time_limit;
  DrpOptimalResult result;
  DrpOccupancy hard(places, horizon), soft(places, horizon);
  DrpSearchSpace space;
  // Replans drone i under the constraints of `c`, avoiding the others' tracks where it can.
  auto replan = [&](const CbsNode& node, int i, const Constraint* c, DrpTrack* out) {
    std::vector<std::pair<int, int>> marked;
    for (const Constraint* k = c; k != nullptr; k = k->parent.get()) {
      if (k->drone != i) continue;
      for (int t = k->step; t <= k->last; ++t) {
        if (k->near) {
          for (int q : places.Near(k->place)) {
            hard.Mark(q, t);
            marked.emplace_back(q, t);
          }
        } else {
          hard.Mark(k->place, t);
          marked.emplace_back(k->place, t);
        }
      }
    }
    for (int j = 0; j < n; ++j) {
      if (j != i && node.tracks[j]) soft.Add(*node.tracks[j]);
    }
    const bool ok =
        PlanDrone(places, starts[i], goals[i], horizon, &hard, &soft, true, &space, out);
    for (auto [p, t] : marked) hard.Mark(p, t, -1);
    for (int j = 0; j < n; ++j) {
      if (j != i && node.tracks[j]) soft.Remove(*node.tracks[j]);
    }
    return ok;
  };
  auto order = [](const std::shared_ptr<CbsNode>& a, const std::shared_ptr<CbsNode>& b) {
    return std::tie(a->cost, a->conflicts) > std::tie(b->cost, b->conflicts);
  };
  std::priority_queue<std::shared_ptr<CbsNode>, std::vector<std::shared_ptr<CbsNode>>,
                      decltype(order)>
      open(order);
  {
    auto root = std::make_shared<CbsNode>();
    root->tracks.resize(n);
    for (int i = 0; i < n; ++i) {
      auto t = std::make_shared<DrpTrack>();
      if (!replan(*root, i, nullptr, t.get())) {
        result.proven = true;  // no drone i track at all: nothing is collision-free
        result.lower_bound = std::numeric_limits<int>::max();
        return result;
      }
      root->cost += TrackCost(*t, horizon);
      root->tracks[i] = std::move(t);
    }
    DrpTrackConflict first;
    root->conflicts = CountConflicts(places, root->tracks, horizon, &first);
    open.push(std::move(root));
  }
  while (!open.empty()) {
    std::shared_ptr<CbsNode> node = open.top();
    result.lower_bound = node->cost;
    if (options.incumbent > 0 && node->cost >= options.incumbent) {
      result.lower_bound = options.incumbent;
      result.proven = true;
      break;
    }
    const bool out_of_time = (options.time_budget_seconds > 0 &&
                              ThreadCpuMs() - cpu0 > 1e3 * options.time_budget_seconds) ||
                             result.nodes >= options.max_nodes;
    if (out_of_time) break;
    open.pop();
    ++result.nodes;
    DrpTrackConflict conflict;
    std::vector<DrpTrackConflict> pairs;
    if (CountConflicts(places, node->tracks, horizon, &conflict, &pairs) == 0) {
      result.proven = true;
      std::vector<DrpTrack> tracks;
      for (const auto& t : node->tracks) tracks.push_back(*t);
      DrpPlan& plan = result.plan;
      plan.cost = node->cost;
      plan.complete = true;
      for (const DrpTrack& t : tracks) {
        plan.arrival.push_back(t.arrival);
        plan.complete = plan.complete && t.arrival > 0;
      }
      plan.actions = DrpActions(places, tracks, LastStep(node->tracks, horizon));
      break;
    }
    // Branch on the conflict whose children raise the cost most (a cardinal one when there is
    // one): the first conflict of each colliding pair, earliest first, a few of them.
    struct Branch {
      std::shared_ptr<Constraint> constraint;
      std::shared_ptr<DrpTrack> track;  // null: this child has no plan at all
      int delta = 0;
    };
    constexpr int kInfeasible = std::numeric_limits<int>::max() / 4;
    std::pair<int, int> best_key{-1, -1};
    std::array<Branch, 2> chosen;
    const int candidates = std::min(static_cast<int>(pairs.size()), options.branch_candidates);
    for (int k = 0; k < candidates; ++k) {
      const DrpTrackConflict& cf = pairs[k];
      std::array<Branch, 2> branch;
      // A drone parked at its goal (a target conflict): either it arrives after this step, or
      // it has arrived by then and the other drone keeps away from its goal from then on.
      auto parked = [&](int d) {
        const DrpTrack& t = *node->tracks[d];
        return t.arrival > 0 && t.arrival <= cf.step;
      };
      const int target = parked(cf.a) ? cf.a : (parked(cf.b) ? cf.b : -1);
      for (int side = 0; side < 2; ++side) {
        const int i = side == 0 ? cf.a : cf.b;
        Branch& br = branch[side];
        br.constraint = std::make_shared<Constraint>();
        br.constraint->drone = i;
        br.constraint->place = node->tracks[i]->places[cf.step];
        br.constraint->step = cf.step;
        br.constraint->last = cf.step;
        if (target >= 0 && i != target) {
          br.constraint->place = goals[target];  // a node: its place id
          br.constraint->last = horizon;
          br.constraint->near = true;
        }
        br.constraint->parent = node->constraints;
        br.track = std::make_shared<DrpTrack>();
        if (replan(*node, i, br.constraint.get(), br.track.get())) {
          br.delta = TrackCost(*br.track, horizon) - TrackCost(*node->tracks[i], horizon);
        } else {
          br.track.reset();
          br.delta = kInfeasible;
        }
      }
      const std::pair<int, int> key{std::min(branch[0].delta, branch[1].delta),
                                    std::max(branch[0].delta, branch[1].delta)};
      if (key > best_key) {
        best_key = key;
        chosen = branch;
      }
      if (key.first > 0) break;  // cardinal: both children cost more
    }
    for (Branch& br : chosen) {
      if (!br.track) continue;
      const int i = br.constraint->drone;
      auto child = std::make_shared<CbsNode>();
      child->tracks = node->tracks;
      child->cost = node->cost + br.delta;
      child->tracks[i] = std::move(br.track);
      child->constraints = std::move(br.constraint);
      DrpTrackConflict first;
      child->conflicts = CountConflicts(places, child->tracks, horizon, &first);
      open.push(std::move(child));
    }
  }
  if (open.empty() && !result.proven) {
    result.proven = true;  // every branch is infeasible: no collision-free episode
    result.lower_bound = std::numeric_limits<int>::max();
  }
  result.seconds = 1e-3 * (ThreadCpuMs() - cpu0);
  return result;
}

int DrpPairwiseBound(const DrpPlaces& places, const std::vector<NodeId>& starts,
                     const std::vector<NodeId>& goals, const DrpOptimalOptions& pair_options) {
  const int n = static_cast<int>(starts.size());
  if (n > 20) throw std::invalid_argument("DrpPairwiseBound: more than 20 drones");
  const int horizon = pair_options.time_limit;
  std::vector<int> alone(n);
  for (int i = 0; i < n; ++i) {
    const int s = places.flights().Steps(starts[i], goals[i]);
    alone[i] = s < 0 ? horizon : std::min(s, horizon);
  }
  std::vector<int> gain(static_cast<size_t>(n) * n, 0);  // a pair's cost above its drones alone
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      DrpOptimalOptions o = pair_options;
      o.incumbent = 0;
      const DrpOptimalResult r =
          SolveDrpOptimal(places, {starts[a], starts[b]}, {goals[a], goals[b]}, o);
      const int bound = std::min(r.lower_bound, 2 * horizon);
      gain[static_cast<size_t>(a) * n + b] = std::max(0, bound - alone[a] - alone[b]);
    }
  }
  // The best disjoint pairs: over subsets of drones, the lowest one either alone or paired.
  std::vector<int> best(static_cast<size_t>(1) << n, 0);
  for (uint32_t mask = 1; mask < best.size(); ++mask) {
    const int a = __builtin_ctz(mask);
    const uint32_t rest = mask & (mask - 1);
    int v = best[rest];
    for (uint32_t m = rest; m != 0; m &= m - 1) {
      const int b = __builtin_ctz(m);
      v = std::max(v, gain[static_cast<size_t>(a) * n + b] + best[rest & ~(1u << b)]);
    }
    best[mask] = v;
  }
  int sum = 0;
  for (int i = 0; i < n; ++i) sum += alone[i];
  return sum + best.back();
}

DrpProof ProveDrpPlan(const DrpPlaces& places, const std::vector<NodeId>& starts,
                      const std::vector<NodeId>& goals, const DrpPlan& incumbent,
                      const DrpProofOptions& options) {
  const double cpu0 = ThreadCpuMs();
  auto left = [&] { return options.cpu_seconds - 1e-3 * (ThreadCpuMs() - cpu0); };
  const int n = static_cast<int>(starts.size());
  const int horizon = options.time_limit;
  DrpProof proof;
  proof.plan = incumbent;
  const int upper = incumbent.actions.empty() ? 0 : incumbent.cost;
  auto take = [&](int bound, const char* method) {
    if (bound > proof.lower_bound) {
      proof.lower_bound = bound;
      proof.method = method;
    }
    if (upper > 0 && proof.lower_bound >= upper) {
      proof.lower_bound = upper;
      proof.proven = true;
    }
  };
  take(DrpLowerBound(places.flights(), starts, goals), "");
  if (proof.proven || n == 0) return proof;
  const DrpGroupSearch search(places);
  if (n <= options.group_drones) {
    DrpGroupOptions o;
    o.time_limit = horizon;
    o.max_labels = options.group_labels;
    o.cpu_seconds = std::max(1e-3, left());
    o.upper_bound = upper;
    const DrpGroupResult r = search.Solve(starts, goals, o);
    if (r.proven && !r.tracks.empty()) {  // cheaper than the incumbent: an optimal plan
      DrpPlan& plan = proof.plan;
      plan = DrpPlan{};
      plan.complete = true;
      int last = 0;
      for (const DrpTrack& t : r.tracks) {
        plan.arrival.push_back(t.arrival);
        plan.cost += t.arrival > 0 ? t.arrival : horizon;
        plan.complete = plan.complete && t.arrival > 0;
        last = std::max(last, t.arrival > 0 ? t.arrival : horizon);
      }
      plan.actions = DrpActions(places, r.tracks, last);
      proof.lower_bound = r.lower_bound;
      proof.proven = true;
      proof.method = "group";
      return proof;
    }
    take(r.lower_bound, "group");
    if (r.proven) proof.proven = true;  // nothing cheaper than the incumbent
    if (proof.proven || left() <= 0) return proof;
  }
  if (n >= 3) {
    DrpSubsetBoundOptions o = options.subsets;
    o.time_limit = horizon;
    o.cpu_seconds = std::max(1e-3, left());
    take(ComputeDrpSubsetBound(search, starts, goals, o).bound, "subsets");
    if (proof.proven || left() <= 0) return proof;
  }
  DrpOptimalOptions o;
  o.time_limit = horizon;
  o.time_budget_seconds = std::max(1e-3, left());
  o.max_nodes = options.cbs_nodes;
  o.incumbent = upper;
  const DrpOptimalResult r = SolveDrpOptimal(places, starts, goals, o);
  if (r.proven && !r.plan.actions.empty() && (upper == 0 || r.plan.cost < upper)) {
    proof.plan = r.plan;
    proof.lower_bound = r.lower_bound;
    proof.proven = true;
    proof.method = "cbs";
    return proof;
  }
  take(r.lower_bound, "cbs");
  if (r.proven) proof.proven = true;
  return proof;
}

}  // namespace skylane
