#include "hfr_egomotion/runtime/camera.h"

#include <cmath>

namespace hfr_egomotion
{
PinholeCamera PinholeCamera::fromFov(int width, int height, double hfov_deg)
{
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  c.fy = c.fx;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

PinholeCamera PinholeCamera::atLevel(int level) const
{
  PinholeCamera c = *this;
  const double s = std::ldexp(1.0, -level);
  c.width = width >> level;
  c.height = height >> level;
  c.fx = fx * s;
  c.fy = fy * s;
  c.cx = (cx + 0.5) * s - 0.5;
  c.cy = (cy + 0.5) * s - 0.5;
  return c;
}

bool PinholeCamera::valid() const
{
  return width > 0 && height > 0 && std::isfinite(fx) && std::isfinite(fy) && fx > 0.0 &&
         fy > 0.0 && std::isfinite(cx) && std::isfinite(cy);
}

Eigen::Matrix<double, 2, 6> flowJacobian(const PinholeCamera& cam, double x, double y, double rho)
{
  // A static point X moves in the camera by dX = −v − ω × X; project and differentiate.
  const double xn = (x - cam.cx) / cam.fx;
  const double yn = (y - cam.cy) / cam.fy;
  Eigen::Matrix<double, 2, 6> A;
  A(0, 0) = -rho * cam.fx;
  A(0, 1) = 0.0;
  A(0, 2) = rho * xn * cam.fx;
  A(0, 3) = xn * yn * cam.fx;
  A(0, 4) = -(1.0 + xn * xn) * cam.fx;
  A(0, 5) = yn * cam.fx;
  A(1, 0) = 0.0;
  A(1, 1) = -rho * cam.fy;
  A(1, 2) = rho * yn * cam.fy;
  A(1, 3) = (1.0 + yn * yn) * cam.fy;
  A(1, 4) = -xn * yn * cam.fy;
  A(1, 5) = -xn * cam.fy;
  return A;
}

}  // namespace hfr_egomotion
