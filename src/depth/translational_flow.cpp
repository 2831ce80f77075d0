#include "hfr_egomotion/depth/translational_flow.h"

#include "epipolar.h"

#include <algorithm>
#include <cmath>
#include <vector>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/optflow.hpp>

namespace hfr_egomotion
{
void composeMotion(RelativeMotion& m, const RelativeMotion& next)
{
  const Matrix6d A = adjoint(m.T);
  m.covariance += A * next.covariance * A.transpose();
  m.T = m.T * next.T;
  m.dt += next.dt;
  m.valid = m.valid && next.valid;
  m.frames += next.frames;
}

void ReferenceChain::start(double stamp, const cv::Mat& image8)
{
  image8.copyTo(reference_);
  reference_stamp_ = last_stamp_ = stamp;
  motion_ = RelativeMotion();
  started_ = true;
}

bool ReferenceChain::add(double stamp, const RelativeMotion& frame_motion)
{
  // The motion must start where the chain ends (1 µs: stamps travel as ROS times).
  if (!started_ || !(std::abs(stamp - frame_motion.dt - last_stamp_) < 1e-6) || !(stamp > last_stamp_))
    return false;
  composeMotion(motion_, frame_motion);
  last_stamp_ = stamp;
  return true;
}

bool ReferencePolicy::due(const ReferenceChain& chain) const
{
  if (!chain.started() || chain.motion().frames < 1)
    return false;
  const RelativeMotion& m = chain.motion();
  if (max_rate_ > 0.0 && m.dt < 1.0 / max_rate_ - 0.25 * m.dt / m.frames)
    return false;
  if (m.frames >= gap_)
    return true;
  if (!(target_ > 0.0))
    return false;
  if (!(px_per_m_ > 0.0))  // no flow measured yet: as soon as the rate allows (with no bound, the gap)
    return max_rate_ > 0.0;
  return px_per_m_ * m.T.translation().norm() >= target_;
}

void ReferencePolicy::measured(double median_px, const RelativeMotion& motion)
{
  const double t = motion.T.translation().norm();
  px_per_m_ = t > 0.0 && median_px > 0.0 ? median_px / t : 0.0;
}

DenseFlow::DenseFlow(const DepthConfig& c)
{
  const std::string bad = c.validate();
  if (!bad.empty())
    throw std::invalid_argument(bad);
  if (c.flow_method == "tvl1")
  {
    impl_ = cv::optflow::DualTVL1OpticalFlow::create();
    return;
  }
  const int preset = c.dis_preset == "ultrafast" ? cv::DISOpticalFlow::PRESET_ULTRAFAST
                     : c.dis_preset == "medium"  ? cv::DISOpticalFlow::PRESET_MEDIUM
                                                 : cv::DISOpticalFlow::PRESET_FAST;
  cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(preset);
  if (c.dis_finest_scale >= 0)
    dis->setFinestScale(c.dis_finest_scale);
  if (c.dis_patch_size > 0)
    dis->setPatchSize(c.dis_patch_size);
  if (c.dis_patch_stride > 0)
    dis->setPatchStride(c.dis_patch_stride);
  if (c.dis_refinement_iterations >= 0)
    dis->setVariationalRefinementIterations(c.dis_refinement_iterations);
  impl_ = dis;
}

void DenseFlow::compute(const cv::Mat& cur8, const cv::Mat& ref8, cv::Mat& flow)
{
  if (cur8.type() != CV_8UC1 || ref8.type() != CV_8UC1 || cur8.size() != ref8.size())
    throw std::invalid_argument("dense flow needs two 8-bit images of one size");
  impl_->calc(cur8, ref8, flow);
}

void toFlowImage(const cv::Mat& blurred, cv::Mat& out8)
{
  blurred.convertTo(out8, CV_8U, 255.0);
}

namespace
{
/// A row's rotational positions, epipolar directions and gradients along them (float, every
/// argument by value or restrict pointer, so that the loop vectorises): q = (q0, q1, q2) + u dq.
void rayRow(int width, float q0, float q1, float q2, float d0, float d1, float d2, float m0, float m1, float m2,
            const float* __restrict gx, const float* __restrict gy, float* __restrict rot, float* __restrict dir,
            float* __restrict j)
{
  for (int u = 0; u < width; ++u)
  {
    const epipolar::RayT<float> e = epipolar::ray<float>(q0 + u * d0, q1 + u * d1, q2 + u * d2, m0, m1, m2);
    rot[2 * u] = e.p0x;
    rot[2 * u + 1] = e.p0y;
    dir[2 * u] = e.ex;
    dir[2 * u + 1] = e.ey;
    j[u] = gx[u] * e.ex + gy[u] * e.ey;
  }
}
/// One row of the translational flow: the dense flow minus the rotational position; NaN where
/// the image gradient along the epipolar line is under `min_g` (textureless, also at the
/// epipole) or the flow lies further than `max_perp` from that line (off it, or not finite).
/// Adds to both counts and returns the row's measured pixels. Vectorises (no branch).
int subtractRow(int width, float v, const float* __restrict flow, const float* __restrict rot,
                const float* __restrict dir, const float* __restrict j, float min_g, float max_perp,
                float* __restrict out, int& textureless, int& off_epipolar)
{
  const float nan = std::numeric_limits<float>::quiet_NaN(), big = std::numeric_limits<float>::max();
  int no_texture = 0, off = 0;
  for (int u = 0; u < width; ++u)
  {
    const float tx = u + flow[2 * u] - rot[2 * u], ty = v + flow[2 * u + 1] - rot[2 * u + 1];
    const float perp = std::abs(tx * dir[2 * u + 1] - ty * dir[2 * u]);
    const int texture = std::abs(j[u]) >= min_g;  // false for NaN: at the epipole there is no line
    const int on = (std::abs(tx) <= big) & (std::abs(ty) <= big) & (perp <= max_perp);
    no_texture += 1 - texture;
    off += texture & (1 - on);
    const bool ok = (texture & on) != 0;
    out[2 * u] = ok ? tx : nan;
    out[2 * u + 1] = ok ? ty : nan;
  }
  textureless += no_texture;
  off_epipolar += off;
  return width - no_texture - off;
}
}  // namespace

namespace
{
/// Each pixel's rotational position, epipolar direction and gradient along it for T_ref_cur.
void rays(const PyramidLevel& cur, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur, cv::Mat& rot,
          cv::Mat& dir, cv::Mat& J)
{
  const int W = cur.gx.cols, H = cur.gx.rows;
  Eigen::Matrix3d KRKinv;
  Eigen::Vector3d m;
  epipolar::setup(cam, T_ref_cur, KRKinv, m);
  rot.create(H, W, CV_32FC2);
  dir.create(H, W, CV_32FC2);
  J.create(H, W, CV_32F);
  const Eigen::Vector3f dq = KRKinv.col(0).cast<float>(), mf = m.cast<float>();
  for (int v = 0; v < H; ++v)
  {
    // q = K R K⁻¹ (u, v, 1) grows by the first column along the row.
    const Eigen::Vector3f q = (KRKinv * Eigen::Vector3d(0.0, v, 1.0)).cast<float>();
    rayRow(W, q.x(), q.y(), q.z(), dq.x(), dq.y(), dq.z(), mf.x(), mf.y(), mf.z(), cur.gx.ptr<float>(v),
           cur.gy.ptr<float>(v), reinterpret_cast<float*>(rot.ptr<cv::Vec2f>(v)),
           reinterpret_cast<float*>(dir.ptr<cv::Vec2f>(v)), J.ptr<float>(v));
  }
}

/// The rotation correction δθ (T_ref_cur's rotation becomes R exp(δθ)) that brings the dense
/// flow onto its epipolar lines: each textured pixel's distance from its line, d = ê⊥ · (x + f −
/// p₀), moves by −ê⊥ᵀ ∂p₀/∂δθ δθ; a Huber-weighted least squares over every 3rd pixel of every
/// 3rd row. False (no correction) with too few pixels or a step over `max_rad`.
bool fitRotation(const cv::Mat& flow, const PinholeCamera& cam, const Eigen::Isometry3d& T_ref_cur,
                 const cv::Mat& rot, const cv::Mat& dir, const cv::Mat& J, double min_g, double max_rad,
                 Eigen::Vector3d& dtheta)
{
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  const Eigen::Matrix3d Kinv = K.inverse(), KR = K * T_ref_cur.linear();
  struct Sample
  {
    Eigen::Vector3d a;
    double d;
  };
  std::vector<Sample> samples;
  samples.reserve(static_cast<size_t>(flow.rows * flow.cols / 9 + 1));
  for (int v = 0; v < flow.rows; v += 3)
  {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(v);
    const cv::Vec2f* p0 = rot.ptr<cv::Vec2f>(v);
    const cv::Vec2f* e = dir.ptr<cv::Vec2f>(v);
    const float* j = J.ptr<float>(v);
    for (int u = 0; u < flow.cols; u += 3)
    {
      if (!(std::abs(j[u]) >= min_g) || !std::isfinite(f[u][0]) || !std::isfinite(f[u][1]))
        continue;
      const double tx = u + f[u][0] - p0[u][0], ty = v + f[u][1] - p0[u][1];
      const Eigen::Vector2d en(e[u][1], -e[u][0]);
      const double d = en.x() * tx + en.y() * ty;
      if (!(std::abs(d) < 2.0))
        continue;
      const Eigen::Vector3d xb = Kinv * Eigen::Vector3d(u, v, 1.0), q = KR * xb;
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << 1.0, 0.0, -p0[u][0], 0.0, 1.0, -p0[u][1];
      const Eigen::Matrix<double, 2, 3> Jp = dpi / q.z() * (-KR * skew(xb));  // ∂p₀/∂δθ
      samples.push_back({ Jp.transpose() * en, d });
    }
  }
  if (samples.size() < 500)
    return false;
  dtheta.setZero();
  const double k = 0.2;  // px: Huber's knee, about twice the flow's std
  for (int it = 0; it < 4; ++it)
  {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const Sample& x : samples)
    {
      const double r = x.d - x.a.dot(dtheta), w = std::abs(r) <= k ? 1.0 : k / std::abs(r);
      A += w * x.a * x.a.transpose();
      b += w * x.a * x.d;
    }
    dtheta = A.ldlt().solve(b);
  }
  return dtheta.allFinite() && dtheta.norm() <= max_rad;  // a larger step is not a correction
}
}  // namespace

FlowCounts translationalFlow(const cv::Mat& flow_in, const PyramidLevel& cur, const PinholeCamera& cam,
                             const Eigen::Isometry3d& T_ref_cur_in, const DepthConfig& config, cv::Mat& out,
                             Eigen::Isometry3d* refined)
{
  Eigen::Isometry3d T_ref_cur = T_ref_cur_in;
  FlowCounts n;
  const int W = flow_in.cols, H = flow_in.rows;
  n.pixels = W * H;
  out.create(H, W, CV_32FC2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Eigen::Vector3d t = T_ref_cur.translation();
  if (!(t.norm() > 0.0))
  {
    out.setTo(cv::Scalar(nan, nan));
    n.no_translation = n.pixels;
    return n;
  }
  // Each pixel's reference position moves from its rotational one along its epipolar line as
  // its inverse depth grows (epipolar.h). Per pixel: the ρ = 0 position, ê, ∇I·ê; kept from call
  // to call (fresh pages cost more than the loop that fills them).
  thread_local cv::Mat rot, dir, J;
  rays(cur, cam, T_ref_cur, rot, dir, J);
  Eigen::Vector3d dtheta;
  if (refined && config.max_rotation_correction_deg > 0.0 &&
      fitRotation(flow_in, cam, T_ref_cur, rot, dir, J, config.min_gradient,
                  config.max_rotation_correction_deg * M_PI / 180.0, dtheta))
  {
    T_ref_cur.linear() = T_ref_cur.linear() * expSO3(dtheta);
    rays(cur, cam, T_ref_cur, rot, dir, J);
  }
  if (refined)
    *refined = T_ref_cur;
  const float min_g = static_cast<float>(config.min_gradient), max_perp = static_cast<float>(config.max_epipolar_px);
  std::vector<float> lengths;
  lengths.reserve(static_cast<size_t>(n.pixels / 16 + 1));
  for (int v = 0; v < H; ++v)
  {
    float* o = reinterpret_cast<float*>(out.ptr<cv::Vec2f>(v));
    n.measured += subtractRow(W, static_cast<float>(v), reinterpret_cast<const float*>(flow_in.ptr<cv::Vec2f>(v)),
                              reinterpret_cast<const float*>(rot.ptr<cv::Vec2f>(v)),
                              reinterpret_cast<const float*>(dir.ptr<cv::Vec2f>(v)), J.ptr<float>(v), min_g, max_perp,
                              o, n.textureless, n.off_epipolar);
    if ((v & 3) == 0)  // the median's sample: every 4th pixel of every 4th row
      for (int u = 0; u < W; u += 4)
        if (std::isfinite(o[2 * u]))
          lengths.push_back(std::sqrt(o[2 * u] * o[2 * u] + o[2 * u + 1] * o[2 * u + 1]));
  }
  if (!lengths.empty())
  {
    std::nth_element(lengths.begin(), lengths.begin() + static_cast<long>(lengths.size() / 2), lengths.end());
    n.median_px = lengths[lengths.size() / 2];
  }
  return n;
}

void flowToColour(const cv::Mat& flow, double max_px, cv::Mat& bgr)
{
  cv::Mat hsv(flow.size(), CV_8UC3);
  for (int v = 0; v < flow.rows; ++v)
  {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(v);
    cv::Vec3b* h = hsv.ptr<cv::Vec3b>(v);
    for (int u = 0; u < flow.cols; ++u)
    {
      const float x = f[u][0], y = f[u][1];
      if (!std::isfinite(x) || !std::isfinite(y))
      {
        h[u] = cv::Vec3b(0, 0, 0);
        continue;
      }
      const double angle = std::atan2(y, x) * 180.0 / CV_PI;  // (−180, 180]
      const double mag = std::min(1.0, std::hypot(x, y) / max_px);
      h[u] = cv::Vec3b(static_cast<uchar>((angle < 0 ? angle + 360.0 : angle) / 2.0), 255,
                       static_cast<uchar>(std::lround(255.0 * mag)));
    }
  }
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
}
}  // namespace hfr_egomotion
