#include "common/train/train_method.h"

#include <stdexcept>

namespace skylane {

TrainMethod ParseTrainMethod(const std::string& text) {
  if (text == "marl-sa") return TrainMethod::kMarlSa;
  if (text == "independent") return TrainMethod::kIndependent;
  if (text == "shared") return TrainMethod::kShared;
  if (text == "search") return TrainMethod::kSearch;
  throw std::invalid_argument("unknown method '" + text +
                              "' (expected marl-sa, independent, shared or search)");
}

const char* ToString(TrainMethod m) {
  switch (m) {
    case TrainMethod::kMarlSa:
      return "marl-sa";
    case TrainMethod::kIndependent:
      return "independent";
    case TrainMethod::kShared:
      return "shared";
    case TrainMethod::kSearch:
      return "search";
  }
  return "?";
}

}  // namespace skylane
