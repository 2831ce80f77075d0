// The epipolar refinement's inner loop (epipolar_refinement.cpp): one patch of the current image
// at one inverse depth, its pixels moved along their epipolar lines into the reference. Built for
// the baseline (epipolar_refinement.cpp) and, on x86-64, for AVX2 with FMA
// (epipolar_kernel_avx2.cpp, 8-pixel rows, the shipped patch size); simd.h picks.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hfr_egomotion
{
namespace detail
{
/// Catmull-Rom's cubic weights (Keys, a = −½) of the samples at −1, 0, 1, 2 for a position t in
/// [0, 1) past sample 0.
inline void cubicWeights(float t, float w[4])
{
  const float t2 = t * t, t3 = t2 * t;
  w[0] = 0.5f * (2.f * t2 - t3 - t);
  w[1] = 0.5f * (3.f * t3 - 5.f * t2 + 2.f);
  w[2] = 0.5f * (4.f * t2 - 3.f * t3 + t);
  w[3] = 0.5f * (t3 - t2);
}

/// The bicubic (Catmull-Rom) sample of an 8-bit image at (x0 + ax, y0 + ay), `at` pointing at
/// (x0, y0) and readable one row and column before it and two after (a padded copy). Bilinear
/// interpolation smooths the image by an amount that depends on the fractional position, which
/// biases a sub-pixel fit towards whole pixels; the cubic's response is nearly flat.
inline float cubicSample(const uint8_t* at, int step, float ax, float ay)
{
  float wx[4], wy[4];
  cubicWeights(ax, wx);
  cubicWeights(ay, wy);
  float s = 0.f;
  for (int b = 0; b < 4; ++b)
  {
    const uint8_t* r = at + (b - 1) * step - 1;
    s += wy[b] * (wx[0] * r[0] + wx[1] * r[1] + wx[2] * r[2] + wx[3] * r[3]);
  }
  return s;
}

/// A patch's pixels, `rows` rows of `cols`, each plane (q = K R K⁻¹ (u, v, 1), the current
/// brightness, a = 255 ∇I·(m q₃ − q m₃)) `stride` floats from one row to the next; the
/// reference an 8-bit image whose pixel (0, 0) is at `ref`, `ref_step` bytes per row, readable
/// one row and column before each position and two after (a padded copy).
struct PatchPlanes
{
  const float *qx, *qy, *qz, *ic, *a;
  size_t stride;
  int rows, cols;
  const uint8_t* ref;
  int ref_step;
  float xmax, ymax;  ///< the reference's last column and row: positions from there on are outside
  float m0, m1, m2;  ///< m = K t
};

/// At inverse depth ρ, each pixel's reference position (q + ρ m) / (q₃ + ρ m₃), clamped inside,
/// its brightness difference e (the reference bicubic with kCubic, else bilinear; written row
/// after row to `e`), and the rate of e along the line j = a / (q₃ + ρ m₃)²: the sums Σe, Σj,
/// Σj², Σje written to `sums`. Returns how many positions were outside.
template <bool kCubic>
int patchResiduals(const PatchPlanes& p, float rho, float* e, float sums[4]);
#if defined(HFR_EGOMOTION_X86_KERNELS)
template <bool kCubic>
int patchResidualsAvx2(const PatchPlanes& p, float rho, float* e, float sums[4]);  ///< cols == 8
#endif
}  // namespace detail
}  // namespace hfr_egomotion
