#include "common/policy/policy_registry.h"

#include <stdexcept>

#include "common/policy/search_policy.h"

namespace skylane {

void PolicyRegistry::Register(const std::string& format, PolicyFactory factory) {
  factories_[format] = std::move(factory);
}

std::unique_ptr<Policy> PolicyRegistry::Make(const std::string& format, const std::string& bytes,
                                             const PolicyContext& context) const {
  const auto it = factories_.find(format);
  if (it == factories_.end()) {
    std::string known;
    for (const auto& [name, f] : factories_) known += (known.empty() ? "" : ", ") + name;
    throw std::invalid_argument("unknown policy format '" + format + "' (known: " + known + ")");
  }
  auto policy = it->second(bytes, context);
  if (!policy) throw std::invalid_argument("policy format '" + format + "' built no policy");
  return policy;
}

std::vector<std::string> PolicyRegistry::formats() const {
  std::vector<std::string> out;
  for (const auto& [name, f] : factories_) out.push_back(name);
  return out;
}

std::unique_ptr<Policy> MakeSearchPolicy(const PolicyContext& context, const std::string& rule) {
  SearchConfig config;
  config.vanish_at_goal = context.vanish_at_goal;
  config.rule = ParseSearchRule(rule);
  return std::make_unique<SearchPolicy>(context.paths, config);
}

void RegisterSearchPolicies(PolicyRegistry& registry) {
  registry.Register(kSearchPolicyFormat, [](const std::string& bytes, const PolicyContext& ctx) {
    return MakeSearchPolicy(ctx, bytes.empty() ? kDefaultSearchRuleName : bytes);
  });
}

}  // namespace skylane
