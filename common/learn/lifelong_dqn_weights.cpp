#include "common/learn/lifelong_dqn_weights.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "common/learn/shield_simulation.h"

namespace skylane {

namespace {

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

}  // namespace skylane
