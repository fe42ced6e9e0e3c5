// What labels the learner's own decisions for the large-margin loss (TrainerConfig::distil).
#pragma once

#include <string>

namespace skylane {

// Nothing, or the decision-time rollout over the learner's current network (distillation).
enum class DistilSource { kNone, kRollout };
const char* ToString(DistilSource s);  // "none" | "rollout"
// "none" | "rollout"; throws std::invalid_argument naming the value otherwise.
DistilSource ParseDistilSource(const std::string& text);

}  // namespace skylane
