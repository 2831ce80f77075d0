// The evaluation layer: the pair scores follow their definitions, and the baselines (flow fit,
// ORB + essential matrix) recover known motion of rendered scenes.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/evaluation/baselines.h"
#include "../test_support.h"

using namespace hfr_egomotion;

TEST(Evaluation, PairScoresFollowTheirDefinitions)
{
  std::vector<Eigen::Isometry3d> truth(4, Eigen::Isometry3d::Identity());
  std::vector<PairMotion> est(4);
  for (int i = 0; i < 4; ++i)
  {
    truth[static_cast<size_t>(i)].linear() = expSO3(Eigen::Vector3d(0.0, 0.01 * (i + 1), 0.0));
    truth[static_cast<size_t>(i)].translation() = Eigen::Vector3d(0.0, 0.0, 0.01);
    est[static_cast<size_t>(i)].ok = true;
    est[static_cast<size_t>(i)].metric = true;
    est[static_cast<size_t>(i)].R = truth[static_cast<size_t>(i)].linear();
    est[static_cast<size_t>(i)].t = Eigen::Vector3d(0.0, 0.01, 0.01);  // 45° off, 10 mm error
  }
  est[3].R = Eigen::Matrix3d::Identity();  // 0.04 rad = 2.29° off
  est[2].ok = false;                       // scored as the identity: 0.03 rad = 1.72° off
  const PairScores s = scorePairs(est, truth, { 1.0, 2.0, 3.0, 4.0 });
  const double d2 = 0.03 * 180.0 / M_PI, d3 = 0.04 * 180.0 / M_PI;
  EXPECT_EQ(s.frames, 4);
  EXPECT_EQ(s.failures, 1);
  EXPECT_NEAR(s.rotation_error_deg_mean, (d2 + d3) / 4.0, 1e-9);
  EXPECT_NEAR(s.rotation_error_deg_rmse, std::sqrt((d2 * d2 + d3 * d3) / 4.0), 1e-9);
  EXPECT_NEAR(s.rotation_fail_fraction, 0.5, 1e-12);
  EXPECT_NEAR(s.rotation_error_deg_median, d2, 1e-9);  // upper median of {0, 0, d2, d3}
  EXPECT_NEAR(s.translation_direction_deg_median, 45.0, 1e-9);  // the failure counts as 90°
  EXPECT_NEAR(s.translation_rmse_mm, std::sqrt((3 * 100.0 + 100.0) / 4.0), 1e-9);
  EXPECT_NEAR(s.ms_per_frame_median, 3.0, 1e-12);
  // Directions only: no metric figure.
  for (auto& e : est)
    e.metric = false;
  EXPECT_LT(scorePairs(est, truth, {}).translation_rmse_mm, 0.0);
}

TEST(Baselines, FlowFitsRecoverTheRotationOfARenderedSequence)
{
  RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 33, 12);
  c.width = c.height = 384;
  c.fps = 30.0;  // larger motion per frame, as the baselines are used
  const auto frames = test::render(c, true);
  const BasisFlowField basis = test::meanDepthBasis(c, frames, allDofs());
  KltBasisBaseline klt(basis);
  DenseFlowBasisBaseline dis(basis);
  double truth = 0.0, e_klt = 0.0, e_dis = 0.0;
  for (size_t k = 1; k < frames.size(); ++k)
  {
    const Eigen::Isometry3d T = cameraMotion(VectorK(frames[k].motion), allDofs(), c.baseToCamera());
    truth += rotationErrorDeg(Eigen::Matrix3d::Identity(), T.linear());
    e_klt += rotationErrorDeg(klt.estimate(frames[k - 1].image, frames[k].image).R, T.linear());
    e_dis += rotationErrorDeg(dis.estimate(frames[k - 1].image, frames[k].image).R, T.linear());
  }
  std::cout << "[ measured ] mean rotation per pair " << truth / 11 << " deg; errors: klt " << e_klt / 11
            << ", dense " << e_dis / 11 << std::endl;
  EXPECT_LT(e_klt, 0.2 * truth);
  EXPECT_LT(e_dis, 0.2 * truth);
}

TEST(Baselines, OrbEssentialRecoversAPlanarScenesMotion)
{
  // The renderer's smooth textures have few FAST corners; ORB gets a scene of rectangles on
  // planes seen before and after a known motion: x_cur = K Rᵀ(I − t nᵀ/d) K⁻¹ x_prev.
  PinholeCamera cam;
  cam.width = cam.height = 384;
  cam.fx = cam.fy = 300.0;
  cam.cx = cam.cy = 191.5;
  cv::Mat prev(384, 384, CV_8U, cv::Scalar(128));
  cv::RNG rng(7);
  for (int i = 0; i < 400; ++i)
  {
    const cv::Point p(rng.uniform(0, 384), rng.uniform(0, 384));
    cv::rectangle(prev, p, p + cv::Point(rng.uniform(4, 30), rng.uniform(4, 30)), cv::Scalar(rng.uniform(0, 256)),
                  cv::FILLED);
  }
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.02, 0.05, 0.03));
  const Eigen::Vector3d t(0.3, -0.05, 0.1);  // a wide baseline: the test checks conventions
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  // Two planes (a single one is a degenerate case of the essential matrix): the upper half of
  // the first image lies 4 m away, the lower half 2 m.
  auto homography = [&](double depth) {
    const Eigen::Matrix3d H =
        K * R.transpose() * (Eigen::Matrix3d::Identity() - t * Eigen::Vector3d(0, 0, 1.0 / depth).transpose()) * K.inverse();
    cv::Mat h(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q)
        h.at<double>(r, q) = H(r, q);
    return h;
  };
  cv::Mat far_img, near_img, near_mask;
  cv::warpPerspective(prev, far_img, homography(4.0), prev.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::warpPerspective(prev, near_img, homography(2.0), prev.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat lower = cv::Mat::zeros(prev.size(), CV_8U);
  lower.rowRange(192, 384).setTo(255);
  cv::warpPerspective(lower, near_mask, homography(2.0), prev.size(), cv::INTER_NEAREST);
  cv::Mat cur = far_img.clone();
  near_img.copyTo(cur, near_mask);
  OrbEssentialBaseline orb(cam);
  const PairMotion m = orb.estimate(prev, cur, false);
  const double truth_deg = rotationErrorDeg(Eigen::Matrix3d::Identity(), R);
  const double err = rotationErrorDeg(m.R, R);
  const double dir = std::acos(std::min(1.0, m.t.dot(t.normalized()))) * 180.0 / M_PI;
  std::cout << "[ measured ] orb: rotation " << truth_deg << " deg, error " << err << " deg; direction error " << dir
            << " deg; " << m.support << " inliers" << std::endl;
  ASSERT_TRUE(m.ok);
  EXPECT_FALSE(m.metric);
  EXPECT_LT(err, 0.2 * truth_deg);
  EXPECT_LT(dir, 10.0);
}
