// Python's round(x, 2) on a double, bit for bit: the binary value rounded half-even to 2 decimals.
#pragma once

namespace skylane {

// The double nearest to the decimal obtained by rounding the exact binary value of x to two
// decimals, ties (only exact binary ties) to even: what CPython's round(x, 2) returns. Exact for
// |x| < 2^44; NaN and infinities come back unchanged, like Python's.
double PythonRound2(double x);

}  // namespace skylane
