#include "policy_registry.h"

#include <algorithm>
#include <stdexcept>

namespace skylane::eval {
namespace {

std::vector<PolicyEntry>& Registry() {
  static std::vector<PolicyEntry> entries;
  return entries;
}

}  // namespace

bool RegisterPolicy(PolicyEntry entry) {
  auto& r = Registry();
  if (FindPolicy(entry.name)) {
    throw std::logic_error("skylane-eval: policy '" + entry.name + "' registered twice");
  }
  r.push_back(std::move(entry));
  std::sort(r.begin(), r.end(),
            [](const PolicyEntry& a, const PolicyEntry& b) { return a.name < b.name; });
  return true;
}

const std::vector<PolicyEntry>& RegisteredPolicies() { return Registry(); }

const PolicyEntry* FindPolicy(const std::string& name) {
  for (const auto& e : Registry()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

}  // namespace skylane::eval
