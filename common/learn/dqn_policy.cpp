#include "common/learn/dqn_policy.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace skylane {

std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield) {
  nlohmann::json j = nlohmann::json::parse(encoder.MetadataJson());
  j["input_skip"] = input_skip;
  j["skip_offset"] = skip_offset;
  if (shield) j["shield"] = true;
  return j.dump();
}

std::shared_ptr<const Encoder> EncoderFromMetadata(const std::string& metadata_json,
                                                   std::shared_ptr<const ShortestPaths> paths,
                                                   const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(metadata_json);
  } catch (const std::exception& e) {
    throw std::runtime_error(what + ": metadata is not JSON: " + e.what());
  }
  if (j.value("encoder", "") != "tau-v1") {
    throw std::runtime_error(what + ": unknown encoder '" + j.value("encoder", "") + "'");
  }
  const int n = j.value("num_nodes", -1);
  if (n != paths->graph().NumNodes()) {
    throw std::runtime_error(what + ": network was trained for a map of " + std::to_string(n) +
                             " nodes, this map has " + std::to_string(paths->graph().NumNodes()));
  }
  SearchConfig sc;
  sc.rule = ParseSearchRule(j.value("search_rule", "improved"));
  sc.vanish_at_goal = j.value("vanish_at_goal", true);
  sc.beta = j.value("beta", 0.0);
  auto search = std::make_shared<SearchPolicy>(paths, sc);
  return std::make_shared<Encoder>(search, ParseActionMask(j.value("mask", "neighbors")),
                                   j.value("search_hint", false));
}

DqnPolicy::DqnPolicy(const std::string& weight_bytes, std::shared_ptr<const ShortestPaths> paths,
                     const std::string& what) {
  std::string meta;
  net_ = DeserializeNetwork(weight_bytes, &meta, what);
  encoder_ = EncoderFromMetadata(meta, std::move(paths), what);
  input_skip_ = nlohmann::json::parse(meta).value("input_skip", 0.0);
  skip_offset_ = nlohmann::json::parse(meta).value("skip_offset", 0);
  shield_ = nlohmann::json::parse(meta).value("shield", false);
  if (net_.input_size() != encoder_->size() || net_.output_size() != encoder_->num_nodes()) {
    throw std::runtime_error(what + ": network shape " + std::to_string(net_.input_size()) + "->" +
                             std::to_string(net_.output_size()) + " does not fit the encoder (" +
                             std::to_string(encoder_->size()) + "->" +
                             std::to_string(encoder_->num_nodes()) + ")");
  }
}

DqnPolicy::DqnPolicy(Mlp net, std::shared_ptr<const Encoder> encoder, double input_skip,
                     int skip_offset, bool shield)
    : net_(std::move(net)),
      shield_(shield),
      encoder_(std::move(encoder)),
      input_skip_(input_skip),
      skip_offset_(skip_offset) {}

NodeId DqnPolicy::Greedy(const Observation& obs) {
  encoder_->Encode(obs, &tau_, &valid_);
  batch_.Clear(net_.input_size());
  AppendRow(tau_, &batch_);
  const MlpMatrix q = net_.Forward(batch_);
  q_.assign(q.data(), q.data() + q.size());
  AddSkip(tau_, input_skip_, skip_offset_, &q_);
  return ArgmaxQ(q_, valid_);
}

NodeId DqnPolicy::Act(const Observation& obs) {
  const DroneState& me = obs.me();
  if (!me.Active()) return me.pos.node;
  if (me.pos.OnEdge()) return me.pos.next;
  const NodeId greedy = Greedy(obs);
  return shield_ ? Shielded(obs, greedy) : greedy;
}

NodeId DqnPolicy::Shielded(const Observation& obs, NodeId greedy) {
  const std::vector<NodeId> search = encoder_->search().JointActions(obs);
  const NodeId hint = search[obs.self];
  if (greedy == hint || hint == kNoNode) return greedy;
  const NodeId v = greedy;  // the node the deviation leads to (here = wait)
  for (DroneId j = 0; j < static_cast<DroneId>(obs.drones.size()); ++j) {
    if (j == obs.self) continue;
    const DroneState& d = obs.drones[j];
    if (!d.Active()) continue;
    if (d.pos.node == v || (d.pos.OnEdge() && d.pos.next == v)) return hint;
    if (d.pos.OnEdge()) continue;  // it flies on; its edge does not touch v
    if (search[j] == v) return hint;
    // Where the same network sends it (every drone of the team flies this network).
    if (Greedy(Observation{j, obs.step, obs.drones}) == v) return hint;
  }
  return greedy;
}

std::string ReadWeightsFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open weights file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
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
