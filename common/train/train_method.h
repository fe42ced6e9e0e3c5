// The training methods: MARL-SA and the baselines it is measured against.
#pragma once

#include <cstdint>
#include <string>

namespace skylane {

enum class TrainMethod : uint8_t {
  kMarlSa,       // one learner; the others: search in round 1, then the learner's frozen copy
  kIndependent,  // every drone its own DQN, all learning from zero at once
  kShared,       // one DQN used and trained by every drone at once
  kSearch,       // the search module only (no learning; the same episodes for the curves)
};
TrainMethod ParseTrainMethod(const std::string& text);  // marl-sa|independent|shared|search
const char* ToString(TrainMethod m);
}  // namespace skylane
