// The reference's two roundings to 2 decimals: CPython's round(x, 2) and numpy's float64 round.
#pragma once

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
double NumpyRound2(double x);

}  // namespace skylane
