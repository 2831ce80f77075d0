#include <random>

#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/geometry.h"

using namespace hfr_egomotion;

namespace
{
Vector6d randomTwist(std::mt19937& rng, double scale)
{
  std::uniform_real_distribution<double> u(-scale, scale);
  Vector6d xi;
  for (int i = 0; i < 6; ++i)
    xi[i] = u(rng);
  return xi;
}
}  // namespace

TEST(Geometry, ExpLogRoundTrip)
{
  std::mt19937 rng(3);
  for (double scale : { 1e-8, 1e-3, 0.3, 1.2 })
  {
    for (int i = 0; i < 50; ++i)
    {
      const Vector6d xi = randomTwist(rng, scale);
      EXPECT_LT((logSE3(expSE3(xi)) - xi).norm(), 1e-9 * std::max(1.0, scale)) << "scale " << scale;
    }
  }
}

TEST(Geometry, AdjointMapsTwistsBetweenFrames)
{
  std::mt19937 rng(4);
  for (int i = 0; i < 20; ++i)
  {
    const Eigen::Isometry3d T = expSE3(randomTwist(rng, 1.0));
    const Vector6d xi = randomTwist(rng, 0.5);
    // T exp(ξ) T⁻¹ = exp(Ad_T ξ)
    const Eigen::Isometry3d lhs = T * expSE3(xi) * T.inverse();
    const Eigen::Isometry3d rhs = expSE3(adjoint(T) * xi);
    EXPECT_LT((lhs.matrix() - rhs.matrix()).norm(), 1e-9);
  }
}

TEST(Geometry, RelativeMotionOfConstantTwistIsThatTwist)
{
  Vector6d xi;
  xi << 0.012, -0.001, 0.002, 0.003, -0.004, 0.005;
  const Eigen::Isometry3d T0 = expSE3(Vector6d::Constant(0.2));
  Eigen::Isometry3d prev = T0;
  for (int k = 1; k < 5; ++k)
  {
    const Eigen::Isometry3d cur = prev * expSE3(xi);
    EXPECT_LT((relativeMotion(prev, cur) - xi).norm(), 1e-12);
    prev = cur;
  }
}

TEST(Geometry, CameraMountFollowsRep103AndOpticalConventions)
{
  const Eigen::Isometry3d T = cameraMount(0.2, 0.0, 0.4, 0.0);
  // Optical z looks along base x, optical x points to base −y (right), optical y to base −z.
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_LT((T.translation() - Eigen::Vector3d(0.2, 0.0, 0.4)).norm(), 1e-12);
  // Pitched down: the optical axis points below the horizon.
  const Eigen::Isometry3d P = cameraMount(0.2, 0.0, 0.4, 0.1);
  EXPECT_NEAR((P.linear() * Eigen::Vector3d::UnitZ()).z(), -std::sin(0.1), 1e-12);
}
