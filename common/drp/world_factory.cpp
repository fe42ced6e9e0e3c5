#include "common/drp/world_factory.h"

#include <stdexcept>

#include "common/drp/drp_rules.h"

namespace skylane {

World MakeWorld(std::shared_ptr<const Graph> graph, const WorldConfig& config,
                const DrpConfig& drp) {
  if (config.rules == RuleSetKind::kDrp) {
    if (!graph) throw std::invalid_argument("World needs a graph");
    auto rules = std::make_unique<DrpRules>(graph, config, drp);
    return World(std::move(graph), config, std::move(rules));
  }
  return World(std::move(graph), config);
}

}  // namespace skylane
