// Tests of the sum tree behind prioritised replay: sums, proportional draws, zero priorities.
#include "common/learn/sum_tree.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/core/rng.h"

namespace skylane {
namespace {

TEST(SumTreeTest, TotalFollowsEverySet) {
  SumTree t(5);  // not a power of two
  EXPECT_EQ(t.capacity(), 5);
  EXPECT_EQ(t.Total(), 0.0);
  const double p[5] = {1.0, 0.5, 2.0, 0.0, 4.0};
  for (int i = 0; i < 5; ++i) t.Set(i, p[i]);
  EXPECT_DOUBLE_EQ(t.Total(), 7.5);
  t.Set(2, 0.25);
  EXPECT_DOUBLE_EQ(t.Total(), 5.75);
  EXPECT_DOUBLE_EQ(t.Get(2), 0.25);
  t.Clear();
  EXPECT_EQ(t.Total(), 0.0);
  EXPECT_THROW(t.Find(0.0), std::logic_error);
}

TEST(SumTreeTest, FindWalksTheCumulativeRanges) {
  SumTree t(4);
  t.Set(0, 1.0);  // [0, 1)
  t.Set(1, 0.0);  // empty
  t.Set(2, 2.0);  // [1, 3)
  t.Set(3, 1.0);  // [3, 4)
  EXPECT_EQ(t.Find(0.0), 0);
  EXPECT_EQ(t.Find(0.999), 0);
  EXPECT_EQ(t.Find(1.0), 2);  // leaf 1 has priority 0: never drawn
  EXPECT_EQ(t.Find(2.5), 2);
  EXPECT_EQ(t.Find(3.0), 3);
  EXPECT_EQ(t.Find(3.999), 3);
  EXPECT_EQ(t.Find(100.0), 3);  // past the total (rounding): the last non-empty leaf
  EXPECT_EQ(t.Find(-1.0), 0);
  t.Set(3, 0.0);
  EXPECT_EQ(t.Find(3.5), 2);  // the last leaf emptied: never returned
}

TEST(SumTreeTest, DrawsAreProportionalToThePriorities) {
  constexpr int kLeaves = 13;
  SumTree t(kLeaves);
  std::vector<double> p(kLeaves);
  for (int i = 0; i < kLeaves; ++i) p[i] = i % 4 == 0 ? 0.0 : 0.5 + i;
  double total = 0.0;
  for (int i = 0; i < kLeaves; ++i) t.Set(i, p[i]), total += p[i];
  Rng rng(11);
  constexpr int kDraws = 200000;
  std::vector<int> count(kLeaves, 0);
  for (int k = 0; k < kDraws; ++k) ++count[t.Find(rng.UniformReal() * t.Total())];
  for (int i = 0; i < kLeaves; ++i) {
    const double expected = kDraws * p[i] / total;
    if (p[i] == 0.0) {
      EXPECT_EQ(count[i], 0) << i;
    } else {
      // 5 standard deviations of a binomial count.
      const double sd = std::sqrt(expected * (1.0 - p[i] / total));
      EXPECT_NEAR(count[i], expected, 5 * sd) << i;
    }
  }
}

TEST(SumTreeTest, BadInputIsRefused) {
  EXPECT_THROW(SumTree(0), std::invalid_argument);
  SumTree t(3);
  EXPECT_THROW(t.Set(3, 1.0), std::invalid_argument);
  EXPECT_THROW(t.Set(-1, 1.0), std::invalid_argument);
  EXPECT_THROW(t.Set(0, -0.5), std::invalid_argument);
  EXPECT_THROW(t.Set(0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(t.Set(0, INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace skylane
