// Helpers shared by the core tests: render a short sequence, build bases from it, run the
// estimator over it. Every test builds its own data (no state shared through globals).
#pragma once

#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/data/renderer.h"
#include "hfr_egomotion/runtime/simd.h"

namespace hfr_egomotion
{
namespace test
{
/// Small default render for tests: 256×256, 120 Hz.
inline RenderConfig smallConfig(TrajectoryType t, uint64_t seed, int frames)
{
  RenderConfig c;
  c.width = 256;
  c.height = 256;
  c.trajectory = t;
  c.seed = seed;
  c.frames = frames;
  return c;
}

inline std::vector<RenderedFrame> render(const RenderConfig& c, bool with_depth)
{
  const SequenceRenderer r(c);
  std::vector<RenderedFrame> out(static_cast<size_t>(c.frames));
  for (int k = 0; k < c.frames; ++k)
    r.render(k, out[static_cast<size_t>(k)], with_depth);
  return out;
}

/// Translational basis from the mean ground-truth inverse depth of `frames`.
inline BasisFlowField meanDepthBasis(const RenderConfig& c, const std::vector<RenderedFrame>& frames,
                                     const std::vector<Dof>& dofs)
{
  InverseDepthGrid grid(33, 33, c.width, c.height);
  for (const auto& f : frames)
    grid.add(f.depth);
  BasisFlowField b = BasisFlowField::analytic(c.camera(), c.baseToCamera(), dofs, 33, 33, grid.field(), "test");
  b.translation_rel_var = grid.relativeVariance();
  return b;
}

/// The tests' estimator configuration: their 256×256 images have half the demo's resolution,
/// so they end with a full-resolution pass (schedule 1:3,0:1) where the 512×512 default stops
/// at half resolution (1:3); both end at 256×256 pixels.
inline EstimatorConfig testConfig()
{
  EstimatorConfig c;
  c.schedule = { { 1, 3 }, { 0, 1 } };
  return c;
}

/// Runs the estimator over the pairs (k−1, k) of `frames`, both images of each pair first passed
/// through `alter(k, prev, cur)` (copies; may be empty); optionally keeps every estimate and the
/// per-pixel robust weights of each pair.
inline std::vector<FrameResult> runWith(const BasisFlowField& basis, const std::vector<RenderedFrame>& frames,
                                        const EstimatorConfig& config,
                                        const std::function<void(int, cv::Mat&, cv::Mat&)>& alter,
                                        std::vector<MotionEstimate>* all = nullptr,
                                        std::vector<cv::Mat>* weights = nullptr)
{
  EgomotionEstimator est(basis, config);
  est.keepInlierWeights(weights != nullptr);
  FramePyramid prev, cur;
  std::vector<FrameResult> out;
  for (size_t k = 1; k < frames.size(); ++k)
  {
    cv::Mat p = frames[k - 1].intensity, c = frames[k].intensity;
    if (alter)
    {
      p = p.clone();
      c = c.clone();
      alter(static_cast<int>(k), p, c);
    }
    prev.build(p, config.pyramidLevels());
    cur.build(c, config.pyramidLevels());
    const MotionEstimate e = est.estimate(prev, cur);
    FrameResult r;
    r.dt = frames[k].stamp - frames[k - 1].stamp;
    r.y = e.y;
    r.information = e.information;
    r.covariance = e.covariance;
    r.truth = frames[k].motion;
    r.valid = e.valid;
    out.push_back(r);
    if (all)
      all->push_back(e);
    if (weights)
      weights->push_back(est.inlierWeights().clone());
  }
  return out;
}

/// Runs the estimator over consecutive frames.
inline std::vector<FrameResult> run(const BasisFlowField& basis, const std::vector<RenderedFrame>& frames,
                                    const EstimatorConfig& config = testConfig())
{
  return runWith(basis, frames, config, {});
}

/// testConfig() with loss variant 0 L2, 1 Cauchy, 2 Tukey, 3 Cauchy with gain compensation.
inline EstimatorConfig variantConfig(int variant)
{
  EstimatorConfig c = testConfig();
  c.loss = variant == 0 ? RobustLoss::L2 : variant == 2 ? RobustLoss::Tukey : RobustLoss::Cauchy;
  c.gain_compensation = variant == 3;
  return c;
}

/// Expects `b`, run with each of `targets` (simd.h), to give `a`'s estimates, information and
/// per-pixel inlier weights up to float rounding (1e-4 relative, 1e-3 in a weight). With gain
/// compensation the frames of every pair differ by an exposure change.
inline void expectSameEstimates(const BasisFlowField& basis, const std::vector<RenderedFrame>& frames,
                                const EstimatorConfig& a_config, const EstimatorConfig& b_config,
                                const std::vector<std::string>& targets, const std::string& what)
{
  const std::string initial = simdTarget();
  std::function<void(int, cv::Mat&, cv::Mat&)> alter;
  if (a_config.gain_compensation)
    alter = [](int, cv::Mat&, cv::Mat& cur) { cur = cur * 1.08 + 0.03; };
  std::vector<cv::Mat> wa, wb;
  const auto a = runWith(basis, frames, a_config, alter, nullptr, &wa);
  ASSERT_FALSE(wa.empty());
  EXPECT_GT(cv::mean(wa[0])[0], 0.3);  // the maps compared below are filled
  const std::string label = what + " " + robustLossName(a_config.loss) + (a_config.gain_compensation ? " gain " : " ");
  for (const std::string& target : targets)
  {
    ASSERT_TRUE(setSimdTarget(target));
    wb.clear();
    const auto b = runWith(basis, frames, b_config, alter, nullptr, &wb);
    double worst_weight = 0.0;  // the per-pixel inlier weights of the last pass
    for (size_t i = 0; i < wa.size(); ++i)
      worst_weight = std::max(worst_weight, cv::norm(wa[i], wb[i], cv::NORM_INF));
    EXPECT_LT(worst_weight, 1e-3) << label << target;
    double worst_y = 0.0, worst_info = 0.0;
    for (size_t i = 0; i < a.size(); ++i)
    {
      worst_y = std::max(worst_y, (a[i].y - b[i].y).norm() / std::max(1e-9, a[i].y.norm()));
      worst_info = std::max(worst_info, (a[i].information - b[i].information).norm() / a[i].information.norm());
    }
    EXPECT_LT(worst_y, 1e-4) << label << target;
    EXPECT_LT(worst_info, 1e-4) << label << target;
  }
  ASSERT_TRUE(setSimdTarget(initial));
}

/// Per-DOF RMS error relative to the RMS of the ground truth on that DOF.
inline std::vector<double> relativeErrors(const Summary& s)
{
  std::vector<double> r;
  for (size_t d = 0; d < s.rmse_by_dof.size(); ++d)
    r.push_back(s.rmse_by_dof[d] / std::max(1e-12, s.rms_truth_by_dof[d]));
  return r;
}
}  // namespace test
}  // namespace hfr_egomotion
