#include "hfr_egomotion/runtime/rectification.h"

#include <cmath>
#include <stdexcept>

namespace hfr_egomotion
{
void undistortRectifyMap(const cv::Matx33d& K, const std::vector<double>& D, const cv::Matx33d& R,
                         const cv::Matx33d& P, cv::Size size, cv::Mat& map_x, cv::Mat& map_y)
{
  if (!D.empty() && D.size() != 4 && D.size() != 5 && D.size() != 8)
    throw std::invalid_argument("distortion needs 4 or 5 (plumb_bob) or 8 (rational_polynomial) coefficients, got " +
                                std::to_string(D.size()));
  double k[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };  // k1 k2 p1 p2 k3 k4 k5 k6
  for (size_t i = 0; i < D.size(); ++i)
    k[i] = D[i];
  const cv::Matx33d PR = P * R;
  if (std::abs(cv::determinant(PR)) < 1e-12)
    throw std::invalid_argument("the rectified projection P·R is singular");
  const cv::Matx33d iR = PR.inv();
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  map_x.create(size, CV_32FC1);
  map_y.create(size, CV_32FC1);
  for (int v = 0; v < size.height; ++v)
  {
    float* mx = map_x.ptr<float>(v);
    float* my = map_y.ptr<float>(v);
    // The ray of (u, v) is iR·(u, v, 1), linear in u: start at u = 0 and step by iR's first column.
    double X = iR(0, 1) * v + iR(0, 2), Y = iR(1, 1) * v + iR(1, 2), W = iR(2, 1) * v + iR(2, 2);
    for (int u = 0; u < size.width; ++u, X += iR(0, 0), Y += iR(1, 0), W += iR(2, 0))
    {
      const double w = W != 0.0 ? 1.0 / W : 1.0;
      const double x = X * w, y = Y * w;
      const double x2 = x * x, y2 = y * y, r2 = x2 + y2, xy2 = 2.0 * x * y;
      const double radial = (1.0 + ((k[4] * r2 + k[1]) * r2 + k[0]) * r2) / (1.0 + ((k[7] * r2 + k[6]) * r2 + k[5]) * r2);
      const double xd = x * radial + k[2] * xy2 + k[3] * (r2 + 2.0 * x2);
      const double yd = y * radial + k[2] * (r2 + 2.0 * y2) + k[3] * xy2;
      mx[u] = static_cast<float>(fx * xd + cx);
      my[u] = static_cast<float>(fy * yd + cy);
    }
  }
}
}  // namespace hfr_egomotion
