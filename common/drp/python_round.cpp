#include "common/drp/python_round.h"

#include <cmath>

namespace skylane {

double PythonRound2(double x) {
  if (!std::isfinite(x)) return x;
  constexpr double kScale = 100.0;
  // x * 100 = y + e exactly (e is the product's rounding error, exact through fma).
  const double y = x * kScale;
  const double e = std::fma(x, kScale, -y);
  // Round y to the nearest integer, ties to even: adding and subtracting 1.5 * 2^52 does it in
  // the default rounding mode for |y| < 2^51; beyond that every double is an integer already.
  constexpr double kMagic = 6755399441055744.0;
  double k = std::fabs(y) < 2251799813685248.0 ? (y + kMagic) - kMagic : y;
  // t = y - k is exact (Sterbenz), so the exact distance from k is t + e; compare it with the
  // two half-way points. (t - 0.5) and (t + 0.5) are exact wherever the answer depends on them,
  // and the sign of a rounded sum of two doubles is the sign of the exact sum.
  const double t = y - k;
  const double above = (t - 0.5) + e;  // > 0: past k + 1/2
  const double below = (t + 0.5) + e;  // < 0: before k - 1/2
  if (above > 0) {
    k += 1;
  } else if (above == 0) {
    if (std::fmod(k, 2.0) != 0) k += 1;  // exact tie between k and k + 1: to even
  } else if (below < 0) {
    k -= 1;
  } else if (below == 0) {
    if (std::fmod(k, 2.0) != 0) k -= 1;  // exact tie between k - 1 and k: to even
  }
  const double r = k / kScale;  // correctly rounded: the double nearest to k / 100
  return r == 0 ? std::copysign(0.0, x) : r;
}

}  // namespace skylane
