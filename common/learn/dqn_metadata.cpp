#include "common/learn/dqn_metadata.h"

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "common/learn/shield_simulation.h"
#include "common/policy/search_policy.h"

namespace skylane {

namespace {

// What rebuilds the same τ: the encoder's settings and its search module's (EncoderFromMetadata
// reads them back).
nlohmann::json EncoderMetadata(const Encoder& encoder) {
  const EncoderLayout& layout = encoder.layout();
  const SearchConfig& search = encoder.search().config();
  nlohmann::json j;
  j["encoder"] = encoder.name();
  if (encoder.rules() != RuleSetKind::kSkylane) j["rules"] = ToString(encoder.rules());
  j["num_nodes"] = layout.num_nodes;
  j["input_size"] = layout.size();
  j["mask"] = ToString(encoder.mask());
  j["search_hint"] = layout.search_hint;
  if (layout.drone_blocks > 0) j["drone_blocks"] = layout.drone_blocks;
  j["search_rule"] = ToString(search.rule);
  j["vanish_at_goal"] = search.vanish_at_goal;
  j["beta"] = search.beta;
  return j;
}

}  // namespace

std::string PolicyMetadataJson(const Encoder& encoder, double input_skip, int skip_offset,
                               bool shield, int shield_lookahead, const PlanConfig& plan) {
  nlohmann::json j = EncoderMetadata(encoder);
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
  if (encoder == "drp-tau-v1") {
    throw std::runtime_error(what + ": trained under DRP rules (encoder drp-tau-v1, " +
                             "skylane-learner --rules drp): it flies only in a DRP world " +
                             "(skylane-drp score --policy dqn --weights FILE)");
  }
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

DqnSettings DqnSettingsFromMetadata(const std::string& metadata_json, const std::string& what) {
  const Metadata m(metadata_json, what);
  DqnSettings s;
  s.input_skip = m.Number("input_skip", 0.0);
  s.skip_offset = m.Integer("skip_offset", 0, 0, kMaxNodes * 4);
  s.shield = m.Bool("shield", false);
  s.shield_lookahead = m.Integer("shield_lookahead", 0, 0, kMaxShieldLookahead);
  PlanConfig& plan = s.plan;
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
  return s;
}

}  // namespace skylane
