// One way to build a world under any rule set by name, for every front end that takes one.
#pragma once

#include <memory>
#include <string>

#include "common/core/world.h"
#include "common/drp/drp_episode.h"

namespace skylane {

// A world under config.rules: skylane's rules, or DRP's with `drp` (its time limit is
// config.max_steps). Throws std::invalid_argument on a bad configuration.
World MakeWorld(std::shared_ptr<const Graph> graph, const WorldConfig& config,
                const DrpConfig& drp = {});

}  // namespace skylane
