#include "common/train/distil_source.h"

#include <stdexcept>

namespace skylane {

const char* ToString(DistilSource s) { return s == DistilSource::kRollout ? "rollout" : "none"; }

DistilSource ParseDistilSource(const std::string& text) {
  if (text == "none") return DistilSource::kNone;
  if (text == "rollout") return DistilSource::kRollout;
  throw std::invalid_argument("--distil: expected none or rollout, got '" + text.substr(0, 40) +
                              "'");
}

}  // namespace skylane
