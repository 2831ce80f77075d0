// Normal equations of the estimator from per-cell moments of the gradients (internal to the
// core library).
//
// W lives on a coarse grid and is sampled bilinearly: at a pixel of cell (i, j) with in-cell
// coordinates (a, b), W(x) = Σ_n φ_n W_n over the cell's four corner nodes n = (i + x, j + y),
// φ = A_x B_y with A_0 = 1 − a, A_1 = a, B_0 = 1 − b, B_1 = b. With per-pixel weight w,
// gradient g = ∇Iᵀ W(x) and residual Dt,
//   H = Σ_i w gᵀg = Σ_{n,n'} W_nᵀ M_{nn'} W_n',   M_{nn'} = Σ_i w φ_n φ_n' ∇I ∇Iᵀ  (2×2),
//   b = −Σ_i w gᵀ Dt = −Σ_n W_nᵀ V_n,               V_n = Σ_i w φ_n ∇I Dt         (2),
// exactly. φ_n φ_n' = (A_x A_x')(B_y B_y') takes three values in a (A_0², A_0 A_1, A_1²) and
// three in b, so a cell needs 3 × 3 × 3 sums of {IxIx, IxIy, IyIy} and 2 × 2 × 2 of {IxDt, IyDt}.
// b is constant along a row and a along a column: per-column accumulators over the rows of a
// cell row (elementwise, so they vectorise), reduced across each cell's columns when the cell
// row ends. The pixels' flows for warping are the same bilinear interpolation of the nodes'
// flows W_n y. Nothing of size h·w·2K is read per frame. The per-row pass is moment_kernel.inc,
// built per instruction set.
//
// With W constant per block (EstimatorConfig::basis_block_px: blocks of at most B×B pixels,
// each within one cell, W_c the bilinear W at the block's centre),
//   H = Σ_c W_cᵀ M_c W_c,  M_c = Σ_{i∈c} w ∇I ∇Iᵀ,   b = −Σ_c W_cᵀ V_c,  V_c = Σ_{i∈c} w ∇I Dt:
// five sums per pixel, and the warped pass's flow W_c y is constant per block.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/gradients.h"
#include "moment_kernel.h"

namespace hfr_egomotion
{
namespace detail
{
/// Grid geometry of one pyramid level.
struct MomentLayout
{
  int level = 0;
  int w = 0, h = 0;        ///< level image size
  int cols = 0, rows = 0;  ///< grid nodes
  double node_sx = 1, node_sy = 1;  ///< node spacing, full-resolution pixels
  int k = 0;
  int cw = 0;              ///< stride of the per-column arrays: w + kMomentPad
  std::vector<int> col_cell, row_cell;  ///< cell index of each column and row
  std::vector<float> col_a, row_b;      ///< in-cell coordinates (col_a padded to cw)
  std::vector<float> col_weights;       ///< 5 rows of stride cw: (1−a)², (1−a)a, a², 1−a, a
  std::vector<int> cell_begin;          ///< first column of each cell (cols − 1 cells, + end)
  std::vector<float> nodes;             ///< cols·rows·2K, flows in this level's pixels
  std::vector<double> w_soa;            ///< the same per node row: K rows of u, K of v (momentCombineStride, padded)
  /// W constant per block (block_px > 0): each cell's columns (rows) split into the fewest
  /// near-equal runs of at most block_px.
  int block_px = 0;
  int bcols = 0, brows = 0;             ///< blocks along a row and a column
  int bstride = 0;                      ///< blockStride(bcols·brows)
  std::vector<int> col_block, row_block;  ///< block index of each column and row
  std::vector<int> block_begin;         ///< first column of each block column (bcols, + end)
  std::vector<double> block_cx, block_cy;  ///< block centres along a row and a column, this level's pixels
  std::vector<float> block_w;           ///< bcols·brows·2K: W at each block's centre, this level's pixels
  std::vector<double> block_w_soa;      ///< the same, K rows of u and K of v, of stride bstride
  void build(const BasisFlowField& basis, int level, int block_px = 0);
  /// Refreshes the basis values (nodes, w_soa, block_w, block_w_soa) from a basis of the same
  /// image size and grid, keeping the geometry.
  void setNodes(const BasisFlowField& basis);
  /// Floats of a band's cell (block) sums, with or without the gain's sums.
  size_t sums(bool gain) const;
  /// The per-pixel basis (h·w·2K, as BasisFlowField::sampleLevel) with W constant per block:
  /// the direct sum's input for the same model.
  void blockBasisPerPixel(std::vector<float>& out) const;
};

/// Per-band working memory, allocated once.
struct MomentScratch
{
  std::vector<float> col;       ///< kMomentColGain per-column accumulators of stride cw
  std::vector<float> row;       ///< per-row flows of the warped pass
  std::vector<int> vec;         ///< per vector of a row: the blocks' shared sampling offsets
  std::vector<float> cell;      ///< kMomentCell (kMomentCellGain) sums per cell, + kMomentPad
  std::vector<float> nodeflow;  ///< per node (per block): flow and translational flow of the estimate
  std::vector<float> gridflow;  ///< per node: the estimate's flow and its displacement (warp_steps > 0)
  double pixels = 0, textured = 0, dt2 = 0, wsum = 0;
  double gain_sums[5] = {};     ///< Σ w·{I_prev², I_prev, 1, I_prev·Dt, Dt} (gain compensation)
  void resize(const MomentLayout& L);
};

struct MomentInput
{
  const PyramidLevel* prev;
  const PyramidLevel* cur;
  const MomentLayout* layout;
  const float* relvar;  ///< h·w basis uncertainty, or null
  float su2, si2, tex2;
  int border, r0, r1;
  const float* y;       ///< K
  const int* trans;
  int ntrans;
  RobustLoss loss;
  float inv_c2;
  float* weights;       ///< h·w out, or null
  bool warp;
  int warp_steps;       ///< EstimatorConfig::warp_integration_steps
  bool gain;            ///< gain compensation: Dt = I_cur − (ga·I_prev + gb) and the gain sums
  float ga, gb;
};

/// Accumulates rows [r0, r1) into `s` (its cell sums and counters are zeroed first).
void accumulateMoments(const MomentInput& in, MomentScratch& s);

/// H (K×K, packed lower triangle row by row: (0,0), (1,0), (1,1), …) and b from the bands' sums,
/// added in band order; with `gain`, also Hg and Ho (K each: the gain's and the offset's rows).
/// `np` and `work` are working memory (np: the bands' sum when there are several).
void combineMoments(const MomentLayout& L, const std::vector<MomentScratch>& bands, int nbands, bool gain, double* H,
                    double* b, double* Hg, double* Ho, std::vector<float>& np, std::vector<double>& work);
}  // namespace detail
}  // namespace hfr_egomotion
