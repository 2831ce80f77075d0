// The runtime's own undistortion maps against OpenCV's calib3d (linked by this test only).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "hfr_egomotion/runtime/rectification.h"

using namespace hfr_egomotion;

namespace
{
double maxDifference(const cv::Mat& a, const cv::Mat& b, const cv::Mat& valid)
{
  cv::Mat d;
  cv::absdiff(a, b, d);
  double m = 0.0;
  cv::minMaxLoc(d, nullptr, &m, nullptr, nullptr, valid);
  return m;
}

void expectSameMaps(const cv::Matx33d& K, const std::vector<double>& D, const cv::Matx33d& R, const cv::Matx33d& P,
                    cv::Size size, double tolerance_px)
{
  cv::Mat mx, my, cx, cy;
  undistortRectifyMap(K, D, R, P, size, mx, my);
  cv::initUndistortRectifyMap(K, D, R, P, size, CV_32FC1, cx, cy);
  ASSERT_EQ(mx.type(), CV_32FC1);
  ASSERT_EQ(mx.size(), size);
  // Compared where the source pixel lies within twice the image (far outside, both read
  // nothing, and float rounding of huge coordinates is not a difference worth a test).
  cv::Mat valid = (cx > -size.width) & (cx < 2 * size.width) & (cy > -size.height) & (cy < 2 * size.height);
  ASSERT_GT(cv::countNonZero(valid), size.area() / 2);
  EXPECT_LT(maxDifference(mx, cx, valid), tolerance_px);
  EXPECT_LT(maxDifference(my, cy, valid), tolerance_px);
}
}  // namespace

TEST(Rectification, PlumbBobMapsEqualOpenCvs)
{
  const cv::Size size(320, 240);
  const cv::Matx33d K(250.0, 0.0, 161.3, 0.0, 248.0, 118.7, 0.0, 0.0, 1.0);
  expectSameMaps(K, { -0.28, 0.09, 0.0012, -0.0007, -0.012 }, cv::Matx33d::eye(), K, size, 1e-3);
  expectSameMaps(K, { -0.28, 0.09, 0.0012, -0.0007 }, cv::Matx33d::eye(), K, size, 1e-3);
}

TEST(Rectification, RotationAndNewProjectionEqualOpenCvs)
{
  const cv::Size size(320, 240);
  const cv::Matx33d K(250.0, 0.0, 161.3, 0.0, 248.0, 118.7, 0.0, 0.0, 1.0);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.02, -0.03, 0.01), R);
  const cv::Matx33d P(230.0, 0.0, 158.0, 0.0, 230.0, 121.0, 0.0, 0.0, 1.0);
  expectSameMaps(K, { 0.12, -0.05, -0.001, 0.002, 0.01 }, R, P, size, 1e-3);
}

TEST(Rectification, RationalPolynomialMapsEqualOpenCvs)
{
  const cv::Size size(320, 240);
  const cv::Matx33d K(250.0, 0.0, 161.3, 0.0, 248.0, 118.7, 0.0, 0.0, 1.0);
  expectSameMaps(K, { 0.4, -0.1, 0.001, -0.002, 0.02, 0.7, -0.05, 0.03 }, cv::Matx33d::eye(), K, size, 1e-3);
}

TEST(Rectification, NoCoefficientsIsTheIdentityAndBadOnesAreRefused)
{
  const cv::Size size(64, 48);
  const cv::Matx33d K(50.0, 0.0, 31.5, 0.0, 50.0, 23.5, 0.0, 0.0, 1.0);
  cv::Mat mx, my;
  undistortRectifyMap(K, {}, cv::Matx33d::eye(), K, size, mx, my);
  EXPECT_NEAR(mx.at<float>(10, 20), 20.0f, 1e-4);
  EXPECT_NEAR(my.at<float>(10, 20), 10.0f, 1e-4);
  EXPECT_THROW(undistortRectifyMap(K, { 0.1, 0.2, 0.3 }, cv::Matx33d::eye(), K, size, mx, my), std::invalid_argument);
  EXPECT_THROW(undistortRectifyMap(K, {}, cv::Matx33d::zeros(), K, size, mx, my), std::invalid_argument);
}
