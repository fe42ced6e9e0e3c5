// Order statistics of a sample: the percentile (lower nearest rank) and the median.
#pragma once

#include <vector>

namespace skylane {

// The q-quantile of `values` (0 <= q <= 1) by nearest rank, rounding down: the element at index
// floor(q * n) of the sorted values, clamped to the last one (q = 0: the smallest, q = 1: the
// largest). 0 for no values; throws std::invalid_argument for q outside [0, 1].
double Percentile(std::vector<double> values, double q);

// Percentile(values, 0.5): the middle value, the upper of the two middle ones for an even count
// ({1, 2, 3, 4} -> 3). 0 for no values.
double Median(std::vector<double> values);

}  // namespace skylane
