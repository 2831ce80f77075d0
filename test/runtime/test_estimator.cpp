// Accuracy of the estimator on rendered sequences with known motion. Each accuracy test also
// runs a negative control (a deliberately wrong basis) and asserts that it fails the same
// tolerance, so the test can fail. Tolerances come from measured figures (in comments) with
// margin.
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "../test_support.h"

using namespace hfr_egomotion;

namespace
{
// Scales (or flips) the columns of a basis: the negative controls.
BasisFlowField distorted(BasisFlowField b, int dof, float factor)
{
  for (int j = 0; j < b.gridRows(); ++j)
    for (int i = 0; i < b.gridCols(); ++i)
    {
      auto n = b.node(i, j);
      if (dof < 0)
        n *= factor;
      else
        n.col(dof) *= factor;
    }
  return b;
}

void report(const char* name, const std::vector<double>& rel)
{
  std::cout << "[ measured ] " << name << ":";
  for (double r : rel)
    std::cout << " " << r;
  std::cout << std::endl;
}
}  // namespace

TEST(Estimator, PureRotationIsRecovered)
{
  RenderConfig c = test::smallConfig(TrajectoryType::PureRotation, 11, 61);
  c.mount_forward_m = c.mount_up_m = 0.0;  // camera at base_link's origin: pure camera rotation
  c.rig_height_m = 1.2;
  const auto frames = test::render(c, false);
  const std::vector<Dof> dofs{ Dof::Wx, Dof::Wy, Dof::Wz };
  // Rotational flows do not depend on the scene: any assumed depth gives the exact basis.
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), dofs, 33, 33, constantInverseDepth(2.0), "test");
  const Summary s = summarize(test::run(basis, frames), dofs);
  const auto rel = test::relativeErrors(s);
  report("pure rotation wy, wz relative rmse", { rel[1], rel[2] });
  EXPECT_EQ(s.valid_frames, 60);
  EXPECT_LT(rel[1], 0.02);
  EXPECT_LT(rel[2], 0.02);
  EXPECT_LT(s.rmse_by_dof[0], 0.02 * s.rms_truth_by_dof[2]);  // no spurious roll
  // Negative control: a basis 1.2× too large must fail the same tolerance.
  const Summary bad = summarize(test::run(distorted(basis, -1, 1.2f), frames), dofs);
  const auto rel_bad = test::relativeErrors(bad);
  EXPECT_GT(std::max(rel_bad[1], rel_bad[2]), 0.02);
}

TEST(Estimator, PureForwardMotionIsRecovered)
{
  RenderConfig train = test::smallConfig(TrajectoryType::PureForward, 21, 60);
  const BasisFlowField basis = test::meanDepthBasis(train, test::render(train, true), pioneerDofs());
  RenderConfig c = test::smallConfig(TrajectoryType::PureForward, 22, 61);
  const auto frames = test::render(c, false);
  const Summary s = summarize(test::run(basis, frames), pioneerDofs());
  report("pure forward vx relative rmse", { s.forward_velocity_rmse_rel });
  EXPECT_LT(s.forward_velocity_rmse_rel, 0.05);
  EXPECT_LT(s.rmse_by_dof[1], 0.02);  // rad/s of spurious pitch
  EXPECT_LT(s.rmse_by_dof[2], 0.02);  // rad/s of spurious yaw
  const Summary bad = summarize(test::run(distorted(basis, 0, 1.2f), frames), pioneerDofs());
  EXPECT_GT(bad.forward_velocity_rmse_rel, 0.05);
}

TEST(Estimator, PioneerMixIsRecovered)
{
  RenderConfig train = test::smallConfig(TrajectoryType::Pioneer, 31, 120);
  const BasisFlowField basis = test::meanDepthBasis(train, test::render(train, true), pioneerDofs());
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 32, 121);
  const auto frames = test::render(c, false);
  const Summary s = summarize(test::run(basis, frames), pioneerDofs());
  const auto rel = test::relativeErrors(s);
  report("pioneer vx, wy, wz relative rmse", rel);
  EXPECT_LT(rel[0], 0.08);
  EXPECT_LT(rel[1], 0.08);
  EXPECT_LT(rel[2], 0.12);
  EXPECT_LT(s.rotation_rate_rmse_rel, 0.08);
  // Negative control: the yaw basis with its sign flipped.
  const Summary bad = summarize(test::run(distorted(basis, 2, -1.0f), frames), pioneerDofs());
  EXPECT_GT(test::relativeErrors(bad)[2], 0.12);
}

TEST(Estimator, WarpingRemovesTheBiasOfOneLinearisedSolve)
{
  RenderConfig train = test::smallConfig(TrajectoryType::PureForward, 41, 40);
  const BasisFlowField basis = test::meanDepthBasis(train, test::render(train, true), pioneerDofs());
  RenderConfig c = test::smallConfig(TrajectoryType::PureForward, 42, 41);
  const auto frames = test::render(c, false);
  EstimatorConfig one = test::testConfig();
  one.schedule = { { 0, 1 } };
  const auto single = test::run(basis, frames, one);
  const auto warped = test::run(basis, frames);
  double ratio_single = 0, ratio_warped = 0;
  for (size_t k = 0; k < single.size(); ++k)
  {
    ratio_single += single[k].y[0] / single[k].truth[0] / single.size();
    ratio_warped += warped[k].y[0] / warped[k].truth[0] / warped.size();
  }
  report("forward speed estimate / truth: single solve, warped", { ratio_single, ratio_warped });
  // Measured at 256×256: single 1.052, warped 1.009. Flows of several pixels take one
  // linearised solve off by a few percent; warping to convergence removes it.
  EXPECT_GT(std::abs(ratio_single - 1.0), 0.03);
  EXPECT_LT(std::abs(ratio_warped - 1.0), 0.02);
}

TEST(Estimator, CovarianceIsConsistentOnAHeldOutSequence)
{
  // Calibrate on one seed, check NEES on 300 frames of another.
  RenderConfig cal = test::smallConfig(TrajectoryType::Pioneer, 51, 301);
  const auto cal_frames = test::render(cal, true);
  BasisFlowField basis = test::meanDepthBasis(cal, cal_frames, pioneerDofs());
  basis.covariance_model = calibrateCovariance(test::run(basis, cal_frames), pioneerDofs(), "test calibration");
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 52, 301);
  const auto results = test::run(basis, test::render(c, false));
  const Summary s = summarize(results, pioneerDofs());
  report("held-out NEES per DOF (mean, vx, wy, wz)",
         { s.nees_per_dof_mean, s.nees_by_dof[0], s.nees_by_dof[1], s.nees_by_dof[2] });
  EXPECT_EQ(s.valid_frames, 300);
  EXPECT_GE(s.nees_per_dof_mean, 0.5);
  EXPECT_LE(s.nees_per_dof_mean, 2.0);
  for (double n : s.nees_by_dof)
  {
    EXPECT_GE(n, 0.33);
    EXPECT_LE(n, 3.0);
  }
  for (const auto& r : results)
  {
    ASSERT_TRUE(r.covariance.allFinite());
    EXPECT_GT(r.covariance.ldlt().vectorD().minCoeff(), 0.0);  // positive definite
  }
  // The raw inverse information alone is overconfident (measured NEES 2.5): the model matters.
  double raw = 0.0;
  for (const auto& r : results)
  {
    const Eigen::VectorXd e = r.y - truthOnDofs(r.truth, pioneerDofs());
    raw += e.dot(r.information * e) / 3.0 / results.size();
  }
  EXPECT_GT(raw, 1.5);
}

TEST(Estimator, TexturelessAndNonFiniteFramesAreFlaggedNeverNaN)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 1, 2);
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), pioneerDofs(), 33, 33, constantInverseDepth(2.0), "test");
  EgomotionEstimator est(basis, EstimatorConfig());
  FramePyramid a, b;
  const cv::Mat flat(c.height, c.width, CV_32F, cv::Scalar(0.5));
  a.build(flat, 2);
  b.build(flat, 2);
  MotionEstimate e = est.estimate(a, b);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.reason, "texture-less frame");
  EXPECT_TRUE(e.y.allFinite());
  EXPECT_TRUE(e.covariance.allFinite());
  // Large: at least the prior's variance.
  EXPECT_GE(e.covariance.diagonal().minCoeff(), 0.5 * 0.1 * 0.1);

  cv::Mat nan_img = flat.clone();
  cv::randu(nan_img, 0.0, 1.0);
  nan_img.at<float>(100, 100) = std::numeric_limits<float>::quiet_NaN();
  a.build(nan_img, 2);
  b.build(flat + 0.01, 2);
  e = est.estimate(a, b);
  EXPECT_FALSE(e.valid);
  EXPECT_TRUE(e.y.allFinite());
  EXPECT_TRUE(e.covariance.allFinite());
}

TEST(Estimator, BadParametersAreRefusedWithAReason)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 1, 2);
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), pioneerDofs(), 33, 33, constantInverseDepth(2.0), "test");
  EstimatorConfig bad;
  bad.sigma_intensity = -1.0;
  EXPECT_THROW(EgomotionEstimator(basis, bad), std::invalid_argument);
  bad = EstimatorConfig();
  bad.schedule = { { 0, 1 }, { 1, 1 } };  // fine before coarse
  EXPECT_NE(bad.validate().find("coarse to fine"), std::string::npos);
  bad.schedule = { { 7, 1 } };
  EXPECT_THROW(EgomotionEstimator(basis, bad), std::invalid_argument);
  EXPECT_THROW(parseSchedule("1-3"), std::invalid_argument);

  const std::string p = testing::TempDir() + "/bad_params.yaml";
  std::ofstream(p) << "%YAML:1.0\nsigma_intensity: 0.02\nsigma_flw_px: 1.0\n";
  try
  {
    loadEstimatorConfig(p);
    ADD_FAILURE() << "typo accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("sigma_flw_px"), std::string::npos);
  }
  const std::string q = testing::TempDir() + "/good_params.yaml";
  std::ofstream(q) << "%YAML:1.0\nsigma_intensity: 0.03\nschedule: \"2:2,1:2,0:1\"\ndepth_filter: 1\n"
                       "depth_filter_process_noise: 0.2\ndepth_filter_inflation: 4.0\ndepth_filter_prior: 1.5\n"
                       "depth_filter_floor: 0.1\ndepth_filter_pixel_step: 2\n";
  const EstimatorConfig ok = loadEstimatorConfig(q);
  EXPECT_DOUBLE_EQ(ok.sigma_intensity, 0.03);
  EXPECT_EQ(formatSchedule(ok.schedule), "2:2,1:2,0:1");
  EXPECT_TRUE(ok.depth_filter);
  EXPECT_DOUBLE_EQ(ok.depth_filter_process_noise, 0.2);
  EXPECT_DOUBLE_EQ(ok.depth_filter_inflation, 4.0);
  EXPECT_DOUBLE_EQ(ok.depth_filter_prior, 1.5);
  EXPECT_DOUBLE_EQ(ok.depth_filter_floor, 0.1);
  EXPECT_EQ(ok.depth_filter_pixel_step, 2);
  std::ofstream(q) << "%YAML:1.0\ndepth_filter_pixel_step: 0\n";
  EXPECT_THROW(loadEstimatorConfig(q), std::invalid_argument);
}

TEST(Estimator, TheCoarseToFineStartFollowsTheMotionBounds)
{
  const MotionBounds bounds;  // 15 m/s at 4 m, 30 deg/s
  // The documented formula: rotation fx ω Δt (1 + x_e²), translation fx x_e v Δt / (Z − v Δt).
  const PinholeCamera indoor = PinholeCamera::fromFov(512, 512, 90.0);
  const double step = 15.0 / 120.0, xe = (512.0 - indoor.cx) / indoor.fx;  // cx: 255.5
  EXPECT_NEAR(largestFlowPx(bounds, indoor, 120.0),
              256.0 * (M_PI / 6 / 120.0) * (1.0 + xe * xe) + 256.0 * xe * step / (4.0 - step), 1e-9);
  // The exact image motion of a point at the side edge, 4 m deep, approached by v Δt.
  EXPECT_NEAR(256.0 * (4.0 / (4.0 - step) - 1.0), 256.0 * step / (4.0 - step), 1e-9);

  // The built-in sets' starts stay: the demo's 120 Hz camera, 7-Scenes' at 30 Hz.
  const auto at120 = EstimatorConfig::forFrameRate(120.0).schedule, at30 = EstimatorConfig::forFrameRate(30.0).schedule;
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at120, bounds, indoor, 120.0)), "1:2");
  PinholeCamera kinect;
  kinect.width = 640;
  kinect.height = 480;
  kinect.fx = kinect.fy = 585.0;
  kinect.cx = 320.0;
  kinect.cy = 240.0;
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at30, bounds, kinect, 30.0)), "2:3,1:3");
  // The street's car camera: 91 px at 30 Hz starts at level 3; 361 px at 10 Hz would need level
  // 5, and the 320-pixel height allows 4 (20 pixels).
  const PinholeCamera car = PinholeCamera::fromFov(1024, 320, 80.0);
  EXPECT_NEAR(largestFlowPx(bounds, car, 30.0), 91.0, 1.0);
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at30, bounds, car, 30.0)), "3:3,2:3,1:3");
  EXPECT_NEAR(largestFlowPx(bounds, car, 10.0), 361.0, 1.0);
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at30, bounds, car, 10.0)), "4:3,3:3,2:3,1:3");
  // Within the levels a pyramid has (the gradient messages' pyramid_levels - 1).
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at30, bounds, car, 10.0, 3)), "3:3,2:3,1:3");
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at30, bounds, car, 10.0, 1)), "2:3,1:3");
  // Approaching the nearest depth within one frame: unbounded, the coarsest level allowed.
  MotionBounds reckless = bounds;
  reckless.min_depth = 1.0;
  EXPECT_TRUE(std::isinf(largestFlowPx(reckless, car, 10.0)));
  EXPECT_EQ(motionBoundSchedule(at30, reckless, car, 10.0).front().level, 4);
  // Faster never starts finer; at rest the given schedule is kept.
  int last = 0;
  for (double v : { 0.0, 1.0, 3.0, 10.0, 20.0, 30.0 })
  {
    MotionBounds b = bounds;
    b.max_speed = v;
    const int first = motionBoundSchedule(at120, b, indoor, 120.0).front().level;
    EXPECT_GE(first, last) << v;
    last = first;
  }
  MotionBounds still;
  still.max_speed = 0.0;
  still.max_yaw_rate = 0.0;
  EXPECT_EQ(formatSchedule(motionBoundSchedule(at120, still, car, 10.0)), "1:2");
}
