#include "hfr_egomotion/depth/direct_measurement.h"

#include "epipolar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace hfr_egomotion
{
namespace
{
constexpr int kSamples = 5;  ///< along the epipolar line, 1 px apart, centred on the pixel
constexpr int kHalf = kSamples / 2;
constexpr int kSearchSteps = 2;  ///< Gauss-Newton steps added after a search (it starts up to 0.25 px off)

/// (x, y) where gradients.h's bilinear may sample it. (A copy of it without its clamps took
/// 4% off this measurement's time: not worth a second one.)
inline bool inside(float x, float y, float xmax, float ymax)
{
  return x >= 0.0f && y >= 0.0f && x < xmax && y < ymax;
}

/// Sum of squared residuals, mean removed (a brightness offset between the frames is no
/// error), of the reference samples `r` against the current ones `c`; `mean_r` their mean.
inline double zssd(const float* r, const float* c, double& mean_r)
{
  double s = 0.0, s2 = 0.0;
  for (int k = 0; k < kSamples; ++k)
  {
    const double e = r[k] - c[k];
    s += e;
    s2 += e * e;
  }
  mean_r = s / kSamples;
  return s2 - s * mean_r;
}
}  // namespace

FlowCounts directTranslationalFlow(const cv::Mat& ref, const PyramidLevel& cur, const PinholeCamera& cam,
                                   const Eigen::Isometry3d& T_ref_cur, const cv::Mat& prior_rho,
                                   const DepthConfig& config, cv::Mat& flow, cv::Mat& sigma_px)
{
  FlowCounts n;
  const int W = cam.width, H = cam.height;
  const cv::Size size(W, H);
  if (W < 2 || H < 2 || ref.type() != CV_32F || ref.size() != size || cur.blurred.type() != CV_32F ||
      cur.blurred.size() != size || cur.gx.size() != size || cur.gy.size() != size)
    throw std::invalid_argument("direct measurement: the reference and current images (CV_32F) and gradients must "
                                "be of the camera's size");
  n.pixels = W * H;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  flow.create(H, W, CV_32FC2);
  sigma_px.create(H, W, CV_32F);
  flow.setTo(cv::Scalar(nan, nan));
  sigma_px.setTo(nan);
  const Eigen::Vector3d t = T_ref_cur.translation();
  if (!(t.norm() > 0.0))
  {
    n.no_translation = n.pixels;
    return n;
  }
  const bool have_prior = !prior_rho.empty() && prior_rho.size() == cv::Size(W, H);
  Eigen::Matrix3d KRKinv;
  Eigen::Vector3d m;
  epipolar::setup(cam, T_ref_cur, KRKinv, m);
  const float xmax = static_cast<float>(W - 1), ymax = static_cast<float>(H - 1);
  const double min_g = config.min_gradient;
  const double max_e = config.direct_max_residual * config.direct_max_residual * kSamples;
  const double var_i2 = 2.0 * config.direct_sigma_intensity * config.direct_sigma_intensity;
  const int iterations = config.direct_iterations;
  // The search's reference samples: half-pixel steps from −0.5 − kHalf to the range's end + kHalf.
  const int candidates = static_cast<int>(std::floor(config.direct_search_px * 2.0)) + 2;  // d = −0.5, 0, 0.5, …
  std::vector<float> line(static_cast<size_t>(candidates + 2 * kSamples));
  std::vector<float> lengths;
  lengths.reserve(static_cast<size_t>(n.pixels / 16 + 1));
  for (int v = 0; v < H; ++v)
  {
    const float* gxr = cur.gx.ptr<float>(v);
    const float* gyr = cur.gy.ptr<float>(v);
    const float* pr = have_prior ? prior_rho.ptr<float>(v) : nullptr;
    cv::Vec2f* fo = flow.ptr<cv::Vec2f>(v);
    float* so = sigma_px.ptr<float>(v);
    Eigen::Vector3d q = KRKinv * Eigen::Vector3d(0.0, v, 1.0);
    const Eigen::Vector3d dq = KRKinv.col(0);
    for (int u = 0; u < W; ++u, q += dq)
    {
      const epipolar::Ray ray = epipolar::ray(q, m);
      const double p0x = ray.p0x, p0y = ray.p0y, ex = ray.ex, ey = ray.ey;
      if (!(q.z() > 0.0) || !(ray.rate > 0.0) || !(std::abs(gxr[u] * ex + gyr[u] * ey) >= min_g))
      {
        ++n.textureless;  // also at the epipole itself: no direction to measure along
        continue;
      }
      const float fex = static_cast<float>(ex), fey = static_cast<float>(ey);
      // The current samples c_k at x + k ê, k = −kHalf−1 … kHalf+1, and their derivative along ê.
      float c[kSamples + 2];
      bool ok = inside(u - (kHalf + 1) * fex, v - (kHalf + 1) * fey, xmax, ymax) &&
                inside(u + (kHalf + 1) * fex, v + (kHalf + 1) * fey, xmax, ymax);
      if (!ok)
      {
        ++n.no_match;
        continue;
      }
      for (int k = 0; k < kSamples + 2; ++k)
        c[k] = bilinear(cur.blurred, u + (k - kHalf - 1) * fex, v + (k - kHalf - 1) * fey);
      const float* cc = c + 1;  // k = −kHalf … kHalf
      double g[kSamples], gm = 0.0;
      for (int k = 0; k < kSamples; ++k)
      {
        g[k] = 0.5 * (c[k + 2] - c[k]);
        gm += g[k];
      }
      gm /= kSamples;
      double hess = 0.0;
      for (double& x : g)
      {
        x -= gm;
        hess += x * x;
      }
      if (!(hess > 0.0))
      {
        ++n.textureless;
        continue;
      }
      // Reference samples at p0 + (d + k) ê.
      float r[kSamples];
      auto sample = [&](double d) {
        const float x0 = static_cast<float>(p0x + (d - kHalf) * ex), y0 = static_cast<float>(p0y + (d - kHalf) * ey);
        if (!inside(x0, y0, xmax, ymax) || !inside(x0 + (kSamples - 1) * fex, y0 + (kSamples - 1) * fey, xmax, ymax))
          return false;
        for (int k = 0; k < kSamples; ++k)
          r[k] = bilinear(ref, x0 + k * fex, y0 + k * fey);
        return true;
      };
      auto refine = [&](double& d, double& e, int steps) {
        for (int it = 0;; ++it)
        {
          if (!sample(d))
            return false;
          double mean_r = 0.0;
          e = zssd(r, cc, mean_r);
          if (it == steps)
            return true;
          double b = 0.0;
          for (int k = 0; k < kSamples; ++k)
            b += g[k] * (r[k] - cc[k] - mean_r);
          d -= std::max(-1.0, std::min(1.0, b / hess));
        }
      };
      double d = 0.0, e = std::numeric_limits<double>::infinity();
      bool found = false;
      const float rho0 = pr ? pr[u] : nan;
      if (rho0 > 0.0f)
      {
        const double s = q.z() + rho0 * m.z();
        if (s > 0.0)
        {
          d = ((q.x() + rho0 * m.x()) / s - p0x) * ex + ((q.y() + rho0 * m.y()) / s - p0y) * ey;
          found = refine(d, e, iterations) && e <= max_e;
        }
      }
      if (!found)
      {
        // Search: reference samples along the line every half pixel, each candidate d uses
        // every second one from its start.
        const double start = -0.5 - kHalf;
        int valid_from = -1, valid_to = -1;
        for (size_t j = 0; j < line.size(); ++j)
        {
          const float x = static_cast<float>(p0x + (start + 0.5 * j) * ex), y = static_cast<float>(p0y + (start + 0.5 * j) * ey);
          if (inside(x, y, xmax, ymax))
          {
            line[j] = bilinear(ref, x, y);
            if (valid_from < 0)
              valid_from = static_cast<int>(j);
            valid_to = static_cast<int>(j);
          }
          else if (valid_from >= 0)
            break;
        }
        double best = std::numeric_limits<double>::infinity();
        int best_i = -1;
        for (int i = 0; i < candidates; ++i)
        {
          if (i < valid_from || i + 2 * (kSamples - 1) > valid_to)
            continue;
          float rs[kSamples];
          for (int k = 0; k < kSamples; ++k)
            rs[k] = line[static_cast<size_t>(i + 2 * k)];
          double mean_r = 0.0;
          const double ei = zssd(rs, cc, mean_r);
          if (ei < best)
          {
            best = ei;
            best_i = i;
          }
        }
        if (best_i >= 0)
        {
          d = -0.5 + 0.5 * best_i;
          found = refine(d, e, iterations + kSearchSteps) && e <= max_e;
        }
      }
      if (!found)
      {
        ++n.no_match;
        continue;
      }
      fo[u] = cv::Vec2f(static_cast<float>(d * ex), static_cast<float>(d * ey));
      so[u] = static_cast<float>(std::sqrt(var_i2 / hess));
      ++n.measured;
      if ((u & 3) == 0 && (v & 3) == 0)
        lengths.push_back(static_cast<float>(std::abs(d)));
    }
  }
  if (!lengths.empty())
  {
    std::nth_element(lengths.begin(), lengths.begin() + static_cast<long>(lengths.size() / 2), lengths.end());
    n.median_px = lengths[lengths.size() / 2];
  }
  return n;
}
}  // namespace hfr_egomotion
