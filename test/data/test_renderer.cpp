#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/gradients.h"
#include "hfr_egomotion/data/renderer.h"
#include "../test_support.h"

using namespace hfr_egomotion;

TEST(Renderer, DeterministicForASeedAndDifferentAcrossSeeds)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 5, 3);
  c.width = c.height = 96;
  const auto a = test::render(c, true);
  const auto b = test::render(c, true);
  for (size_t k = 0; k < a.size(); ++k)
  {
    EXPECT_EQ(cv::norm(a[k].image, b[k].image, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a[k].depth, b[k].depth, cv::NORM_INF), 0.0);
    EXPECT_EQ(a[k].T_odom_base.matrix(), b[k].T_odom_base.matrix());
  }
  c.seed = 6;
  const SequenceRenderer other(c);
  const SequenceRenderer same(test::smallConfig(TrajectoryType::Pioneer, 5, 3));
  EXPECT_GT((other.basePose(200).translation() - same.basePose(200).translation()).norm(), 1e-3);
}

TEST(Renderer, PioneerTrajectoryStaysInItsEnvelope)
{
  for (uint64_t seed : { 1, 2, 3, 4 })
  {
    RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, seed, 1200);  // 10 s at 120 Hz
    const SequenceRenderer r(c);
    double vmin = 1e9, vmax = 0, wz = 0, pitch = 0;
    for (int k = 1; k < c.frames; ++k)
    {
      const Vector6d m = relativeMotion(r.basePose(k - 1), r.basePose(k)) * c.fps;
      vmin = std::min(vmin, m[0]);
      vmax = std::max(vmax, m[0]);
      wz = std::max(wz, std::abs(m[5]));
      const Eigen::Vector3d x = r.basePose(k).linear() * Eigen::Vector3d::UnitX();
      pitch = std::max(pitch, std::abs(std::asin(x.z())));
      EXPECT_NEAR(r.basePose(k).translation().z(), 0.0, 1e-12);
    }
    EXPECT_GE(vmin, 0.5 * std::cos(2.1 * M_PI / 180) - 1e-6) << seed;
    EXPECT_LE(vmax, 1.5 + 1e-6) << seed;
    EXPECT_LE(wz, 30.5 * M_PI / 180) << seed;
    EXPECT_GT(wz, 10.0 * M_PI / 180) << seed;  // it does turn
    EXPECT_LE(pitch, 2.0 * M_PI / 180) << seed;
    EXPECT_GT(pitch, 0.5 * M_PI / 180) << seed;
    // The camera sits 0.4 m above the floor on base_link.
    EXPECT_NEAR(r.baseToCamera().translation().z(), 0.4, 1e-12);
  }
}

TEST(Renderer, GroundTruthMotionIsTheRelativePoseOverTheFrameInterval)
{
  RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 2, 4);
  c.width = c.height = 32;
  const auto f = test::render(c, false);
  for (size_t k = 1; k < f.size(); ++k)
  {
    EXPECT_NEAR(f[k].stamp - f[k - 1].stamp, 1.0 / 120.0, 1e-12);
    const Eigen::Isometry3d rebuilt = f[k - 1].T_odom_base * expSE3(f[k].motion);
    EXPECT_LT((rebuilt.matrix() - f[k].T_odom_base.matrix()).norm(), 1e-10);
  }
  EXPECT_EQ(f[0].motion, Vector6d::Zero());
}

TEST(Renderer, DepthIsTheCorridorGeometry)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 1, 2);
  RenderedFrame f;
  SequenceRenderer(c).render(1, f, true);
  const PinholeCamera cam = c.camera();
  const Eigen::Isometry3d T_wc = f.T_odom_base * c.baseToCamera();
  int checked = 0;
  for (int r = 0; r < c.height; r += 17)
  {
    for (int col = 0; col < c.width; col += 17)
    {
      const Eigen::Vector3d ray((col - cam.cx) / cam.fx, (r - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d d = T_wc.linear() * ray, o = T_wc.translation();
      // Optical depth to each plane of the corridor (floor, ceiling, side walls).
      double z = 1e9;
      if (d.z() < 0)
        z = std::min(z, -o.z() / d.z());
      if (d.z() > 0)
        z = std::min(z, (2.5 - o.z()) / d.z());
      if (d.y() > 0)
        z = std::min(z, (1.5 - o.y()) / d.y());
      if (d.y() < 0)
        z = std::min(z, (-1.5 - o.y()) / d.y());
      if (d.x() > 0)
        z = std::min(z, (30.0 - o.x()) / d.x());
      EXPECT_NEAR(f.depth.at<float>(r, col), z, 1e-4 * z) << r << "," << col;
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST(Renderer, StreetDefaultsAreTheCarsCamera)
{
  const RenderConfig c = RenderConfig::forScene(SceneType::Street);
  EXPECT_EQ(c.trajectory, TrajectoryType::Car);
  EXPECT_EQ(c.width, 1024);
  EXPECT_EQ(c.height, 320);
  EXPECT_EQ(c.hfov_deg, 80.0);
  EXPECT_NEAR(c.baseToCamera().translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(c.baseToCamera().translation().z(), 1.6, 1e-12);
  EXPECT_TRUE(c.validate().empty()) << c.validate();
  RenderConfig wrong = c;
  wrong.trajectory = TrajectoryType::Pioneer;
  EXPECT_NE(wrong.validate().find("street scene and the car trajectory"), std::string::npos);
  wrong = test::smallConfig(TrajectoryType::Car, 1, 2);
  EXPECT_FALSE(wrong.validate().empty());
}

TEST(Renderer, CarTrajectoryStaysInItsEnvelope)
{
  for (uint64_t seed : { 1, 2, 3, 4 })
  {
    RenderConfig c = RenderConfig::forScene(SceneType::Street);
    c.seed = seed;
    c.fps = 30.0;
    c.frames = 1200;  // 40 s
    const SequenceRenderer r(c);
    double vmin = 1e9, vmax = 0, wz = 0, tilt = 0, tilt_max = 0, length = 0;
    for (int k = 1; k < c.frames; ++k)
    {
      const Vector6d m = relativeMotion(r.basePose(k - 1), r.basePose(k)) * c.fps;
      vmin = std::min(vmin, m[0]);
      vmax = std::max(vmax, m[0]);
      wz = std::max(wz, std::abs(m[5]));
      // Left and right turns alternate: the heading stays between 0 and 90°.
      const Eigen::Vector3d x = r.basePose(k).linear() * Eigen::Vector3d::UnitX();
      const double heading = std::atan2(x.y(), x.x());
      EXPECT_GT(heading, -0.05) << seed;
      EXPECT_LT(heading, 0.5 * M_PI + 0.05) << seed;
      length += (r.basePose(k).translation() - r.basePose(k - 1).translation()).norm();
      const Eigen::Vector3d z = r.basePose(k).linear() * Eigen::Vector3d::UnitZ();
      tilt = std::acos(std::min(1.0, z.z()));
      tilt_max = std::max(tilt_max, tilt);
      EXPECT_LT(std::abs(r.basePose(k).translation().z()), 0.02) << seed;
    }
    EXPECT_GE(vmin, 5.0) << seed;
    EXPECT_LE(vmax, 15.0) << seed;
    EXPECT_LE(wz, 30.0 * M_PI / 180) << seed;
    EXPECT_GT(wz, 25.0 * M_PI / 180) << seed;  // it turns at a crossing
    EXPECT_GE(length, 250.0) << seed;
    EXPECT_LT(tilt_max, 3.0 * M_PI / 180) << seed;
    EXPECT_GT(tilt_max, 0.3 * M_PI / 180) << seed;
  }
}

TEST(Renderer, StreetDepthIsTheGroundNearbyAndNothingInTheSky)
{
  RenderConfig c = RenderConfig::forScene(SceneType::Street);
  c.width = 256;
  c.height = 80;
  c.fps = 10.0;
  c.frames = 300;
  c.seed = 2;
  const SequenceRenderer r(c);
  const PinholeCamera cam = c.camera();
  int sky = 0, bright_sky = 0, ground = 0, far = 0;
  double nearest = 1e9;
  for (int k = 0; k < c.frames; k += 15)
  {
    RenderedFrame f;
    r.render(k, f, true);
    const Eigen::Isometry3d T_wc = f.T_odom_base * c.baseToCamera();
    for (int row = 0; row < c.height; ++row)
    {
      for (int col = 0; col < c.width; ++col)
      {
        const float z = f.depth.at<float>(row, col);
        const Eigen::Vector3d d = T_wc.linear() * Eigen::Vector3d((col - cam.cx) / cam.fx, (row - cam.cy) / cam.fy, 1.0);
        if (z == 0.0f)
        {
          ++sky;
          EXPECT_GT(d.z(), 0.0) << "only rays going up see the sky";
          bright_sky += f.image.at<uint8_t>(row, col) > 190;  // untextured (edges excepted)
          continue;
        }
        nearest = std::min(nearest, static_cast<double>(z));
        far += z > 30.0f;
        // A point at the road's height is on the ground plane (z = 0 in odom).
        const Eigen::Vector3d p = T_wc * (z * Eigen::Vector3d((col - cam.cx) / cam.fx, (row - cam.cy) / cam.fy, 1.0));
        if (std::abs(p.z()) < 1e-6)
          ++ground;
        EXPECT_GT(p.z(), -1e-6);
      }
    }
  }
  const double pixels = 20.0 * c.width * c.height;
  EXPECT_GT(sky / pixels, 0.03);
  EXPECT_GT(bright_sky, 0.9 * sky);
  EXPECT_GT(ground / pixels, 0.25);
  EXPECT_GT(far / pixels, 0.01);  // deep views through gaps and down the street
  EXPECT_GT(nearest, 2.0);        // the car never touches a building or a parked car
}

TEST(Renderer, ImagesAreTexturedAndNotSaturatedInBothScenes)
{
  for (SceneType s : { SceneType::Corridor, SceneType::Room })
  {
    for (TrajectoryType t : { TrajectoryType::Pioneer, TrajectoryType::SixDof })
    {
      RenderConfig c = test::smallConfig(t, 3, 1);
      c.scene = s;
      RenderedFrame f;
      SequenceRenderer(c).render(0, f, false);
      cv::Scalar mean, stddev;
      cv::meanStdDev(f.image, mean, stddev);
      EXPECT_GT(stddev[0], 15.0) << sceneName(s) << "/" << trajectoryName(t);
      EXPECT_GT(mean[0], 50.0);
      EXPECT_LT(mean[0], 200.0);
      const double saturated = cv::countNonZero(f.image >= 250) + cv::countNonZero(f.image <= 5);
      EXPECT_LT(saturated / f.image.total(), 0.02);
      // Texture at pixel scale: gradients a real camera would see.
      FramePyramid p;
      p.build(f.intensity, 1);
      cv::Mat mag;
      cv::magnitude(p.level(0).gx, p.level(0).gy, mag);
      EXPECT_GT(cv::mean(mag)[0], 3.0 / 255.0);
    }
  }
}

TEST(Renderer, AntiAliasingMakesSupersamplingConverge)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 4, 1);
  c.noise_sigma_dn = 0.0;
  c.quantize = false;
  RenderedFrame a, b;
  c.supersample = 2;
  SequenceRenderer(c).render(0, a, false);
  c.supersample = 6;
  SequenceRenderer(c).render(0, b, false);
  // Textures finer than two pixels are faded out, so 4 and 36 samples per pixel agree closely.
  const double rms = cv::norm(a.intensity, b.intensity, cv::NORM_L2) / std::sqrt(a.intensity.total()) * 255.0;
  EXPECT_LT(rms, 2.0);
}

TEST(Renderer, NoiseAndBrightnessJitterAreAsConfigured)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 4, 2);
  c.quantize = false;
  c.noise_sigma_dn = 0.0;
  RenderedFrame clean, noisy;
  SequenceRenderer(c).render(0, clean, false);
  c.noise_sigma_dn = 3.0;
  SequenceRenderer(c).render(0, noisy, false);
  cv::Mat diff = (noisy.intensity - clean.intensity) * 255.0;
  cv::Scalar m, s;
  cv::meanStdDev(diff, m, s);
  EXPECT_NEAR(s[0], 3.0, 0.15);
  c.noise_sigma_dn = 0.0;
  c.brightness_jitter = 0.05;
  RenderedFrame j0, j1;
  SequenceRenderer(c).render(0, j0, false);
  SequenceRenderer(c).render(1, j1, false);
  const double g0 = cv::mean(j0.intensity)[0] / cv::mean(clean.intensity)[0];
  EXPECT_GT(std::abs(g0 - 1.0), 1e-4);  // a gain change was applied
  EXPECT_LT(std::abs(g0 - 1.0), 0.25);
}

TEST(Renderer, FramesObeyBrightnessConstancyUnderTheTrueFlow)
{
  // Warping frame k by the flow that true depth and true motion predict must explain most of
  // the change from frame k−1: the renderer and the flow model agree.
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 7, 2);
  c.noise_sigma_dn = 0.0;
  c.quantize = false;
  const auto f = test::render(c, true);
  const PinholeCamera cam = c.camera();
  // Where a point seen at frame 0 appears at frame 1: exact reprojection, no linearisation.
  const Eigen::Isometry3d T_c1_c0 =
      (f[1].T_odom_base * c.baseToCamera()).inverse() * (f[0].T_odom_base * c.baseToCamera());
  FramePyramid p0, p1;
  p0.build(f[0].intensity, 1);
  p1.build(f[1].intensity, 1);
  double warped = 0.0, unwarped = 0.0;
  int n = 0;
  for (int r = 8; r < c.height - 8; ++r)
  {
    for (int col = 8; col < c.width - 8; ++col)
    {
      const double z = f[0].depth.at<float>(r, col);
      const Eigen::Vector3d X1 = T_c1_c0 * Eigen::Vector3d(z * (col - cam.cx) / cam.fx, z * (r - cam.cy) / cam.fy, z);
      const float xs = static_cast<float>(cam.fx * X1.x() / X1.z() + cam.cx);
      const float ys = static_cast<float>(cam.fy * X1.y() / X1.z() + cam.cy);
      if (xs < 0 || ys < 0 || xs > c.width - 1 || ys > c.height - 1)
        continue;
      const double e0 = p1.level(0).blurred.at<float>(r, col) - p0.level(0).blurred.at<float>(r, col);
      const double e1 = bilinear(p1.level(0).blurred, xs, ys) - p0.level(0).blurred.at<float>(r, col);
      unwarped += e0 * e0;
      warped += e1 * e1;
      ++n;
    }
  }
  ASSERT_GT(n, 1000);
  // Measured 0.14: what remains is bilinear interpolation of pixel-scale texture.
  EXPECT_LT(std::sqrt(warped / unwarped), 0.2);
}

TEST(Renderer, InvalidConfigurationsAreRefused)
{
  RenderConfig c;
  c.fps = 0.0;
  EXPECT_THROW(SequenceRenderer{ c }, std::invalid_argument);
  c = RenderConfig();
  c.width = 4;
  EXPECT_THROW(SequenceRenderer{ c }, std::invalid_argument);
  c = RenderConfig();
  c.noise_sigma_dn = -1.0;
  EXPECT_THROW(SequenceRenderer{ c }, std::invalid_argument);
}
