#include "common/learn/dqn_policy.h"

#include <algorithm>
#include <stdexcept>

#include "common/learn/dqn.h"
#include "common/learn/dqn_metadata.h"

namespace skylane {

class DqnPolicy::Greedy final : public Policy {
 public:
  explicit Greedy(DqnPolicy& dqn) : dqn_(dqn) {}
  NodeId Act(const Observation& obs) override { return dqn_.BaseAction(obs); }
  std::string name() const override { return dqn_.name(); }

 private:
  DqnPolicy& dqn_;
};

DqnPolicy::DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
                     const std::string& what)
    : greedy_(std::make_unique<Greedy>(*this)) {
  std::string meta;
  net_ = DeserializeNetwork(weight_bytes, &meta, what);
  encoder_ = EncoderFromMetadata(meta, std::move(paths), what);
  const DqnSettings s = DqnSettingsFromMetadata(meta, what);
  input_skip_ = s.input_skip;
  skip_offset_ = s.skip_offset;
  shield_ = s.shield;
  shield_lookahead_ = s.shield_lookahead;
  if (net_.input_size() != encoder_->size() || net_.output_size() != encoder_->num_nodes()) {
    throw std::runtime_error(what + ": network shape " + std::to_string(net_.input_size()) + "->" +
                             std::to_string(net_.output_size()) + " does not fit the encoder (" +
                             std::to_string(encoder_->size()) + "->" +
                             std::to_string(encoder_->num_nodes()) + ")");
  }
  set_plan(s.plan);
}

DqnPolicy::DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip,
                     int skip_offset, bool shield, int shield_lookahead, PlanConfig plan)
    : net_(std::move(net)),
      greedy_(std::make_unique<Greedy>(*this)),
      shield_(shield),
      shield_lookahead_(shield_lookahead),
      encoder_(std::move(encoder)),
      input_skip_(input_skip),
      skip_offset_(skip_offset) {
  set_plan(plan);
}

DqnPolicy::~DqnPolicy() = default;

void DqnPolicy::set_plan_others_model(Policy* model) {
  plan_others_model_ = model;
  if (rollout_) rollout_->set_others_model(model);
}

void DqnPolicy::set_plan(const PlanConfig& plan) {
  plan_ = plan;
  rollout_.reset();
  if (plan_.depth <= 0) return;
  rollout_ = std::make_unique<RolloutPolicy>(
      *greedy_, encoder_->search(), plan_,
      [this](const Observation& obs, std::vector<NodeId>* out) { Candidates(obs, out); });
  rollout_->set_others_model(plan_others_model_);
}

void DqnPolicy::Candidates(const Observation& obs, std::vector<NodeId>* out) {
  out->clear();
  QValues(obs, &q_, &valid_);
  const std::vector<int> valid = valid_;  // the shield below overwrites valid_
  for (int a : valid) {
    const NodeId c = Guarded(obs, a);
    if (std::find(out->begin(), out->end(), c) == out->end()) out->push_back(c);
  }
}

void DqnPolicy::QValues(const Observation& obs, std::vector<MlpScalar>* q,
                        std::vector<int>* valid) {
  encoder_->Encode(obs, &tau_, valid);
  batch_.Clear(net_.input_size());
  AppendRow(tau_, &batch_);
  const MlpMatrix out = net_.Forward(batch_);
  q->assign(out.data(), out.data() + out.size());
  AddSkip(tau_, input_skip_, skip_offset_, q);
}

NodeId DqnPolicy::GreedyAction(const Observation& obs) {
  QValues(obs, &q_, &valid_);
  return ArgmaxQ(q_, valid_);
}

NodeId DqnPolicy::Act(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active()) return me.pos.node;
  if (me.pos.OnEdge()) return me.pos.next;
  // The rollout chooses among actions the shield already let through (the candidates), so what
  // it simulated is what the drone does.
  if (rollout_) {
    // The shield's counters count real decisions only, not the simulated ones.
    const int64_t deviations = deviations_, vetoed = vetoed_;
    const NodeId a = rollout_->Act(obs);
    deviations_ = deviations, vetoed_ = vetoed;
    if (a != encoder_->search().JointActions(obs)[obs.self]) ++deviations_;
    return a;
  }
  return BaseAction(obs);
}

NodeId DqnPolicy::BaseAction(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active()) return me.pos.node;
  if (me.pos.OnEdge()) return me.pos.next;
  return Guarded(obs, GreedyAction(obs));
}

NodeId DqnPolicy::Guarded(const Observation& obs, NodeId proposal) {
  if (!shield_ && shield_lookahead_ <= 0) return proposal;
  return Shielded(obs, proposal);
}

bool DqnPolicy::LookaheadSafe(const Observation& obs, const std::vector<NodeId>& first) {
  if (!shield_simulation_) {
    shield_simulation_ = std::make_unique<ShieldSimulation>(encoder_->search(), shield_lookahead_);
  }
  return shield_simulation_->Safe(obs, first);
}

NodeId DqnPolicy::Shielded(const Observation& obs, NodeId greedy) {
  const std::vector<NodeId> search = encoder_->search().JointActions(obs);
  const NodeId hint = search[obs.self];
  if (greedy == hint || hint == kNoNode) return greedy;
  ++deviations_;
  if (shield_lookahead_ > 0) {
    // The drones before this one (lower ids) decide first by this same rule: were they copies of
    // this network, this is their decision (every copy computes it the same way); the later
    // ones are taken to fly the search module. So each deviation is checked against the final
    // choices of the drones before it, and the last deviating drone checks the exact joint step.
    std::vector<NodeId> first(obs.drones.size(), kNoNode);
    for (DroneId j = 0; j < obs.self; ++j) {
      const DroneState& d = obs.drones[j];
      if (!d.Active() || d.pos.OnEdge() || search[j] == kNoNode) continue;
      const NodeId g = GreedyAction(Observation{j, obs.step, obs.drones});
      if (g == search[j]) continue;
      first[j] = g;
      if (!LookaheadSafe(obs, first)) first[j] = search[j];
    }
    first[obs.self] = greedy;
    if (LookaheadSafe(obs, first)) return greedy;
    ++vetoed_;
    return hint;
  }
  const NodeId v = greedy;  // the node the deviation leads to (here = wait)
  for (DroneId j = 0; j < static_cast<DroneId>(obs.drones.size()); ++j) {
    if (j == obs.self) continue;
    const DroneState& d = obs.drones[j];
    if (!d.Active()) continue;
    const bool blocked =
        d.pos.node == v || (d.pos.OnEdge() && d.pos.next == v) ||
        (!d.pos.OnEdge() && (search[j] == v ||
                             // Where the same network sends it (every drone of the team flies it).
                             GreedyAction(Observation{j, obs.step, obs.drones}) == v));
    if (blocked) {
      ++vetoed_;
      return hint;
    }
  }
  return greedy;
}

}  // namespace skylane
