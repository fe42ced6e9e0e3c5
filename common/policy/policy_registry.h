// Turns a relayed policy update (format tag + opaque bytes) into a Policy a drone can fly with.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/paths/shortest_paths.h"
#include "common/policy/policy.h"

namespace skylane {

// What a factory may use to build a policy for the room a drone flies in.
struct PolicyContext {
  std::shared_ptr<const ShortestPaths> paths;  // of the room's map
  bool vanish_at_goal = true;
  int num_drones = 0;
};

// Builds a policy from the bytes of a PolicyUpdate; throws std::invalid_argument (with a message
// naming what is wrong) when the bytes are not acceptable.
using PolicyFactory =
    std::function<std::unique_ptr<Policy>(const std::string& bytes, const PolicyContext& context)>;

constexpr const char* kSearchPolicyFormat = "skylane.search.v1";  // bytes: the rule; "" = fleet

class PolicyRegistry {
 public:
  void Register(const std::string& format, PolicyFactory factory);
  bool Has(const std::string& format) const { return factories_.count(format) > 0; }
  // Throws std::invalid_argument for an unknown format or rejected bytes.
  std::unique_ptr<Policy> Make(const std::string& format, const std::string& bytes,
                               const PolicyContext& context) const;
  std::vector<std::string> formats() const;

 private:
  std::map<std::string, PolicyFactory> factories_;
};

// The search module, the policy every drone starts with.
std::unique_ptr<Policy> MakeSearchPolicy(const PolicyContext& context,
                                         const std::string& rule = "improved");

// Registers kSearchPolicyFormat (bytes: the rule name). The learned formats register themselves
// from the learn library (RegisterBuiltinPolicies in common/learn/dqn_format.h).
void RegisterSearchPolicies(PolicyRegistry& registry);

}  // namespace skylane
