// Raw-pointer inner loops of the sparse MLP path and Adam, with an AVX2+FMA variant chosen at run
// time when the CPU has it (the rest of the build stays baseline x86-64).
#pragma once

#include <cstddef>

namespace skylane::kernels {

// out[0..h) = bias + sum_k val[k] * w[idx[k]*h .. +h)   (w column-major, columns of length h)
void SparseColumnSum(const float* w, int h, const int* idx, const float* val, int nnz,
                     const float* bias, float* out);
// y[0..n) += a * x[0..n)
void Axpy(float a, const float* x, float* y, int n);
// One Adam step on n parameters: m, v moments; g scaled by `scale`.
void AdamStep(float* p, const float* g, float* m, float* v, int n, float b1, float b2, float step,
              float eps, float scale);

}  // namespace skylane::kernels
