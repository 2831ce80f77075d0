#include "moment_accumulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

namespace hfr_egomotion
{
namespace detail
{
namespace
{
constexpr int kCol = 17;   // per-column accumulators: 9 P, 4 Q, pixels, textured, Dt², weight
constexpr int kRow = 6;    // per-row pixel data: gx, gy, Dt, valid, |u_translation|², zeros
constexpr int kCell = 35;  // per cell: 27 P sums, 8 Q sums
}  // namespace

void MomentLayout::build(const BasisFlowField& basis, int level)
{
  const double s = std::ldexp(1.0, level);
  w = basis.imageWidth() >> level;
  h = basis.imageHeight() >> level;
  cols = basis.gridCols();
  rows = basis.gridRows();
  k = basis.numDofs();
  const double sx = basis.nodeX(1), sy = basis.nodeY(1);
  // The same cell and in-cell coordinates as BasisFlowField::sample at the pixel centres.
  auto locate = [](double p, double step, int n, int& cell, float& t) {
    const double g = std::clamp(p / step, 0.0, n - 1.0);
    cell = std::min(static_cast<int>(g), n - 2);
    t = static_cast<float>(g - cell);
  };
  col_cell.resize(static_cast<size_t>(w));
  col_a.resize(static_cast<size_t>(w));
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
  const float inv_s = static_cast<float>(1.0 / s);
  nodes = basis.data();
  for (float& v : nodes)
    v *= inv_s;
}

void MomentScratch::resize(const MomentLayout& L)
{
  if (col.size() < static_cast<size_t>(kCol * L.w))
    col.assign(static_cast<size_t>(kCol * L.w), 0.f);
  if (row.size() < static_cast<size_t>(kRow * L.w) + 4 * static_cast<size_t>(L.cols))
    row.assign(static_cast<size_t>(kRow * L.w) + 4 * static_cast<size_t>(L.cols), 0.f);
  if (nodeflow.size() < static_cast<size_t>(L.cols) * L.rows * 4)
    nodeflow.assign(static_cast<size_t>(L.cols) * L.rows * 4, 0.f);
  const size_t cells = static_cast<size_t>(L.cols - 1) * (L.rows - 1) * kCell;
  if (cell.size() < cells)
    cell.assign(cells, 0.0);
}

namespace
{
struct RowWeights
{
  float bb0, bb1, bb2, b0, b1;  // (1−b)², (1−b)b, b², 1−b, b of the row
};

inline float robustWeight(const MomentInput& in, float gx, float gy, float dt, float flow_var)
{
  const float inv_j = 1.f / (flow_var * (gx * gx + gy * gy) + in.si2);
  const float e2 = dt * dt * inv_j * in.inv_c2;
  if (in.loss == RobustLoss::Cauchy)
    return 1.f / (1.f + e2);
  if (in.loss == RobustLoss::Tukey)
    return e2 < 1.f ? (1.f - e2) * (1.f - e2) : 0.f;
  return 1.f;
}

// Four lanes of floats (GCC/Clang vector extensions: SSE2 on x86-64, NEON on ARM).
typedef float v4 __attribute__((vector_size(16)));
inline v4 load4(const float* p)
{
  v4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
inline void add4(float* p, v4 v)
{
  v4 o;
  std::memcpy(&o, p, sizeof(o));
  o += v;
  std::memcpy(p, &o, sizeof(o));
}

// The elementwise part: one row's pixels into the per-column accumulators, four columns at a
// time, then the remaining columns one by one (the same arithmetic).
template <RobustLoss Loss, typename T>
inline void pixelAccumulate(const T gx, const T gy, const T dt, const T val, const T rvc, const T ut2, float su2,
                            float si2, float tex2, float inv_c2, const RowWeights& rw, float* const* acc, int c)
{
  const T grad2 = gx * gx + gy * gy;
  const T fv = su2 + rvc * ut2;
  const T inv_j = 1.f / (fv * grad2 + si2);
  T wt = inv_j * 0.f + 1.f;
  if (Loss == RobustLoss::Cauchy)
    wt = 1.f / (1.f + dt * dt * inv_j * inv_c2);
  else if (Loss == RobustLoss::Tukey)
  {
    const T e2 = dt * dt * inv_j * inv_c2;
    const T t = 1.f - e2;
    wt = e2 < 1.f ? t * t : t * 0.f;
  }
  const T ww = inv_j * wt * val;
  const T pxx = ww * gx * gx, pxy = ww * gx * gy, pyy = ww * gy * gy;
  const T qx = ww * gx * dt, qy = ww * gy * dt;
  const T terms[17] = { pxx * rw.bb0, pxy * rw.bb0, pyy * rw.bb0, pxx * rw.bb1, pxy * rw.bb1, pyy * rw.bb1,
                        pxx * rw.bb2, pxy * rw.bb2, pyy * rw.bb2, qx * rw.b0,   qy * rw.b0,   qx * rw.b1,
                        qy * rw.b1,   val,          grad2 >= tex2 ? val : val * 0.f, val * dt * dt, val * wt };
  for (int q = 0; q < 17; ++q)
  {
    if constexpr (std::is_same<T, float>::value)
      acc[q][c] += terms[q];
    else
      add4(acc[q] + c, terms[q]);
  }
}

template <RobustLoss Loss>
void rowAccumulate(const MomentInput& in, const RowWeights& rw, const float* rv, MomentScratch& s, int c0, int c1,
                   int w)
{
  const float* gxr = s.row.data();
  const float* gyr = gxr + w;
  const float* dtr = gyr + w;
  const float* valr = dtr + w;
  const float* utr = valr + w;
  float* acc[17];
  for (int q = 0; q < 17; ++q)
    acc[q] = s.col.data() + static_cast<size_t>(q) * w;
  int c = c0;
  for (; c + 4 <= c1; c += 4)
    pixelAccumulate<Loss, v4>(load4(gxr + c), load4(gyr + c), load4(dtr + c), load4(valr + c), load4(rv + c),
                              load4(utr + c), in.su2, in.si2, in.tex2, in.inv_c2, rw, acc, c);
  for (; c < c1; ++c)
    pixelAccumulate<Loss, float>(gxr[c], gyr[c], dtr[c], valr[c], rv[c], utr[c], in.su2, in.si2, in.tex2, in.inv_c2,
                                 rw, acc, c);
}

// Adds the column accumulators of cell row j into the cells' sums and clears them.
void flush(const MomentLayout& L, int j, int c0, int c1, MomentScratch& s)
{
  const int w = L.w;
  float* col = s.col.data();
  for (int i = 0; i < L.cols - 1; ++i)
  {
    const int a0 = std::max(c0, L.cell_begin[static_cast<size_t>(i)]);
    const int a1 = std::min(c1, L.cell_begin[static_cast<size_t>(i + 1)]);
    if (a0 >= a1)
      continue;
    double acc[kCell] = {};
    for (int c = a0; c < a1; ++c)
    {
      const float a = L.col_a[static_cast<size_t>(c)], A0 = 1.f - a;
      const float AA[3] = { A0 * A0, A0 * a, a * a }, A[2] = { A0, a };
      for (int aa = 0; aa < 3; ++aa)
        for (int q = 0; q < 9; ++q)
          acc[aa * 9 + q] += static_cast<double>(col[q * w + c] * AA[aa]);
      for (int x = 0; x < 2; ++x)
        for (int q = 0; q < 4; ++q)
          acc[27 + x * 4 + q] += static_cast<double>(col[(9 + q) * w + c] * A[x]);
    }
    double* cell = &s.cell[(static_cast<size_t>(j) * (L.cols - 1) + i) * kCell];
    for (int m = 0; m < kCell; ++m)
      cell[m] += acc[m];
  }
  double sums[4] = {};
  for (int q = 0; q < 4; ++q)
    for (int c = c0; c < c1; ++c)
      sums[q] += col[(13 + q) * w + c];
  s.pixels += sums[0];
  s.textured += sums[1];
  s.dt2 += sums[2];
  s.wsum += sums[3];
  std::fill(s.col.begin(), s.col.begin() + kCol * w, 0.f);
}
}  // namespace

void accumulateMoments(const MomentInput& in, MomentScratch& s)
{
  const MomentLayout& L = *in.layout;
  const int w = L.w, h = L.h, K = L.k, B = in.border;
  const int c0 = B, c1 = w - B;
  std::fill(s.cell.begin(), s.cell.end(), 0.0);
  std::fill(s.col.begin(), s.col.begin() + kCol * w, 0.f);
  s.pixels = s.textured = s.dt2 = s.wsum = 0.0;
  float* gxr = s.row.data();
  float* gyr = gxr + w;
  float* dtr = gyr + w;
  float* valr = dtr + w;
  float* utr = valr + w;
  const float* zeros = utr + w;  // never written: the basis uncertainty of a basis without one
  float* nodeflow = utr + 2 * w;  // per node column of the current row: u, v, translational u, v
  if (in.warp)
  {
    // Per node: the flow of the current estimate and of its translational part (level px).
    for (int n = 0; n < L.cols * L.rows; ++n)
    {
      const float* Wn = &L.nodes[static_cast<size_t>(n) * 2 * K];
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
  }
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  const cv::Mat &cb = in.cur->blurred, &cgx = in.cur->gx, &cgy = in.cur->gy;
  const size_t cstep = cb.step1();
  int current = -1;
  for (int r = in.r0; r < in.r1; ++r)
  {
    const int j = L.row_cell[static_cast<size_t>(r)];
    if (j != current)
    {
      if (current >= 0)
        flush(L, current, c0, c1, s);
      current = j;
    }
    const float b = L.row_b[static_cast<size_t>(r)], B0 = 1.f - b;
    const float bb0 = B0 * B0, bb1 = B0 * b, bb2 = b * b;
    const float* pb = in.prev->blurred.ptr<float>(r);
    const float* pgx = in.prev->gx.ptr<float>(r);
    const float* pgy = in.prev->gy.ptr<float>(r);
    if (!in.warp)
    {
      const float* qb = cb.ptr<float>(r);
      const float* qgx = cgx.ptr<float>(r);
      const float* qgy = cgy.ptr<float>(r);
      for (int c = c0; c < c1; ++c)
      {
        gxr[c] = 0.5f * (pgx[c] + qgx[c]);
        gyr[c] = 0.5f * (pgy[c] + qgy[c]);
        dtr[c] = qb[c] - pb[c];
        valr[c] = 1.f;
        utr[c] = 0.f;
      }
    }
    else
    {
      // The nodes' flows W_n y (computed once per pass) interpolated to this row.
      const float* n0 = &s.nodeflow[static_cast<size_t>(j) * L.cols * 4];
      const float* n1 = n0 + static_cast<size_t>(L.cols) * 4;
      for (int q = 0; q < 4 * L.cols; ++q)
        nodeflow[q] = B0 * n0[q] + b * n1[q];
      for (int c = c0; c < c1; ++c)
      {
        const int i = L.col_cell[static_cast<size_t>(c)];
        const float a = L.col_a[static_cast<size_t>(c)], A0 = 1.f - a;
        const float* f = &nodeflow[4 * i];
        const float u = A0 * f[0] + a * f[4], v = A0 * f[1] + a * f[5];
        const float ut = A0 * f[2] + a * f[6], vt = A0 * f[3] + a * f[7];
        utr[c] = ut * ut + vt * vt;
        const float xs = c + u, ys = r + v;
        if (!(xs >= 0.f && xs <= xmax && ys >= 0.f && ys <= ymax))
        {
          gxr[c] = gyr[c] = dtr[c] = valr[c] = 0.f;
          continue;
        }
        const BilinearTap sample(xs, ys, w, h, cstep);
        gxr[c] = 0.5f * (pgx[c] + sample(cgx));
        gyr[c] = 0.5f * (pgy[c] + sample(cgy));
        dtr[c] = sample(cb) - pb[c];
        valr[c] = 1.f;
      }
    }
    // Per pixel: weight, products, and the column accumulators (elementwise over the row).
    const float* rv = in.relvar ? in.relvar + static_cast<size_t>(r) * w : zeros;
    const RowWeights rw{ bb0, bb1, bb2, B0, b };
    switch (in.loss)
    {
      case RobustLoss::Cauchy: rowAccumulate<RobustLoss::Cauchy>(in, rw, rv, s, c0, c1, w); break;
      case RobustLoss::Tukey: rowAccumulate<RobustLoss::Tukey>(in, rw, rv, s, c0, c1, w); break;
      default: rowAccumulate<RobustLoss::L2>(in, rw, rv, s, c0, c1, w); break;
    }
    if (in.weights)
    {
      // The robust weight of each pixel used (recomputed: it keeps the loop above store-free).
      float* wout = in.weights + static_cast<size_t>(r) * w;
      for (int c = c0; c < c1; ++c)
        if (valr[c] > 0.f)
          wout[c] = robustWeight(in, gxr[c], gyr[c], dtr[c], in.su2 + rv[c] * utr[c]);
    }
  }
  if (current >= 0)
    flush(L, current, c0, c1, s);
}

void combineMoments(const MomentLayout& L, const std::vector<MomentScratch>& bands, int nbands, double* H, double* b,
                    std::vector<double>& np)
{
  const int K = L.k, nc = L.cols - 1, nr = L.rows - 1, nodes = L.cols * L.rows;
  // Node-pair moments M_{nn'} (9 neighbour slots × 3) and V_n (2) per node.
  np.assign(static_cast<size_t>(nodes) * 29, 0.0);
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nc; ++i)
    {
      double cell[kCell] = {};
      for (int t = 0; t < nbands; ++t)
      {
        const double* c = &bands[static_cast<size_t>(t)].cell[(static_cast<size_t>(j) * nc + i) * kCell];
        for (int m = 0; m < kCell; ++m)
          cell[m] += c[m];
      }
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x)
        {
          const int n = (j + y) * L.cols + (i + x);
          double* p = &np[static_cast<size_t>(n) * 29];
          for (int y2 = 0; y2 < 2; ++y2)
            for (int x2 = 0; x2 < 2; ++x2)
            {
              const int aa = x == x2 ? 2 * x : 1, bb = y == y2 ? 2 * y : 1;
              const int slot = (x2 - x + 1) + 3 * (y2 - y + 1);
              for (int k = 0; k < 3; ++k)
                p[slot * 3 + k] += cell[(aa * 3 + bb) * 3 + k];
            }
          p[27] += cell[27 + x * 4 + y * 2];
          p[28] += cell[27 + x * 4 + y * 2 + 1];
        }
    }
  const int NH = K * (K + 1) / 2;
  std::fill(H, H + NH, 0.0);
  std::fill(b, b + K, 0.0);
  double T[2][6];
  for (int jn = 0; jn < L.rows; ++jn)
    for (int in = 0; in < L.cols; ++in)
    {
      const int n = jn * L.cols + in;
      const double* p = &np[static_cast<size_t>(n) * 29];
      std::fill(&T[0][0], &T[0][0] + 12, 0.0);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const int i2 = in + dx, j2 = jn + dy;
          if (i2 < 0 || j2 < 0 || i2 >= L.cols || j2 >= L.rows)
            continue;
          const double* m = &p[((dx + 1) + 3 * (dy + 1)) * 3];
          if (m[0] == 0.0 && m[1] == 0.0 && m[2] == 0.0)
            continue;
          const float* W2 = &L.nodes[(static_cast<size_t>(j2) * L.cols + i2) * 2 * K];
          for (int q = 0; q < K; ++q)
          {
            T[0][q] += m[0] * W2[2 * q] + m[1] * W2[2 * q + 1];
            T[1][q] += m[1] * W2[2 * q] + m[2] * W2[2 * q + 1];
          }
        }
      const float* W1 = &L.nodes[static_cast<size_t>(n) * 2 * K];
      int idx = 0;
      for (int pdof = 0; pdof < K; ++pdof)
      {
        for (int q = 0; q <= pdof; ++q)
          H[idx++] += W1[2 * pdof] * T[0][q] + W1[2 * pdof + 1] * T[1][q];
        b[pdof] -= W1[2 * pdof] * p[27] + W1[2 * pdof + 1] * p[28];
      }
    }
}
}  // namespace detail
}  // namespace hfr_egomotion
