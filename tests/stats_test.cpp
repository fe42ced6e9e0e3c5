// Percentile and Median (common/core/stats.h): the lower-nearest-rank convention the benchmarks
// and the evaluation summaries used before they shared it.
#include "common/core/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace skylane {
namespace {

TEST(Stats, EmptyIsZero) {
  EXPECT_EQ(Median({}), 0.0);
  EXPECT_EQ(Percentile({}, 0.0), 0.0);
  EXPECT_EQ(Percentile({}, 0.99), 0.0);
  EXPECT_EQ(Percentile({}, 1.0), 0.0);
}

TEST(Stats, MedianOfOddAndEvenSizes) {
  EXPECT_EQ(Median({7.0}), 7.0);
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({5.0, -1.0, 4.0, 0.5, 2.0}), 2.0);
  // Even: the upper of the two middle values, not their mean.
  EXPECT_EQ(Median({2.0, 1.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 3.0);
  EXPECT_EQ(Median({1.0, 1.0, 9.0, 9.0}), 9.0);
}

TEST(Stats, PercentileIsTheElementAtFloorQTimesN) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, given in reverse
  EXPECT_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_EQ(Percentile(v, 0.5), 51.0);    // index 50
  EXPECT_EQ(Percentile(v, 0.9), 91.0);    // index 90
  EXPECT_EQ(Percentile(v, 0.99), 100.0);  // index 99
  EXPECT_EQ(Percentile(v, 1.0), 100.0);   // index 100, clamped to the last
  const std::vector<double> ten = {10, 9, 8, 7, 6, 5, 4, 3, 2, 1};
  EXPECT_EQ(Percentile(ten, 0.9), 10.0);  // index 9
  EXPECT_EQ(Percentile(ten, 0.89), 9.0);  // index 8 (8.9 rounds down)
  EXPECT_EQ(Percentile({4.0}, 0.99), 4.0);
}

TEST(Stats, LeavesTheCallersValuesAlone) {
  const std::vector<double> v = {3.0, 1.0, 2.0};
  std::vector<double> copy = v;
  EXPECT_EQ(Median(copy), 2.0);
  EXPECT_EQ(copy, v);
}

TEST(Stats, MatchesTheSortAndIndexFormulaOnRandomSamples) {
  // The formula tools/bench/bench_net.cpp computed inline: sort, then
  // v[min(n - 1, size_t(q * n))]; the median was its q = 0.5.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> value(-1e3, 1e3);
  for (size_t n = 1; n <= 41; ++n) {
    std::vector<double> v(n);
    for (double& x : v) x = std::round(value(rng));  // with ties
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    for (double q : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.99, 1.0}) {
      const double expected = sorted[std::min(n - 1, static_cast<size_t>(q * n))];
      EXPECT_EQ(Percentile(v, q), expected) << "n " << n << " q " << q;
    }
    EXPECT_EQ(Median(v), sorted[n / 2]) << "n " << n;
  }
}

TEST(Stats, RefusesAQuantileOutsideZeroToOne) {
  EXPECT_THROW(Percentile({1.0, 2.0}, -0.1), std::invalid_argument);
  EXPECT_THROW(Percentile({1.0, 2.0}, 1.5), std::invalid_argument);
  EXPECT_THROW(Percentile({}, std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
