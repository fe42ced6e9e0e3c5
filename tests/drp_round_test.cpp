// Python-compatible rounding to 2 decimals (round-half-even on the binary double).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "common/drp/drp_episode.h"
#include "common/drp/python_dist.h"
#include "common/drp/python_round.h"

namespace skylane {
namespace {

// The slow exact reference: glibc's printf rounds the exact binary value (ties to even), and
// strtod returns the double nearest to the decimal, which is what CPython's round does.
double ViaPrintf(double x) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2f", x);
  return std::strtod(text, nullptr);
}

TEST(PythonRound2, MatchesPythonOnKnownCases) {
  // Values printed by CPython 3.11: round(v, 2).
  EXPECT_EQ(PythonRound2(2.675), 2.67);  // 2.67499999... in binary
  EXPECT_EQ(PythonRound2(0.125), 0.12);  // an exact binary tie: to even
  EXPECT_EQ(PythonRound2(0.375), 0.38);  // an exact binary tie: to even
  EXPECT_EQ(PythonRound2(1.005), 1.0);
  EXPECT_EQ(PythonRound2(0.285), 0.28);
  EXPECT_EQ(PythonRound2(1.115), 1.11);
  EXPECT_EQ(PythonRound2(-2.675), -2.67);
  EXPECT_EQ(PythonRound2(-0.125), -0.12);
  EXPECT_EQ(PythonRound2(0.005), 0.01);
  EXPECT_EQ(PythonRound2(0.015), 0.01);
  EXPECT_EQ(PythonRound2(0.025), 0.03);
  EXPECT_EQ(PythonRound2(123456.785), 123456.79);
  EXPECT_EQ(PythonRound2(13970511.515), 13970511.52);
  EXPECT_EQ(PythonRound2(2.5), 2.5);
  EXPECT_TRUE(std::signbit(PythonRound2(-0.001)));  // Python gives -0.0
}

TEST(PythonRound2, NaiveScalingIsNotEnough) {
  // std::round(x * 100) / 100 gets these wrong (0.015 * 100 rounds to exactly 1.5).
  EXPECT_NE(std::round(0.015 * 100) / 100, PythonRound2(0.015));  // 0.02 against 0.01
  EXPECT_NE(std::round(0.125 * 100) / 100, PythonRound2(0.125));
}

TEST(PythonRound2, EqualsTheExactReferenceOnRandomAndNearTieValues) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wide(-2e7, 2e7);
  std::uniform_int_distribution<long> cents(-2000000000L, 2000000000L);
  for (int k = 0; k < 200000; ++k) {
    const double a = wide(rng);
    ASSERT_EQ(PythonRound2(a), ViaPrintf(a)) << a;
    // Near a half-cent: the decimal k + 0.5 cents and its binary neighbours.
    const double tie = (static_cast<double>(cents(rng)) + 0.5) / 100.0;
    for (double v : {tie, std::nextafter(tie, 0.0), std::nextafter(tie, 1e30)}) {
      ASSERT_EQ(PythonRound2(v), ViaPrintf(v)) << v;
    }
  }
  for (int k = -2000; k <= 2000; ++k) {  // exact binary ties: multiples of 1/8
    const double v = k / 8.0;
    ASSERT_EQ(PythonRound2(v), ViaPrintf(v)) << v;
  }
}

// numpy's round on a float64 (what the reference applies to its flight points and rates):
// rint(x * 100) / 100, the values numpy 1.24 gives (round(np.float64(x), 2)).
TEST(NumpyRound2, MatchesNumpyOnKnownCases) {
  EXPECT_EQ(NumpyRound2(2.675), 2.68);  // 2.675 * 100 rounds to 267.5: to even, 268
  EXPECT_EQ(NumpyRound2(1.115), 1.12);
  EXPECT_EQ(NumpyRound2(0.015), 0.02);
  EXPECT_EQ(NumpyRound2(0.125), 0.12);  // an exact tie: to even
  EXPECT_EQ(NumpyRound2(0.375), 0.38);
  EXPECT_EQ(NumpyRound2(1.005), 1.0);
  EXPECT_EQ(NumpyRound2(13970511.515), 13970511.52);
  EXPECT_TRUE(std::signbit(NumpyRound2(-0.001)));  // numpy gives -0.0 too
}

// Case E of docs/DRP.md: the first 5-unit move from (13970000, 3560000) toward
// (13970016.72, 3560228.43) is x = 13970000.365 before rounding; the reference (numpy) makes it
// 13970000.36, CPython's round 13970000.37.
TEST(NumpyRound2, DiffersFromPythonRoundOnTheReferencesFlight) {
  const double dx = 16.72, dy = 228.43;
  const double x = 13970000.0 + 5 * dx / std::sqrt(dx * dx + dy * dy);
  EXPECT_EQ(NumpyRound2(x), 13970000.36);
  EXPECT_EQ(PythonRound2(x), 13970000.37);
}

// math.dist as CPython 3.11 computes it (the reference's collision distance), on pairs 5 apart
// whose naive sqrt(dx * dx + dy * dy) rounds the other way (values printed by Python 3.11).
TEST(PythonDist, MatchesMathDistWhereTheNaiveFormulaDoesNot) {
  EXPECT_EQ(PythonDist(2.87, -26.25, -1.93, -24.85), 4.999999999999999);
  EXPECT_EQ(PythonDist(-31.87, -16.95, -33.27, -12.15), 5.0);
  EXPECT_EQ(PythonDist(1.76, -55.03, 6.56, -53.63), 4.999999999999999);
  EXPECT_EQ(DrpDistance(2.87, -26.25, -1.93, -24.85), 5.0);  // the naive formula
  EXPECT_TRUE(DrpCollide(2.87, -26.25, -1.93, -24.85));      // the reference: a collision
  EXPECT_FALSE(DrpCollide(-31.87, -16.95, -33.27, -12.15));
  EXPECT_EQ(PythonDist(0, 0, 3, 4), 5.0);
  EXPECT_EQ(PythonDist(1, 1, 1, 1), 0.0);
}

}  // namespace
}  // namespace skylane
