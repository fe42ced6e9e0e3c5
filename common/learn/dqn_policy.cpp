#include "common/learn/dqn_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/core/file_read.h"

namespace skylane {

std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield, int shield_lookahead, const PlanConfig& plan) {
  nlohmann::json j = nlohmann::json::parse(encoder.MetadataJson());
  j["input_skip"] = input_skip;
  j["skip_offset"] = skip_offset;
  if (shield) j["shield"] = true;
  if (shield_lookahead > 0) j["shield_lookahead"] = shield_lookahead;
  if (plan.depth > 0) {
    j["plan_depth"] = plan.depth;
    j["plan_others"] = ToString(plan.others);
    j["plan_collision_penalty"] = plan.collision_penalty;
    if (plan.search_base) j["plan_search_base"] = true;
  }
  return j.dump();
}

namespace {

// The metadata of untrusted weights: each field must have its type (integers in range, finite
// numbers), checked before any conversion; errors name the file and the field.
class Metadata {
 public:
  Metadata(const std::string& text, std::string what) : what_(std::move(what)) {
    try {
      j_ = nlohmann::json::parse(text);
    } catch (const std::exception& e) {
      throw std::runtime_error(what_ + ": metadata is not JSON: " + e.what());
    }
    if (!j_.is_object()) throw std::runtime_error(what_ + ": metadata must be a JSON object");
  }
  std::string String(const char* key, const std::string& fallback) const {
    const auto* v = Find(key);
    if (!v) return fallback;
    if (!v->is_string()) Fail(key, "must be a string");
    return v->get<std::string>();
  }
  bool Bool(const char* key, bool fallback) const {
    const auto* v = Find(key);
    if (!v) return fallback;
    if (!v->is_boolean()) Fail(key, "must be true or false");
    return v->get<bool>();
  }
  double Number(const char* key, double fallback) const {
    const auto* v = Find(key);
    if (!v) return fallback;
    if (!v->is_number() || !std::isfinite(v->get<double>())) Fail(key, "must be a finite number");
    return v->get<double>();
  }
  int Integer(const char* key, int fallback, int lo, int hi) const {
    const auto* v = Find(key);
    if (!v) return fallback;
    int64_t x = 0;
    bool ok = false;
    if (v->is_number_unsigned()) {
      ok = v->get<uint64_t>() <= static_cast<uint64_t>(hi);
      if (ok) x = static_cast<int64_t>(v->get<uint64_t>());
    } else if (v->is_number_integer()) {
      x = v->get<int64_t>();
      ok = true;
    }
    if (!ok || x < lo || x > hi) {
      Fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return static_cast<int>(x);
  }

 private:
  const nlohmann::json* Find(const char* key) const {
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  [[noreturn]] void Fail(const char* key, const std::string& problem) const {
    throw std::runtime_error(what_ + ": metadata \"" + key + "\" " + problem);
  }
  nlohmann::json j_;
  std::string what_;
};

}  // namespace

std::shared_ptr<const Encoder> EncoderFromMetadata(const std::string& metadata_json,
                                                   std::shared_ptr<const ShortestPaths> paths,
                                                   const std::string& what) {
  const Metadata meta(metadata_json, what);
  const std::string encoder = meta.String("encoder", "");
  if (encoder != "tau-v1") {
    throw std::runtime_error(what + ": unknown encoder '" + encoder.substr(0, 40) + "'");
  }
  const int n = meta.Integer("num_nodes", -1, 0, kMaxNodes);
  if (n != paths->graph().NumNodes()) {
    throw std::runtime_error(what + ": network was trained for a map of " + std::to_string(n) +
                             " nodes, this map has " + std::to_string(paths->graph().NumNodes()));
  }
  SearchConfig sc;
  sc.rule = ParseSearchRule(meta.String("search_rule", "improved"));
  sc.vanish_at_goal = meta.Bool("vanish_at_goal", true);
  sc.beta = meta.Number("beta", 0.0);
  auto search = std::make_shared<SearchPolicy>(paths, sc);
  return std::make_shared<Encoder>(search, ParseActionMask(meta.String("mask", "neighbors")),
                                   meta.Bool("search_hint", false),
                                   meta.Integer("drone_blocks", 0, 0, kMaxDroneBlocks));
}

DqnPolicy::DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
                     const std::string& what) {
  std::string meta;
  net_ = DeserializeNetwork(weight_bytes, &meta, what);
  encoder_ = EncoderFromMetadata(meta, std::move(paths), what);
  const Metadata m(meta, what);
  input_skip_ = m.Number("input_skip", 0.0);
  skip_offset_ = m.Integer("skip_offset", 0, 0, kMaxNodes * 4);
  shield_ = m.Bool("shield", false);
  shield_lookahead_ = m.Integer("shield_lookahead", 0, 0, kMaxShieldLookahead);
  PlanConfig plan;
  plan.depth = m.Integer("plan_depth", 0, 0, kMaxPlanDepth);
  plan.collision_penalty = m.Number("plan_collision_penalty", plan.collision_penalty);
  plan.search_base = m.Bool("plan_search_base", false);
  try {
    plan.others = ParsePlanOthers(m.String("plan_others", "search"));
  } catch (const std::invalid_argument&) {
    throw std::runtime_error(what + ": metadata \"plan_others\" must be search or network");
  }
  if (plan.collision_penalty < 0.0) {
    throw std::runtime_error(what + ": metadata \"plan_collision_penalty\" must be >= 0");
  }
  if (net_.input_size() != encoder_->size() || net_.output_size() != encoder_->num_nodes()) {
    throw std::runtime_error(what + ": network shape " + std::to_string(net_.input_size()) + "->" +
                             std::to_string(net_.output_size()) + " does not fit the encoder (" +
                             std::to_string(encoder_->size()) + "->" +
                             std::to_string(encoder_->num_nodes()) + ")");
  }
  set_plan(plan);
}

DqnPolicy::DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip,
                     int skip_offset, bool shield, int shield_lookahead, PlanConfig plan)
    : net_(std::move(net)),
      shield_(shield),
      shield_lookahead_(shield_lookahead),
      encoder_(std::move(encoder)),
      input_skip_(input_skip),
      skip_offset_(skip_offset) {
  set_plan(plan);
}

void DqnPolicy::set_plan_others_model(Policy* model) {
  plan_others_model_ = model;
  if (lookahead_) lookahead_->set_others_model(model);
}

void DqnPolicy::set_plan(const PlanConfig& plan) {
  plan_ = plan;
  lookahead_.reset();
  if (plan_.depth <= 0) return;
  lookahead_ = std::make_unique<DecisionLookahead>(
      encoder_->search(), plan_, [this](const Observation& obs) { return BaseAction(obs); },
      [this](const Observation& obs, std::vector<NodeId>* out) {
        out->clear();
        QValues(obs, &q_, &valid_);
        const std::vector<int> valid = valid_;  // the shield below overwrites valid_
        for (int a : valid) {
          const NodeId c = Guarded(obs, a);
          if (std::find(out->begin(), out->end(), c) == out->end()) out->push_back(c);
        }
      });
  lookahead_->set_others_model(plan_others_model_);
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

NodeId DqnPolicy::Greedy(const Observation& obs) {
  QValues(obs, &q_, &valid_);
  return ArgmaxQ(q_, valid_);
}

NodeId DqnPolicy::Act(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active()) return me.pos.node;
  if (me.pos.OnEdge()) return me.pos.next;
  // The planner chooses among actions its shield already let through (DecisionLookahead's
  // candidates), so what it simulated is what the drone does.
  if (lookahead_) {
    // The shield's counters count real decisions only, not the simulated ones.
    const int64_t deviations = deviations_, vetoed = vetoed_;
    const NodeId a = lookahead_->Plan(obs);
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
  return Guarded(obs, Greedy(obs));
}

NodeId DqnPolicy::Guarded(const Observation& obs, NodeId proposal) {
  if (!shield_ && shield_lookahead_ <= 0) return proposal;
  return Shielded(obs, proposal);
}

namespace {
// The lookahead world's step limit: the largest a World takes (its episodes never end by it; an
// observation past it is not looked ahead from).
constexpr int kMaxLookaheadWorldSteps = 10000000;
}  // namespace

bool DqnPolicy::LookaheadSafe(const Observation& obs, const std::vector<NodeId>& first) {
  const SearchPolicy& search = encoder_->search();
  if (!lookahead_world_) {
    WorldConfig wc;
    wc.vanish_at_goal = search.config().vanish_at_goal;
    wc.max_steps = kMaxLookaheadWorldSteps;
    lookahead_world_ = std::make_unique<World>(search.paths().graph_ptr(), wc);
    lookahead_search_ = std::make_unique<SearchPolicy>(search);
  }
  World& w = *lookahead_world_;
  if (obs.step >= kMaxLookaheadWorldSteps - shield_lookahead_) return false;
  w.Reset(std::vector<DroneState>(obs.drones.begin(), obs.drones.end()), obs.step);
  std::vector<NodeId> joint(obs.drones.size());
  for (int t = 0; t < shield_lookahead_ && !w.done(); ++t) {
    for (int i = 0; i < w.NumDrones(); ++i) {
      joint[i] = t == 0 && first[i] != kNoNode ? first[i] : lookahead_search_->Act(Observe(w, i));
    }
    if (w.Step(joint).collisions > 0) return false;
  }
  return true;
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
      const NodeId g = Greedy(Observation{j, obs.step, obs.drones});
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
                             Greedy(Observation{j, obs.step, obs.drones}) == v));
    if (blocked) {
      ++vetoed_;
      return hint;
    }
  }
  return greedy;
}

std::string ReadWeightsFile(const std::string& path, uint64_t max_bytes) {
  return ReadRegularFile(path, max_bytes, "weights file");
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throw std::runtime_error(path + ": cannot rename " + tmp + " into place");
  }
}

void RegisterBuiltinPolicies(PolicyRegistry& registry) {
  RegisterSearchPolicies(registry);
  // The learner's frozen greedy Q-network: bytes = SerializeNetwork(...).
  registry.Register(kDqnWeightsFormat, [](const std::string& bytes, const PolicyContext& ctx) {
    return std::make_unique<DqnPolicy>(bytes, ctx.paths, "policy update");
  });
}

}  // namespace skylane
