#include "common/core/stats.h"

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace skylane {

double Percentile(std::vector<double> values, double q) {
  if (!(q >= 0.0 && q <= 1.0)) {
    throw std::invalid_argument("Percentile: q must be in [0, 1], got " + std::to_string(q));
  }
  if (values.empty()) return 0.0;
  const size_t i = std::min(values.size() - 1, static_cast<size_t>(q * values.size()));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(i), values.end());
  return values[i];
}

double Median(std::vector<double> values) { return Percentile(std::move(values), 0.5); }

}  // namespace skylane
