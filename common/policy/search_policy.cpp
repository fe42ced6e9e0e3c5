#include "common/policy/search_policy.h"

#include <algorithm>
#include <functional>
#include <queue>
#include <stdexcept>
#include <tuple>

#include "common/core/rules.h"

namespace skylane {

SearchRule ParseSearchRule(const std::string& text) {
  if (text == "paper") return SearchRule::kPaper;
  if (text == "improved") return SearchRule::kImproved;
  if (text == "fleet") return SearchRule::kFleet;
  throw std::invalid_argument("unknown search rule '" + text +
                              "' (expected paper, improved or fleet)");
}

const char* ToString(SearchRule rule) {
  switch (rule) {
    case SearchRule::kPaper:
      return "paper";
    case SearchRule::kImproved:
      return "improved";
    case SearchRule::kFleet:
      return "fleet";
  }
  return "improved";
}

struct SearchPolicy::Plan {
  std::vector<char> decided;
  std::vector<NodeId> action;  // what the drone names this step (its own node = wait)
  std::vector<NodeId> target;  // the node it flies toward after this step; kNoNode = at rest
  std::vector<double> coll;    // coll(V) of the drone the simulation was asked about
};

SearchPolicy::SearchPolicy(std::shared_ptr<const ShortestPaths> paths, SearchConfig config)
    : paths_(std::move(paths)), config_(config) {
  if (!paths_) throw std::invalid_argument("SearchPolicy needs shortest paths");
  if (config_.beta < 0.0) {
    throw std::invalid_argument("SearchConfig.beta must be >= 0, got " +
                                std::to_string(config_.beta));
  }
  int max_k = 1;
  for (const Edge& e : paths_->graph().edges()) max_k = std::max(max_k, e.steps);
  const double auto_beta = 2.0 * max_k + 1.0;
  beta_ = config_.beta > 0.0 ? config_.beta : auto_beta;
  if (config_.rule == SearchRule::kFleet) {
    fleet_ = std::make_shared<FleetStep>(paths_, config_.vanish_at_goal);
    if (config_.gridlock_repair) {
      repair_ = std::make_shared<FleetRepair>(paths_, config_.vanish_at_goal, config_.repair);
    }
  }
}

// Copies get their own scratch space and an empty cache, so copies can run in separate threads.
SearchPolicy::SearchPolicy(const SearchPolicy& other)
    : paths_(other.paths_), config_(other.config_), beta_(other.beta_) {
  if (other.fleet_) fleet_ = std::make_shared<FleetStep>(*other.fleet_);
  if (other.repair_) repair_ = std::make_shared<FleetRepair>(*other.repair_);
}

SearchPolicy& SearchPolicy::operator=(const SearchPolicy& other) {
  if (this != &other) {
    SearchPolicy copy(other);
    *this = std::move(copy);
  }
  return *this;
}

std::string SearchPolicy::name() const {
  switch (config_.rule) {
    case SearchRule::kPaper:
      return "search-paper";
    case SearchRule::kFleet:
      return "search-fleet";
    default:
      return "search";
  }
}

SearchPriority SearchPolicy::Priority(const Observation& obs, DroneId drone) const {
  const DroneState& d = obs.drones[drone];
  if (!d.Active()) return SearchPriority{kUnreachable, drone};
  if (d.pos.OnEdge()) {
    return SearchPriority{d.pos.edge_steps - d.pos.progress + paths_->Distance(d.pos.next, d.goal),
                          drone};
  }
  return SearchPriority{paths_->Distance(d.pos.node, d.goal), drone};
}

int SearchPolicy::EscapeCost(const Observation& obs, DroneId i, DroneId j,
                             std::vector<int>* escape) const {
  // escape[x] = steps from x to the nearest node off every shortest path of j, never passing
  // through j's node or a node another drone holds. The cost for i is the best neighbour's
  // steps + escape.
  const Graph& g = paths_->graph();
  const int num_nodes = g.NumNodes();
  const DroneState& dj = obs.drones[j];
  const NodeId pj = dj.pos.node;
  const std::span<const int> dgj = paths_->DistancesTo(dj.goal);
  // Nodes on some shortest path of j: reachable from pj along "tight" edges (k + d(b) == d(a)).
  // Uses only the goal's distance row, so no per-node rows pile up on large maps.
  std::vector<char> on_path(num_nodes, 0);
  {
    std::vector<NodeId> stack{pj};
    on_path[pj] = 1;
    while (!stack.empty()) {
      const NodeId a = stack.back();
      stack.pop_back();
      for (const Neighbor& nb : g.Neighbors(a)) {
        if (!on_path[nb.node] && dgj[a] < kUnreachable && nb.steps + dgj[nb.node] == dgj[a]) {
          on_path[nb.node] = 1;
          stack.push_back(nb.node);
        }
      }
    }
  }
  escape->assign(num_nodes, kUnreachable);
  std::vector<char> closed(num_nodes, 0);
  closed[pj] = 1;
  for (DroneId k = 0; k < static_cast<DroneId>(obs.drones.size()); ++k) {
    if (k != i && k != j &&
        OccupiesNode(obs.drones[k], obs.drones[k].pos.node, config_.vanish_at_goal)) {
      closed[obs.drones[k].pos.node] = 1;
    }
  }
  using Item = std::pair<int, NodeId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (NodeId x = 0; x < num_nodes; ++x) {
    if (!closed[x] && !on_path[x]) {
      (*escape)[x] = 0;
      queue.emplace(0, x);
    }
  }
  while (!queue.empty()) {
    const auto [d, x] = queue.top();
    queue.pop();
    if (d != (*escape)[x]) continue;
    for (const Neighbor& nb : g.Neighbors(x)) {
      if (closed[nb.node] || d + nb.steps >= (*escape)[nb.node]) continue;
      (*escape)[nb.node] = d + nb.steps;
      queue.emplace(d + nb.steps, nb.node);
    }
  }
  const NodeId u = obs.drones[i].pos.node;
  int best = kUnreachable;
  for (const Neighbor& nb : g.Neighbors(u)) {
    if (!closed[nb.node] && (*escape)[nb.node] < kUnreachable) {
      best = std::min(best, nb.steps + (*escape)[nb.node]);
    }
  }
  return best;
}

void SearchPolicy::Simulate(const Observation& obs, DroneId want, Plan* plan) const {
  const Graph& g = paths_->graph();
  const int n = static_cast<int>(obs.drones.size());
  const int num_nodes = g.NumNodes();
  const bool paper = config_.rule == SearchRule::kPaper;
  plan->decided.assign(n, 0);
  plan->action.assign(n, kNoNode);
  plan->target.assign(n, kNoNode);
  plan->coll.clear();

  std::vector<DroneId> order;
  std::vector<DroneId> occupant(num_nodes, kNoDrone);
  for (DroneId j = 0; j < n; ++j) {
    const DroneState& d = obs.drones[j];
    if (OccupiesNode(d, d.pos.node, config_.vanish_at_goal) && occupant[d.pos.node] == kNoDrone) {
      occupant[d.pos.node] = j;
    }
    if (!d.Active()) {
      plan->decided[j] = 1;
      plan->action[j] = d.pos.node;
      continue;
    }
    if (d.pos.OnEdge()) {
      plan->decided[j] = 1;
      plan->action[j] = d.pos.next;
      plan->target[j] = d.pos.next;
      continue;
    }
    order.push_back(j);
  }
  std::vector<SearchPriority> prio(n);
  for (DroneId j = 0; j < n; ++j) prio[j] = Priority(obs, j);
  std::sort(order.begin(), order.end(), [&](DroneId a, DroneId b) { return prio[a] < prio[b]; });
  std::vector<NodeId> hop(n, kNoNode);  // shortest-path next hop of every drone at a node
  for (DroneId j : order) hop[j] = paths_->NextHop(obs.drones[j].pos.node, obs.drones[j].goal);
  // Improved, stay-at-goal: parked drones never move again, so decisions and predictions route
  // around them (coll(V) itself keeps the map's distances).
  std::vector<std::vector<int>> around(n);
  if (!paper && !config_.vanish_at_goal) {
    std::vector<char> parked(num_nodes, 0);
    bool any = false;
    for (const DroneState& d : obs.drones) {
      if (d.status == DroneStatus::kArrived && !d.pos.OnEdge()) {
        parked[d.pos.node] = 1;
        any = true;
      }
    }
    for (DroneId j : any ? order : std::vector<DroneId>{}) {
      std::vector<int>& dist = around[j];
      dist.assign(num_nodes, kUnreachable);
      using Item = std::pair<int, NodeId>;
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
      dist[obs.drones[j].goal] = 0;
      queue.emplace(0, obs.drones[j].goal);
      while (!queue.empty()) {
        const auto [d, x] = queue.top();
        queue.pop();
        if (d != dist[x]) continue;
        for (const Neighbor& nb : g.Neighbors(x)) {
          if (parked[nb.node] || d + nb.steps >= dist[nb.node]) continue;
          dist[nb.node] = d + nb.steps;
          queue.emplace(d + nb.steps, nb.node);
        }
      }
      const NodeId u = obs.drones[j].pos.node;
      hop[j] = kNoNode;
      for (const Neighbor& nb : g.Neighbors(u)) {
        if (dist[u] < kUnreachable && dist[nb.node] < kUnreachable &&
            nb.steps + dist[nb.node] == dist[u]) {
          hop[j] = nb.node;
          break;
        }
      }
    }
  }

  // Nodes a yielding drone vacates for a particular drone this step (others keep out).
  std::vector<DroneId> reserved_for(num_nodes, kNoDrone);
  std::function<void(DroneId, bool)> decide = [&](DroneId i, bool may_redecide) {
    const DroneState& me = obs.drones[i];
    const NodeId u = me.pos.node;
    const NodeId goal = me.goal;
    const std::span<const int> dg = paths_->DistancesTo(goal);

    auto blocked = [&](NodeId v) {
      if (reserved_for[v] != kNoDrone && reserved_for[v] != i) return true;
      const DroneId occ = occupant[v];
      if (occ != kNoDrone && occ != i) {
        // Improved: following a drone that is leaving v (not toward u) is safe.
        const bool leaving = !paper && plan->decided[occ] && plan->target[occ] != kNoNode &&
                             plan->target[occ] != u && obs.drones[occ].Active();
        if (!leaving) return true;
      }
      for (DroneId j = 0; j < n; ++j) {
        if (j == i) continue;
        const DroneState& d = obs.drones[j];
        if (!d.Active()) continue;
        if (d.pos.OnEdge()) {
          if (d.pos.node == v && d.pos.next == u) return true;  // head-on on the nearest edge
          if (d.pos.next == v) {
            // Paper: a drone entering v this step. Improved: v is reserved for that drone.
            if (!paper || d.pos.progress + 1 >= d.pos.edge_steps) return true;
          }
          continue;
        }
        if (paper) {
          if (prio[j] < prio[i] && hop[j] == v) return true;  // predicted next hop
        } else if (plan->decided[j] && plan->target[j] == v) {
          return true;  // a higher-priority drone decided to fly toward v
        }
      }
      return false;
    };

    std::vector<double> vc(num_nodes, -1.0);
    const NodeId spec_hop = paths_->NextHop(u, goal);
    std::vector<NodeId> open;  // unblocked neighbours, by id
    for (const Neighbor& nb : g.Neighbors(u)) {
      const NodeId v = nb.node;
      if (dg[v] >= kUnreachable || blocked(v)) continue;
      open.push_back(v);
      if (v == spec_hop) {
        vc[v] = 0.0;
      } else {
        const int extra = nb.steps + dg[v] - dg[u];
        vc[v] = extra == 0 ? 0.0 : -static_cast<double>(extra) / beta_;
      }
    }
    bool wait_safe = true;
    if (!paper) {
      for (DroneId j = 0; j < n; ++j) {
        if (j != i && obs.drones[j].Active() && plan->decided[j] && plan->target[j] == u) {
          wait_safe = false;  // someone is flying into u: staying means a collision
        }
      }
    }
    // Yield (improved). Head-on: i wants j's node and j wants u. Both drones compute the same
    // verdict: the one that can get off the other's shortest paths sooner steps aside (ties:
    // the lower priority). Otherwise: a higher-priority drone waits because it wants u.
    DroneId yield_to = kNoDrone;
    std::vector<int> escape;
    if (!paper) {
      for (DroneId j : order) {
        if (j == i || hop[i] != obs.drones[j].pos.node || hop[j] != u) continue;
        std::vector<int> other;
        const int mine = EscapeCost(obs, i, j, &escape);
        const int theirs = EscapeCost(obs, j, i, &other);
        if (mine < theirs || (mine == theirs && prio[j] < prio[i])) yield_to = j;
        break;
      }
    }
    if (!paper && yield_to == kNoDrone) {
      for (DroneId j : order) {
        if (j == i || !plan->decided[j] || !(prio[j] < prio[i])) continue;
        if (plan->target[j] == kNoNode && hop[j] == u) {
          yield_to = j;
          EscapeCost(obs, i, j, &escape);
          break;
        }
      }
    }
    if (yield_to != kNoDrone && !open.empty()) wait_safe = false;
    vc[u] = wait_safe ? -1.0 / beta_ : -1.0;

    NodeId choice = u;
    if (paper) {
      double best = vc[u];
      for (NodeId v : open) {
        if (vc[v] > best || (vc[v] == best && v < choice)) {
          best = vc[v];
          choice = v;
        }
      }
    } else if (yield_to != kNoDrone && !open.empty()) {
      // Step aside along the quickest way off the yielded-to drone's shortest paths.
      auto key = [&](NodeId v) {
        const int e = escape[v] >= kUnreachable ? kUnreachable : g.Steps(u, v) + escape[v];
        return std::make_tuple(e, -vc[v], v);
      };
      choice = *std::min_element(open.begin(), open.end(),
                                 [&](NodeId a, NodeId b) { return key(a) < key(b); });
    } else {
      // The decision score is coll(V), except around parked drones (stay-at-goal).
      std::vector<double> score = vc;
      if (!around[i].empty()) {
        const std::vector<int>& da = around[i];
        for (NodeId v : open) {
          const int extra = da[u] >= kUnreachable || da[v] >= kUnreachable
                                ? kUnreachable
                                : g.Steps(u, v) + da[v] - da[u];
          score[v] = v == hop[i] ? 0.0 : extra >= kUnreachable ? -1.0 : -extra / beta_;
        }
      }
      double best = score[u];
      bool moving = false;
      for (NodeId v : open) {
        // Ties prefer moving over waiting (progress frees the node), then the lower id.
        if (score[v] > best || (score[v] == best && !moving)) {
          best = score[v];
          choice = v;
          moving = true;
        }
      }
    }
    plan->decided[i] = 1;
    plan->action[i] = choice;
    plan->target[i] = choice == u ? kNoNode : choice;
    if (i == want) plan->coll = std::move(vc);
    if (yield_to != kNoDrone && choice != u) {
      reserved_for[u] = yield_to;
      // The drone it makes way for already decided to wait: let it follow in this very step,
      // before anyone else can take the vacated node.
      if (may_redecide && plan->decided[yield_to] && plan->target[yield_to] == kNoNode &&
          obs.drones[yield_to].Active() && !obs.drones[yield_to].pos.OnEdge()) {
        decide(yield_to, false);
      }
    }
  };
  for (DroneId i : order) decide(i, true);
}

std::vector<double> SearchPolicy::Coll(const Observation& obs) const {
  const int num_nodes = paths_->graph().NumNodes();
  const DroneState& me = obs.me();
  std::vector<double> vc(num_nodes, -1.0);
  if (!me.Active()) return vc;
  if (me.pos.OnEdge()) {
    vc[me.pos.next] = 0.0;
    return vc;
  }
  Plan plan;
  Simulate(obs, obs.self, &plan);
  return plan.coll;
}

NodeId SearchPolicy::Act(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active()) return me.pos.node;
  if (me.pos.OnEdge()) return me.pos.next;
  if (config_.rule == SearchRule::kFleet) {
    const auto same = [](const DroneState& a, const DroneState& b) {
      return a.pos == b.pos && a.status == b.status && a.start == b.start && a.goal == b.goal;
    };
    if (obs.step != cached_step_ || cached_drones_.size() != obs.drones.size() ||
        !std::equal(obs.drones.begin(), obs.drones.end(), cached_drones_.begin(), same)) {
      if (repair_ && repair_->Observe(obs.step, obs.drones)) {
        const FleetStep::Pins pins{repair_->pinned(), repair_->blocked()};
        if (!fleet_->Decide(obs.drones, &cached_actions_, &pins)) repair_->Abort();
      } else {
        fleet_->Decide(obs.drones, &cached_actions_);
      }
      cached_drones_.assign(obs.drones.begin(), obs.drones.end());
      cached_step_ = obs.step;
    }
    return cached_actions_[obs.self];
  }
  Plan plan;
  Simulate(obs, obs.self, &plan);
  return plan.action[obs.self];
}

std::vector<NodeId> SearchPolicy::JointActions(const Observation& obs) const {
  if (config_.rule == SearchRule::kFleet) {
    FleetStep step(paths_, config_.vanish_at_goal);
    std::vector<NodeId> actions;
    step.Decide(obs.drones, &actions);
    return actions;
  }
  Plan plan;
  Simulate(obs, kNoDrone, &plan);
  return plan.action;
}

}  // namespace skylane
