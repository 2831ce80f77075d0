// Learning basis flows from rendered recordings with known motion: the learned bases against the
// analytic bases of the rendered scene, egomotion with learned bases on a held-out sequence,
// and the learner's refusals. Tolerances come from the measured figures printed as
// "[ measured ]", with margin; each comparison has a negative control that must fail it.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "hfr_egomotion/learning/learner.h"
#include "hfr_egomotion/data/sequence_io.h"
#include "../test_support.h"

using namespace hfr_egomotion;

namespace
{
// Relative RMS difference of column `d` of two fields over the nodes away from the border.
double relativeDifference(const BasisFlowField& a, const BasisFlowField& b, int d)
{
  double e = 0.0, n = 0.0;
  for (int j = 2; j < a.gridRows() - 2; ++j)
    for (int i = 2; i < a.gridCols() - 2; ++i)
    {
      const double x = a.nodeX(i), y = a.nodeY(j);
      Eigen::VectorXd m = Eigen::VectorXd::Zero(a.numDofs());
      m[d] = 1.0;
      const Eigen::Vector2d fa = a.flow(x, y, m), fb = b.flow(x, y, m);
      e += (fa - fb).squaredNorm();
      n += fb.squaredNorm();
    }
  return std::sqrt(e / n);
}

template <typename Learner>
BasisFlowField learn(const RenderConfig& c, const std::vector<RenderedFrame>& frames, LearnerConfig lc, int step)
{
  Learner learner(c.camera(), c.baseToCamera(), lc);
  for (size_t k = static_cast<size_t>(step); k < frames.size(); k += static_cast<size_t>(step))
    learner.addPair(frames[k - static_cast<size_t>(step)].image, frames[k].image,
                    relativeMotion(frames[k - static_cast<size_t>(step)].T_odom_base, frames[k].T_odom_base));
  LearnReport report;
  BasisFlowField b = learner.finish("test", report);
  std::cout << report.text();
  return b;
}

// The tests learn at 30 Hz: per-frame flows of a few pixels, as a learning drive would give
// when its frames are taken a few camera frames apart.
RenderConfig learningConfig(uint64_t seed, int frames)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, seed, frames);
  c.fps = 30.0;
  return c;
}
}  // namespace

TEST(Learner, TranslationalBasisMatchesTheScenesMeanInverseDepth)
{
  const RenderConfig c = learningConfig(41, 121);
  const auto frames = test::render(c, true);
  LearnerConfig lc;
  lc.dofs = pioneerDofs();
  const BasisFlowField analytic = test::meanDepthBasis(c, frames, lc.dofs);
  const BasisFlowField flow = learn<FlowBasisLearner>(c, frames, lc, 1);
  const BasisFlowField grad = learn<GradientBasisLearner>(c, frames, lc, 1);
  const BasisFlowField comb = learn<CombinedBasisLearner>(c, frames, lc, 1);
  // Negative control: the constant-depth basis at 2 m, a plausible but wrong scene.
  const BasisFlowField wrong =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), lc.dofs, 33, 33, constantInverseDepth(2.0), "2 m");
  const double e_flow = relativeDifference(flow, analytic, 0), e_grad = relativeDifference(grad, analytic, 0);
  const double e_comb = relativeDifference(comb, analytic, 0);
  const double e_wrong = relativeDifference(wrong, analytic, 0);
  std::cout << "[ measured ] vx basis relative difference to the mean-inverse-depth basis: flow learner " << e_flow
            << ", gradient learner " << e_grad << ", combined " << e_comb << ", constant 2 m " << e_wrong << std::endl;
  EXPECT_LT(e_flow, 0.25);
  EXPECT_LT(e_grad, 0.25);
  EXPECT_LT(e_comb, 0.25);
  EXPECT_GT(e_wrong, 0.25);
  // The combined map is the mean of the other two wherever both learners reached a node.
  BasisFlowField mean = flow;
  for (int j = 0; j < mean.gridRows(); ++j)
    for (int i = 0; i < mean.gridCols(); ++i)
      mean.node(i, j) = 0.5f * (flow.node(i, j) + grad.node(i, j));
  const double e_mean = relativeDifference(comb, mean, 0);
  std::cout << "[ measured ] combined against the mean of the two learners' bases: " << e_mean << std::endl;
  EXPECT_LT(e_mean, 1e-6);
  EXPECT_FALSE(comb.translation_rel_var.empty());
  // Yaw moves the camera sideways (it sits 0.15 m ahead of the axis): the learned lever-arm
  // part makes the yaw basis the scene's too; the 2 m basis gets it wrong.
  const double y_flow = relativeDifference(flow, analytic, 2), y_wrong = relativeDifference(wrong, analytic, 2);
  std::cout << "[ measured ] wz basis: flow learner " << y_flow << ", constant 2 m " << y_wrong << std::endl;
  EXPECT_LT(y_flow, 0.5 * y_wrong);
}

TEST(Learner, LearnedRotationalBasesMatchTheAnalyticOnes)
{
  // Yaw and pitch of a camera at base_link's origin: flows independent of the scene, so the
  // analytic bases are exact. (Per node, the regression separates DOF only as far as the
  // recording excites them independently; a recording should move each DOF on its own.)
  RenderConfig c = learningConfig(42, 121);
  c.trajectory = TrajectoryType::PureRotation;
  c.mount_forward_m = c.mount_up_m = 0.0;
  c.rig_height_m = 1.2;
  const auto frames = test::render(c, false);
  LearnerConfig lc;
  lc.dofs = parseDofs("wy,wz");
  lc.learn_rotation = true;
  const BasisFlowField learned = learn<FlowBasisLearner>(c, frames, lc, 1);
  const BasisFlowField analytic =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), lc.dofs, 33, 33, constantInverseDepth(2.0), "test");
  const double e_wy = relativeDifference(learned, analytic, 0), e_wz = relativeDifference(learned, analytic, 1);
  std::cout << "[ measured ] learned rotational bases, relative difference to the analytic ones: wy " << e_wy
            << ", wz " << e_wz << std::endl;
  EXPECT_LT(e_wy, 0.05);
  EXPECT_LT(e_wz, 0.05);
  // Negative control: the analytic bases of a camera with a 10% longer focal length differ by
  // more than that.
  PinholeCamera longer = c.camera();
  longer.fx *= 1.1;
  longer.fy *= 1.1;
  const BasisFlowField other =
      BasisFlowField::analytic(longer, c.baseToCamera(), lc.dofs, 33, 33, constantInverseDepth(2.0), "test");
  EXPECT_GT(relativeDifference(other, analytic, 1), 0.05);
}

TEST(Learner, EgomotionWithLearnedBasesIsAsAccurateAsWithTheScenesOwn)
{
  // Learn on one 30 Hz drive, estimate on a held-out 120 Hz sequence of the same corridor.
  const RenderConfig train = learningConfig(43, 121);
  const auto train_frames = test::render(train, true);
  RenderConfig test_cfg = test::smallConfig(TrajectoryType::Pioneer, 44, 121);
  const auto test_frames = test::render(test_cfg, false);
  LearnerConfig lc;
  lc.dofs = pioneerDofs();
  const BasisFlowField learned = learn<FlowBasisLearner>(train, train_frames, lc, 1);
  const BasisFlowField analytic = test::meanDepthBasis(train, train_frames, lc.dofs);
  const auto rl = test::relativeErrors(summarize(test::run(learned, test_frames), lc.dofs));
  const auto ra = test::relativeErrors(summarize(test::run(analytic, test_frames), lc.dofs));
  const BasisFlowField wrong =
      BasisFlowField::analytic(train.camera(), train.baseToCamera(), lc.dofs, 33, 33, constantInverseDepth(2.0), "2 m");
  const auto rw = test::relativeErrors(summarize(test::run(wrong, test_frames), lc.dofs));
  std::cout << "[ measured ] relative rmse vx, wy, wz: learned " << rl[0] << " " << rl[1] << " " << rl[2]
            << "; mean inverse depth " << ra[0] << " " << ra[1] << " " << ra[2] << "; constant 2 m " << rw[0] << " "
            << rw[1] << " " << rw[2] << std::endl;
  // Margin: within 0.03 of the scene's own mean-inverse-depth basis on every DOF.
  for (int d = 0; d < 3; ++d)
    EXPECT_LT(rl[static_cast<size_t>(d)], ra[static_cast<size_t>(d)] + 0.03) << d;
  // Negative control: the constant-depth basis misses that margin on forward speed.
  EXPECT_GT(rw[0], ra[0] + 0.03);
}

TEST(Learner, RefusesARecordingWithoutMotionOnALearnedDof)
{
  RenderConfig c = learningConfig(45, 41);
  c.trajectory = TrajectoryType::PureForward;
  const auto frames = test::render(c, false);
  LearnerConfig lc;
  lc.dofs = parseDofs("vx,vy,wz");
  FlowBasisLearner learner(c.camera(), c.baseToCamera(), lc);
  for (size_t k = 1; k < frames.size(); ++k)
    learner.addPair(frames[k - 1].image, frames[k].image, relativeMotion(frames[k - 1].T_odom_base, frames[k].T_odom_base));
  LearnReport report;
  try
  {
    learner.finish("test", report);
    ADD_FAILURE() << "a DOF without motion was learned";
  }
  catch (const LearnerError& e)
  {
    EXPECT_NE(std::string(e.what()).find("no motion on vy"), std::string::npos) << e.what();
  }
  // Too few pairs.
  FlowBasisLearner few(c.camera(), c.baseToCamera(), lc);
  few.addPair(frames[0].image, frames[1].image, frames[1].motion);
  EXPECT_THROW(few.finish("test", report), LearnerError);
  // Frames of the wrong size.
  EXPECT_THROW(few.addPair(cv::Mat(10, 10, CV_8U), cv::Mat(10, 10, CV_8U), frames[1].motion), LearnerError);
  // Nothing to learn: rotational DOF of a camera on the rotation axis, rotation analytic.
  lc.dofs = parseDofs("wy,wz");
  c.mount_forward_m = c.mount_up_m = 0.0;
  EXPECT_THROW(FlowBasisLearner(c.camera(), c.baseToCamera(), lc), LearnerError);
}

TEST(Learner, PosesAreShiftedByTheTimeOffsetAndRepeatedFramesMerged)
{
  const RenderConfig c = learningConfig(46, 31);
  const std::string dir = testing::TempDir() + "/learn_offset";
  {
    const SequenceRenderer r(c);
    SequenceInfo info;
    info.camera = c.camera();
    info.T_base_camera = c.baseToCamera();
    info.fps = c.fps;
    SequenceWriter w(dir, info);
    RenderedFrame f;
    for (int k = 0; k < c.frames; ++k)
    {
      r.render(k, f, false);
      if (k == 10)
      {
        RenderedFrame g;
        r.render(9, g, false);
        f.image = g.image;  // frame 10 repeats frame 9
      }
      w.add(groundTruth(f), f.image);
    }
  }
  const SequenceReader seq(dir);
  LearnerConfig lc;
  lc.dofs = pioneerDofs();
  FlowBasisLearner a(c.camera(), c.baseToCamera(), lc);
  EXPECT_EQ(learnFromSequence(seq, 0, 30, 0.0, a), 29);  // 30 pairs, one repeat merged
  FlowBasisLearner b(c.camera(), c.baseToCamera(), lc);
  // Shifted by two frames: the two pairs at the end have no poses.
  EXPECT_EQ(learnFromSequence(seq, 0, 30, 2.0 / c.fps, b), 27);
  FlowBasisLearner none(c.camera(), c.baseToCamera(), lc);
  try
  {
    learnFromSequence(seq, 0, 30, 100.0, none);
    ADD_FAILURE() << "poses far off the images' stamps were accepted";
  }
  catch (const LearnerError& e)
  {
    EXPECT_NE(std::string(e.what()).find("no frame pair has poses"), std::string::npos) << e.what();
  }
}
