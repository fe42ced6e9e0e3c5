// The reference's two roundings to 2 decimals: CPython's round(x, 2) and numpy's float64 round.
#pragma once

#include <cmath>

namespace skylane {

// The double nearest to the decimal obtained by rounding the exact binary value of x to two
// decimals, ties (only exact binary ties) to even: what CPython's round(x, 2) returns on a Python
// float. Exact for |x| < 2^44; NaN and infinities come back unchanged, like Python's.
double PythonRound2(double x);

// What round(x, 2) returns on a numpy float64 (numpy's np.round): rint(x * 100) / 100, the
// product rounded to a double first, then to the nearest integer, halves to even. The reference
// rounds its flight coordinates and observation rates this way (they are numpy values there),
// and only its map coordinates (Python floats) with PythonRound2; the two differ where x * 100
// rounds onto or across a half, e.g. 13970000.365 (0.36 here, 0.37 for CPython).
inline double NumpyRound2(double x) {
  constexpr double kScale = 100.0;
  const double y = x * kScale;  // rounded to a double first
  // rint(y), halves to even: adding and subtracting 1.5 * 2^52 does it in the default rounding
  // mode for |y| < 2^51 (inline, where nearbyint is a libm call); beyond, y is an integer or
  // not finite, and nearbyint returns it unchanged.
  constexpr double kMagic = 6755399441055744.0;
  if (!(std::fabs(y) < 2251799813685248.0)) return std::nearbyint(y) / kScale;
  const double k = (y + kMagic) - kMagic;
  return (k == 0 ? std::copysign(0.0, y) : k) / kScale;
}

}  // namespace skylane
