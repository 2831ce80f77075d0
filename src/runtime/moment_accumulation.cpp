#include "moment_accumulation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

#include "hfr_egomotion/runtime/simd.h"

namespace hfr_egomotion
{
namespace
{
struct SimdTarget
{
  detail::SimdKernels k;
  bool (*supported)();
};

#if defined(__x86_64__) || defined(_M_X64)
constexpr const char* kBaselineName = "sse2";
#elif defined(__aarch64__) || defined(__ARM_NEON)
constexpr const char* kBaselineName = "neon";
#else
constexpr const char* kBaselineName = "generic";
#endif

bool always()
{
  return true;
}

const std::vector<SimdTarget>& simdTargets()
{
  static const std::vector<SimdTarget> targets = [] {
#define HFR_KERNELS(ns, name)                                                                                \
  detail::SimdKernels                                                                                        \
  {                                                                                                          \
    name, &detail::ns::accumulateRows, &detail::ns::combine, &detail::ns::blur, &detail::ns::sobel,          \
        &detail::ns::downsample, &detail::ns::blurDown8, &detail::ns::blurDownF                              \
  }
    std::vector<SimdTarget> t{ { HFR_KERNELS(generic, kBaselineName), &always } };
#if defined(HFR_EGOMOTION_X86_KERNELS)
    __builtin_cpu_init();
    t.push_back({ HFR_KERNELS(avx2, "avx2"),
                  [] { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); } });
    t.push_back({ HFR_KERNELS(avx512, "avx512"), [] { return __builtin_cpu_supports("avx512f") != 0; } });
#endif
#undef HFR_KERNELS
    return t;
  }();
  return targets;
}

// The widest supported target, or the one HFR_EGOMOTION_SIMD names.
size_t initialTarget()
{
  const auto& t = simdTargets();
  size_t best = 0;
  for (size_t i = 0; i < t.size(); ++i)
    if (t[i].supported())
      best = i;
  if (const char* env = std::getenv("HFR_EGOMOTION_SIMD"))
  {
    const std::string want = env == std::string("generic") ? kBaselineName : env;
    for (size_t i = 0; i < t.size(); ++i)
      if (want == t[i].k.name && t[i].supported())
        return i;
    std::cerr << "hfr_egomotion: HFR_EGOMOTION_SIMD=" << env << " is not available on this CPU or build; using "
              << t[best].k.name << "\n";
  }
  return best;
}

std::atomic<size_t>& currentTarget()
{
  static std::atomic<size_t> current(initialTarget());
  return current;
}
}  // namespace

std::vector<std::string> availableSimdTargets()
{
  std::vector<std::string> out;
  for (const SimdTarget& t : simdTargets())
    if (t.supported())
      out.push_back(t.k.name);
  return out;
}

std::string simdTarget()
{
  return simdTargets()[currentTarget().load()].k.name;
}

bool setSimdTarget(const std::string& name)
{
  const std::string want = name == "generic" ? kBaselineName : name;
  const auto& t = simdTargets();
  for (size_t i = 0; i < t.size(); ++i)
    if (want == t[i].k.name && t[i].supported())
    {
      currentTarget().store(i);
      return true;
    }
  return false;
}

namespace detail
{
const SimdKernels& activeKernels()
{
  return simdTargets()[currentTarget().load(std::memory_order_relaxed)].k;
}


void MomentLayout::build(const BasisFlowField& basis, int level, int block_px)
{
  const double s = std::ldexp(1.0, level);
  w = basis.imageWidth() >> level;
  h = basis.imageHeight() >> level;
  cols = basis.gridCols();
  rows = basis.gridRows();
  k = basis.numDofs();
  const double sx = basis.nodeX(1), sy = basis.nodeY(1);
  node_sx = sx;
  node_sy = sy;
  // The same cell and in-cell coordinates as BasisFlowField::sample at the pixel centres.
  auto locate = [](double p, double step, int n, int& cell, float& t) {
    const GridCoordinate q = gridCoordinate(p, step, n);
    cell = q.cell;
    t = static_cast<float>(q.frac);
  };
  col_cell.resize(static_cast<size_t>(w));
  col_a.assign(static_cast<size_t>(w + kMomentPad), 0.f);  // padded: read by whole vectors
  row_cell.resize(static_cast<size_t>(h));
  row_b.resize(static_cast<size_t>(h));
  for (int c = 0; c < w; ++c)
    locate((c + 0.5) * s - 0.5, sx, cols, col_cell[static_cast<size_t>(c)], col_a[static_cast<size_t>(c)]);
  for (int r = 0; r < h; ++r)
    locate((r + 0.5) * s - 0.5, sy, rows, row_cell[static_cast<size_t>(r)], row_b[static_cast<size_t>(r)]);
  cell_begin.assign(static_cast<size_t>(cols), w);
  for (int c = w - 1; c >= 0; --c)
    cell_begin[static_cast<size_t>(col_cell[static_cast<size_t>(c)])] = c;
  for (int i = cols - 3; i >= 0; --i)  // cells no column falls in start where the next one does
    cell_begin[static_cast<size_t>(i)] = std::min(cell_begin[static_cast<size_t>(i)], cell_begin[static_cast<size_t>(i + 1)]);
  cw = w + kMomentPad;
  col_weights.assign(static_cast<size_t>(5 * cw), 0.f);
  for (int c = 0; c < w; ++c)
  {
    const float a = col_a[static_cast<size_t>(c)], A0 = 1.f - a;
    const float wt[5] = { A0 * A0, A0 * a, a * a, A0, a };
    for (int k = 0; k < 5; ++k)
      col_weights[static_cast<size_t>(k * cw + c)] = wt[k];
  }
  this->level = level;
  this->block_px = block_px;
  bcols = brows = bstride = 0;
  col_block.clear();
  row_block.clear();
  block_begin.clear();
  block_cx.clear();
  block_cy.clear();
  block_w.clear();
  block_w_soa.clear();
  if (block_px <= 0)
  {
    setNodes(basis);
    return;
  }
  // Each cell's pixels along an axis (contiguous, as the cell index grows with the pixel) split
  // into the fewest near-equal runs of at most block_px; each run's centre in this level's pixels.
  auto split = [block_px](const std::vector<int>& cell_of, std::vector<int>& block_of, std::vector<int>& begin,
                          std::vector<double>& centre) {
    const int n = static_cast<int>(cell_of.size());
    block_of.resize(static_cast<size_t>(n));
    for (int p0 = 0; p0 < n;)
    {
      int p1 = p0;
      while (p1 < n && cell_of[static_cast<size_t>(p1)] == cell_of[static_cast<size_t>(p0)])
        ++p1;
      const int len = p1 - p0, nb = (len + block_px - 1) / block_px;
      for (int t = 0; t < nb; ++t)
      {
        const int b0 = p0 + len * t / nb, b1 = p0 + len * (t + 1) / nb;
        for (int q = b0; q < b1; ++q)
          block_of[static_cast<size_t>(q)] = static_cast<int>(begin.size());
        begin.push_back(b0);
        centre.push_back(0.5 * (b0 + b1 - 1));
      }
      p0 = p1;
    }
    begin.push_back(n);
  };
  std::vector<int> row_begin;
  split(col_cell, col_block, block_begin, block_cx);
  split(row_cell, row_block, row_begin, block_cy);
  bcols = static_cast<int>(block_cx.size());
  brows = static_cast<int>(block_cy.size());
  bstride = blockStride(bcols * brows);
  setNodes(basis);
}

void MomentLayout::setNodes(const BasisFlowField& basis)
{
  const double s = std::ldexp(1.0, level);
  const float inv_s = static_cast<float>(1.0 / s);
  nodes = basis.data();
  for (float& v : nodes)
    v *= inv_s;
  const size_t S = static_cast<size_t>(momentCombineStride(cols));
  w_soa.assign(static_cast<size_t>(rows) * 2 * k * S, 0.0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
      for (int d = 0; d < k; ++d)
        for (int c = 0; c < 2; ++c)
          w_soa[(static_cast<size_t>(j) * 2 * k + c * k + d) * S + 1 + i] =
              nodes[(static_cast<size_t>(j) * cols + i) * 2 * k + 2 * d + c];
  if (block_px <= 0)
    return;
  const int nb = bcols * brows;
  block_w.resize(static_cast<size_t>(nb) * 2 * k);
  block_w_soa.assign(static_cast<size_t>(2 * k) * bstride, 0.0);
  for (int j = 0; j < brows; ++j)
    for (int i = 0; i < bcols; ++i)
    {
      const int n = j * bcols + i;
      float* o = &block_w[static_cast<size_t>(n) * 2 * k];
      const double x = (block_cx[static_cast<size_t>(i)] + 0.5) * s - 0.5;
      basis.sample(x, (block_cy[static_cast<size_t>(j)] + 0.5) * s - 0.5, o);
      for (int q = 0; q < 2 * k; ++q)
        o[q] *= inv_s;
      for (int d = 0; d < k; ++d)
        for (int c = 0; c < 2; ++c)
          block_w_soa[static_cast<size_t>(c * k + d) * bstride + n] = o[2 * d + c];
    }
}

size_t MomentLayout::sums(bool gain) const
{
  return block_px > 0 ? static_cast<size_t>(gain ? kBlockColGain : kBlockCol) * bstride
                      : static_cast<size_t>(cols - 1) * (rows - 1) * (gain ? kMomentCellGain : kMomentCell);
}

void MomentLayout::blockBasisPerPixel(std::vector<float>& out) const
{
  const size_t k2 = static_cast<size_t>(2 * k);
  out.resize(static_cast<size_t>(w) * h * k2);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
    {
      const size_t n = static_cast<size_t>(row_block[static_cast<size_t>(r)]) * bcols + col_block[static_cast<size_t>(c)];
      std::copy(&block_w[n * k2], &block_w[n * k2] + k2, &out[(static_cast<size_t>(r) * w + c) * k2]);
    }
}

void MomentScratch::resize(const MomentLayout& L)
{
  if (col.size() < static_cast<size_t>(kMomentColGain * L.cw))
    col.assign(static_cast<size_t>(kMomentColGain * L.cw), 0.f);
  const int cols = std::max(L.cols, L.bcols + 1);
  if (row.size() < static_cast<size_t>(4 * cols + 7 * L.cw))
    row.assign(static_cast<size_t>(4 * cols + 7 * L.cw), 0.f);
  // The blocks' warped pass: a record per vector (at most cw / 4 + 1, moment_kernel.inc), then two
  // ints per block (at most one block per column).
  const size_t vecs = static_cast<size_t>(kBlockVecRecord) * (L.cw / 4 + 1) + 2 * static_cast<size_t>(L.cw);
  if (vec.size() < vecs)
    vec.assign(vecs, 0);
  const size_t flows = std::max(static_cast<size_t>(L.cols) * L.rows, static_cast<size_t>(L.bcols) * L.brows) * 4;
  if (nodeflow.size() < flows)
    nodeflow.assign(flows, 0.f);
  if (gridflow.size() < static_cast<size_t>(L.cols) * L.rows * 4)
    gridflow.assign(static_cast<size_t>(L.cols) * L.rows * 4, 0.f);
  // Padded: the cells' sums are added by whole vectors (the last one's lanes past it are zero).
  const size_t cells = L.sums(true) + kMomentPad;
  if (cell.size() < cells)
    cell.assign(cells, 0.f);
}

void accumulateMoments(const MomentInput& in, MomentScratch& s)
{
  const MomentLayout& L = *in.layout;
  const int K = L.k;
  const bool blocks = L.block_px > 0;
  std::fill(s.cell.begin(), s.cell.begin() + L.sums(in.gain) + kMomentPad, 0.f);
  std::fill(s.col.begin(), s.col.begin() + (in.gain ? kMomentColGain : kMomentCol) * L.cw, 0.f);
  if (in.warp)
  {
    // Per node (per block): the flow of the current estimate and of its translational part (level px).
    const float* W = blocks ? L.block_w.data() : L.nodes.data();
    for (int n = 0; n < (blocks ? L.bcols * L.brows : L.cols * L.rows); ++n)
    {
      const float* Wn = W + static_cast<size_t>(n) * 2 * K;
      float u = 0.f, v = 0.f, ut = 0.f, vt = 0.f;
      for (int d = 0; d < K; ++d)
      {
        u += Wn[2 * d] * in.y[d];
        v += Wn[2 * d + 1] * in.y[d];
      }
      for (int q = 0; q < in.ntrans; ++q)
      {
        const int d = in.trans[q];
        ut += Wn[2 * d] * in.y[d];
        vt += Wn[2 * d + 1] * in.y[d];
      }
      float* f = &s.nodeflow[static_cast<size_t>(n) * 4];
      f[0] = u;
      f[1] = v;
      f[2] = ut;
      f[3] = vt;
    }
    if (in.warp_steps > 0)
    {
      // The warp follows the field along each point's path (NodeFlowField): each node's
      // displacement over the frame in place of its flow; a block's is the nodes' displacements
      // at its centre, bilinearly, as its flow is theirs.
      const int nodes = L.cols * L.rows, K2 = 2 * K;
      const double sc = std::ldexp(1.0, L.level);
      for (int n = 0; n < nodes; ++n)
      {
        const float* Wn = &L.nodes[static_cast<size_t>(n) * K2];
        float u = 0.f, v = 0.f;
        for (int d = 0; d < K; ++d)
        {
          u += Wn[2 * d] * in.y[d];
          v += Wn[2 * d + 1] * in.y[d];
        }
        s.gridflow[4 * static_cast<size_t>(n)] = u;
        s.gridflow[4 * static_cast<size_t>(n) + 1] = v;
      }
      NodeFlowField field;
      field.uv = s.gridflow.data();
      field.stride = 4;
      field.cols = L.cols;
      field.rows = L.rows;
      field.step_x = L.node_sx;
      field.step_y = L.node_sy;
      field.scale = sc;
      for (int n = 0; n < nodes; ++n)
      {
        double dx, dy;
        field.displacement((n % L.cols) * L.node_sx, (n / L.cols) * L.node_sy, in.warp_steps, dx, dy);
        s.gridflow[4 * static_cast<size_t>(n) + 2] = static_cast<float>(dx / sc);
        s.gridflow[4 * static_cast<size_t>(n) + 3] = static_cast<float>(dy / sc);
      }
      if (blocks)
      {
        field.uv = s.gridflow.data() + 2;
        field.scale = 1.0;
        for (int n = 0; n < L.bcols * L.brows; ++n)
        {
          double u, v;
          field.at((L.block_cx[static_cast<size_t>(n % L.bcols)] + 0.5) * sc - 0.5,
                   (L.block_cy[static_cast<size_t>(n / L.bcols)] + 0.5) * sc - 0.5, u, v);
          s.nodeflow[static_cast<size_t>(n) * 4] = static_cast<float>(u);
          s.nodeflow[static_cast<size_t>(n) * 4 + 1] = static_cast<float>(v);
        }
      }
      else
        for (int n = 0; n < nodes; ++n)
        {
          s.nodeflow[static_cast<size_t>(n) * 4] = s.gridflow[4 * static_cast<size_t>(n) + 2];
          s.nodeflow[static_cast<size_t>(n) * 4 + 1] = s.gridflow[4 * static_cast<size_t>(n) + 3];
        }
    }
  }
  for (const PyramidLevel* p : { in.prev, in.cur })
    if (p->gx.step1() != p->blurred.step1() || p->gy.step1() != p->blurred.step1())
      throw std::invalid_argument("a pyramid level's blurred image and gradients must have the same row step");
  MomentKernelArgs a{};
  a.w = L.w;
  a.h = L.h;
  a.cols = blocks ? L.bcols + 1 : L.cols;
  a.rows = blocks ? L.brows + 1 : L.rows;
  a.c0 = in.border;
  a.c1 = L.w - in.border;
  a.r0 = in.r0;
  a.r1 = in.r1;
  a.col_cell = blocks ? L.col_block.data() : L.col_cell.data();
  a.row_cell = blocks ? L.row_block.data() : L.row_cell.data();
  a.row_b = L.row_b.data();
  a.cell_begin = blocks ? L.block_begin.data() : L.cell_begin.data();
  a.blocks = blocks ? 1 : 0;
  a.block_stride = L.bstride;
  a.col_weights = L.col_weights.data();
  a.col_a = L.col_a.data();
  a.pb = in.prev->blurred.ptr<float>();
  a.pgx = in.prev->gx.ptr<float>();
  a.pgy = in.prev->gy.ptr<float>();
  a.cb = in.cur->blurred.ptr<float>();
  a.cgx = in.cur->gx.ptr<float>();
  a.cgy = in.cur->gy.ptr<float>();
  a.pstep = in.prev->blurred.step1();
  a.cstep = in.cur->blurred.step1();
  a.relvar = in.relvar;
  a.su2 = in.su2;
  a.si2 = in.si2;
  a.tex2 = in.tex2;
  a.inv_c2 = in.inv_c2;
  a.loss = in.loss == RobustLoss::Cauchy ? 1 : in.loss == RobustLoss::Tukey ? 2 : 0;
  a.nodeflow = in.warp ? s.nodeflow.data() : nullptr;
  a.gain = in.gain ? 1 : 0;
  a.ga = in.ga;
  a.gb = in.gb;
  a.weights = in.weights;
  a.cw = L.cw;
  a.col = s.col.data();
  a.row = s.row.data();
  a.vec = s.vec.data();
  a.cell = s.cell.data();
  activeKernels().accumulate(a);
  s.pixels = a.pixels;
  s.textured = a.textured;
  s.dt2 = a.dt2;
  s.wsum = a.wsum;
  for (int q = 0; q < 5; ++q)
    s.gain_sums[q] = a.gain_sums[q];
}

void combineMoments(const MomentLayout& L, const std::vector<MomentScratch>& bands, int nbands, bool gain, double* H,
                    double* b, double* Hg, double* Ho, std::vector<float>& np, std::vector<double>& work)
{
  // The bands' cell sums, added in band order.
  const bool blocks = L.block_px > 0;
  const float* cells = bands[0].cell.data();
  if (nbands > 1)
  {
    const size_t n = L.sums(gain);
    np.assign(cells, cells + n);
    for (int t = 1; t < nbands; ++t)
    {
      const float* c = bands[static_cast<size_t>(t)].cell.data();
      for (size_t m = 0; m < n; ++m)
        np[m] += c[m];
    }
    cells = np.data();
  }
  const int K = L.k;
  work.resize(static_cast<size_t>(momentCombineWork(K, L.cols)));
  MomentCombineArgs a{};
  a.cols = L.cols;
  a.rows = L.rows;
  a.k = K;
  a.gain = gain ? 1 : 0;
  a.cells = cells;
  a.w_soa = L.w_soa.data();
  a.block_w = blocks ? L.block_w_soa.data() : nullptr;
  a.blocks = L.bcols * L.brows;
  a.block_stride = L.bstride;
  a.work = work.data();
  a.H = H;
  a.b = b;
  a.Hg = Hg;
  a.Ho = Ho;
  activeKernels().combine(a);
}
}  // namespace detail
}  // namespace hfr_egomotion
