#include "common/learn/mlp_kernels.h"

#include <cmath>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define SKYLANE_HAVE_AVX2_PATH 1
#endif

namespace skylane::kernels {

namespace {

void SparseColumnSumScalar(const float* __restrict w, int h, const int* __restrict idx,
                           const float* __restrict val, int nnz, const float* __restrict bias,
                           float* __restrict out) {
  for (int i = 0; i < h; ++i) out[i] = bias[i];
  for (int k = 0; k < nnz; ++k) {
    const float* __restrict c = w + static_cast<size_t>(idx[k]) * h;
    const float a = val[k];
    for (int i = 0; i < h; ++i) out[i] += a * c[i];
  }
}

void AxpyScalar(float a, const float* __restrict x, float* __restrict y, int n) {
  for (int i = 0; i < n; ++i) y[i] += a * x[i];
}

#ifdef SKYLANE_HAVE_AVX2_PATH
__attribute__((target("avx2,fma"))) inline __m256i TailMask(int remaining) {
  // Lane l is on when l < remaining.
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(remaining), lanes);
}

// Blocks of 32 outputs stay in four registers while the non-zero columns stream through.
__attribute__((target("avx2,fma"))) void SparseColumnSumAvx2(const float* __restrict w, int h,
                                                             const int* __restrict idx,
                                                             const float* __restrict val, int nnz,
                                                             const float* __restrict bias,
                                                             float* __restrict out) {
  for (int c = 0; c < h; c += 32) {
    const int nb = h - c < 32 ? h - c : 32;
    const __m256i m0 = TailMask(nb), m1 = TailMask(nb - 8), m2 = TailMask(nb - 16),
                  m3 = TailMask(nb - 24);
    __m256 a0 = _mm256_maskload_ps(bias + c, m0);
    __m256 a1 = _mm256_maskload_ps(bias + c + 8, m1);
    __m256 a2 = _mm256_maskload_ps(bias + c + 16, m2);
    __m256 a3 = _mm256_maskload_ps(bias + c + 24, m3);
    for (int k = 0; k < nnz; ++k) {
      const float* col = w + static_cast<size_t>(idx[k]) * h + c;
      const __m256 x = _mm256_set1_ps(val[k]);
      a0 = _mm256_fmadd_ps(x, _mm256_maskload_ps(col, m0), a0);
      a1 = _mm256_fmadd_ps(x, _mm256_maskload_ps(col + 8, m1), a1);
      a2 = _mm256_fmadd_ps(x, _mm256_maskload_ps(col + 16, m2), a2);
      a3 = _mm256_fmadd_ps(x, _mm256_maskload_ps(col + 24, m3), a3);
    }
    _mm256_maskstore_ps(out + c, m0, a0);
    _mm256_maskstore_ps(out + c + 8, m1, a1);
    _mm256_maskstore_ps(out + c + 16, m2, a2);
    _mm256_maskstore_ps(out + c + 24, m3, a3);
  }
}

__attribute__((target("avx2,fma"))) void AxpyAvx2(float a, const float* __restrict x,
                                                  float* __restrict y, int n) {
  const __m256 va = _mm256_set1_ps(a);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(y + i, _mm256_fmadd_ps(va, _mm256_loadu_ps(x + i), _mm256_loadu_ps(y + i)));
  }
  if (i < n) {
    const __m256i m = TailMask(n - i);
    _mm256_maskstore_ps(
        y + i, m, _mm256_fmadd_ps(va, _mm256_maskload_ps(x + i, m), _mm256_maskload_ps(y + i, m)));
  }
}

const bool kHasAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#endif

}  // namespace

void SparseColumnSum(const float* w, int h, const int* idx, const float* val, int nnz,
                     const float* bias, float* out) {
#ifdef SKYLANE_HAVE_AVX2_PATH
  if (kHasAvx2) return SparseColumnSumAvx2(w, h, idx, val, nnz, bias, out);
#endif
  SparseColumnSumScalar(w, h, idx, val, nnz, bias, out);
}

void Axpy(float a, const float* x, float* y, int n) {
#ifdef SKYLANE_HAVE_AVX2_PATH
  if (kHasAvx2) return AxpyAvx2(a, x, y, n);
#endif
  AxpyScalar(a, x, y, n);
}

namespace {

void AdamStepScalar(float* __restrict p, const float* __restrict g, float* __restrict m,
                    float* __restrict v, int i, int n, float b1, float b2, float step, float eps,
                    float c1, float c2) {
  for (; i < n; ++i) {
    const float gi = g[i];
    const float mi = b1 * m[i] + c1 * gi;
    const float vi = b2 * v[i] + c2 * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= step * mi / (std::sqrt(vi) + eps);
  }
}

#ifdef SKYLANE_HAVE_AVX2_PATH
__attribute__((target("avx2,fma"))) void AdamStepAvx2(float* __restrict p,
                                                      const float* __restrict g,
                                                      float* __restrict m, float* __restrict v,
                                                      int n, float b1, float b2, float step,
                                                      float eps, float c1, float c2) {
  const __m256 vb1 = _mm256_set1_ps(b1), vb2 = _mm256_set1_ps(b2), vc1 = _mm256_set1_ps(c1),
               vc2 = _mm256_set1_ps(c2), vstep = _mm256_set1_ps(step), veps = _mm256_set1_ps(eps);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 gi = _mm256_loadu_ps(g + i);
    const __m256 mi = _mm256_fmadd_ps(vb1, _mm256_loadu_ps(m + i), _mm256_mul_ps(vc1, gi));
    const __m256 vi =
        _mm256_fmadd_ps(vb2, _mm256_loadu_ps(v + i), _mm256_mul_ps(vc2, _mm256_mul_ps(gi, gi)));
    _mm256_storeu_ps(m + i, mi);
    _mm256_storeu_ps(v + i, vi);
    const __m256 upd =
        _mm256_div_ps(_mm256_mul_ps(vstep, mi), _mm256_add_ps(_mm256_sqrt_ps(vi), veps));
    _mm256_storeu_ps(p + i, _mm256_sub_ps(_mm256_loadu_ps(p + i), upd));
  }
  AdamStepScalar(p, g, m, v, i, n, b1, b2, step, eps, c1, c2);
}

#endif

}  // namespace

void AdamStep(float* p, const float* g, float* m, float* v, int n, float b1, float b2, float step,
              float eps, float scale) {
  const float c1 = (1.0f - b1) * scale;
  const float c2 = (1.0f - b2) * scale * scale;
#ifdef SKYLANE_HAVE_AVX2_PATH
  if (kHasAvx2) return AdamStepAvx2(p, g, m, v, n, b1, b2, step, eps, c1, c2);
#endif
  AdamStepScalar(p, g, m, v, 0, n, b1, b2, step, eps, c1, c2);
}

}  // namespace skylane::kernels
