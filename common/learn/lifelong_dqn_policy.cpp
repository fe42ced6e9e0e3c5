#include "common/learn/lifelong_dqn_policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/lifelong/lifelong_rules.h"

namespace skylane {

namespace {

// The lifelong rules of a world; throws std::logic_error when it is not in lifelong mode.
const LifelongRules& RulesOf(const World& world, const char* caller) {
  const LifelongRules* rules = LifelongOf(world);
  if (rules == nullptr) {
    throw std::logic_error(std::string("lifelong_dqn_policy: ") + caller +
                           ": the world is not in lifelong mode (no lifelong rules: "
                           "MakeLifelongWorld builds one)");
  }
  return *rules;
}

LifelongOrderView View(const LifelongRules& rules, DroneId i) {
  LifelongOrderView v;
  if (rules.phase(i) == OrderPhase::kToPickup) {
    v.after_target = rules.orders()[rules.order_of(i)].dropoff;
  }
  return v;
}

}  // namespace

LifelongDqnPolicy::LifelongDqnPolicy(std::shared_ptr<const ShortestPaths> paths, int hops,
                                     SearchConfig search, int shield_horizon,
                                     double deviation_margin)
    : paths_(paths),
      encoder_(paths, hops),
      shield_(
          paths,
          [&] {
            search.vanish_at_goal = false;
            return search;
          }(),
          shield_horizon > 0 ? shield_horizon : LifelongShield::DefaultHorizon(paths->graph())),
      deviation_margin_(deviation_margin) {
  if (!std::isfinite(deviation_margin) || deviation_margin < 0) {
    throw std::invalid_argument(
        "lifelong_dqn_policy: the deviation margin must be a finite "
        "number >= 0, got " +
        std::to_string(deviation_margin));
  }
}

LifelongDqnPolicy::LifelongDqnPolicy(std::shared_ptr<const ShortestPaths> paths,
                                     const LifelongDqnWeights& weights, SearchConfig search)
    : LifelongDqnPolicy(std::move(paths), weights.hops, search, weights.shield_lookahead,
                        weights.deviation_margin) {}

void LifelongDqnPolicy::Begin(int drones) {
  waited_.assign(drones, 0);
  last_node_.assign(drones, kNoNode);
  last_order_.assign(drones, -1);
}

void LifelongDqnPolicy::Observe(const World& world) {
  const int n = world.NumDrones();
  if (static_cast<int>(waited_.size()) != n) {
    throw std::logic_error("lifelong_dqn_policy: Begin(" + std::to_string(waited_.size()) +
                           ") for a world of " + std::to_string(n) + " drones");
  }
  const LifelongRules& rules = RulesOf(world, "Observe");
  shield_.RuleActions(world, &predicted_);
  first_.assign(n, kNoNode);
  obs0_ = skylane::Observe(world, 0);
  for (DroneId i = 0; i < n; ++i) {
    const DroneState& d = world.drones()[i];
    // Consecutive steps standing still with the same order (an input).
    const int ord = rules.order_of(i);
    if (ord != last_order_[i] || d.pos.OnEdge() || d.pos.node != last_node_[i])
      waited_[i] = 0;
    else if (ord >= 0)
      ++waited_[i];
    last_order_[i] = ord;
    last_node_[i] = d.pos.OnEdge() ? kNoNode : d.pos.node;
  }
}

bool LifelongDqnPolicy::Encode(const World& world, DroneId i) {
  const LifelongRules& rules = RulesOf(world, "Encode");
  const DroneState& d = world.drones()[i];
  if (d.pos.OnEdge() || !d.Active() || rules.order_of(i) < 0) return false;
  world.LegalActions(i, &legal_);
  if (legal_.size() < 2) return false;
  LifelongOrderView view = View(rules, i);
  view.waited = waited_[i];
  Observation obs = obs0_;
  obs.self = i;
  encoder_.Encode(obs, legal_, predicted_, view, &tau_, &slot_nodes_, &valid_);
  return true;
}

int LifelongDqnPolicy::SlotOf(NodeId node) const {
  for (int s = 0; s < static_cast<int>(slot_nodes_.size()); ++s) {
    if (slot_nodes_[s] == node) return s;
  }
  throw std::logic_error("lifelong_dqn_policy: the fleet rule's move " + std::to_string(node) +
                         " is not a legal action");
}

LifelongMove LifelongDqnPolicy::Shield(const World& world, DroneId i, int slot,
                                       const std::vector<MlpScalar>* q) {
  LifelongMove m;
  const int hinted = SlotOf(predicted_[i]);
  while (slot != hinted) {
    first_[i] = slot_nodes_[slot];
    if (shield_.Safe(world, first_, predicted_)) break;
    ++m.refused;
    first_[i] = kNoNode;
    std::erase(valid_, slot);
    slot = q == nullptr || valid_.empty() ? hinted : ArgmaxQ(*q, valid_);
  }
  if (slot < 0) {
    throw std::logic_error("lifelong_dqn_policy: no slot for drone " + std::to_string(i));
  }
  m.slot = slot;
  m.node = slot_nodes_[slot];
  m.deviates = slot != hinted;
  return m;
}

void LifelongDqnPolicy::ApplyDeviationMargin(DroneId i, std::vector<MlpScalar>* q) const {
  if (deviation_margin_ <= 0) return;
  const NodeId rule_move = predicted_[i];
  for (int s : valid_) {
    if (slot_nodes_[s] != rule_move) (*q)[s] -= static_cast<MlpScalar>(deviation_margin_);
  }
}

NodeId LifelongDqnPolicy::Greedy(const World& world, DroneId i, const Dqn& net,
                                 LifelongDqnCounts* counts) {
  if (!Encode(world, i)) return predicted_[i];
  ++counts->decisions;
  net.QValues(tau_, &q_);
  ApplyDeviationMargin(i, &q_);
  const LifelongMove m = Shield(world, i, ArgmaxQ(q_, valid_), &q_);
  counts->refused += m.refused;
  if (m.deviates) ++counts->deviations;
  return m.node;
}

void LifelongDqnPolicy::Decide(const World& world, const Dqn& net, std::span<const char> flies,
                               std::vector<NodeId>* actions, LifelongDqnCounts* counts) {
  Observe(world);
  *actions = predicted_;
  for (DroneId i = 0; i < world.NumDrones(); ++i) {
    if (i < static_cast<DroneId>(flies.size()) && flies[i]) {
      (*actions)[i] = Greedy(world, i, net, counts);
    }
  }
}

}  // namespace skylane
