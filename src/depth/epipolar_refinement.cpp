// The dense flow refined along the motion's epipolar lines (translational_flow.h,
// refineAlongEpipolar): one inverse depth per patch by Gauss-Newton on the brightness, then each
// pixel's the weighted mean of its patches'.
#include "hfr_egomotion/depth/translational_flow.h"

#include "epipolar.h"
#include "epipolar_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/simd.h"

namespace hfr_egomotion
{
namespace detail
{
template <bool kCubic>
int patchResiduals(const PatchPlanes& p, float rho, float* e, float sums[4])
{
  int outside = 0;
  float s0 = 0.f, s1 = 0.f, s2 = 0.f, s3 = 0.f;
  for (int row = 0; row < p.rows; ++row)
  {
    const size_t o = static_cast<size_t>(row) * p.stride;
    for (int i = 0; i < p.cols; ++i)
    {
      const float inv = 1.f / (p.qz[o + i] + rho * p.m2);
      float x = (p.qx[o + i] + rho * p.m0) * inv, y = (p.qy[o + i] + rho * p.m1) * inv;
      outside += !(x >= 0.f && y >= 0.f && x < p.xmax && y < p.ymax);
      x = std::min(std::max(0.f, x), p.xmax - 1e-3f);  // a NaN becomes 0 (max(0, NaN) is 0), as in
      y = std::min(std::max(0.f, y), p.ymax - 1e-3f);  // the AVX2 kernel
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);  // ≥ 0: truncation is floor
      const float ax = x - x0, ay = y - y0;
      const uint8_t* at = p.ref + static_cast<ptrdiff_t>(y0) * p.ref_step + x0;
      float sample;
      if constexpr (kCubic)
        sample = cubicSample(at, p.ref_step, ax, ay);
      else
      {
        const uint8_t* below = at + p.ref_step;
        const float top = at[0] + ax * (at[1] - at[0]), bottom = below[0] + ax * (below[1] - below[0]);
        sample = top + ay * (bottom - top);
      }
      const float d = sample - p.ic[o + i], j = p.a[o + i] * inv * inv;
      e[row * p.cols + i] = d;
      s0 += d;
      s1 += j;
      s2 += j * j;
      s3 += j * d;
    }
  }
  sums[0] = s0;
  sums[1] = s1;
  sums[2] = s2;
  sums[3] = s3;
  return outside;
}
template int patchResiduals<false>(const PatchPlanes&, float, float*, float[4]);
template int patchResiduals<true>(const PatchPlanes&, float, float*, float[4]);
}  // namespace detail

namespace
{
/// A pixel's inverse depth from its translational flow (tx, ty) at q (epipolar.h): the flow's
/// distance along the line d = t·ê = ρ s / (q₃ + ρ m₃), s = |m q₃ − q m₃| / q₃; ±inf or NaN where
/// there is none.
inline float rhoFromFlow(float x, float y, float z, float m0, float m1, float m2, float tx, float ty)
{
  const float ex = m0 * z - x * m2, ey = m1 * z - y * m2;
  const float en = std::sqrt(ex * ex + ey * ey), d = (tx * ex + ty * ey) / en;
  return d * z / (en / z - d * m2);
}

/// One row of the per-pixel planes (restrict pointers, no branch: it vectorises).
void planeRow(int W, float v, const Eigen::Matrix3f& A, float m0, float m1, float m2, const float* __restrict t,
              const float* __restrict gx, const float* __restrict gy, const uchar* __restrict c, float* __restrict qx,
              float* __restrict qy, float* __restrict qz, float* __restrict ic, float* __restrict aj,
              float* __restrict r0, float* __restrict finite)
{
  for (int u = 0; u < W; ++u)
  {
    const float x = A(0, 0) * u + A(0, 1) * v + A(0, 2), y = A(1, 0) * u + A(1, 1) * v + A(1, 2),
                z = A(2, 0) * u + A(2, 1) * v + A(2, 2);
    qx[u] = x;
    qy[u] = y;
    qz[u] = z;
    ic[u] = c[u];
    const float ex = m0 * z - x * m2, ey = m1 * z - y * m2;
    aj[u] = 255.f * (gx[u] * ex + gy[u] * ey);
    const float r = rhoFromFlow(x, y, z, m0, m1, m2, t[2 * u], t[2 * u + 1]);
    const bool ok = std::abs(r) <= std::numeric_limits<float>::max();  // false for NaN and ±inf
    r0[u] = ok ? r : 0.f;
    finite[u] = ok ? 1.f : 0.f;
  }
}

/// A patch row's densification: each pixel's sums of the patch's ρ and weight 1 / max(1, |e|).
void densifyRow(int n, float rho, const float* __restrict e, float* __restrict num, float* __restrict den)
{
  for (int i = 0; i < n; ++i)
  {
    const float w = 1.f / std::max(1.f, std::abs(e[i]));
    num[i] += w * rho;
    den[i] += w;
  }
}

/// One row of the result: each refined pixel's flow at its ρ, on its epipolar line.
int resultRow(int W, float m0, float m1, float m2, const float* __restrict num, const float* __restrict den,
              const float* __restrict qx, const float* __restrict qy, const float* __restrict qz, float* __restrict t)
{
  int refined = 0;
  for (int u = 0; u < W; ++u)
  {
    const bool ok = std::abs(t[2 * u]) <= std::numeric_limits<float>::max() && den[u] > 0.f;
    const float rho = num[u] / (ok ? den[u] : 1.f), inv = 1.f / (qz[u] + rho * m2), iz = 1.f / qz[u];
    const float x = (qx[u] + rho * m0) * inv - qx[u] * iz, y = (qy[u] + rho * m1) * inv - qy[u] * iz;
    t[2 * u] = ok ? x : t[2 * u];
    t[2 * u + 1] = ok ? y : t[2 * u + 1];
    refined += ok;
  }
  return refined;
}

/// One patch's part of the joint fit of the rotation: its sums at inverse depth ρ for the
/// rotation of A = K R K⁻¹ (M = K R), reduced over the patch's brightness offset: h, g (ρ's
/// Hessian and gradient), c (ρ's coupling to the rotation), B, b (the rotation's), and the mean
/// squared residual. False where a pixel leaves the reference or ρ is not constrained.
struct JointPatch
{
  double h = 0, g = 0, ms = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
};

struct JointSetup
{
  Eigen::Matrix3f A, M;
  float m0, m1, m2, ifx, ify, cx, cy, xmax, ymax;
};

bool jointPatch(const JointSetup& s, const cv::Mat& padded, const cv::Mat& cur8, const PyramidLevel& cur, int x0,
                int y0, int P, float rho, JointPatch& out)
{
  // Float sums over a patch (64 pixels), the patch's reduction in double.
  float se = 0, sj = 0, sjj = 0, sje = 0, see = 0;
  float st[3] = { 0, 0, 0 }, ste[3] = { 0, 0, 0 }, sjt[3] = { 0, 0, 0 }, stt[6] = { 0, 0, 0, 0, 0, 0 };
  for (int v = y0; v < y0 + P; ++v)
  {
    const float* gx = cur.gx.ptr<float>(v);
    const float* gy = cur.gy.ptr<float>(v);
    const uchar* c = cur8.ptr<uchar>(v);
    const float fv = static_cast<float>(v), yb = (fv - s.cy) * s.ify;
    for (int u = x0; u < x0 + P; ++u)
    {
      const float fu = static_cast<float>(u);
      const float qx = s.A(0, 0) * fu + s.A(0, 1) * fv + s.A(0, 2), qy = s.A(1, 0) * fu + s.A(1, 1) * fv + s.A(1, 2),
                  qz = s.A(2, 0) * fu + s.A(2, 1) * fv + s.A(2, 2);
      const float inv = 1.f / (qz + rho * s.m2);
      const float x = (qx + rho * s.m0) * inv, y = (qy + rho * s.m1) * inv;
      if (!(x >= 0.f && y >= 0.f && x < s.xmax && y < s.ymax))
        return false;
      const int xi = static_cast<int>(x), yi = static_cast<int>(y);
      const float ax = x - xi, ay = y - yi;
      const uchar* at = padded.ptr<uchar>(yi + 1) + xi + 1;  // (xi, yi) of the reference
      const float e = detail::cubicSample(at, static_cast<int>(padded.step), ax, ay) - c[u];
      const float g0 = 255.f * gx[u], g1 = 255.f * gy[u];
      // ∂p/∂ρ = (m q₃ − q m₃) / (q₃ + ρ m₃)²; ∂p/∂δθ = [I | −p] / (q₃ + ρ m₃) · (−K R [x̄]×), so
      // that e's rate along δθ is x̄ × Mᵀ r with r = [I | −p]ᵀ ∇I / (q₃ + ρ m₃).
      const float j = (g0 * (s.m0 * qz - qx * s.m2) + g1 * (s.m1 * qz - qy * s.m2)) * inv * inv;
      const float r0v = g0 * inv, r1v = g1 * inv, r2v = -(g0 * x + g1 * y) * inv;
      const float s0 = s.M(0, 0) * r0v + s.M(1, 0) * r1v + s.M(2, 0) * r2v;
      const float s1 = s.M(0, 1) * r0v + s.M(1, 1) * r1v + s.M(2, 1) * r2v;
      const float s2 = s.M(0, 2) * r0v + s.M(1, 2) * r1v + s.M(2, 2) * r2v;
      const float xb = (fu - s.cx) * s.ifx;
      const float t0 = yb * s2 - s1, t1 = s0 - xb * s2, t2 = xb * s1 - yb * s0;  // x̄ = (xb, yb, 1)
      se += e;
      see += e * e;
      sj += j;
      sjj += j * j;
      sje += j * e;
      const float t[3] = { t0, t1, t2 };
      for (int k = 0, n = 0; k < 3; ++k)
      {
        st[k] += t[k];
        ste[k] += t[k] * e;
        sjt[k] += t[k] * j;
        for (int l = k; l < 3; ++l)
          stt[n++] += t[k] * t[l];  // the upper triangle, row after row
      }
    }
  }
  const double n = static_cast<double>(P * P);
  const Eigen::Vector3d St(st[0], st[1], st[2]);
  Eigen::Matrix3d Stt;
  Stt << stt[0], stt[1], stt[2], stt[1], stt[3], stt[4], stt[2], stt[4], stt[5];
  out.h = sjj - static_cast<double>(sj) * sj / n;
  out.g = sje - static_cast<double>(sj) * se / n;
  out.c = Eigen::Vector3d(sjt[0], sjt[1], sjt[2]) - St * (sj / n);
  out.b = Eigen::Vector3d(ste[0], ste[1], ste[2]) - St * (se / n);
  out.B = Stt - St * St.transpose() / n;
  out.ms = (see - static_cast<double>(se) * se / n) / n;
  return out.h > 1e-6;
}

/// The rotation fitted jointly with the inverse depths of patches every 2P pixels (started from
/// the mean of their pixels' from the translational flow `tflow`, where a quarter of them have
/// one), by Gauss-Newton on the mean-normalised brightness with the patches' unknowns
/// eliminated (Schur complement) and each patch weighted by Huber's weight of its RMS residual.
/// False where it cannot (too few patches, a step that is not finite, a correction over
/// `max_rad`): T is then left as it was. `padded`: the reference with a border of one pixel
/// before and two after, as the kernels read it (sampled bicubically).
bool fitRotationWithPatches(const cv::Mat& cur8, const cv::Mat& padded, const PyramidLevel& cur, const cv::Mat& tflow,
                            const PinholeCamera& cam, int P, int iterations, double max_rad, Eigen::Isometry3d& T)
{
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  const Eigen::Matrix3d Kinv = K.inverse(), R0 = T.linear();
  const Eigen::Vector3d md = K * T.translation();
  JointSetup js;
  js.m0 = static_cast<float>(md.x());
  js.m1 = static_cast<float>(md.y());
  js.m2 = static_cast<float>(md.z());
  js.ifx = static_cast<float>(1.0 / cam.fx);
  js.ify = static_cast<float>(1.0 / cam.fy);
  js.cx = static_cast<float>(cam.cx);
  js.cy = static_cast<float>(cam.cy);
  js.xmax = static_cast<float>(cur8.cols - 1);  // the reference's size
  js.ymax = static_cast<float>(cur8.rows - 1);
  struct Patch
  {
    int x0, y0;
    float rho;
  };
  thread_local std::vector<Patch> patches;
  patches.clear();
  const Eigen::Matrix3f A0 = (K * R0 * Kinv).cast<float>();
  for (int y0 = 0; y0 + P <= cur8.rows; y0 += 2 * P)
    for (int x0 = 0; x0 + P <= cur8.cols; x0 += 2 * P)
    {
      float sum = 0.f;
      int measured = 0;
      for (int v = y0; v < y0 + P; ++v)
      {
        const cv::Vec2f* t = tflow.ptr<cv::Vec2f>(v);
        for (int u = x0; u < x0 + P; ++u)
        {
          const Eigen::Vector3f q = A0 * Eigen::Vector3f(static_cast<float>(u), static_cast<float>(v), 1.f);
          const float r = rhoFromFlow(q.x(), q.y(), q.z(), js.m0, js.m1, js.m2, t[u][0], t[u][1]);
          if (std::abs(r) <= std::numeric_limits<float>::max())
          {
            sum += r;
            ++measured;
          }
        }
      }
      if (measured * 4 >= P * P)
        patches.push_back({ x0, y0, sum / static_cast<float>(measured) });
    }
  if (patches.size() < 50)
    return false;
  Eigen::Matrix3d R = R0;
  thread_local std::vector<JointPatch> jp;
  thread_local std::vector<char> ok;
  jp.resize(patches.size());
  ok.resize(patches.size());
  const double k = 4.0;  // Huber's knee on a patch's RMS brightness residual (8-bit levels)
  for (int it = 0; it < iterations; ++it)
  {
    js.A = (K * R * Kinv).cast<float>();
    js.M = (K * R).cast<float>();
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int used = 0;
    for (size_t i = 0; i < patches.size(); ++i)
    {
      ok[i] = jointPatch(js, padded, cur8, cur, patches[i].x0, patches[i].y0, P, patches[i].rho, jp[i]);
      if (!ok[i])
        continue;
      const JointPatch& p = jp[i];
      const double rms = std::sqrt(std::max(p.ms, 0.0)), w = rms <= k ? 1.0 : k / rms;
      H += w * (p.B - p.c * p.c.transpose() / p.h);
      rhs += w * (p.b - p.c * (p.g / p.h));
      ++used;
    }
    if (used < 50)
      return false;
    const Eigen::Vector3d step = -H.ldlt().solve(rhs);
    if (!step.allFinite())
      return false;
    for (size_t i = 0; i < patches.size(); ++i)
      if (ok[i])
        patches[i].rho -= static_cast<float>((jp[i].g + jp[i].c.dot(step)) / jp[i].h);
    R = R * expSO3(step);
  }
  const double angle = logSO3(R0.transpose() * R).norm();
  if (!(angle <= max_rad))
    return false;
  T.linear() = R;
  return true;
}
}  // namespace

int refineAlongEpipolar(const cv::Mat& cur8, const cv::Mat& ref8, const PyramidLevel& cur, const PinholeCamera& cam,
                        const Eigen::Isometry3d& T_ref_cur, const DepthConfig& config, cv::Mat& tflow,
                        Eigen::Isometry3d* fitted)
{
  const int iterations = config.epipolar_iterations, P = config.epipolar_patch_size, S = config.epipolar_patch_stride;
  if (fitted)
    *fitted = T_ref_cur;
  if (iterations <= 0 || tflow.empty())
    return 0;
  if (cur8.type() != CV_8UC1 || ref8.type() != CV_8UC1 || cur8.size() != ref8.size() || cur8.size() != tflow.size() ||
      tflow.type() != CV_32FC2 || cur.gx.size() != cur8.size() || cur.gy.size() != cur8.size() || P < 2 || S < 1)
    throw std::invalid_argument("the epipolar refinement needs two 8-bit images, the gradients and a flow of one size");
  const int W = cur8.cols, H = cur8.rows;
  if (W < P + 1 || H < P + 1)
    return 0;
  Eigen::Isometry3d T = T_ref_cur;
  Eigen::Matrix3d KRKinv;
  Eigen::Vector3d md;
  epipolar::setup(cam, T, KRKinv, md);
  Eigen::Matrix3f A = KRKinv.cast<float>();
  const float m0 = static_cast<float>(md.x()), m1 = static_cast<float>(md.y()), m2 = static_cast<float>(md.z());
  // Per pixel: q = K R K⁻¹ (u, v, 1); its brightness; a = 255 ∇I·(m q₃ − q m₃), so that its
  // reference brightness moves at a / (q₃ + ρ m₃)² per unit of ρ (dp/dρ = (m q₃ − q m₃) / (q₃ +
  // ρ m₃)²); its inverse depth from the flow (0 and not counted where there is none), the flow's
  // distance along the line being d = t·ê = ρ s / (q₃ + ρ m₃) with s = |m q₃ − q m₃| / q₃. Then
  // the sums, over the patches that cover it, of their inverse depths and of their weights. Kept
  // from call to call.
  thread_local cv::Mat QX, QY, QZ, IC, AJ, R0, FIN, num, den, ref, sum_r0, sum_fin;
  for (cv::Mat* m : { &QX, &QY, &QZ, &IC, &AJ, &R0, &FIN, &num, &den })
    m->create(H, W, CV_32F);
  num.setTo(0);
  den.setTo(0);
  // The reference with its border repeated, a row and column before and two after: the cubic
  // reads 4×4 pixels around each position.
  cv::copyMakeBorder(ref8, ref, 1, 2, 1, 2, cv::BORDER_REPLICATE);
  // The rotation first, where asked (the flow's inverse depths are then read at the new
  // rotational positions: the correction is a small fraction of a pixel).
  if (fitted && config.epipolar_rotation_iterations > 0 && config.max_rotation_correction_deg > 0.0 &&
      fitRotationWithPatches(cur8, ref, cur, tflow, cam, P, config.epipolar_rotation_iterations,
                             config.max_rotation_correction_deg * M_PI / 180.0, T))
  {
    epipolar::setup(cam, T, KRKinv, md);
    A = KRKinv.cast<float>();
    *fitted = T;
  }
  for (int v = 0; v < H; ++v)
    planeRow(W, static_cast<float>(v), A, m0, m1, m2, reinterpret_cast<const float*>(tflow.ptr<cv::Vec2f>(v)),
             cur.gx.ptr<float>(v), cur.gy.ptr<float>(v), cur8.ptr<uchar>(v), QX.ptr<float>(v), QY.ptr<float>(v),
             QZ.ptr<float>(v), IC.ptr<float>(v), AJ.ptr<float>(v), R0.ptr<float>(v), FIN.ptr<float>(v));
  // The patches' starts from sums over them (integral images: a patch's sum in four reads).
  cv::integral(R0, sum_r0, CV_64F);
  cv::integral(FIN, sum_fin, CV_64F);
  const std::string target = simdTarget();
  // The steps before the last sample the reference bilinearly (they move ρ from the flow's start,
  // a tenth of a pixel and more), the last bicubically: it decides where ρ ends, and bilinear
  // samples would draw it towards whole-pixel shifts (doc/depth.md).
  auto bilinear = &detail::patchResiduals<false>;
  auto cubic = &detail::patchResiduals<true>;
#if defined(HFR_EGOMOTION_X86_KERNELS)
  if (P == 8 && (target == "avx2" || target == "avx512"))
  {
    bilinear = &detail::patchResidualsAvx2<false>;
    cubic = &detail::patchResidualsAvx2<true>;
  }
#endif
  detail::PatchPlanes pp;
  pp.stride = static_cast<size_t>(QX.step1());
  pp.rows = pp.cols = P;
  pp.ref = ref.ptr<uchar>(1) + 1;
  pp.ref_step = static_cast<int>(ref.step);
  pp.xmax = static_cast<float>(W - 1);
  pp.ymax = static_cast<float>(H - 1);
  pp.m0 = m0;
  pp.m1 = m1;
  pp.m2 = m2;
  const float n = static_cast<float>(P * P);
  std::vector<float> e(static_cast<size_t>(P * P));
  for (int y0 = 0; y0 + P <= H; y0 += S)
    for (int x0 = 0; x0 + P <= W; x0 += S)
    {
      // The start: the mean inverse depth of the patch's measured pixels (a quarter at least).
      auto box = [&](const cv::Mat& I) {
        return I.at<double>(y0 + P, x0 + P) - I.at<double>(y0, x0 + P) - I.at<double>(y0 + P, x0) + I.at<double>(y0, x0);
      };
      const double measured = box(sum_fin);
      if (measured * 4 < P * P)
        continue;
      float rho = static_cast<float>(box(sum_r0) / measured);
      pp.qx = QX.ptr<float>(y0) + x0;
      pp.qy = QY.ptr<float>(y0) + x0;
      pp.qz = QZ.ptr<float>(y0) + x0;
      pp.ic = IC.ptr<float>(y0) + x0;
      pp.a = AJ.ptr<float>(y0) + x0;
      // Gauss-Newton on the mean-normalised brightness difference (an offset between the frames
      // is free). A patch that leaves the reference is not used.
      bool ok = true;
      for (int it = 0; it < iterations && ok; ++it)
      {
        float sums[4];
        ok = (it + 1 < iterations ? bilinear : cubic)(pp, rho, e.data(), sums) == 0;
        const float h = sums[2] - sums[1] * sums[1] / n, g = sums[3] - sums[1] * sums[0] / n;
        ok = ok && h > 1e-6f;
        rho -= ok ? g / h : 0.f;
        ok = ok && std::isfinite(rho);
      }
      if (!ok)
        continue;
      // Densification: each pixel weighted by the patch's fit there (its brightness difference at
      // the last step's start: a pass more at the result changed no figure), as DIS densifies.
      for (int v = y0; v < y0 + P; ++v)
        densifyRow(P, rho, e.data() + (v - y0) * P, num.ptr<float>(v) + x0, den.ptr<float>(v) + x0);
    }
  int refined = 0;
  for (int v = 0; v < H; ++v)
    refined += resultRow(W, m0, m1, m2, num.ptr<float>(v), den.ptr<float>(v), QX.ptr<float>(v), QY.ptr<float>(v),
                         QZ.ptr<float>(v), reinterpret_cast<float*>(tflow.ptr<cv::Vec2f>(v)));
  return refined;
}
}  // namespace hfr_egomotion
