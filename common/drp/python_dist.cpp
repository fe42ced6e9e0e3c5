#include "common/drp/python_dist.h"

#include <algorithm>
#include <cmath>

namespace skylane {
namespace {

struct DoubleLength {
  double hi;
  double lo;
};

DoubleLength ExactProduct(double x, double y) {
  const double z = x * y;
  return {z, std::fma(x, y, -z)};
}

DoubleLength FastSum(double a, double b) {  // |a| >= |b|
  const double x = a + b;
  return {x, (a - x) + b};
}

}  // namespace

double PythonDist(double ax, double ay, double bx, double by) {
  const double d[2] = {std::fabs(ax - bx), std::fabs(ay - by)};
  const double max = std::max(d[0], d[1]);
  if (std::isinf(max)) return max;
  if (std::isnan(d[0]) || std::isnan(d[1])) return std::nan("");
  if (max == 0.0) return 0.0;
  int max_e = 0;
  std::frexp(max, &max_e);
  if (max_e < -1023) return std::hypot(d[0], d[1]);  // subnormal differences: not met here
  const double scale = std::ldexp(1.0, -max_e);
  double csum = 1.0, frac1 = 0.0, frac2 = 0.0;
  for (double x : d) {
    x *= scale;  // lossless
    const DoubleLength pr = ExactProduct(x, x);
    const DoubleLength sm = FastSum(csum, pr.hi);
    csum = sm.hi;
    frac1 += pr.lo;
    frac2 += sm.lo;
  }
  double h = std::sqrt(csum - 1.0 + (frac1 + frac2));
  const DoubleLength pr = ExactProduct(-h, h);
  const DoubleLength sm = FastSum(csum, pr.hi);
  csum = sm.hi;
  frac1 += pr.lo;
  frac2 += sm.lo;
  const double x = csum - 1.0 + (frac1 + frac2);
  h += x / (2.0 * h);  // differential correction
  return h / scale;
}

}  // namespace skylane
