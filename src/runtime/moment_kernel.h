// The per-frame kernels: the per-row pass and the combination of the moment accumulation
// (moment_accumulation.h) and the pyramid's filters (gradients.h), compiled once per
// instruction set (moment_kernel.inc) and chosen at run time (simd.h). The interface is plain
// pointers and numbers on purpose: the instruction-set-specific translation units include no
// library header with inline code, so the linker cannot merge an AVX-512 copy of an inline
// function into code that runs on a CPU without it.
#pragma once

#include <cstddef>

namespace hfr_egomotion
{
namespace detail
{
constexpr int kMomentCol = 13;   ///< per-column accumulators: 9 P, 4 Q
constexpr int kMomentCell = 35;  ///< per cell: 27 P sums, 8 Q sums
/// With gain compensation (unknowns a, b of I_cur ≈ a·I_prev + b): per column also 8 sums of
/// w∇I·{I_prev, 1} weighted by b; per cell also the 16 sums of φ_n w∇I·{I_prev, 1}. The global
/// sums (pixels, textured, Dt², weight; with gain w·{I_prev², I_prev, 1, I_prev·Dt, Dt}) are
/// vector registers over a cell row's rows.
constexpr int kMomentColGain = 21;
constexpr int kMomentGlobal = 9;
constexpr int kMomentCellGain = 51;
constexpr int kMomentPad = 16;   ///< padding of every per-column array: the widest vector
/// With W constant per block (EstimatorConfig::basis_block_px): per column and per block the
/// five sums w·{IxIx, IxIy, IyIy, IxDt, IyDt}; with gain compensation also w∇I·{I_prev, 1}.
/// The blocks' sums are stored per sum (rows of blockStride(blocks) floats).
constexpr int kBlockCol = 5;
constexpr int kBlockColGain = 9;
/// The blocks' warped pass: per vector of a row, a record of its lanes' groups of shared
/// sampling offsets (their count, the rows at which they read inside the image, then at most
/// four groups of two ints: the taps' offset and the first lane).
constexpr int kBlockVecRecord = 11;
/// Stride of the blocks' per-sum rows and of their W: whole vectors of every target.
constexpr int blockStride(int blocks)
{
  return (blocks + 15) / 16 * 16;
}

struct MomentKernelArgs
{
  // Level geometry (MomentLayout).
  int w, h, cols, rows;            ///< level size, grid nodes
  int c0, c1, r0, r1;              ///< accumulated columns and this band's rows
  const int* col_cell;             ///< cell index of each column
  const int* row_cell;             ///< cell index of each row
  const float* row_b;              ///< in-cell row coordinate
  const int* cell_begin;           ///< first column of each cell (cols − 1 cells, + end)
  const float* col_weights;        ///< 5 rows of stride cw: (1−a)², (1−a)a, a², 1−a, a per column
  const float* col_a;              ///< in-cell column coordinate
  // Images of the two frames (floats; steps in floats).
  const float *pb, *pgx, *pgy;
  const float *cb, *cgx, *cgy;
  size_t pstep, cstep;
  const float* relvar;             ///< h·w basis uncertainty (step w), or null
  float su2, si2, tex2, inv_c2;
  int loss;                        ///< 0 L2, 1 Cauchy, 2 Tukey
  const float* nodeflow;           ///< warped pass: per node (per block) u, v, translational u, v; else null
  /// 1: W constant per block. Then cols − 1 and rows − 1 count blocks, col_cell, row_cell and
  /// cell_begin are the blocks', and `cell` holds kBlockCol (kBlockColGain) rows of
  /// block_stride sums.
  int blocks;
  int block_stride;
  int gain;                        ///< 1: Dt = I_cur − (ga·I_prev + gb), and the gain sums
  float ga, gb;
  float* weights;                  ///< h·w robust weights out (step w), or null
  // Working memory (MomentScratch) and results.
  int cw;                          ///< stride of the per-column arrays: w + kMomentPad
  float* col;                      ///< kMomentCol (kMomentColGain) rows of stride cw, zero on entry
  float* row;                      ///< 4·cols floats, then 7 rows of stride cw
  int* vec;                        ///< blocks' warped pass: kBlockVecRecord ints per vector of a row (cw / 4 + 1 vectors), then two per block
  float* cell;                     ///< kMomentCell (kMomentCellGain) per cell, (cols − 1)·(rows − 1) cells and kMomentPad, zeroed by the caller
  double pixels, textured, dt2, wsum;
  double gain_sums[5];             ///< Σ w·{I_prev², I_prev, 1, I_prev·Dt, Dt} (gain only)
};

/// The combination of the cells' sums with the grid's W into H and b (moment_accumulation.h).
struct MomentCombineArgs
{
  int cols, rows, k;
  int gain;             ///< 1: the cells have kMomentCellGain sums, and Hg, Ho are wanted
  const float* cells;   ///< kMomentCell (kMomentCellGain) per cell, (cols − 1)·(rows − 1) cells (all bands added)
  const double* w_soa;  ///< per node row: K rows of the nodes' u, then K of v, each of stride momentCombineStride(cols): 0, the cols nodes, zeros
  /// W constant per block: `cells` holds kBlockCol (kBlockColGain) rows of block_stride sums,
  /// block_w the blocks' W (K rows of u, K of v, of block_stride, zero past `blocks`); else null.
  const double* block_w;
  int blocks, block_stride;
  double* work;         ///< momentCombineWork(K, cols) doubles
  double* H;            ///< K(K+1)/2, packed lower triangle row by row
  double* b;            ///< K
  double* Hg;           ///< K: H between the gain and each DOF, −Σ_n W_nᵀ Σ φ_n w∇I I_prev (gain only)
  double* Ho;           ///< K: the same for the offset, −Σ_n W_nᵀ Σ φ_n w∇I (gain only)
};

/// Stride of the combination's rows along the node columns, and of the grid's padded W: the
/// columns rounded up to whole vectors of every target, a zero column each side.
constexpr int momentCombineStride(int cols)
{
  return (cols + 15) / 16 * 16 + 16;
}
/// Working memory of the combination, in doubles.
constexpr int momentCombineWork(int K, int cols)
{
  return (33 + K * (K + 1) / 2 + 3 * K) * momentCombineStride(cols) + kMomentCellGain * (cols - 1);
}

using MomentKernel = void (*)(MomentKernelArgs&);
using MomentCombine = void (*)(const MomentCombineArgs&);

/// The pyramid's filters on float images (steps in floats), edges replicated: 3×3 Gaussian
/// [1 2 1]²/16 (`row`: w + 2 floats), Sobel / 8 (`rows`: 2(w + 2) floats), 2×2 mean to
/// (w/2)×(h/2).
using BlurKernel = void (*)(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float* row);
using SobelKernel = void (*)(const float* in, size_t istep, float* gx, float* gy, size_t ostep, int w, int h,
                             float* rows);
using DownsampleKernel = void (*)(const float* in, size_t istep, float* out, size_t ostep, int w, int h);
/// The 2×2 mean of the 3×3 Gaussian in one pass ([1 3 3 1]/8 at stride 2 each way, edges
/// replicated) to (w/2)×(h/2), times scale; from 8-bit or float pixels (`row`: w + 2 floats).
using BlurDown8Kernel = void (*)(const unsigned char* in, size_t istep, float* out, size_t ostep, int w, int h,
                                 float scale, float* row);
using BlurDownFKernel = void (*)(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float scale,
                                 float* row);

struct SimdKernels
{
  const char* name;
  MomentKernel accumulate;
  MomentCombine combine;
  BlurKernel blur;
  SobelKernel sobel;
  DownsampleKernel downsample;
  BlurDown8Kernel blur_down8;
  BlurDownFKernel blur_downf;
};
/// The kernels of the target in use (simd.h).
const SimdKernels& activeKernels();

// The kernels of one instruction set, each defined in its own translation unit.
#define HFR_EGOMOTION_DECLARE_KERNELS(ns)                                                                  \
  namespace ns                                                                                             \
  {                                                                                                        \
  void accumulateRows(MomentKernelArgs& a);                                                                \
  void combine(const MomentCombineArgs& a);                                                                \
  void blur(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float* row);            \
  void sobel(const float* in, size_t istep, float* gx, float* gy, size_t ostep, int w, int h, float* rows); \
  void downsample(const float* in, size_t istep, float* out, size_t ostep, int w, int h);                  \
  void blurDown8(const unsigned char* in, size_t istep, float* out, size_t ostep, int w, int h, float scale,  \
                 float* row);                                                                              \
  void blurDownF(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float scale,         \
                 float* row);                                                                              \
  }
HFR_EGOMOTION_DECLARE_KERNELS(generic)
#if defined(HFR_EGOMOTION_X86_KERNELS)
HFR_EGOMOTION_DECLARE_KERNELS(avx2)
HFR_EGOMOTION_DECLARE_KERNELS(avx512)
#endif
#undef HFR_EGOMOTION_DECLARE_KERNELS
}  // namespace detail
}  // namespace hfr_egomotion
