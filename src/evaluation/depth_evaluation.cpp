#include "hfr_egomotion/evaluation/depth_evaluation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/evaluation/evaluation.h"

namespace hfr_egomotion
{
namespace
{
bool has(float z)
{
  return std::isfinite(z) && z > 0.0f;
}
}  // namespace

cv::Mat depthAtLevel(const cv::Mat& gt, int factor)
{
  if (factor <= 1)
    return gt.clone();
  cv::Mat out(gt.rows / factor, gt.cols / factor, CV_32F, cv::Scalar(0));
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u)
    {
      double sum = 0, lo = 1e30, hi = 0;
      bool ok = true;
      for (int dv = 0; dv < factor && ok; ++dv)
        for (int du = 0; du < factor; ++du)
        {
          const float z = gt.at<float>(v * factor + dv, u * factor + du);
          if (!has(z))
          {
            ok = false;
            break;
          }
          sum += z;
          lo = std::min(lo, static_cast<double>(z));
          hi = std::max(hi, static_cast<double>(z));
        }
      if (ok && hi <= 1.05 * lo)
        out.at<float>(v, u) = static_cast<float>(sum / (factor * factor));
    }
  return out;
}

cv::Mat depthEdges(const cv::Mat& gt, int radius)
{
  cv::Mat e(gt.size(), CV_8U, cv::Scalar(0));
  for (int v = 0; v < gt.rows; ++v)
    for (int u = 0; u < gt.cols; ++u)
    {
      const float z = gt.at<float>(v, u);
      if (!has(z))
        continue;
      const int nb[4][2] = { { v - 1, u }, { v + 1, u }, { v, u - 1 }, { v, u + 1 } };
      for (const auto& n : nb)
      {
        if (n[0] < 0 || n[1] < 0 || n[0] >= gt.rows || n[1] >= gt.cols)
          continue;
        const float w = gt.at<float>(n[0], n[1]);
        if (!has(w) || std::max(z, w) > 1.1f * std::min(z, w))
          e.at<uint8_t>(v, u) = 255;
      }
    }
  if (radius > 0)
    cv::dilate(e, e, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  return e;
}

DepthScore scoreDepth(const cv::Mat& depth, const cv::Mat& gt, const cv::Mat& rho, const cv::Mat& rho_var, double scale)
{
  DepthScore s;
  s.scale = scale;
  // An empty estimate (a map that has just started again) has no pixel.
  if ((!depth.empty() && depth.size() != gt.size()) || (!rho.empty() && (rho.size() != gt.size() || rho_var.size() != gt.size())))
    throw std::invalid_argument("depth scores need the estimate and the ground truth at one size");
  const cv::Mat edges = depthEdges(gt, 3);
  std::vector<double> err, edge_err;
  double within = 0, nees = 0;
  for (int v = 0; v < gt.rows; ++v)
    for (int u = 0; u < gt.cols; ++u)
    {
      const float zg = gt.at<float>(v, u);
      if (!has(zg))
        continue;
      ++s.valid;
      if (!rho.empty() && !rho_var.empty() && has(rho.at<float>(v, u)) && std::isfinite(rho_var.at<float>(v, u)))
      {
        const double d = rho.at<float>(v, u) / scale - 1.0 / zg;
        nees += d * d * scale * scale / rho_var.at<float>(v, u);
        ++s.nees_pixels;
      }
      const float z = depth.empty() ? 0.0f : depth.at<float>(v, u);
      if (!has(z))
        continue;
      ++s.confident;
      const double ze = z * scale, e = std::abs(ze - zg) / zg;
      err.push_back(e);
      within += std::max(ze / zg, zg / ze) < 1.1 ? 1 : 0;
      if (edges.at<uint8_t>(v, u))
        edge_err.push_back(e);
    }
  s.confident_fraction = s.valid ? static_cast<double>(s.confident) / s.valid : 0.0;
  s.within_10pct = err.empty() ? 0.0 : within / static_cast<double>(err.size());
  s.edge_pixels = static_cast<int>(edge_err.size());
  s.rel_error_median = medianOf(err, std::nan(""));
  s.rel_error_edges_median = medianOf(edge_err, std::nan(""));
  s.nees_mean = s.nees_pixels ? nees / s.nees_pixels : std::nan("");
  return s;
}

double medianScale(const cv::Mat& depth, const cv::Mat& gt)
{
  std::vector<double> r;
  for (int v = 0; v < gt.rows; ++v)
    for (int u = 0; u < gt.cols; ++u)
      if (has(gt.at<float>(v, u)) && has(depth.at<float>(v, u)))
        r.push_back(gt.at<float>(v, u) / depth.at<float>(v, u));
  return medianOf(r, 1.0);
}
}  // namespace hfr_egomotion
