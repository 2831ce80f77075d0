#include "hfr_egomotion/depth/inverse_depth_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hfr_egomotion/runtime/scalar_kalman.h"

namespace hfr_egomotion
{
namespace
{
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
}

namespace
{
/// One pixel's measurement, the arithmetic of measureInverseDepth without a branch, so that a
/// row of pixels vectorises (T = float, fuse) and a single pixel is exact (T = double).
/// `r0..r2`: the current pixel's direction in the reference camera, R x̄; `t0, t1`: the
/// translation's first two components; `m0..m2`: K t (m₂ = t₂); `sigma`: Σ of the motion
/// (row-major 6×6). `ok` false, `rho` NaN: no answer (behind a camera, no translation along the
/// pixel's line).
template <typename T>
struct Measured
{
  T rho, variance, flow_variance, epipolar_px;
  bool ok;
};

template <typename T>
inline Measured<T> measureKernel(T fx, T fy, T cx, T cy, T r0, T r1, T r2, T t0, T t1, T m0, T m1, T m2,
                                 T flow_x, T flow_y, T flow_var_px2, const T* sigma)
{
  // The reference pixel of a current pixel at inverse depth ρ is p = (q + ρ m) / (q₃ + ρ m₃),
  // q = K R x̄, m = K t: p (q₃ + ρ m₃) = q + ρ m is linear in ρ, a ρ = b per image axis, solved by
  // least squares (the projection of the flow on the direction the translation predicts);
  // b = p q₃ − q = flow q₃.
  const T q1 = fx * r0 + cx * r2, q2 = fy * r1 + cy * r2, q3 = r2;
  const T iq3 = T(1) / q3;
  const T px = q1 * iq3 + flow_x, py = q2 * iq3 + flow_y;  // observed reference pixel
  const T ax = m0 - px * m2, ay = m1 - py * m2;
  const T bx = flow_x * q3, by = flow_y * q3;
  const T aa = ax * ax + ay * ay, ab = ax * bx + ay * by;
  const T inv_aa = T(1) / aa;
  const T rho = ab * inv_aa;
  const T s = q3 + rho * m2;  // Z_ref / Z_cur, and the third component of Y = R x̄ + ρ t = ρ X_ref
  const T is = T(1) / s;
  // dp/dρ = a / s; a flow error of σ per axis moves ρ by σ s / |a| along it.
  const T jx = ax * is, jy = ay * is, inv_jj = s * s * inv_aa;
  Measured<T> out;
  out.rho = rho;
  out.flow_variance = flow_var_px2 * inv_jj;
  out.epipolar_px = std::abs(flow_x * ay - flow_y * ax) * std::sqrt(inv_aa);  // the rows do not read it
  // Motion: the point X_ref = Y / ρ moves with a perturbation δ = (δv, δω) by δv + δω × X_ref;
  // its pixel by J_π of that; ρ by −(J_ρ · J_π δX) / |J_ρ|². With 1/X₃ = ρ / s and X₁,₂ / X₃² =
  // Y₁,₂ / (s X₃).
  const T Yx = r0 + rho * t0, Yy = r1 + rho * t1;
  const T iz = rho * is, inv_rho = aa / ab;
  const T w0 = fx * iz * jx, w1 = fy * iz * jy, w2 = -(fx * Yx * jx + fy * Yy * jy) * is * iz;
  const T Xx = Yx * inv_rho, Xy = Yy * inv_rho, Xz = s * inv_rho;
  const T g[6] = { w0 * inv_jj,
                   w1 * inv_jj,
                   w2 * inv_jj,
                   (Xy * w2 - Xz * w1) * inv_jj,
                   (Xz * w0 - Xx * w2) * inv_jj,
                   (Xx * w1 - Xy * w0) * inv_jj };
  T quad = 0;
  for (int i = 0; i < 6; ++i)
  {
    T h = 0;
    for (int j = 0; j < 6; ++j)
      h += sigma[6 * i + j] * g[j];
    quad += g[i] * h;
  }
  out.variance = out.flow_variance + quad;
  // No answer: NaN (a select, not a branch, so that the row vectorises).
  out.ok = q3 > T(0) && aa > T(0) && s > T(0) && rho > T(0);
  if (!out.ok)
    out.rho = std::numeric_limits<T>::quiet_NaN();
  return out;
}

/// measureKernel over a row of `width` pixels: `flow` interleaved (x, y), `sigma_px` each pixel's
/// flow std (kPerPixel) or var0 + rel2 |flow|²; inverse depth (NaN: no answer) and variance out.
/// Scalars by value and restrict pointers, so that the loop vectorises.
template <bool kPerPixel>
void measureRow(int width, float fx, float fy, float cx, float cy, float a0, float a1, float a2, float d0, float d1,
                float d2, float t0, float t1, float m0, float m1, float m2, float var0, float rel2,
                const float* __restrict sigma, const float* __restrict flow, const float* __restrict sigma_px,
                float* __restrict rho_out, float* __restrict var_out)
{
  for (int u = 0; u < width; ++u)
  {
    const float fu = flow[2 * u], fv = flow[2 * u + 1];
    const float fvar = kPerPixel ? sigma_px[u] * sigma_px[u] : var0 + rel2 * (fu * fu + fv * fv);
    const Measured<float> z = measureKernel<float>(fx, fy, cx, cy, a0 + u * d0, a1 + u * d1, a2 + u * d2, t0, t1,
                                                   m0, m1, m2, fu, fv, fvar, sigma);
    rho_out[u] = z.rho;
    var_out[u] = z.variance;
  }
}

/// The move of a row of the map: where each pixel's point lands in the current camera (the
/// nearest pixel's index in a W×H image, −1: none), its inverse depth there and its variance
/// carried through dρ_cur/dρ_ref and inflated by the process noise (`q`, relative std). The
/// row's direction is (a0, a1, a2) + u d; t: the translation from the map's camera into the
/// current one. Vectorises (restrict pointers, no branch).
void moveRow(int W, int H, float fx, float fy, float cx, float cy, float a0, float a1, float a2, float d0, float d1,
             float d2, float t0, float t1, float t2, float q, const float* __restrict rho, const float* __restrict var,
             int* __restrict index, float* __restrict rho_out, float* __restrict var_out)
{
  const float width = static_cast<float>(W), height = static_cast<float>(H);
  for (int u = 0; u < W; ++u)
  {
    const float r = rho[u];
    const float x0 = a0 + u * d0, x1 = a1 + u * d1, x2 = a2 + u * d2;
    // ρ X_cur = R' x̄ + ρ t'
    const float y3 = x2 + r * t2;
    const float iy3 = 1.0f / y3;
    const float fu = fx * (x0 + r * t0) * iy3 + cx + 0.5f, fv = fy * (x1 + r * t1) * iy3 + cy + 0.5f;
    const bool ok = (r > 0.0f) & (y3 > 0.0f) & (fu >= 0.0f) & (fv >= 0.0f) & (fu < width) & (fv < height);
    const int tu = static_cast<int>(ok ? fu : 0.0f), tv = static_cast<int>(ok ? fv : 0.0f);  // the nearest pixel
    index[u] = ok ? tv * W + tu : -1;
    const float rn = r * iy3, dd = x2 * iy3 * iy3;  // dρ_cur / dρ_ref
    rho_out[u] = rn;
    var_out[u] = scalar_kalman::predictVariance(rn, dd * dd * var[u], q);
  }
}

/// A pixel whose inverse depth `r` has the variance `s` is confident when it is known to the
/// relative std `c`.
inline bool isConfident(float r, float s, double c)
{
  return r > 0.0f && s <= c * c * r * r;
}

Eigen::Vector3d pixelTimesK(const PinholeCamera& cam, const Eigen::Vector3d& t)
{
  return Eigen::Vector3d(cam.fx * t.x() + cam.cx * t.z(), cam.fy * t.y() + cam.cy * t.z(), t.z());
}

/// R K⁻¹: the direction of pixel (u, v) in the other camera is R K⁻¹ (u, v, 1).
Eigen::Matrix3d rotationTimesKinv(const PinholeCamera& cam, const Eigen::Matrix3d& R)
{
  Eigen::Matrix3d Kinv;
  Kinv << 1.0 / cam.fx, 0, -cam.cx / cam.fx, 0, 1.0 / cam.fy, -cam.cy / cam.fy, 0, 0, 1;
  return R * Kinv;
}
}  // namespace

bool measureInverseDepth(const PinholeCamera& cam, double u, double v, double flow_x, double flow_y,
                         const Eigen::Isometry3d& T_ref_cur, const Matrix6d& covariance, double sigma_flow_px,
                         InverseDepthMeasurement& out)
{
  const Eigen::Vector3d Rx = rotationTimesKinv(cam, T_ref_cur.linear()) * Eigen::Vector3d(u, v, 1.0);
  const Eigen::Vector3d& t = T_ref_cur.translation();
  const Eigen::Vector3d m = pixelTimesK(cam, t);
  const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> sigma = covariance;
  const Measured<double> z =
      measureKernel<double>(cam.fx, cam.fy, cam.cx, cam.cy, Rx.x(), Rx.y(), Rx.z(), t.x(), t.y(), m.x(), m.y(),
                            m.z(), flow_x, flow_y, sigma_flow_px * sigma_flow_px, sigma.data());
  out.rho = z.rho;
  if (!z.ok)
    return false;
  out.variance = z.variance;
  out.flow_variance = z.flow_variance;
  out.epipolar_px = z.epipolar_px;
  return true;
}

InverseDepthMap::InverseDepthMap(DepthConfig config) : config_(std::move(config))
{
  const std::string bad = config_.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
}

void InverseDepthMap::reset()
{
  rho_.release();
  var_.release();
  misses_.release();
}

void InverseDepthMap::predict(const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur)
{
  move(cam, T_ref_cur);
}

void InverseDepthMap::move(const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur)
{
  const bool same = !rho_.empty() && cam.width == cam_.width && cam.height == cam_.height;
  cam_ = cam;
  if (!same)
  {
    rho_.create(cam.height, cam.width, CV_32F);
    var_.create(cam.height, cam.width, CV_32F);
    misses_.create(cam.height, cam.width, CV_8U);
    rho_.setTo(kNaN);
    var_.setTo(kNaN);
    misses_.setTo(0);
    return;
  }
  const int W = cam.width, H = cam.height;
  rho_.copyTo(rho_prev_);
  rho_next_.create(H, W, CV_32F);
  var_next_.create(H, W, CV_32F);
  misses_next_.create(H, W, CV_8U);
  rho_next_.setTo(kNaN);
  var_next_.setTo(kNaN);
  misses_next_.setTo(0);
  // Each pixel's point, seen from the current camera: ρ X_cur = R' x̄ + ρ t', splatted to its
  // nearest pixel; the nearest surface wins (z-buffer: the largest inverse depth).
  const Eigen::Isometry3d T = T_ref_cur.inverse();
  const Eigen::Matrix3d RKinv = rotationTimesKinv(cam, T.linear());
  const Eigen::Vector3d& t = T.translation();
  const float q = static_cast<float>(config_.process_noise);
  const Eigen::Vector3f du = RKinv.col(0).cast<float>(), tf = t.cast<float>();
  move_index_.resize(static_cast<size_t>(W));
  row_rho_.resize(static_cast<size_t>(W));
  row_var_.resize(static_cast<size_t>(W));
  for (int v = 0; v < H; ++v)
  {
    const float* r = rho_.ptr<float>(v);
    const uint8_t* mi = misses_.ptr<uint8_t>(v);
    const Eigen::Vector3f r0 = (RKinv * Eigen::Vector3d(0.0, v, 1.0)).cast<float>();
    moveRow(W, H, static_cast<float>(cam.fx), static_cast<float>(cam.fy), static_cast<float>(cam.cx),
            static_cast<float>(cam.cy), r0.x(), r0.y(), r0.z(), du.x(), du.y(), du.z(), tf.x(), tf.y(), tf.z(), q, r,
            var_.ptr<float>(v), move_index_.data(), row_rho_.data(), row_var_.data());
    float* target_rho = rho_next_.ptr<float>();
    float* target_var = var_next_.ptr<float>();
    uint8_t* target_misses = misses_next_.ptr<uint8_t>();
    for (int u = 0; u < W; ++u)
    {
      const int k = move_index_[static_cast<size_t>(u)];
      if (k < 0 || target_rho[k] >= row_rho_[static_cast<size_t>(u)])
        continue;
      target_rho[k] = row_rho_[static_cast<size_t>(u)];
      target_var[k] = row_var_[static_cast<size_t>(u)];
      target_misses[k] = mi[u];
    }
  }
  // Holes the splat leaves where the image expands: a pixel with two or more direct neighbours
  // takes the furthest of them (at an occlusion edge, the background it uncovers).
  for (int v = 0; v < H; ++v)
  {
    float* r = rho_.ptr<float>(v);
    float* s = var_.ptr<float>(v);
    uint8_t* mi = misses_.ptr<uint8_t>(v);
    const float* c = rho_next_.ptr<float>(v);
    const float* cs = var_next_.ptr<float>(v);
    const uint8_t* cm = misses_next_.ptr<uint8_t>(v);
    for (int u = 0; u < W; ++u)
    {
      r[u] = c[u];
      s[u] = cs[u];
      mi[u] = cm[u];
      if (c[u] > 0.0f)
        continue;
      int count = 0, best_r = -1, best_c = -1;
      float best = std::numeric_limits<float>::infinity();
      const int nb[4][2] = { { v - 1, u }, { v + 1, u }, { v, u - 1 }, { v, u + 1 } };
      for (const auto& n : nb)
      {
        if (n[0] < 0 || n[1] < 0 || n[0] >= H || n[1] >= W)
          continue;
        const float x = rho_next_.at<float>(n[0], n[1]);
        if (!(x > 0.0f))
          continue;
        ++count;
        if (x < best)
        {
          best = x;
          best_r = n[0];
          best_c = n[1];
        }
      }
      if (count >= 2)
      {
        r[u] = best;
        s[u] = var_next_.at<float>(best_r, best_c);
        mi[u] = misses_next_.at<uint8_t>(best_r, best_c);
      }
    }
  }
  // The splat moved each point to its nearest pixel, up to half a pixel off, and a hole took its
  // furthest neighbour's. Each pixel now reads its point back at its own position: it looks up
  // where it comes from in the old map (at the inverse depth it was given) and interpolates the
  // old map there, where the four pixels around that position lie on one surface (within 5 % of
  // each other), so that a slanted surface neither drifts by half a pixel a move nor, where the
  // image expands (the floor ahead), takes the far side of each hole.
  {
    const Eigen::Matrix3d RKinv_rc = rotationTimesKinv(cam, T_ref_cur.linear());
    const Eigen::Vector3f a = RKinv_rc.col(2).cast<float>(), b = RKinv_rc.col(1).cast<float>(),
                          d = RKinv_rc.col(0).cast<float>(), trc = T_ref_cur.translation().cast<float>();
    const Eigen::Vector3f r3 = T.linear().row(2).transpose().cast<float>();
    const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy), cx = static_cast<float>(cam.cx),
                cy = static_cast<float>(cam.cy), tz = tf.z();
    gather_u_.resize(static_cast<size_t>(W));
    gather_v_.resize(static_cast<size_t>(W));
    gather_k_.resize(static_cast<size_t>(W));
    float* gu = gather_u_.data();
    float* gv = gather_v_.data();
    float* gk = gather_k_.data();
    const float umax = static_cast<float>(W - 1), vmax = static_cast<float>(H - 1);
    for (int v = 0; v < H; ++v)
    {
      float* target = rho_.ptr<float>(v);
      const Eigen::Vector3f base = a + static_cast<float>(v) * b;
      // Where each pixel comes from (−1: nowhere to read) and r₃ · x̄_old: a row at a time, no
      // branch (it vectorises); then the reads.
      for (int u = 0; u < W; ++u)
      {
        const float rn = target[u];
        // ρ' X_old = R x̄' + ρ' t (T_ref_cur = (R, t)); its pixel in the old map.
        const float y0 = base.x() + u * d.x() + rn * trc.x(), y1 = base.y() + u * d.y() + rn * trc.y(),
                    y2 = base.z() + u * d.z() + rn * trc.z();
        const float iz = 1.0f / y2;
        const float xu = fx * y0 * iz + cx, xv = fy * y1 * iz + cy;
        const bool ok = (rn > 0.0f) & (y2 > 0.0f) & (xu >= 0.0f) & (xv >= 0.0f) & (xu < umax) & (xv < vmax);
        gu[u] = ok ? xu : -1.0f;
        gv[u] = xv;
        gk[u] = (r3.x() * y0 + r3.y() * y1 + r3.z() * y2) * iz;
      }
      for (int u = 0; u < W; ++u)
      {
        if (gu[u] < 0.0f)
          continue;
        const int iu = static_cast<int>(gu[u]), iv = static_cast<int>(gv[u]);
        const float au = gu[u] - iu, av = gv[u] - iv;
        const float* o0 = rho_prev_.ptr<float>(iv) + iu;
        const float* o1 = o0 + rho_prev_.step1();
        const float lo = std::min(std::min(o0[0], o0[1]), std::min(o1[0], o1[1]));
        const float hi = std::max(std::max(o0[0], o0[1]), std::max(o1[0], o1[1]));
        if (!(lo > 0.0f) || hi - lo > 0.05f * hi)
          continue;
        const float top = o0[0] + au * (o0[1] - o0[0]), bottom = o1[0] + au * (o1[1] - o1[0]);
        const float ro = top + av * (bottom - top);
        // That point (inverse depth ρ_o at x̄_old = Y / Y₃) in the current camera.
        const float z = gk[u] + ro * tz;
        if (z > 0.0f)
          target[u] = ro / z;
      }
    }
  }
}

DepthCounts InverseDepthMap::update(const cv::Mat& flow, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur,
                                    const Matrix6d& covariance, const cv::Mat& sigma_px)
{
  if (flow.type() != CV_32FC2 || flow.cols != cam.width || flow.rows != cam.height)
    throw std::invalid_argument("translational flow must be CV_32FC2 of the camera's size");
  move(cam, T_ref_cur);
  return fuse(flow, cam, T_ref_cur, covariance, sigma_px);
}

DepthCounts InverseDepthMap::fuse(const cv::Mat& flow, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur,
                                  const Matrix6d& covariance, const cv::Mat& sigma_px)
{
  if (flow.type() != CV_32FC2 || flow.cols != cam.width || flow.rows != cam.height)
    throw std::invalid_argument("translational flow must be CV_32FC2 of the camera's size");
  if (!sigma_px.empty() && (sigma_px.type() != CV_32F || sigma_px.size() != flow.size()))
    throw std::invalid_argument("the flow's std must be CV_32F of the flow's size");
  if (rho_.empty() || rho_.size() != flow.size())
    move(cam, T_ref_cur);  // no map in this frame yet: an empty one
  DepthCounts n;
  n.pixels = cam.width * cam.height;
  const double rho_min = 1.0 / config_.max_depth, rho_max = 1.0 / config_.min_depth;
  const double max_rel2 = config_.max_measurement_rel_std * config_.max_measurement_rel_std;
  const Eigen::Matrix3d RKinv = rotationTimesKinv(cam, T_ref_cur.linear());
  const Eigen::Vector3d& t = T_ref_cur.translation();
  const Eigen::Vector3d m = pixelTimesK(cam, t);
  // The measurement in single precision, a row at a time (it vectorises), then the filter.
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy), cx = static_cast<float>(cam.cx),
              cy = static_cast<float>(cam.cy);
  const float tf[2] = { static_cast<float>(t.x()), static_cast<float>(t.y()) };
  const float mf[3] = { static_cast<float>(m.x()), static_cast<float>(m.y()), static_cast<float>(m.z()) };
  float sigma[36];
  for (int i = 0; i < 36; ++i)
    sigma[i] = static_cast<float>(covariance(i / 6, i % 6));
  const Eigen::Vector3f du = RKinv.col(0).cast<float>();
  // The dense flow's variance per pixel: a constant part and one that grows with the flow
  // (doc/depth.md, "The dense flow's noise grows with the flow"), or the caller's.
  const float var0 = static_cast<float>(config_.flow_sigma_px * config_.flow_sigma_px),
              rel2 = static_cast<float>(config_.flow_sigma_rel * config_.flow_sigma_rel);
  row_rho_.resize(static_cast<size_t>(cam.width));
  row_var_.resize(static_cast<size_t>(cam.width));
  float* zr = row_rho_.data();
  float* zv = row_var_.data();
  for (int v = 0; v < cam.height; ++v)
  {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(v);
    const float* sp = sigma_px.empty() ? nullptr : sigma_px.ptr<float>(v);
    const Eigen::Vector3f r0 = (RKinv * Eigen::Vector3d(0.0, v, 1.0)).cast<float>();
    (sp ? measureRow<true> : measureRow<false>)(cam.width, fx, fy, cx, cy, r0.x(), r0.y(), r0.z(), du.x(), du.y(),
                                                du.z(), tf[0], tf[1], mf[0], mf[1], mf[2], var0, rel2, sigma,
                                                &f[0][0], sp, zr, zv);
    float* r = rho_.ptr<float>(v);
    float* s = var_.ptr<float>(v);
    uint8_t* mi = misses_.ptr<uint8_t>(v);
    for (int u = 0; u < cam.width; ++u)
    {
      if (std::isfinite(f[u][0]) && std::isfinite(f[u][1]))
      {
        ++n.measurements;
        const InverseDepthMeasurement z{ zr[u], zv[u], 0.0, 0.0 };
        if (!(z.rho >= rho_min && z.rho <= rho_max) || !std::isfinite(z.variance))
          ++n.out_of_range;
        else if (z.variance > max_rel2 * z.rho * z.rho)
          ++n.near_focus;
        else if (!(r[u] > 0.0f))
        {
          r[u] = static_cast<float>(z.rho);
          s[u] = static_cast<float>(z.variance);
          mi[u] = 0;
          ++n.initialised;
        }
        else if (!scalar_kalman::passesGate(r[u], s[u], z.rho, z.variance, config_.gate_sigma))
        {
          if (++mi[u] >= config_.max_rejections)
          {
            r[u] = static_cast<float>(z.rho);
            s[u] = static_cast<float>(z.variance);
            mi[u] = 0;
            ++n.restarted;
          }
          else
            ++n.gated;
        }
        else
        {
          double mean = r[u], var = s[u];
          scalar_kalman::update(mean, var, z.rho, z.variance);
          r[u] = static_cast<float>(mean);
          s[u] = static_cast<float>(var);
          mi[u] = 0;
          ++n.updated;
        }
      }
      if (r[u] > 0.0f)
      {
        ++n.with_state;
        n.confident += isConfident(r[u], s[u], config_.confident_rel_std) ? 1 : 0;
      }
    }
  }
  return n;
}

bool InverseDepthMap::confident(int row, int col) const
{
  return isConfident(rho_.at<float>(row, col), var_.at<float>(row, col), config_.confident_rel_std);
}

void InverseDepthMap::depthImage(cv::Mat& depth, cv::Mat* depth_variance) const
{
  depth.create(rho_.size(), CV_32F);
  if (depth_variance)
    depth_variance->create(rho_.size(), CV_32F);
  const double c = config_.confident_rel_std;
  for (int v = 0; v < rho_.rows; ++v)
  {
    const float* r = rho_.ptr<float>(v);
    const float* s = var_.ptr<float>(v);
    float* d = depth.ptr<float>(v);
    float* dv = depth_variance ? depth_variance->ptr<float>(v) : nullptr;
    for (int u = 0; u < rho_.cols; ++u)
    {
      const bool has = r[u] > 0.0f;
      d[u] = isConfident(r[u], s[u], c) ? 1.0f / r[u] : kNaN;
      if (dv)
        dv[u] = has ? s[u] / (r[u] * r[u] * r[u] * r[u]) : kNaN;  // var z = var ρ / ρ⁴
    }
  }
}
}  // namespace hfr_egomotion
