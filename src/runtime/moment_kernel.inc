// The per-frame kernels (the moment accumulation's per-row pass and its combination, the
// pyramid's blur, Sobel, 2×2 mean and one-pass blur-and-mean), written once for a vector of HFR_MOMENT_LANES
// floats (GCC vector extensions: vector ?:, __builtin_shuffle and __builtin_convertvector, which
// Clang spells differently) and compiled once per instruction set: included by
// moment_kernel_*.cpp, each with its own compiler flags and namespace (HFR_MOMENT_NAMESPACE).
// Everything here has internal linkage or lives in that namespace, and nothing calls an inline
// function of another header (moment_kernel.h).
//
// Per row: the pixels' gradients, temporal difference and weight, four columns at a time (or
// eight, sixteen), into per-column accumulators weighted by the row's in-cell coordinate b;
// when a cell row ends, each cell's columns are reduced with the a-weights into its 35 sums.
// The warped pass samples the current frame at x + W(x) y bilinearly; where the lanes of a
// vector share their integer offset (the flow changes slowly across the image) the four taps
// are vector loads, elsewhere each lane is sampled on its own. With W constant per block
// (MomentKernelArgs::blocks) a pixel adds five unweighted sums, a block row's flows, offsets and
// weights are set once (blockFlows), and a vector's lanes take their taps from at most four
// groups of shared offsets.
#include "moment_kernel.h"

#ifndef HFR_MOMENT_LANES
#error "HFR_MOMENT_LANES must be defined"
#endif

namespace hfr_egomotion
{
namespace detail
{
namespace HFR_MOMENT_NAMESPACE
{
namespace
{
constexpr int V = HFR_MOMENT_LANES;
// The cells' reduction (flush) works on at most eight columns at a time: cells are about eight
// columns wide at the schedule's levels, and wider vectors would mostly add zeros.
constexpr int VF = V > 8 ? 8 : V;
template <int N>
struct Vec
{
  typedef float f __attribute__((vector_size(4 * N)));
  typedef int i __attribute__((vector_size(4 * N)));
};
typedef Vec<V>::f vf;
typedef Vec<V>::i vi;

template <typename T>
inline T ld(const float* p)
{
  T v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
inline vf ld(const float* p)
{
  return ld<vf>(p);
}
inline void addTo(float* p, vf v)
{
  vf o;
  __builtin_memcpy(&o, p, sizeof(o));
  o += v;
  __builtin_memcpy(p, &o, sizeof(o));
}
// The first n ≤ V floats at p, the other lanes zero: the last vector of a row reads no further
// than the row's accumulated columns (an image may end right after them).
inline vf ldn(const float* p, int n)
{
  if (n >= V)
    return ld(p);
  vf v{};
  __builtin_memcpy(&v, p, sizeof(float) * static_cast<size_t>(n));
  return v;
}
inline vf splat(float s)
{
  return vf{} + s;
}
template <int N>
inline typename Vec<N>::f laneIndex()
{
  typename Vec<N>::f v{};
  for (int l = 0; l < N; ++l)
    v[l] = static_cast<float>(l);
  return v;
}
inline vf laneIndex()
{
  return laneIndex<V>();
}

inline vi laneInt()
{
  vi v{};
  for (int l = 0; l < V; ++l)
    v[l] = l;
  return v;
}

// Lane permutations: GCC's __builtin_shuffle with a run-time index vector. Clang (the fuzzing
// and sanitizer build's compiler) has no such builtin, so there the same permutation is written
// lane by lane.
template <typename T, typename I>
inline T shuffle(T a, I index)
{
#if defined(__clang__)
  constexpr int n = static_cast<int>(sizeof(T) / sizeof(a[0]));
  T r;
  for (int l = 0; l < n; ++l)
    r[l] = a[index[l] % n];
  return r;
#else
  return __builtin_shuffle(a, index);
#endif
}

template <typename T, typename I>
inline T shuffle(T a, T b, I index)
{
#if defined(__clang__)
  constexpr int n = static_cast<int>(sizeof(T) / sizeof(a[0]));
  T r;
  for (int l = 0; l < n; ++l)
  {
    const int k = index[l] % (2 * n);
    r[l] = k < n ? a[k] : b[k - n];
  }
  return r;
#else
  return __builtin_shuffle(a, b, index);
#endif
}

// True when every lane of the mask is set: a tree of log2(V) rotations and ands.
inline bool allLanes(vi m)
{
  for (int s = V / 2; s >= 1; s /= 2)
  {
    vi rot;
    for (int l = 0; l < V; ++l)
      rot[l] = (l + s) % V;
    m &= shuffle(m, rot);
  }
  return m[0] != 0;
}

// (a0 + a1, a2 + a3, …, b0 + b1, b2 + b3, …)
template <int N>
inline typename Vec<N>::f pairSums(typename Vec<N>::f a, typename Vec<N>::f b)
{
  typename Vec<N>::i even, odd;
  for (int l = 0; l < N; ++l)
  {
    even[l] = 2 * l;
    odd[l] = 2 * l + 1;
  }
  return shuffle(a, b, even) + shuffle(a, b, odd);
}

// Lane l of the result is the sum of the lanes of x[l], for N vectors x (overwritten): a tree
// of N − 1 pair sums instead of N horizontal sums.
template <int N>
inline typename Vec<N>::f laneSums(typename Vec<N>::f* x)
{
  for (int n = N; n > 1; n /= 2)
    for (int i = 0; i < n / 2; ++i)
      x[i] = pairSums<N>(x[2 * i], x[2 * i + 1]);
  return x[0];
}

struct RowWeights
{
  float bb0, bb1, bb2, b0, b1;  // (1−b)², (1−b)b, b², 1−b, b of the row
};

// One vector of pixels into the per-column accumulators at column c and the global sums g
// (kMomentGlobal vectors); returns the robust weight. pv: the previous frame's intensity (the
// gain sums).
template <int Loss, bool Gain, bool Blk>
inline vf pixel(vf gx, vf gy, vf dt, vf pv, vf val, vf rvc, vf ut2, const MomentKernelArgs& a, const RowWeights& rw,
                int c, vf* g)
{
  const vf grad2 = gx * gx + gy * gy;
  const vf fv = a.su2 + rvc * ut2;
  const vf inv_j = 1.f / (fv * grad2 + a.si2);
  vf wt = splat(1.f);
  if (Loss == 1)
    wt = 1.f / (1.f + dt * dt * inv_j * a.inv_c2);
  else if (Loss == 2)
  {
    const vf e2 = dt * dt * inv_j * a.inv_c2;
    const vf t = 1.f - e2;
    wt = e2 < 1.f ? t * t : splat(0.f);
  }
  const vf ww = inv_j * wt * val;
  const vf pxx = ww * gx * gx, pxy = ww * gx * gy, pyy = ww * gy * gy;
  const vf qx = ww * gx * dt, qy = ww * gy * dt;
  float* col = a.col + c;
  const size_t cw = static_cast<size_t>(a.cw);
  if (Blk)  // W constant per block: the five sums, unweighted
  {
    const vf terms[kBlockCol] = { pxx, pxy, pyy, qx, qy };
    for (int q = 0; q < kBlockCol; ++q)
      addTo(col + static_cast<size_t>(q) * cw, terms[q]);
  }
  else
  {
    const vf terms[kMomentCol] = { pxx * rw.bb0, pxy * rw.bb0, pyy * rw.bb0, pxx * rw.bb1, pxy * rw.bb1,
                                   pyy * rw.bb1, pxx * rw.bb2, pxy * rw.bb2, pyy * rw.bb2, qx * rw.b0,
                                   qy * rw.b0,   qx * rw.b1,   qy * rw.b1 };
    for (int q = 0; q < kMomentCol; ++q)
      addTo(col + static_cast<size_t>(q) * cw, terms[q]);
  }
  g[0] += val;
  g[1] += grad2 >= a.tex2 ? val : splat(0.f);
  g[2] += val * dt * dt;
  g[3] += val * wt;
  if (Gain)
  {
    const vf gx1 = ww * gx, gy1 = ww * gy, gxp = gx1 * pv, gyp = gy1 * pv, wp = ww * pv;
    if (Blk)
    {
      const vf more[kBlockColGain - kBlockCol] = { gxp, gyp, gx1, gy1 };
      for (int q = 0; q < kBlockColGain - kBlockCol; ++q)
        addTo(col + static_cast<size_t>(kBlockCol + q) * cw, more[q]);
    }
    else
    {
      const vf more[kMomentColGain - kMomentCol] = { gxp * rw.b0, gyp * rw.b0, gxp * rw.b1, gyp * rw.b1,
                                                     gx1 * rw.b0, gy1 * rw.b0, gx1 * rw.b1, gy1 * rw.b1 };
      for (int q = 0; q < kMomentColGain - kMomentCol; ++q)
        addTo(col + static_cast<size_t>(kMomentCol + q) * cw, more[q]);
    }
    g[4] += wp * pv;
    g[5] += wp;
    g[6] += ww;
    g[7] += wp * dt;
    g[8] += ww * dt;
  }
  return wt;
}

// The temporal difference of the current frame's (warped) intensity to the previous one's,
// after the gain and offset when they are estimated.
template <bool Gain>
inline vf residual(vf cur, vf pv, const MomentKernelArgs& a)
{
  return Gain ? cur - (a.ga * pv + a.gb) : cur - pv;
}

inline void storeWeights(const MomentKernelArgs& a, int r, int c, vf wt, vi ok)
{
  float* out = a.weights + static_cast<size_t>(r) * a.w;
  for (int l = 0; l < V; ++l)
    if (ok[l])
      out[c + l] = wt[l];
}

// The first column of a row's vectors: c0 rounded down to a multiple of V.
inline int alignedStart(const MomentKernelArgs& a)
{
  return a.c0 - a.c0 % V;
}

// A row without warping: both frames at the same pixel.
template <int Loss, bool Gain, bool Blk>
void rowPlain(const MomentKernelArgs& a, int r, const RowWeights& rw, vf* sums)
{
  vf g[kMomentGlobal];  // in registers over the row
  for (int q = 0; q < kMomentGlobal; ++q)
    g[q] = sums[q];
  const float* pb = a.pb + static_cast<size_t>(r) * a.pstep;
  const float* pgx = a.pgx + static_cast<size_t>(r) * a.pstep;
  const float* pgy = a.pgy + static_cast<size_t>(r) * a.pstep;
  const float* qb = a.cb + static_cast<size_t>(r) * a.cstep;
  const float* qgx = a.cgx + static_cast<size_t>(r) * a.cstep;
  const float* qgy = a.cgy + static_cast<size_t>(r) * a.cstep;
  const float* rv = a.relvar ? a.relvar + static_cast<size_t>(r) * a.w : nullptr;
  const vf lane = laneIndex(), zero = splat(0.f), one = splat(1.f);
  const float begin = static_cast<float>(a.c0), end = static_cast<float>(a.c1);
  // Vectors aligned to V columns from column 0 (whole blocks per vector, aligned loads); the
  // lanes outside [c0, c1) weigh nothing.
  for (int c = alignedStart(a); c < a.c1; c += V)
  {
    const vf lc = lane + static_cast<float>(c);
    const vi ok = (lc >= begin) & (lc < end);
    const vf val = ok ? one : zero;
    const int n = a.w - c;  // the row's columns from c
    const vf gx = ok ? 0.5f * (ldn(pgx + c, n) + ldn(qgx + c, n)) : zero;
    const vf gy = ok ? 0.5f * (ldn(pgy + c, n) + ldn(qgy + c, n)) : zero;
    const vf pv = ok ? ldn(pb + c, n) : zero;
    const vf dt = ok ? residual<Gain>(ldn(qb + c, n), pv, a) : zero;
    const vf wt = pixel<Loss, Gain, Blk>(gx, gy, dt, pv, val, rv ? ldn(rv + c, n) : zero, zero, a, rw, c, g);
    if (a.weights)
      storeWeights(a, r, c, wt, ok);
  }
  for (int q = 0; q < kMomentGlobal; ++q)
    sums[q] = g[q];
}

// The warped pass's per-column flows u, v and |translational flow|² (rows of a.row after 4·cols
// floats, of stride cw, zero past c1).
inline float* flowRows(const MomentKernelArgs& a)
{
  return a.row + 4 * a.cols;
}

// The bilinear W: the flows of row r (in-cell coordinate b, cell row j), interpolated between
// the node rows j and j + 1 (into a.row), then linear in a within each cell.
void bilinearFlows(const MomentKernelArgs& a, int j, float b, float* ub, float* vb, float* tb)
{
  const int cols = a.cols;
  float* nf = a.row;  // per node column of this row: u, v, translational u, v
  const float* n0 = a.nodeflow + static_cast<size_t>(j) * cols * 4;
  const float* n1 = n0 + static_cast<size_t>(cols) * 4;
  const float B0 = 1.f - b;
  for (int q = 0; q < 4 * cols; ++q)
    nf[q] = B0 * n0[q] + b * n1[q];
  // One vector expression per cell's columns. A vector that runs past its cell's end is
  // overwritten by the next cell (the last one's runs into the padding).
  for (int i = 0; i < cols - 1; ++i)
  {
    const int e = a.cell_begin[i + 1];
    const float* f = nf + 4 * i;
    for (int c = a.cell_begin[i]; c < e; c += V)
    {
      const vf x = ld(a.col_a + c), A0 = 1.f - x;
      const vf u = A0 * f[0] + x * f[4], v = A0 * f[1] + x * f[5];
      const vf ut = A0 * f[2] + x * f[6], vt = A0 * f[3] + x * f[7];
      __builtin_memcpy(ub + c, &u, sizeof(u));
      __builtin_memcpy(vb + c, &v, sizeof(v));
      const vf t2 = ut * ut + vt * vt;
      __builtin_memcpy(tb + c, &t2, sizeof(t2));
    }
  }
  for (int c = a.c1; c < a.c1 + V; ++c)
    ub[c] = vb[c] = tb[c] = 0.f;
}

// W constant per block: the flows of block row j, the same for all its rows, and what the
// warped pass's sampling needs of them. A block's samples lie at integer offsets (dx, dy) =
// (⌊u⌋, ⌊v⌋) from its pixels with the same bilinear weights for all of them (the fractions of u
// and v). Per column: u, v, |translational flow|² and the four weights (rows of a.row after
// 4·cols floats, of stride cw). Per vector of the row (from alignedStart in steps of V), vec
// holds a record of kVecRecord ints: its groups of consecutive lanes with equal offsets (at most
// kGroups; 0: lane by lane, for too many groups, a non-finite flow or a sample leaving the
// image along x), the rows [rmin, rmax] at which whole vectors read at every group's offsets lie
// in the image's memory, then per group the offset of its whole vector's first tap from the
// start of row r of the current frame, less r·cstep, and its first lane.
constexpr int kGroups = 4;
constexpr int kVecRecord = 3 + 2 * kGroups;
static_assert(kVecRecord == kBlockVecRecord, "the scratch's record size");
constexpr int kOutside = -2147483647 - 1;  // a block whose samples may leave the image along x
void blockFlows(const MomentKernelArgs& a, int j)
{
  typedef Vec<VF>::f vff;
  float* ub = flowRows(a);
  float* vb = ub + a.cw;
  float* tb = vb + a.cw;
  float* wr = tb + a.cw;  // 4 rows: w00, w10, w01, w11
  int* bo = a.vec + kVecRecord * (a.cw / 4 + 1);  // per block: dx (or kOutside), dy
  const int nb = a.cols - 1;
  for (int i = 0; i < nb; ++i)
  {
    const float* f = a.nodeflow + (static_cast<size_t>(j) * nb + i) * 4;
    const float t2 = f[2] * f[2] + f[3] * f[3];
    const bool finite = f[0] > -1e6f && f[0] < 1e6f && f[1] > -1e6f && f[1] < 1e6f;
    const float fx = finite ? f[0] : 0.f, fy = finite ? f[1] : 0.f;
    const float oxf = __builtin_floorf(fx), oyf = __builtin_floorf(fy);
    const float ax = fx - oxf, by = fy - oyf;
    const int b0 = a.cell_begin[i], b1 = a.cell_begin[i + 1];
    const int dx = static_cast<int>(oxf), dy = static_cast<int>(oyf);
    // The accumulated columns' samples and their right-hand taps stay in the row.
    const int lo = b0 > a.c0 ? b0 : a.c0, hi = (b1 < a.c1 ? b1 : a.c1) - 1;
    const bool inside = finite && lo + dx >= 0 && hi + dx <= a.w - 2 && dy > -a.h && dy < a.h;
    bo[2 * i] = inside ? dx : kOutside;
    bo[2 * i + 1] = dy;
    // Whole vectors from the block's first column: a vector running past the block is
    // overwritten by the next one (the last one's runs into the padding).
    const float row[7] = { f[0], f[1], t2, (1.f - ax) * (1.f - by), ax * (1.f - by), (1.f - ax) * by, ax * by };
    float* const dst[7] = { ub, vb, tb, wr, wr + a.cw, wr + 2 * a.cw, wr + 3 * a.cw };
    for (int c = b0; c < b1; c += VF)
      for (int q = 0; q < 7; ++q)
      {
        const vff v = vff{} + row[q];
        __builtin_memcpy(dst[q] + c, &v, sizeof(v));
      }
  }
  for (int c = a.c1; c < a.c1 + V; ++c)
    ub[c] = vb[c] = tb[c] = 0.f;
  // Per vector: its lanes' groups and the rows at which they read inside the image.
  const long cs = static_cast<long>(a.cstep);
  int* o = a.vec;
  for (int c = alignedStart(a); c < a.c1; c += V, o += kVecRecord)
  {
    const int e = c + V < a.c1 ? c + V : a.c1;
    int n = 0;
    long rmin = -2147483647L, rmax = 2147483647L;
    // The lanes before c0 (masked) go with the first group, those past c1 with the last.
    for (int q = c > a.c0 ? c : a.c0; q < e;)
    {
      const int bi = a.col_cell[q];
      const int dx = bo[2 * bi], dy = bo[2 * bi + 1];
      if (n == kGroups || dx == kOutside)
      {
        n = 0;  // lane by lane
        break;
      }
      int q1 = a.cell_begin[bi + 1];
      while (q1 < e && bo[2 * a.col_cell[q1]] == dx && bo[2 * a.col_cell[q1] + 1] == dy)
        q1 = a.cell_begin[a.col_cell[q1] + 1];
      // Lane 0's taps at column c + dx of rows y0 = r + dy and y0 + 1, V + 1 floats each: from
      // y0·cs + c + dx ≥ 0 to g4 floats past the end of row y0 + 1, at most the rows below it.
      const long start = c + dx, g4 = start + V + 1 - a.w;
      const long ylo = start < 0 ? (-start + cs - 1) / cs : 0;
      const long yhi = a.h - 2 - (g4 > 0 ? (g4 + cs - 1) / cs : 0);
      rmin = rmin > ylo - dy ? rmin : ylo - dy;
      rmax = rmax < yhi - dy ? rmax : yhi - dy;
      int* g = o + 3 + 2 * n;
      g[0] = static_cast<int>(dy * cs + start);
      g[1] = q - c;
      ++n;
      q = q1;
    }
    const bool fast = n > 0 && rmin <= rmax;
    o[0] = n;
    o[1] = fast ? static_cast<int>(rmin) : 1;
    o[2] = fast ? static_cast<int>(rmax) : 0;
  }
}

// Whole vectors of the four bilinear taps at p (rows of step cs), weighted.
inline vf taps4(const float* p, size_t cs, vf w00, vf w10, vf w01, vf w11)
{
  return w00 * ld(p) + w10 * ld(p + 1) + w01 * ld(p + cs) + w11 * ld(p + cs + 1);
}

// The lane-by-lane sampling of the warped pass at column c: per lane the bilinear taps of the
// current frame at x + u, y + v (where the lanes share their integer offsets, as vectors); ok
// is set for the accumulated lanes whose sample lies in the image.
inline void sampleLanes(const MomentKernelArgs& a, const float* ub, const float* vb, int r, int c, vi cols, vf& sb,
                        vf& sgx, vf& sgy, vi& ok)
{
  const size_t cs = a.cstep;
  const float xmax = static_cast<float>(a.w - 1), ymax = static_cast<float>(a.h - 1);
  const vf lane = laneIndex(), zero = splat(0.f);
  const vf xs = lane + static_cast<float>(c) + ld(ub + c), ys = static_cast<float>(r) + ld(vb + c);
  ok = (xs >= 0.f) & (xs <= xmax) & (ys >= 0.f) & (ys <= ymax) & cols;
  // Clamped into the image (NaN to 0) before the conversion, so every lane has valid taps.
  const vf xc = xs >= 0.f ? (xs <= xmax ? xs : splat(xmax)) : zero;
  const vf yc = ys >= 0.f ? (ys <= ymax ? ys : splat(ymax)) : zero;
  vi x0 = __builtin_convertvector(xc, vi), y0 = __builtin_convertvector(yc, vi);
  x0 = x0 < a.w - 1 ? x0 : x0 * 0 + (a.w - 2);
  y0 = y0 < a.h - 1 ? y0 : y0 * 0 + (a.h - 2);
  const vf ax = xc - __builtin_convertvector(x0, vf), by = yc - __builtin_convertvector(y0, vf);
  const vf w00 = (1.f - ax) * (1.f - by), w10 = ax * (1.f - by), w01 = (1.f - ax) * by, w11 = ax * by;
  const int dx = x0[0], dy = y0[0];
  if (allLanes(ok & (x0 == laneInt() + dx) & (y0 == dy)))
  {
    const size_t o = static_cast<size_t>(dy) * cs + static_cast<size_t>(dx);
    sb = taps4(a.cb + o, cs, w00, w10, w01, w11);
    sgx = taps4(a.cgx + o, cs, w00, w10, w01, w11);
    sgy = taps4(a.cgy + o, cs, w00, w10, w01, w11);
    return;
  }
  sb = sgx = sgy = zero;
  for (int l = 0; l < V; ++l)
  {
    if (!ok[l])
      continue;
    const size_t o = static_cast<size_t>(y0[l]) * cs + static_cast<size_t>(x0[l]);
    auto tap = [&](const float* m) {
      const float* p = m + o;
      return w00[l] * p[0] + w10[l] * p[1] + w01[l] * p[cs] + w11[l] * p[cs + 1];
    };
    sb[l] = tap(a.cb);
    sgx[l] = tap(a.cgx);
    sgy[l] = tap(a.cgy);
  }
}

// The same, out of line: with W constant per block it is the exception (image borders), and
// inline its registers would crowd the blocks' fast path.
__attribute__((noinline)) void sampleLanesCold(const MomentKernelArgs& a, const float* ub, const float* vb, int r,
                                               int c, vi cols, vf& sb, vf& sgx, vf& sgy, vi& ok)
{
  sampleLanes(a, ub, vb, r, c, cols, sb, sgx, sgy, ok);
}

template <int Loss, bool Gain, bool Blk>
void rowWarped(const MomentKernelArgs& a, int r, int j, float b, const RowWeights& rw, vf* sums)
{
  float* ub = flowRows(a);
  float* vb = ub + a.cw;
  float* tb = vb + a.cw;
  if (!Blk)
    bilinearFlows(a, j, b, ub, vb, tb);

  const float* pb = a.pb + static_cast<size_t>(r) * a.pstep;
  const float* pgx = a.pgx + static_cast<size_t>(r) * a.pstep;
  const float* pgy = a.pgy + static_cast<size_t>(r) * a.pstep;
  const float* rv = a.relvar ? a.relvar + static_cast<size_t>(r) * a.w : nullptr;
  const size_t cs = a.cstep;
  const float begin = static_cast<float>(a.c0), end = static_cast<float>(a.c1);
  const vf lane = laneIndex(), zero = splat(0.f), one = splat(1.f);
  vf g[kMomentGlobal];  // in registers over the row
  for (int q = 0; q < kMomentGlobal; ++q)
    g[q] = sums[q];
  const float* wr = tb + a.cw;
  const int* vec = a.vec;
  // Row r of the current frame's images, where a group's taps are its record's offset away.
  const float* const cb = a.cb + static_cast<size_t>(r) * cs;
  const float* const cgx = a.cgx + static_cast<size_t>(r) * cs;
  const float* const cgy = a.cgy + static_cast<size_t>(r) * cs;
  for (int c = alignedStart(a); c < a.c1; c += V, vec += kVecRecord)
  {
    const vf lc = lane + static_cast<float>(c);
    const vi cols = (lc >= begin) & (lc < end);  // the lanes of accumulated columns
    vf sb, sgx, sgy;
    vi ok;
    if (Blk && r >= vec[1] && r <= vec[2])
    {
      // The lanes' offsets and weights are the block row's: no per-lane arithmetic. With
      // several groups, each group's lanes are taken from whole vectors read at its offsets.
      const vf w00 = ld(wr + c), w10 = ld(wr + a.cw + c), w01 = ld(wr + 2 * a.cw + c), w11 = ld(wr + 3 * a.cw + c);
      auto taps = [&](const int* gq, vf& tb0, vf& tgx, vf& tgy) {
        const long o = gq[0];
        tb0 = taps4(cb + o, cs, w00, w10, w01, w11);
        tgx = taps4(cgx + o, cs, w00, w10, w01, w11);
        tgy = taps4(cgy + o, cs, w00, w10, w01, w11);
      };
      taps(vec + 3, sb, sgx, sgy);
      for (int q = 1; q < vec[0]; ++q)
      {
        const int* gq = vec + 3 + 2 * q;
        vf tb2, tgx, tgy;
        taps(gq, tb2, tgx, tgy);
        const vi in = lane >= static_cast<float>(gq[1]);  // groups are consecutive: from here on
        sb = in ? tb2 : sb;
        sgx = in ? tgx : sgx;
        sgy = in ? tgy : sgy;
      }
      ok = cols;
    }
    else if (Blk)
      sampleLanesCold(a, ub, vb, r, c, cols, sb, sgx, sgy, ok);
    else
      sampleLanes(a, ub, vb, r, c, cols, sb, sgx, sgy, ok);
    const vf val = ok ? one : zero;
    const int n = a.w - c;  // the row's columns from c
    const vf gx = ok ? 0.5f * (ldn(pgx + c, n) + sgx) : zero;
    const vf gy = ok ? 0.5f * (ldn(pgy + c, n) + sgy) : zero;
    const vf pv = ok ? ldn(pb + c, n) : zero;
    const vf dt = ok ? residual<Gain>(sb, pv, a) : zero;
    const vf wt = pixel<Loss, Gain, Blk>(gx, gy, dt, pv, val, rv ? ldn(rv + c, n) : zero, ld(tb + c), a, rw, c, g);
    if (a.weights)
      storeWeights(a, r, c, wt, ok);
  }
  for (int q = 0; q < kMomentGlobal; ++q)
    sums[q] = g[q];
}

// Sums over the columns [a0, a1) of accumulators q0 … q0 + N − 1 times column weight k.
template <int N>
inline void weightedSums(const float* col, const float* cwt, size_t cw, int a0, int a1, int k, int q0,
                         Vec<VF>::f* out)
{
  typedef Vec<VF>::f vff;
  const vff lane = laneIndex<VF>(), zero = vff{};
  vff sum[N];
  for (int q = 0; q < N; ++q)
    sum[q] = zero;
  for (int c = a0; c < a1; c += VF)
  {
    const vff wgt = lane + static_cast<float>(c) < static_cast<float>(a1) ? ld<vff>(cwt + k * cw + c) : zero;
    for (int q = 0; q < N; ++q)
      sum[q] += ld<vff>(col + (q0 + q) * cw + c) * wgt;
  }
  for (int q = 0; q < N; ++q)
    out[q] = sum[q];
}

// The global sums, in float lanes over a cell row's rows, into the doubles of `a`; then the
// first n accumulator rows cleared.
template <bool Gain>
void flushGlobals(MomentKernelArgs& a, vf* sums, int n)
{
  double* const dst[kMomentGlobal] = { &a.pixels,       &a.textured,     &a.dt2,          &a.wsum,        a.gain_sums,
                                       a.gain_sums + 1, a.gain_sums + 2, a.gain_sums + 3, a.gain_sums + 4 };
  for (int q = 0; q < (Gain ? kMomentGlobal : 4); ++q)
  {
    double t = 0.0;
    for (int l = 0; l < V; ++l)
      t += static_cast<double>(sums[q][l]);
    sums[q] = splat(0.f);
    *dst[q] += t;
  }
  float* z = a.col;
  for (size_t m = 0; m < static_cast<size_t>(n) * a.cw; ++m)
    z[m] = 0.f;
}

// W constant per block: adds the column accumulators of block row j into the blocks' sums
// (one row of block_stride per sum) and clears them. VF blocks at a time: per sum, each block's
// columns summed into a vector, then the VF vectors' lane sums, block i0 + t in lane t, added to
// the sums' row as one vector. A block's columns outside [c0, c1) hold zeros (no pixel there),
// and the lanes past the last block add zeros (into the padding or the next row).
template <bool Gain>
void flushBlocks(MomentKernelArgs& a, int j, vf* sums)
{
  constexpr int N = Gain ? kBlockColGain : kBlockCol;
  typedef Vec<VF>::f vff;
  typedef float vffu __attribute__((vector_size(4 * VF), aligned(4)));
  const vff lane = laneIndex<VF>(), zero = vff{};
  const size_t cw = static_cast<size_t>(a.cw);
  const int nb = a.cols - 1;
  for (int i0 = 0; i0 < nb; i0 += VF)
  {
    vff x[N][VF];
    for (int t = 0; t < VF; ++t)
    {
      for (int q = 0; q < N; ++q)
        x[q][t] = zero;
      if (i0 + t >= nb)
        continue;
      const int b0 = a.cell_begin[i0 + t], b1 = a.cell_begin[i0 + t + 1];
      for (int c = b0; c < b1; c += VF)
      {
        const vff in = lane + static_cast<float>(c) < static_cast<float>(b1) ? vff{} + 1.f : zero;
        for (int q = 0; q < N; ++q)
          x[q][t] += ld<vff>(a.col + q * cw + c) * in;
      }
    }
    float* cell = a.cell + static_cast<size_t>(j) * nb + i0;
    for (int q = 0; q < N; ++q)
      *reinterpret_cast<vffu*>(cell + static_cast<size_t>(q) * a.block_stride) += laneSums<VF>(x[q]);
  }
  flushGlobals<Gain>(a, sums, N);
}

// Adds the column accumulators of cell row j into the cells' sums and clears them.
template <bool Gain>
void flush(MomentKernelArgs& a, int j, vf* sums)
{
  constexpr int kCell = Gain ? kMomentCellGain : kMomentCell;
  const size_t cw = static_cast<size_t>(a.cw);
  const float* col = a.col;
  const float* cwt = a.col_weights;
  typedef Vec<VF>::f vff;
  const vff zero = vff{};
  for (int i = 0; i < a.cols - 1; ++i)
  {
    const int a0 = a.c0 > a.cell_begin[i] ? a.c0 : a.cell_begin[i];
    const int a1 = a.c1 < a.cell_begin[i + 1] ? a.c1 : a.cell_begin[i + 1];
    if (a0 >= a1)
      continue;
    constexpr int kGroups = (kCell + VF - 1) / VF;
    vff acc[kGroups * VF];
    for (int m = kCell; m < kGroups * VF; ++m)
      acc[m] = zero;
    // One weight at a time, so that its (at most nine) sums stay in registers.
    weightedSums<9>(col, cwt, cw, a0, a1, 0, 0, acc);
    weightedSums<9>(col, cwt, cw, a0, a1, 1, 0, acc + 9);
    weightedSums<9>(col, cwt, cw, a0, a1, 2, 0, acc + 18);
    weightedSums<4>(col, cwt, cw, a0, a1, 3, 9, acc + 27);
    weightedSums<4>(col, cwt, cw, a0, a1, 4, 9, acc + 31);
    if (Gain)
    {
      weightedSums<4>(col, cwt, cw, a0, a1, 3, kMomentCol, acc + 35);  // w∇I·I_prev
      weightedSums<4>(col, cwt, cw, a0, a1, 4, kMomentCol, acc + 39);
      weightedSums<4>(col, cwt, cw, a0, a1, 3, kMomentCol + 4, acc + 43);  // w∇I
      weightedSums<4>(col, cwt, cw, a0, a1, 4, kMomentCol + 4, acc + 47);
    }
    // Whole vectors: the last one's lanes past kCell are zero, added to the next cell (or the
    // padding).
    float* cell = a.cell + (static_cast<size_t>(j) * (a.cols - 1) + i) * kCell;
    for (int g = 0; g < kGroups; ++g)
    {
      typedef float vffu __attribute__((vector_size(4 * VF), aligned(4)));
      vffu* p = reinterpret_cast<vffu*>(cell + g * VF);
      *p += laneSums<VF>(acc + g * VF);
    }
  }
  flushGlobals<Gain>(a, sums, Gain ? kMomentColGain : kMomentCol);
}

template <int Loss, bool Blk>
void row(const MomentKernelArgs& a, int r, int j, float b, vf* sums)
{
  const float B0 = 1.f - b;
  const RowWeights rw{ B0 * B0, B0 * b, b * b, B0, b };
  if (a.nodeflow)
    a.gain ? rowWarped<Loss, true, Blk>(a, r, j, b, rw, sums) : rowWarped<Loss, false, Blk>(a, r, j, b, rw, sums);
  else
    a.gain ? rowPlain<Loss, true, Blk>(a, r, rw, sums) : rowPlain<Loss, false, Blk>(a, r, rw, sums);
}

// The combination's loops along the node columns, with restrict parameters (which GCC honours
// where it ignores restrict locals) so that they vectorise.
inline void addRow(double* __restrict dst, const float* __restrict src, int n)
{
  for (int i = 0; i < n; ++i)
    dst[i] += static_cast<double>(src[i]);
}
inline void dotRow(double* __restrict h, const double* __restrict wx, const double* __restrict t0,
                   const double* __restrict wy, const double* __restrict t1, double sign, int n)
{
  for (int i = 0; i < n; ++i)
    h[i] += sign * (wx[i] * t0[i] + wy[i] * t1[i]);
}

// Vectors of VD doubles along the node columns.
constexpr int VD = V / 2 > 1 ? V / 2 : 1;
typedef double vd __attribute__((vector_size(8 * VD)));
typedef double vdu __attribute__((vector_size(8 * VD), aligned(8)));
inline vd ldd(const double* p)
{
  return *reinterpret_cast<const vdu*>(p);
}

// Per node row, with the node columns as the vectorised axis: the node-pair moments M_{nn'}
// (9 neighbour slots × 3) and V_n (2) gathered from the (up to) four cells each node is a
// corner of; then, per vector of node columns, T_n = Σ_{n'} M_{nn'} W_n' in registers and
// H += W_nᵀ T_n, b −= W_nᵀ V_n, accumulated per node column and summed once at the end. The
// grid's W is read from rows padded with a zero column on each side (the neighbours of the
// first and last node), the moments from rows zero past the last node.
template <int K>
void combineK(const MomentCombineArgs& a)
{
  constexpr int NH = K * (K + 1) / 2;
  const int C = a.cols, nc = a.cols - 1, nr = a.rows - 1;
  const int S = momentCombineStride(C);
  const int ncell = a.gain ? kMomentCellGain : kMomentCell;
  double* p = a.work;          // 29 rows of S (33 with gain: U_n and U'_n, the gain's and offset's)
  double* hv = p + 33 * S;     // NH rows of S
  double* bv = hv + NH * S;    // K rows of S
  double* gv = bv + K * S;     // gain: K rows of Hg, K of Ho
  for (int n = 0; n < (NH + 3 * K) * S; ++n)
    hv[n] = 0.0;
  // The cells of cell rows jn − 1 and jn, transposed (ncell rows of nc) so that the
  // gathering below runs along contiguous node columns.
  float* ct[2] = { reinterpret_cast<float*>(gv + 2 * K * S), reinterpret_cast<float*>(gv + 2 * K * S) + kMomentCellGain * nc };
  for (int jn = 0; jn < a.rows; ++jn)
  {
    {
      float* tmp = ct[1];  // row jn − 1 was transposed as the previous node row's row jn
      ct[1] = ct[0];
      ct[0] = tmp;
    }
    if (jn < nr)
    {
      const float* row = a.cells + static_cast<size_t>(jn) * nc * ncell;
      for (int i = 0; i < nc; ++i)
        for (int m = 0; m < ncell; ++m)
          ct[0][m * nc + i] = row[i * ncell + m];
    }
    for (int n = 0; n < 33 * S; ++n)
      p[n] = 0.0;
    for (int y = 0; y < 2; ++y)
    {
      const int j = jn - y;
      if (j < 0 || j >= nr)
        continue;
      const float* cells = ct[y];
      for (int x = 0; x < 2; ++x)  // node in is corner (x, y) of cell in − x
      {
        for (int y2 = 0; y2 < 2; ++y2)
          for (int x2 = 0; x2 < 2; ++x2)
          {
            const int aa = x == x2 ? 2 * x : 1, bb = y == y2 ? 2 * y : 1;
            const int slot = (x2 - x + 1) + 3 * (y2 - y + 1);
            for (int k = 0; k < 3; ++k)
              addRow(p + (slot * 3 + k) * S + x, cells + ((aa * 3 + bb) * 3 + k) * nc, nc);
          }
        for (int q = 0; q < 2; ++q)
        {
          addRow(p + (27 + q) * S + x, cells + (27 + x * 4 + y * 2 + q) * nc, nc);
          if (a.gain)
          {
            addRow(p + (29 + q) * S + x, cells + (35 + x * 4 + y * 2 + q) * nc, nc);
            addRow(p + (31 + q) * S + x, cells + (43 + x * 4 + y * 2 + q) * nc, nc);
          }
        }
      }
    }
    const double* w1 = a.w_soa + static_cast<size_t>(jn) * 2 * K * S + 1;
    for (int i0 = 0; i0 < C; i0 += VD)
    {
      vd t0[K], t1[K];
      for (int q = 0; q < K; ++q)
        t0[q] = t1[q] = vd{};
      for (int dy = -1; dy <= 1; ++dy)
      {
        const int j2 = jn + dy;
        if (j2 < 0 || j2 >= a.rows)
          continue;
        const double* w2 = a.w_soa + static_cast<size_t>(j2) * 2 * K * S + 1 + i0;
        for (int dx = -1; dx <= 1; ++dx)
        {
          const double* m = p + ((dx + 1) + 3 * (dy + 1)) * 3 * S + i0;
          const vd m0 = ldd(m), m1 = ldd(m + S), m2 = ldd(m + 2 * S);
          for (int q = 0; q < K; ++q)
          {
            const vd wx = ldd(w2 + q * S + dx), wy = ldd(w2 + (K + q) * S + dx);
            t0[q] += m0 * wx + m1 * wy;
            t1[q] += m1 * wx + m2 * wy;
          }
        }
      }
      int idx = 0;
      for (int d = 0; d < K; ++d)
      {
        const vd wx = ldd(w1 + d * S + i0), wy = ldd(w1 + (K + d) * S + i0);
        for (int q = 0; q <= d; ++q, ++idx)
        {
          vdu* h = reinterpret_cast<vdu*>(hv + idx * S + i0);
          *h += wx * t0[q] + wy * t1[q];
        }
      }
    }
    for (int d = 0; d < K; ++d)
    {
      const double *wx = w1 + d * S, *wy = w1 + (K + d) * S;
      dotRow(bv + d * S, wx, p + 27 * S, wy, p + 28 * S, -1.0, C);
      if (a.gain)
      {
        dotRow(gv + d * S, wx, p + 29 * S, wy, p + 30 * S, -1.0, C);
        dotRow(gv + (K + d) * S, wx, p + 31 * S, wy, p + 32 * S, -1.0, C);
      }
    }
  }
  for (int m = 0; m < NH; ++m)
  {
    double s = 0.0;
    for (int i = 0; i < C; ++i)
      s += hv[m * S + i];
    a.H[m] = s;
  }
  for (int d = 0; d < K; ++d)
  {
    double s = 0.0;
    for (int i = 0; i < C; ++i)
      s += bv[d * S + i];
    a.b[d] = s;
  }
  for (int d = 0; a.gain && d < K; ++d)
  {
    double sg = 0.0, so = 0.0;
    for (int i = 0; i < C; ++i)
    {
      sg += gv[d * S + i];
      so += gv[(K + d) * S + i];
    }
    a.Hg[d] = sg;
    a.Ho[d] = so;
  }
}

// W constant per block: per vector of VD blocks, T = M_c W_c and H += W_cᵀ T, b −= W_cᵀ V_c
// (with gain, the gain's and offset's rows −W_cᵀ U_c, −W_cᵀ U'_c), summed over the lanes once at
// the end. The blocks' sums and W are rows of block_stride, zero past the last block.
template <int K>
void combineBlocksK(const MomentCombineArgs& a)
{
  constexpr int NH = K * (K + 1) / 2;
  typedef float vfd __attribute__((vector_size(4 * VD), aligned(4)));
  const size_t S = static_cast<size_t>(a.block_stride);
  auto ldc = [&a, S](int q, int i) { return __builtin_convertvector(*reinterpret_cast<const vfd*>(a.cells + q * S + i), vd); };
  vd h[NH], bv[K], hg[K], ho[K];
  for (int m = 0; m < NH; ++m)
    h[m] = vd{};
  for (int d = 0; d < K; ++d)
    bv[d] = hg[d] = ho[d] = vd{};
  for (int i = 0; i < a.blocks; i += VD)
  {
    const vd mxx = ldc(0, i), mxy = ldc(1, i), myy = ldc(2, i), qx = ldc(3, i), qy = ldc(4, i);
    vd wx[K], wy[K];
    for (int d = 0; d < K; ++d)
    {
      wx[d] = ldd(a.block_w + d * S + i);
      wy[d] = ldd(a.block_w + (K + d) * S + i);
    }
    int idx = 0;
    for (int d = 0; d < K; ++d)
    {
      const vd t0 = mxx * wx[d] + mxy * wy[d], t1 = mxy * wx[d] + myy * wy[d];
      for (int q = 0; q <= d; ++q, ++idx)
        h[idx] += wx[q] * t0 + wy[q] * t1;
      bv[d] -= wx[d] * qx + wy[d] * qy;
    }
    if (a.gain)
    {
      const vd ux = ldc(5, i), uy = ldc(6, i), ox = ldc(7, i), oy = ldc(8, i);
      for (int d = 0; d < K; ++d)
      {
        hg[d] -= wx[d] * ux + wy[d] * uy;
        ho[d] -= wx[d] * ox + wy[d] * oy;
      }
    }
  }
  auto total = [](vd v) {
    double t = 0.0;
    for (int l = 0; l < VD; ++l)
      t += v[l];
    return t;
  };
  for (int m = 0; m < NH; ++m)
    a.H[m] = total(h[m]);
  for (int d = 0; d < K; ++d)
  {
    a.b[d] = total(bv[d]);
    if (a.gain)
    {
      a.Hg[d] = total(hg[d]);
      a.Ho[d] = total(ho[d]);
    }
  }
}

template <int K>
void combineAny(const MomentCombineArgs& a)
{
  a.block_w ? combineBlocksK<K>(a) : combineK<K>(a);
}
}  // namespace

void combine(const MomentCombineArgs& a)
{
  switch (a.k)
  {
    case 1: combineAny<1>(a); break;
    case 2: combineAny<2>(a); break;
    case 3: combineAny<3>(a); break;
    case 4: combineAny<4>(a); break;
    case 5: combineAny<5>(a); break;
    default: combineAny<6>(a); break;
  }
}

// The pyramid's filters: plain loops over restrict rows, which the compiler vectorises for the
// translation unit's instruction set.
namespace
{
void blurRow(const float* __restrict a, const float* __restrict b, const float* __restrict d, float* __restrict v,
             float* __restrict o, int w)
{
  for (int c = 0; c < w; ++c)
    v[c] = a[c] + 2.f * b[c] + d[c];
  v[-1] = v[0];
  v[w] = v[w - 1];
  for (int c = 0; c < w; ++c)
    o[c] = (v[c - 1] + 2.f * v[c] + v[c + 1]) * (1.f / 16.f);
}

void sobelRow(const float* __restrict a, const float* __restrict b, const float* __restrict d, float* __restrict vs,
              float* __restrict vd, float* __restrict ox, float* __restrict oy, int w)
{
  for (int c = 0; c < w; ++c)
  {
    vs[c] = a[c] + 2.f * b[c] + d[c];
    vd[c] = d[c] - a[c];
  }
  vs[-1] = vs[0];
  vs[w] = vs[w - 1];
  vd[-1] = vd[0];
  vd[w] = vd[w - 1];
  for (int c = 0; c < w; ++c)  // Sobel divided by 8: intensity per pixel
  {
    ox[c] = (vs[c + 1] - vs[c - 1]) * 0.125f;
    oy[c] = (vd[c - 1] + 2.f * vd[c] + vd[c + 1]) * 0.125f;
  }
}

void downsampleRow(const float* __restrict a, const float* __restrict b, float* __restrict o, int ow)
{
  for (int c = 0; c < ow; ++c)
    o[c] = 0.25f * (a[2 * c] + a[2 * c + 1] + b[2 * c] + b[2 * c + 1]);
}

// Rows 2r − 1 … 2r + 2 (edges replicated) weighted 1, 3, 3, 1 into v[0 … w), v[−1] and v[w]
// replicated; then [1 3 3 1] across at stride 2, times scale / 64.
template <typename T>
void blurDownRow(const T* __restrict a, const T* __restrict b, const T* __restrict c, const T* __restrict d,
                 float* __restrict v, float* __restrict o, int w, float scale)
{
  for (int x = 0; x < w; ++x)
    v[x] = static_cast<float>(a[x]) + 3.f * (static_cast<float>(b[x]) + static_cast<float>(c[x])) +
           static_cast<float>(d[x]);
  v[-1] = v[0];
  v[w] = v[w - 1];
  const float s = scale * (1.f / 64.f);
  for (int x = 0; x < w / 2; ++x)
    o[x] = (v[2 * x - 1] + 3.f * (v[2 * x] + v[2 * x + 1]) + v[2 * x + 2]) * s;
}

// The same from 8-bit pixels in 16-bit integers (at most 64·255), converted once per output
// pixel: the same values as in float, where every sum is an exact integer too.
void blurDownRow8(const unsigned char* __restrict a, const unsigned char* __restrict b,
                  const unsigned char* __restrict c, const unsigned char* __restrict d, unsigned short* __restrict v,
                  float* __restrict o, int w, float scale)
{
  for (int x = 0; x < w; ++x)
    v[x] = static_cast<unsigned short>(a[x] + 3 * (b[x] + c[x]) + d[x]);
  v[-1] = v[0];
  v[w] = v[w - 1];
  const float s = scale * (1.f / 64.f);
  for (int x = 0; x < w / 2; ++x)
    o[x] = static_cast<float>(static_cast<unsigned short>(v[2 * x - 1] + 3 * (v[2 * x] + v[2 * x + 1]) + v[2 * x + 2])) * s;
}

// The 2×2 mean of the 3×3 blur (blur, then downsample) in one pass: the same filter, [1 3 3 1]/8
// in each direction at stride 2, also at the replicated edges.
template <typename T>
void blurDownT(const T* in, size_t istep, float* out, size_t ostep, int w, int h, float scale, float* row)
{
  for (int r = 0; r < h / 2; ++r)
  {
    const int r0 = 2 * r > 0 ? 2 * r - 1 : 0, r3 = 2 * r + 2 < h ? 2 * r + 2 : h - 1;
    const T *pa = in + static_cast<size_t>(r0) * istep, *pb = in + static_cast<size_t>(2 * r) * istep,
            *pc = in + static_cast<size_t>(2 * r + 1) * istep, *pd = in + static_cast<size_t>(r3) * istep;
    float* o = out + static_cast<size_t>(r) * ostep;
    if constexpr (sizeof(T) == 1)  // the row buffer (w + 2 floats) holds w + 2 shorts
      blurDownRow8(pa, pb, pc, pd, reinterpret_cast<unsigned short*>(row) + 1, o, w, scale);
    else
      blurDownRow<T>(pa, pb, pc, pd, row + 1, o, w, scale);
  }
}
}  // namespace

void blurDown8(const unsigned char* in, size_t istep, float* out, size_t ostep, int w, int h, float scale, float* row)
{
  blurDownT(in, istep, out, ostep, w, h, scale, row);
}

void blurDownF(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float scale, float* row)
{
  blurDownT(in, istep, out, ostep, w, h, scale, row);
}

void blur(const float* in, size_t istep, float* out, size_t ostep, int w, int h, float* row)
{
  for (int r = 0; r < h; ++r)
    blurRow(in + static_cast<size_t>(r > 0 ? r - 1 : 0) * istep, in + static_cast<size_t>(r) * istep,
            in + static_cast<size_t>(r < h - 1 ? r + 1 : h - 1) * istep, row + 1, out + static_cast<size_t>(r) * ostep,
            w);
}

void sobel(const float* in, size_t istep, float* gx, float* gy, size_t ostep, int w, int h, float* rows)
{
  for (int r = 0; r < h; ++r)
    sobelRow(in + static_cast<size_t>(r > 0 ? r - 1 : 0) * istep, in + static_cast<size_t>(r) * istep,
             in + static_cast<size_t>(r < h - 1 ? r + 1 : h - 1) * istep, rows + 1, rows + w + 3,
             gx + static_cast<size_t>(r) * ostep, gy + static_cast<size_t>(r) * ostep, w);
}

void downsample(const float* in, size_t istep, float* out, size_t ostep, int w, int h)
{
  for (int r = 0; r < h / 2; ++r)
    downsampleRow(in + static_cast<size_t>(2 * r) * istep, in + static_cast<size_t>(2 * r + 1) * istep,
                  out + static_cast<size_t>(r) * ostep, w / 2);
}

void accumulateRows(MomentKernelArgs& a)
{
  a.pixels = a.textured = a.dt2 = a.wsum = 0.0;
  for (double& g : a.gain_sums)
    g = 0.0;
  vf sums[kMomentGlobal];
  for (vf& v : sums)
    v = splat(0.f);
  auto flushRow = [&a, &sums](int j) {
    if (a.blocks)
      a.gain ? flushBlocks<true>(a, j, sums) : flushBlocks<false>(a, j, sums);
    else
      a.gain ? flush<true>(a, j, sums) : flush<false>(a, j, sums);
  };
  int current = -1;
  for (int r = a.r0; r < a.r1; ++r)
  {
    const int j = a.row_cell[r];
    if (j != current)
    {
      if (current >= 0)
        flushRow(current);
      current = j;
      if (a.blocks && a.nodeflow)
        blockFlows(a, j);
    }
    const float b = a.row_b[r];
    const int kind = a.loss + (a.blocks ? 3 : 0);
    switch (kind)
    {
      case 1: row<1, false>(a, r, j, b, sums); break;
      case 2: row<2, false>(a, r, j, b, sums); break;
      case 3: row<0, true>(a, r, j, b, sums); break;
      case 4: row<1, true>(a, r, j, b, sums); break;
      case 5: row<2, true>(a, r, j, b, sums); break;
      default: row<0, false>(a, r, j, b, sums); break;
    }
  }
  if (current >= 0)
    flushRow(current);
}
}  // namespace HFR_MOMENT_NAMESPACE
}  // namespace detail
}  // namespace hfr_egomotion
