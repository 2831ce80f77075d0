// What real cameras bring, on rendered sequences with known motion: auto-exposure (gain and
// offset), a moving object (robust weights), the constant-velocity prior, and reads that stay
// inside the images. Each accuracy claim runs its negative control (the same
// data without the feature) and asserts that it fails the same tolerance. Tolerances come from
// the measured figures printed as "[ measured ]", with margin.
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <stdexcept>

#include <sys/mman.h>
#include <unistd.h>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/simd.h"
#include "../test_support.h"

using namespace hfr_egomotion;

namespace
{
double worstRelative(const Summary& s)
{
  const auto rel = test::relativeErrors(s);
  return *std::max_element(rel.begin(), rel.end());
}
}  // namespace

TEST(Robustness, GainAndOffsetChangesAreCompensated)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 31, 41);
  const auto frames = test::render(c, true);
  const std::vector<Dof> dofs = pioneerDofs();
  const BasisFlowField basis = test::meanDepthBasis(c, frames, dofs);
  // Auto-exposure: every other frame 8% brighter with an offset of 2% of the range.
  auto exposure = [](int k, cv::Mat&, cv::Mat& cur) {
    if (k % 2 == 1)
      cur = cur * 1.08 + 0.02;
  };
  EstimatorConfig with = test::testConfig();
  with.gain_compensation = true;
  std::vector<MotionEstimate> est;
  const Summary on = summarize(test::runWith(basis, frames, with, exposure, &est), dofs);
  const Summary off = summarize(test::runWith(basis, frames, test::testConfig(), exposure), dofs);
  const Summary clean = summarize(test::run(basis, frames), dofs);
  double gain_err = 0.0;
  for (size_t i = 0; i < est.size(); ++i)
  {
    const bool brighter = (i + 1) % 2 == 1;
    gain_err = std::max(gain_err, std::abs(est[i].quality.gain - (brighter ? 1.08 : 1.0)));
  }
  std::cout << "[ measured ] worst relative rmse: compensated " << worstRelative(on) << ", uncompensated "
            << worstRelative(off) << ", unaltered " << worstRelative(clean) << "; worst gain error " << gain_err
            << std::endl;
  EXPECT_LT(worstRelative(on), 1.5 * worstRelative(clean) + 0.01);
  EXPECT_LT(gain_err, 0.01);
  // Negative control: without compensation the same frames fail the tolerance.
  EXPECT_GT(worstRelative(off), 1.5 * worstRelative(clean) + 0.01);
}

TEST(Robustness, MovingObjectIsDownweighted)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 32, 41);
  const auto frames = test::render(c, true);
  const std::vector<Dof> dofs = pioneerDofs();
  const BasisFlowField basis = test::meanDepthBasis(c, frames, dofs);
  // A textured 64×64 object in the middle that moves 4 px right and down per frame, against
  // the scene's motion.
  cv::Mat texture(64, 64, CV_32F);
  cv::randu(texture, 0.0, 1.0);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.5);
  const cv::Rect box(96, 96, 64, 64);
  auto object = [&](int k, cv::Mat& prev, cv::Mat& cur) {
    auto paste = [&](cv::Mat& img, double shift) {
      const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, shift, 0, 1, shift);
      cv::Mat moved;
      cv::warpAffine(texture, moved, M, texture.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
      moved.copyTo(img(box));
    };
    paste(prev, 4.0 * (k - 1) - 40.0);
    paste(cur, 4.0 * k - 40.0);
  };
  EstimatorConfig robust = test::testConfig();
  robust.loss = RobustLoss::Cauchy;
  std::vector<cv::Mat> weights;
  const Summary on = summarize(test::runWith(basis, frames, robust, object, nullptr, &weights), dofs);
  const Summary off = summarize(test::runWith(basis, frames, test::testConfig(), object), dofs);
  const Summary clean = summarize(test::run(basis, frames), dofs);
  double inside = 0.0, outside = 0.0;
  for (const cv::Mat& w : weights)
  {
    cv::Mat mask = cv::Mat::zeros(w.size(), CV_8U);
    mask(box).setTo(255);
    cv::Mat used = w > 0.f;
    inside += cv::mean(w, mask & used)[0];
    outside += cv::mean(w, ~mask & used)[0];
  }
  inside /= weights.size();
  outside /= weights.size();
  std::cout << "[ measured ] worst relative rmse: Cauchy " << worstRelative(on) << ", L2 " << worstRelative(off)
            << ", no object " << worstRelative(clean) << "; mean weight on the object " << inside << ", elsewhere "
            << outside << std::endl;
  EXPECT_LT(worstRelative(on), 0.6 * worstRelative(off));
  EXPECT_LT(inside, 0.75 * outside);
}

TEST(Robustness, ConstantVelocityPriorPredictsAndCombines)
{
  const std::vector<Dof> dofs{ Dof::Vx, Dof::Wz };
  EstimatorConfig c;
  c.process_noise_translation = 0.5;
  c.process_noise_rotation = 1.0;
  MatrixK zero_info = MatrixK::Zero(2, 2);
  zero_info.diagonal() << 100.0, 100.0;
  MotionPrior prior(dofs, c, zero_info);
  ASSERT_TRUE(prior.enabled());
  VectorK mean;
  MatrixK info;
  EXPECT_FALSE(prior.predict(0.01, mean, info));  // nothing to predict from yet
  MotionEstimate e;
  e.valid = true;
  e.y = VectorK(2);
  e.y << 0.01, 0.002;  // 1 m/s, 0.2 rad/s over 10 ms
  e.covariance = MatrixK::Identity(2, 2) * 1e-8;
  prior.update(e, 0.01);
  ASSERT_TRUE(prior.predict(0.02, mean, info));
  // Prediction v·Δt with variance (Σ_v + qΔt)Δt², combined with the zero-motion prior.
  const double var_v = 1e-8 / 1e-4 + 0.25 * 0.02, var_w = 1e-8 / 1e-4 + 1.0 * 0.02;
  const double pv = 1.0 / (var_v * 4e-4), pw = 1.0 / (var_w * 4e-4);
  EXPECT_NEAR(info(0, 0), pv + 100.0, 1e-6 * pv);
  EXPECT_NEAR(info(1, 1), pw + 100.0, 1e-6 * pw);
  EXPECT_NEAR(mean[0], pv * 0.02 / (pv + 100.0), 1e-12);
  EXPECT_NEAR(mean[1], pw * 0.004 / (pw + 100.0), 1e-12);
  // A flagged frame resets it.
  e.valid = false;
  prior.update(e, 0.01);
  EXPECT_FALSE(prior.predict(0.01, mean, info));
  // Disabled without process noise.
  EXPECT_FALSE(MotionPrior(dofs, EstimatorConfig(), zero_info).enabled());
}

TEST(Robustness, ConfigurationKeysAreReadAndChecked)
{
  EXPECT_EQ(parseRobustLoss("cauchy"), RobustLoss::Cauchy);
  EXPECT_EQ(parseRobustLoss("tukey"), RobustLoss::Tukey);
  EXPECT_THROW(parseRobustLoss("huber?"), std::invalid_argument);
  EstimatorConfig c;
  c.loss_scale = 0.0;
  EXPECT_NE(c.validate().find("loss_scale"), std::string::npos);
  c = EstimatorConfig();
  c.process_noise_rotation = -1.0;
  EXPECT_NE(c.validate().find("process noises"), std::string::npos);
  // Defaults per frame rate: 120 Hz keeps the package default; 30 Hz starts deeper.
  EXPECT_EQ(formatSchedule(EstimatorConfig::forFrameRate(120.0).schedule), "1:2");
  const EstimatorConfig slow = EstimatorConfig::forFrameRate(30.0);
  EXPECT_EQ(formatSchedule(slow.schedule), "2:3,1:3");
  EXPECT_EQ(slow.loss, RobustLoss::Cauchy);
  EXPECT_TRUE(slow.gain_compensation);
  EXPECT_TRUE(slow.depth_filter);
  EXPECT_FALSE(EstimatorConfig::forFrameRate(120.0).depth_filter);
  EXPECT_TRUE(slow.validate().empty());
  c = EstimatorConfig();
  c.depth_filter_floor = -0.1;
  EXPECT_NE(c.validate().find("depth_filter"), std::string::npos);
}

namespace
{
// A float image whose last row ends exactly where an unreadable page begins: a read past the
// image's end faults (the message buffers the nodelets hand over end like this).
class GuardedImage
{
public:
  /// The image ends right before an inaccessible page, or (`before`) starts right after one.
  GuardedImage(const cv::Mat& src, bool before = false)
  {
    const size_t page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
    const size_t bytes = src.total() * sizeof(float);
    const size_t data_pages = (bytes + page - 1) / page;
    size_ = (data_pages + 1) * page;
    base_ = static_cast<char*>(mmap(nullptr, size_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    if (base_ == MAP_FAILED)
      throw std::runtime_error("mmap failed");
    mprotect(before ? base_ : base_ + data_pages * page, page, PROT_NONE);
    float* data = reinterpret_cast<float*>(before ? base_ + page : base_ + data_pages * page - bytes);
    mat_ = cv::Mat(src.rows, src.cols, CV_32F, data);
    src.copyTo(mat_);
  }
  ~GuardedImage() { munmap(base_, size_); }
  GuardedImage(const GuardedImage&) = delete;
  GuardedImage& operator=(const GuardedImage&) = delete;
  const cv::Mat& mat() const { return mat_; }

private:
  char* base_ = nullptr;
  size_t size_ = 0;
  cv::Mat mat_;
};
}  // namespace

TEST(Estimator, ReadsNothingPastTheImagesOfTheSmallestLevel)
{
  // The narrowest level the estimator accepts (8 columns) with a one-pixel border: the vector
  // kernels' last vector of a row must not read past the image, nor the first before it (a
  // fault here, not a wrong figure), with every instruction set, in the plain and the warped
  // pass, also when the iterations start from motions whose flows leave the image.
  RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 36, 3);
  c.width = 32;
  c.height = 32;
  const auto frames = test::render(c, false);
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 5, 5, constantInverseDepth(2.0), "test");
  EstimatorConfig cfg = test::testConfig();
  cfg.schedule = parseSchedule("2:3");
  cfg.border_px = 1;
  cfg.min_textured_fraction = 0.0;
  FramePyramid built[2];
  built[0].build(frames[0].intensity, 3, 2);
  built[1].build(frames[1].intensity, 3, 2);
  std::vector<std::unique_ptr<GuardedImage>> keep;
  FramePyramid guarded[2][2];  // [guard after, guard before][frame]
  for (int side = 0; side < 2; ++side)
    for (int f = 0; f < 2; ++f)
      guarded[side][f].setViews(3, [&](int l, PyramidLevel& out) {
        const PyramidLevel& in = built[f].level(l);
        if (l < 2)
        {
          out = in;
          return;
        }
        for (const cv::Mat* m : { &in.blurred, &in.gx, &in.gy })
          keep.push_back(std::make_unique<GuardedImage>(*m, side == 1));
        out.blurred = keep[keep.size() - 3]->mat();
        out.gx = keep[keep.size() - 2]->mat();
        out.gy = keep[keep.size() - 1]->mat();
      });
  // Starting motions: none, and random ones whose flows reach several pixels of the 8×8 level
  // in every direction, varying across it (the first pass warps by them).
  std::vector<VectorK> starts(1, VectorK::Zero(6));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 200; ++n)
  {
    VectorK y(6);
    for (int d = 0; d < 6; ++d)
      y[d] = u(rng) * (d < 3 ? 1.0 : 0.6);
    starts.push_back(y);
  }
  const std::string initial = simdTarget();
  for (const std::string& target : availableSimdTargets())
  {
    ASSERT_TRUE(setSimdTarget(target));
    for (const int block : { 8, 0 })
    {
      EstimatorConfig bc = cfg;
      bc.basis_block_px = block;
      EgomotionEstimator est(basis, bc);
      est.keepInlierWeights(true);
      for (const VectorK& y0 : starts)
        for (int side = 0; side < 2; ++side)
        {
          const MotionEstimate e = est.estimate(guarded[side][0], guarded[side][1], &y0);
          const MotionEstimate ref = est.estimate(built[0], built[1], &y0);
          EXPECT_TRUE(e.y.allFinite()) << target;
          EXPECT_EQ(e.y, ref.y) << target << " block " << block;  // the same pixels, wherever they live
        }
    }
  }
  ASSERT_TRUE(setSimdTarget(initial));
}

TEST(Estimator, RefusesPyramidsWithoutGradientsAtTheScheduleLevels)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 34, 3);
  const auto frames = test::render(c, false);
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), pioneerDofs(), 33, 33, constantInverseDepth(2.0), "test");
  FramePyramid a, b;  // gradients from level 1 on, as the gradient nodelet's first_gradient_level: 1
  a.build(frames[0].intensity, 2, 1);
  b.build(frames[1].intensity, 2, 1);
  EstimatorConfig fine = test::testConfig();
  fine.schedule = parseSchedule("1:1,0:1");
  EgomotionEstimator needs_level0(basis, fine);
  EXPECT_THROW(needs_level0.estimate(a, b), std::invalid_argument);
  EstimatorConfig coarse = test::testConfig();
  coarse.schedule = parseSchedule("1:2");
  EgomotionEstimator level1(basis, coarse);
  EXPECT_TRUE(level1.estimate(a, b).valid);
}

TEST(Estimator, RowBandThreadsAreRepeatableAndAgreeWithOneThread)
{
  const RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 34, 6);
  const auto frames = test::render(c, false);
  const BasisFlowField basis =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 33, 33, constantInverseDepth(2.0), "test");
  EstimatorConfig one = test::testConfig(), two = test::testConfig();
  two.threads = 2;
  const auto r1 = test::run(basis, frames, one), r2 = test::run(basis, frames, two), r2b = test::run(basis, frames, two);
  for (size_t i = 0; i < r1.size(); ++i)
  {
    EXPECT_EQ(r2[i].y, r2b[i].y);  // bitwise: the bands are reduced in order
    // Another band split changes only the order of (float) sums.
    EXPECT_LT((r2[i].y - r1[i].y).norm(), 1e-4 * r1[i].y.norm());
  }
  EstimatorConfig bad = test::testConfig();
  bad.threads = 99;
  EXPECT_NE(bad.validate().find("threads"), std::string::npos);
}

TEST(Estimator, MomentAccumulationEqualsTheDirectSum)
{
  // The per-cell moments are exact for the bilinear basis: the same estimates and information
  // as the per-pixel sum, up to float rounding, with warping, robust weights and a basis with
  // uncertainty, at every K, with every instruction set this CPU runs (simd.h).
  const RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 35, 8);
  const auto frames = test::render(c, true);
  const std::string initial = simdTarget();
  const std::vector<std::string> targets = availableSimdTargets();
  ASSERT_FALSE(targets.empty());
  if (!std::getenv("HFR_EGOMOTION_SIMD"))
  {
    EXPECT_EQ(targets.back(), initial);  // the widest is the default
  }
  EXPECT_FALSE(setSimdTarget("no-such-target"));
  EXPECT_EQ(simdTarget(), initial);
  for (const std::string dofs : { "wz", "vx,wz", "pioneer", "6dof" })
  {
    const BasisFlowField basis = test::meanDepthBasis(c, frames, parseDofs(dofs));
    for (int variant = 0; variant < 4; ++variant)  // each loss, and Cauchy with gain compensation
    {
      EstimatorConfig direct = test::variantConfig(variant);
      direct.basis_block_px = 0;  // bilinear W
      direct.moment_accumulation = false;
      EstimatorConfig moments = direct;
      moments.moment_accumulation = true;
      test::expectSameEstimates(basis, frames, direct, moments, targets, dofs);
    }
  }
  // Negative control: a basis one node off (shifted grid) changes the estimate far beyond that.
  const BasisFlowField basis = test::meanDepthBasis(c, frames, allDofs());
  BasisFlowField shifted = basis;
  for (int j = 0; j < shifted.gridRows(); ++j)
    for (int i = shifted.gridCols() - 1; i > 0; --i)
      shifted.node(i, j) = basis.node(i - 1, j);
  const auto a = test::run(basis, frames), b = test::run(shifted, frames);
  EXPECT_GT((a[0].y - b[0].y).norm() / a[0].y.norm(), 1e-3);
}

TEST(Estimator, BlockConstantBasisMomentsEqualTheDirectSum)
{
  // W constant per block (basis_block_px): the five-sum moment path against the direct sum
  // over the same per-pixel W, with every loss, gain compensation and every instruction set;
  // at block size 1 the moment path with one block per pixel equals the bilinear direct sum.
  const RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 35, 8);
  const auto frames = test::render(c, true);
  const std::vector<std::string> targets = availableSimdTargets();
  for (const std::string dofs : { "wz", "pioneer", "6dof" })
  {
    const BasisFlowField basis = test::meanDepthBasis(c, frames, parseDofs(dofs));
    for (const int block : { 8, 3 })
      for (int variant = 0; variant < 4; ++variant)
      {
        EstimatorConfig direct = test::variantConfig(variant);
        direct.basis_block_px = block;
        direct.moment_accumulation = false;
        EstimatorConfig moments = direct;
        moments.moment_accumulation = true;
        test::expectSameEstimates(basis, frames, direct, moments, targets, dofs + " block " + std::to_string(block));
      }
  }
  const BasisFlowField basis = test::meanDepthBasis(c, frames, allDofs());
  EstimatorConfig bilinear = test::variantConfig(3);
  bilinear.basis_block_px = 0;
  bilinear.moment_accumulation = false;
  EstimatorConfig per_pixel = bilinear;
  per_pixel.basis_block_px = 1;
  per_pixel.moment_accumulation = true;
  test::expectSameEstimates(basis, frames, bilinear, per_pixel, targets, "6dof block 1");
  // The block-constant W is a different model, close to the bilinear one on this smooth basis:
  // the estimates move, by less than their own error.
  EstimatorConfig blocks = test::variantConfig(0);
  blocks.basis_block_px = 8;
  EstimatorConfig bilinear_l2 = blocks;
  bilinear_l2.basis_block_px = 0;
  const auto a = test::run(basis, frames, bilinear_l2), b = test::run(basis, frames, blocks);
  double moved = 0.0, error = 0.0;
  for (size_t i = 0; i < a.size(); ++i)
  {
    moved = std::max(moved, (a[i].y - b[i].y).norm());
    error = std::max(error, (a[i].y - a[i].truth).norm());
  }
  EXPECT_GT(moved, 0.0);
  EXPECT_LT(moved, error);
  EstimatorConfig bad = test::testConfig();
  bad.basis_block_px = -1;
  EXPECT_NE(bad.validate().find("basis_block_px"), std::string::npos);
  bad.basis_block_px = 65;
  EXPECT_NE(bad.validate().find("basis_block_px"), std::string::npos);
}
