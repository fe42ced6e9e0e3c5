#include "common/train/drp_dqn_policy.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/learn/dqn.h"
#include "common/learn/dqn_metadata.h"

namespace skylane {

namespace {

// A metadata field of its type, or the fallback when missing; errors name `what` and the key.
template <typename T>
T Field(const nlohmann::json& j, const char* key, T fallback, const std::string& what) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw std::runtime_error(what + ": metadata \"" + key + "\" has the wrong type");
  }
}

}  // namespace

std::shared_ptr<const DrpEncoder> DrpEncoderFromMetadata(const std::string& metadata_json,
                                                         std::shared_ptr<const ShortestPaths> paths,
                                                         const World* world,
                                                         const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(metadata_json);
  } catch (const std::exception& e) {
    throw std::runtime_error(what + ": metadata is not JSON: " + e.what());
  }
  if (!j.is_object()) throw std::runtime_error(what + ": metadata must be a JSON object");
  const std::string encoder = Field<std::string>(j, "encoder", "", what);
  const std::string rules = Field<std::string>(j, "rules", "", what);
  if (encoder == "tau-v1") {
    throw std::runtime_error(what + ": trained under skylane rules (encoder '" +
                             encoder.substr(0, 40) + "'): a DRP team needs weights trained with " +
                             "skylane-learner --rules drp (encoder drp-tau-v1)");
  }
  if (encoder != "drp-tau-v1" || rules != "drp") {
    throw std::runtime_error(what + ": unknown encoder '" + encoder.substr(0, 40) + "' / rules '" +
                             rules.substr(0, 40) + "' (expected drp-tau-v1 / drp)");
  }
  const int n = Field<int>(j, "num_nodes", -1, what);
  if (n != paths->graph().NumNodes()) {
    throw std::runtime_error(what + ": network was trained for a map of " + std::to_string(n) +
                             " nodes, this map has " + std::to_string(paths->graph().NumNodes()));
  }
  SearchConfig sc;
  sc.vanish_at_goal = Field<bool>(j, "vanish_at_goal", false, what);
  sc.beta = Field<double>(j, "beta", 0.0, what);
  const int blocks = Field<int>(j, "drone_blocks", 0, what);
  if (blocks < 0 || blocks > kMaxDroneBlocks) {
    throw std::runtime_error(what + ": metadata \"drone_blocks\" " + std::to_string(blocks) +
                             " outside 0.." + std::to_string(kMaxDroneBlocks));
  }
  try {
    sc.rule = ParseSearchRule(Field<std::string>(j, "search_rule", "improved", what));
    return std::make_shared<DrpEncoder>(std::make_shared<SearchPolicy>(paths, sc),
                                        ParseActionMask(Field<std::string>(j, "mask", "", what)),
                                        Field<bool>(j, "search_hint", false, what), blocks, world);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(what + ": " + e.what());
  }
}

std::unique_ptr<DqnPolicy> MakeDrpDqnPolicy(const std::string& weight_bytes,
                                            std::shared_ptr<const ShortestPaths> paths,
                                            const World* world, const std::string& what) {
  std::string meta;
  Mlp net = DeserializeNetwork(weight_bytes, &meta, what);
  auto encoder = DrpEncoderFromMetadata(meta, std::move(paths), world, what);
  const DqnSettings s = DqnSettingsFromMetadata(meta, what);
  if (s.shield || s.shield_lookahead > 0 || s.plan.depth > 0) {
    throw std::runtime_error(what +
                             ": a shield or decision-time rollout does not apply under DRP rules "
                             "(both restart a world from DroneState)");
  }
  if (net.input_size() != encoder->size() || net.output_size() != encoder->num_nodes()) {
    throw std::runtime_error(what + ": network shape " + std::to_string(net.input_size()) + "->" +
                             std::to_string(net.output_size()) + " does not fit the encoder (" +
                             std::to_string(encoder->size()) + "->" +
                             std::to_string(encoder->num_nodes()) + ")");
  }
  return std::make_unique<DqnPolicy>(std::move(net), std::move(encoder), s.input_skip,
                                     s.skip_offset);
}

}  // namespace skylane
