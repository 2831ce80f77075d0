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
/// A patch's pixels, `rows` rows of `cols`, each plane (q = K R K⁻¹ (u, v, 1), the current
/// brightness, a = 255 ∇I·(m q₃ − q m₃)) `stride` floats from one row to the next; the
/// reference an 8-bit image `ref` of `ref_step` bytes per row, readable 3 bytes past each
/// position (a padded copy).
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
/// its brightness difference e (bilinear, written row after row to `e`), and the rate of e along
/// the line j = a / (q₃ + ρ m₃)²: the sums Σe, Σj, Σj², Σje written to `sums`. Returns how many
/// positions were outside.
int patchResiduals(const PatchPlanes& p, float rho, float* e, float sums[4]);
#if defined(HFR_EGOMOTION_X86_KERNELS)
int patchResidualsAvx2(const PatchPlanes& p, float rho, float* e, float sums[4]);  ///< cols == 8
#endif
}  // namespace detail
}  // namespace hfr_egomotion
