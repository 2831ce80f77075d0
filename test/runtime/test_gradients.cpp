#include <cmath>
#include <cstdint>
#include <cstring>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/gradients.h"
#include "hfr_egomotion/runtime/simd.h"

using namespace hfr_egomotion;

namespace
{
const double kW = 2.0 * M_PI / 40.0;  // 40-pixel period along x
const double kV = 2.0 * M_PI / 56.0;  // 56-pixel period along y

// I(x, y) = 0.5 + 0.2 sin(kW (x − dx)) cos(kV (y − dy))
cv::Mat smoothImage(int w, int h, double dx = 0.0, double dy = 0.0)
{
  cv::Mat m(h, w, CV_32F);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      m.at<float>(r, c) = static_cast<float>(0.5 + 0.2 * std::sin(kW * (c - dx)) * std::cos(kV * (r - dy)));
  return m;
}
}  // namespace

TEST(Gradients, SobelOverEightIsTheDerivativeOfTheBlurredImage)
{
  FramePyramid p;
  p.build(smoothImage(160, 160), 1);
  const auto& L = p.level(0);
  // Discrete response of blur ([1 2 1]/4 both axes) then Sobel/8 to a separable sinusoid.
  const double bx = 0.5 * (1 + std::cos(kW)), by = 0.5 * (1 + std::cos(kV));
  double max_exact = 0.0, max_cont = 0.0, peak = 0.0;
  for (int r = 10; r < 150; ++r)
  {
    for (int c = 10; c < 150; ++c)
    {
      const double dIdx = 0.2 * kW * std::cos(kW * c) * std::cos(kV * r);
      const double dIdy = -0.2 * kV * std::sin(kW * c) * std::sin(kV * r);
      const double ex = 0.2 * std::sin(kW) * std::cos(kW * c) * std::cos(kV * r) * bx * by * by;
      const double ey = -0.2 * std::sin(kV) * std::sin(kW * c) * std::sin(kV * r) * by * bx * bx;
      max_exact = std::max({ max_exact, std::abs(L.gx.at<float>(r, c) - ex), std::abs(L.gy.at<float>(r, c) - ey) });
      max_cont = std::max({ max_cont, std::abs(L.gx.at<float>(r, c) - dIdx), std::abs(L.gy.at<float>(r, c) - dIdy) });
      peak = std::max(peak, std::abs(dIdx));
    }
  }
  EXPECT_LT(max_exact, 2e-6);        // the filters are what they claim
  EXPECT_LT(max_cont, 0.04 * peak);  // and a derivative in intensity per pixel (not ×8)
  EXPECT_GT(peak, 0.02);
}

TEST(Gradients, TemporalDifferenceObeysBrightnessConstancy)
{
  const double u = 0.3, v = -0.2;  // the scene moves by (u, v) pixels
  FramePyramid a, b;
  a.build(smoothImage(160, 160), 1);
  b.build(smoothImage(160, 160, u, v), 1);
  cv::Mat dt;
  temporalGradient(a.level(0), b.level(0), dt);
  double err = 0.0, sig = 0.0;
  for (int r = 10; r < 150; ++r)
  {
    for (int c = 10; c < 150; ++c)
    {
      const double pred = -(a.level(0).gx.at<float>(r, c) * u + a.level(0).gy.at<float>(r, c) * v);
      err += std::pow(dt.at<float>(r, c) - pred, 2);
      sig += pred * pred;
    }
  }
  EXPECT_LT(std::sqrt(err / sig), 0.15);
}

TEST(Gradients, EncodingsGiveTheSameGreyAndWrongTypesAreRefused)
{
  cv::Mat mono(4, 4, CV_8U, cv::Scalar(128));
  cv::Mat bgr(4, 4, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat bgra(4, 4, CV_8UC4, cv::Scalar(128, 128, 128, 255));
  cv::Mat m16(4, 4, CV_16U, cv::Scalar(128 * 257));
  cv::Mat out;
  for (const auto& in : { std::make_pair(mono, "mono8"), std::make_pair(bgr, "bgr8"), std::make_pair(bgr, "rgb8"),
                          std::make_pair(bgra, "bgra8"), std::make_pair(bgra, "rgba8"), std::make_pair(m16, "mono16") })
  {
    PixelEncoding e;
    ASSERT_TRUE(parseEncoding(in.second, e));
    ASSERT_TRUE(toGrayFloat(in.first, e, out)) << in.second;
    EXPECT_NEAR(out.at<float>(2, 2), 128.0 / 255.0, 1e-6) << in.second;
  }
  PixelEncoding e;
  EXPECT_FALSE(parseEncoding("yuv422", e));
  ASSERT_TRUE(parseEncoding("mono8", e));
  out.release();
  EXPECT_FALSE(toGrayFloat(bgr, e, out));  // a colour Mat labelled mono8
  EXPECT_TRUE(out.empty());
}

TEST(Gradients, BigEndianMono16IsReadInItsByteOrder)
{
  cv::Mat little(4, 5, CV_16UC1), big(4, 5, CV_16UC1);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 5; ++c)
    {
      const uint16_t v = static_cast<uint16_t>(1000 * r + 97 * c + 3);  // distinct high and low bytes
      little.at<uint16_t>(r, c) = v;
      const uint8_t bytes[2] = { static_cast<uint8_t>(v >> 8), static_cast<uint8_t>(v & 0xFF) };  // big-endian
      std::memcpy(&big.at<uint16_t>(r, c), bytes, 2);
    }
  const uint16_t one = 1;
  const bool host_big = *reinterpret_cast<const uint8_t*>(&one) == 0;
  cv::Mat a, b;
  ASSERT_TRUE(toGrayFloat(host_big ? big : little, PixelEncoding::Mono16, a, host_big));
  ASSERT_TRUE(toGrayFloat(big, PixelEncoding::Mono16, b, true));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_FLOAT_EQ(b.at<float>(2, 3), (2000 + 291 + 3) / 65535.0f);
  // Read as the other order, the same bytes give other values (the flag matters).
  cv::Mat wrong;
  ASSERT_TRUE(toGrayFloat(big, PixelEncoding::Mono16, wrong, false));
  EXPECT_GT(cv::norm(wrong, b, cv::NORM_INF), 0.01);
}

TEST(Gradients, PyramidLevelsKeepPixelCentres)
{
  // A linear ramp survives blur and 2×2 means exactly (away from the border), so level l's
  // pixel (i, j) must hold the ramp at full-resolution coordinate (i + 0.5)·2^l − 0.5.
  cv::Mat ramp(128, 128, CV_32F);
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c)
      ramp.at<float>(r, c) = static_cast<float>(0.001 * c + 0.002 * r);
  FramePyramid p;
  p.build(ramp, 3);
  for (int l = 0; l < 3; ++l)
  {
    const cv::Mat& b = p.level(l).blurred;
    const double s = std::ldexp(1.0, l);
    for (int r = 4; r < b.rows - 4; r += 3)
      for (int c = 4; c < b.cols - 4; c += 3)
        EXPECT_NEAR(b.at<float>(r, c), 0.001 * ((c + 0.5) * s - 0.5) + 0.002 * ((r + 0.5) * s - 0.5), 1e-5);
    // The gradient is per pixel of that level.
    EXPECT_NEAR(p.level(l).gx.at<float>(b.rows / 2, b.cols / 2), 0.001 * s, 1e-6);
  }
}

TEST(Gradients, BilinearSamplingIsExactForLinearImagesBetweenPixels)
{
  cv::Mat m(8, 8, CV_32F);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c)
      m.at<float>(r, c) = static_cast<float>(3.0 * c - 2.0 * r);
  // 1/64-pixel offsets, finer than remap's 1/32 quantisation.
  for (float x : { 0.0f, 1.015625f, 3.5f, 6.984375f, 7.0f })
    for (float y : { 0.0f, 2.015625f, 7.0f })
      EXPECT_NEAR(bilinear(m, x, y), 3.0 * x - 2.0 * y, 1e-5);
}

TEST(Gradients, EveryInstructionSetGivesTheSameFilters)
{
  // The filters are compiled per instruction set (simd.h): each one this CPU runs must give the
  // baseline's images, and the blur must be OpenCV's 3×3 Gaussian with replicated edges.
  cv::Mat img(61, 77, CV_32F);  // odd sizes: vector tails and an odd row and column to drop
  cv::randu(img, 0.0, 1.0);
  const std::string initial = hfr_egomotion::simdTarget();
  const std::vector<std::string> targets = hfr_egomotion::availableSimdTargets();
  ASSERT_TRUE(hfr_egomotion::setSimdTarget(targets.front()));
  cv::Mat b0, gx0, gy0, d0;
  hfr_egomotion::blur3x3(img, b0);
  hfr_egomotion::sobelGradients(b0, gx0, gy0);
  hfr_egomotion::downsample2x2(b0, d0);
  cv::Mat ref;
  cv::GaussianBlur(img, ref, cv::Size(3, 3), 0.0, 0.0, cv::BORDER_REPLICATE);
  EXPECT_LT(cv::norm(b0, ref, cv::NORM_INF), 1e-5);
  EXPECT_EQ(d0.size(), cv::Size(38, 30));
  for (const std::string& t : targets)
  {
    ASSERT_TRUE(hfr_egomotion::setSimdTarget(t));
    cv::Mat b, gx, gy, d;
    hfr_egomotion::blur3x3(img, b);
    hfr_egomotion::sobelGradients(b, gx, gy);
    hfr_egomotion::downsample2x2(b, d);
    EXPECT_LT(cv::norm(b, b0, cv::NORM_INF), 1e-6) << t;
    EXPECT_LT(cv::norm(gx, gx0, cv::NORM_INF), 1e-6) << t;
    EXPECT_LT(cv::norm(gy, gy0, cv::NORM_INF), 1e-6) << t;
    EXPECT_LT(cv::norm(d, d0, cv::NORM_INF), 1e-6) << t;
  }
  ASSERT_TRUE(hfr_egomotion::setSimdTarget(initial));
}

TEST(Gradients, PyramidsFromTheFirstScheduleLevelMatchTheFullPyramid)
{
  // build(…, first_level) leaves the levels below first_level empty and goes down to it with the
  // 2×2 mean of the 3×3 blur in one pass per level ([1 3 3 1]/8 at stride 2): the same filter as
  // blurring, then downsampling, so the computed levels must match the full pyramid's, from
  // float and from 8-bit frames (scaled by 1/255), for every instruction set, with even and odd
  // sizes (an odd row and column are dropped, as by downsample2x2).
  const std::string initial = hfr_egomotion::simdTarget();
  for (const cv::Size size : { cv::Size(96, 64), cv::Size(77, 61) })
  {
    cv::Mat img8(size, CV_8U), img;
    cv::randu(img8, 0, 256);
    img8.convertTo(img, CV_32F, 1.0 / 255.0);
    for (const std::string& t : hfr_egomotion::availableSimdTargets())
    {
      ASSERT_TRUE(hfr_egomotion::setSimdTarget(t));
      FramePyramid full;
      full.build(img, 3);
      for (int first = 1; first <= 2; ++first)
        for (const cv::Mat* in : { &img, &img8 })
        {
          FramePyramid p;
          p.build(*in, 3, first, first);
          const std::string what = t + ", first level " + std::to_string(first) + (in == &img8 ? ", 8-bit" : "");
          for (int l = 0; l < first; ++l)
          {
            EXPECT_TRUE(p.level(l).blurred.empty()) << what;
            EXPECT_TRUE(p.level(l).gx.empty()) << what;
          }
          for (int l = first; l < 3; ++l)
          {
            ASSERT_EQ(p.level(l).blurred.size(), full.level(l).blurred.size()) << what;
            EXPECT_LT(cv::norm(p.level(l).blurred, full.level(l).blurred, cv::NORM_INF), 1e-6) << what;
            EXPECT_LT(cv::norm(p.level(l).gx, full.level(l).gx, cv::NORM_INF), 1e-6) << what;
            EXPECT_LT(cv::norm(p.level(l).gy, full.level(l).gy, cv::NORM_INF), 1e-6) << what;
          }
        }
      // A negative control: the plain 2×2 mean of the unblurred frame is not that filter.
      cv::Mat d, b;
      hfr_egomotion::downsample2x2(img, d);
      hfr_egomotion::blur3x3(d, b);
      EXPECT_GT(cv::norm(b, full.level(1).blurred, cv::NORM_INF), 1e-2) << t;
    }
  }
  ASSERT_TRUE(hfr_egomotion::setSimdTarget(initial));
}
