// Python's math.dist on two 2-D points, bit for bit (the reference's collision distance).
#pragma once

namespace skylane {

// What CPython 3.11's math.dist((ax, ay), (bx, by)) returns: the differences' lengths scaled
// to [0.5, 1), squared and summed without loss (exact products, compensated sums), a square
// root and one differential correction, scaled back. It is the correctly rounded length in
// nearly every case, where sqrt(dx * dx + dy * dy) is off by an ulp in about one case in 15; the
// two decide "closer than 5" differently for some pairs 5 apart, e.g. (2.87, -26.25) and
// (-1.93, -24.85): math.dist 4.999999999999999, the naive formula 5.0.
double PythonDist(double ax, double ay, double bx, double by);

}  // namespace skylane
