#include "common/learn/lifelong_dqn_policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/learn/shield_simulation.h"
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

nlohmann::json MetadataObject(const std::string& metadata, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(metadata.empty() ? std::string("{}") : metadata);
  } catch (const std::exception& e) {
    throw std::runtime_error(what + ": metadata is not JSON: " + e.what());
  }
  if (!j.is_object()) throw std::runtime_error(what + ": metadata must be a JSON object");
  return j;
}

// A metadata value as found, for messages (cut at 40 characters).
std::string Shown(const nlohmann::json& v) { return v.dump().substr(0, 40); }

int IntegerField(const nlohmann::json& j, const char* key, int fallback, int lo, int hi,
                 const std::string& what) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if (!it->is_number_integer() || it->get<int64_t>() < lo || it->get<int64_t>() > hi) {
    throw std::runtime_error(what + ": metadata \"" + key + "\" must be an integer in [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                             Shown(*it));
  }
  return static_cast<int>(it->get<int64_t>());
}

// A finite number >= lo (`fallback` when absent).
double NumberField(const nlohmann::json& j, const char* key, double fallback, double lo,
                   const std::string& what) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() < lo) {
    throw std::runtime_error(what + ": metadata \"" + key + "\" must be a finite number" +
                             (std::isfinite(lo) ? " >= " + Shown(lo) : std::string()) + ", got " +
                             Shown(*it));
  }
  return it->get<double>();
}

}  // namespace

std::string WeightsEncoderName(const std::string& weight_bytes, const std::string& what) {
  std::string metadata;
  DeserializeNetwork(weight_bytes, &metadata, what);
  const nlohmann::json j = MetadataObject(metadata, what);
  const auto it = j.find("encoder");
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

LifelongDqnWeights LifelongWeightsFromBytes(const std::string& weight_bytes,
                                            std::shared_ptr<const ShortestPaths> paths,
                                            const std::string& what) {
  std::string metadata;
  LifelongDqnWeights w;
  w.net = DeserializeNetwork(weight_bytes, &metadata, what);
  const nlohmann::json j = MetadataObject(metadata, what);
  const auto enc = j.find("encoder");
  const std::string encoder = enc != j.end() && enc->is_string() ? enc->get<std::string>() : "";
  if (encoder != kLifelongEncoderName) {
    throw std::runtime_error(what + ": not a lifelong network: its encoder is '" +
                             encoder.substr(0, 40) + "', lifelong drones read '" +
                             kLifelongEncoderName + "' (skylane-learner --mode lifelong)");
  }
  const int nodes = paths->graph().NumNodes();
  if (!j.contains("num_nodes")) {
    throw std::runtime_error(what +
                             ": metadata has no \"num_nodes\" (the size of the map it "
                             "was trained on); this map has " +
                             std::to_string(nodes) + " nodes");
  }
  const int n = IntegerField(j, "num_nodes", -1, 0, kMaxNodes, what);
  if (n != nodes) {
    throw std::runtime_error(what + ": network was trained for a map of " + std::to_string(n) +
                             " nodes (metadata \"num_nodes\"), this map has " +
                             std::to_string(nodes));
  }
  w.hops = IntegerField(j, "hops", 2, 0, kMaxNodes, what);
  w.input_skip = NumberField(j, "input_skip", 0.0, -std::numeric_limits<double>::infinity(), what);
  w.skip_offset = IntegerField(j, "skip_offset", 0, 0, kMaxNodes * 4, what);
  w.shield_lookahead = IntegerField(j, "shield_lookahead", 0, 0, kMaxShieldLookahead, what);
  w.deviation_margin = NumberField(j, "deviation_margin", 0.0, 0.0, what);
  const auto rule = j.find("search_rule");
  if (rule == j.end()) {
    w.search_rule = ParseSearchRule(kDefaultSearchRuleName);
  } else {
    try {
      if (!rule->is_string()) throw std::invalid_argument("not a string");
      w.search_rule = ParseSearchRule(rule->get<std::string>());
    } catch (const std::invalid_argument&) {
      throw std::runtime_error(what +
                               ": metadata \"search_rule\" must be paper, improved or fleet, "
                               "got " +
                               Shown(*rule));
    }
  }
  const LifelongEncoder shape = [&] {
    try {
      return LifelongEncoder(paths, w.hops);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(what + ": metadata \"hops\" " + std::to_string(w.hops) + ": " +
                               e.what());
    }
  }();
  if (w.net.input_size() != shape.size() || w.net.output_size() != shape.slots()) {
    throw std::runtime_error(what + ": network has " + std::to_string(w.net.input_size()) +
                             " inputs and " + std::to_string(w.net.output_size()) +
                             " outputs; the lifelong encoder on this map (hops " +
                             std::to_string(w.hops) + ") has " + std::to_string(shape.size()) +
                             " and " + std::to_string(shape.slots()));
  }
  return w;
}

Dqn LifelongActingDqn(const LifelongDqnWeights& weights, const LifelongEncoder& encoder) {
  DqnConfig dc;
  dc.hidden = {1};  // replaced by the weights' own layers
  dc.batch_size = 1;
  dc.replay_capacity = 1;
  dc.demo_capacity = 1;
  dc.input_skip = weights.input_skip;
  dc.skip_offset = weights.skip_offset;
  dc.action_mask = true;
  Dqn dqn(encoder.size(), encoder.slots(), dc);
  dqn.mutable_net() = weights.net;
  return dqn;
}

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
