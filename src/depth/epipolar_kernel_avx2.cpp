// The epipolar refinement's patch residuals for 8-pixel rows with AVX2 and FMA (this file is
// built with -mavx2 -mfma; epipolar_refinement.cpp calls it where the CPU has them).
#include "epipolar_kernel.h"

#include <immintrin.h>

namespace hfr_egomotion
{
namespace detail
{
namespace
{
inline float sum8(__m256 v)
{
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

/// cubicWeights (epipolar_kernel.h) for 8 positions, in the same order of operations.
inline void cubic(__m256 t, __m256 w[4])
{
  const __m256 half = _mm256_set1_ps(0.5f), t2 = _mm256_mul_ps(t, t), t3 = _mm256_mul_ps(t2, t);
  w[0] = _mm256_mul_ps(half, _mm256_sub_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(2.f), t2), t3), t));
  w[1] = _mm256_mul_ps(half, _mm256_add_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(3.f), t3),
                                                         _mm256_mul_ps(_mm256_set1_ps(5.f), t2)),
                                           _mm256_set1_ps(2.f)));
  w[2] = _mm256_mul_ps(half, _mm256_add_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(4.f), t2),
                                                         _mm256_mul_ps(_mm256_set1_ps(3.f), t3)),
                                           t));
  w[3] = _mm256_mul_ps(half, _mm256_sub_ps(t3, t2));
}
}  // namespace

template <bool kCubic>
int patchResidualsAvx2(const PatchPlanes& p, float rho, float* e, float sums[4])
{
  const __m256 r = _mm256_set1_ps(rho), m0 = _mm256_set1_ps(p.m0), m1 = _mm256_set1_ps(p.m1),
               m2 = _mm256_set1_ps(p.m2), zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f),
               xmax = _mm256_set1_ps(p.xmax), ymax = _mm256_set1_ps(p.ymax),
               xc = _mm256_set1_ps(p.xmax - 1e-3f), yc = _mm256_set1_ps(p.ymax - 1e-3f);
  const __m256i step = _mm256_set1_epi32(p.ref_step), low = _mm256_set1_epi32(0xFF);
  __m256 s0 = zero, s1 = zero, s2 = zero, s3 = zero;
  int outside = 0;
  for (int row = 0; row < p.rows; ++row)
  {
    const size_t o = static_cast<size_t>(row) * p.stride;
    const __m256 inv = _mm256_div_ps(one, _mm256_fmadd_ps(r, m2, _mm256_loadu_ps(p.qz + o)));
    __m256 x = _mm256_mul_ps(_mm256_fmadd_ps(r, m0, _mm256_loadu_ps(p.qx + o)), inv);
    __m256 y = _mm256_mul_ps(_mm256_fmadd_ps(r, m1, _mm256_loadu_ps(p.qy + o)), inv);
    const __m256 in = _mm256_and_ps(
        _mm256_and_ps(_mm256_cmp_ps(x, zero, _CMP_GE_OQ), _mm256_cmp_ps(y, zero, _CMP_GE_OQ)),
        _mm256_and_ps(_mm256_cmp_ps(x, xmax, _CMP_LT_OQ), _mm256_cmp_ps(y, ymax, _CMP_LT_OQ)));
    outside += 8 - __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(in)));
    // Clamped inside (max with 0 first: a NaN becomes 0).
    x = _mm256_min_ps(_mm256_max_ps(x, zero), xc);
    y = _mm256_min_ps(_mm256_max_ps(y, zero), yc);
    const __m256i xi = _mm256_cvttps_epi32(x), yi = _mm256_cvttps_epi32(y);
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(xi)), fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(yi));
    const __m256i at = _mm256_add_epi32(_mm256_mullo_epi32(yi, step), xi);
    __m256 sample;
    if constexpr (kCubic)
    {
      // Catmull-Rom's weights (epipolar_kernel.h's cubicWeights), then four bytes from the column
      // before each position in the row before it, at it and the two after: the 4×4 samples.
      __m256 wx[4], wy[4];
      cubic(fx, wx);
      cubic(fy, wy);
      const int* base = reinterpret_cast<const int*>(p.ref - p.ref_step - 1);
      sample = zero;
      __m256i off = at;
      for (int b = 0; b < 4; ++b, off = _mm256_add_epi32(off, step))
      {
        const __m256i g = _mm256_i32gather_epi32(base, off, 1);
        __m256 h = _mm256_mul_ps(wx[0], _mm256_cvtepi32_ps(_mm256_and_si256(g, low)));
        h = _mm256_fmadd_ps(wx[1], _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g, 8), low)), h);
        h = _mm256_fmadd_ps(wx[2], _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g, 16), low)), h);
        h = _mm256_fmadd_ps(wx[3], _mm256_cvtepi32_ps(_mm256_srli_epi32(g, 24)), h);
        sample = _mm256_fmadd_ps(wy[b], h, sample);
      }
    }
    else
    {
      // Four bytes at each position and one row below: the two neighbours along the row in each.
      const __m256i g0 = _mm256_i32gather_epi32(reinterpret_cast<const int*>(p.ref), at, 1);
      const __m256i g1 = _mm256_i32gather_epi32(reinterpret_cast<const int*>(p.ref), _mm256_add_epi32(at, step), 1);
      const __m256 a00 = _mm256_cvtepi32_ps(_mm256_and_si256(g0, low));
      const __m256 a01 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g0, 8), low));
      const __m256 a10 = _mm256_cvtepi32_ps(_mm256_and_si256(g1, low));
      const __m256 a11 = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(g1, 8), low));
      const __m256 top = _mm256_fmadd_ps(fx, _mm256_sub_ps(a01, a00), a00);
      const __m256 bottom = _mm256_fmadd_ps(fx, _mm256_sub_ps(a11, a10), a10);
      sample = _mm256_fmadd_ps(fy, _mm256_sub_ps(bottom, top), top);
    }
    const __m256 d = _mm256_sub_ps(sample, _mm256_loadu_ps(p.ic + o));
    const __m256 j = _mm256_mul_ps(_mm256_loadu_ps(p.a + o), _mm256_mul_ps(inv, inv));
    _mm256_storeu_ps(e + row * 8, d);
    s0 = _mm256_add_ps(s0, d);
    s1 = _mm256_add_ps(s1, j);
    s2 = _mm256_fmadd_ps(j, j, s2);
    s3 = _mm256_fmadd_ps(j, d, s3);
  }
  sums[0] = sum8(s0);
  sums[1] = sum8(s1);
  sums[2] = sum8(s2);
  sums[3] = sum8(s3);
  return outside;
}
template int patchResidualsAvx2<false>(const PatchPlanes&, float, float*, float[4]);
template int patchResidualsAvx2<true>(const PatchPlanes&, float, float*, float[4]);
}  // namespace detail
}  // namespace hfr_egomotion
