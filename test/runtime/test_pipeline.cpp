// The per-frame pipeline's policy, without a ROS master: reset restarts the motion prior, a
// repeated frame merges its interval with the next, and each time rule (an interval far under
// the nominal, a gap, time going back) does what doc/design.md says.
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/pipeline.h"
#include "../test_support.h"

using namespace hfr_egomotion;

namespace
{
struct PipelineScene
{
  RenderConfig rc = test::smallConfig(TrajectoryType::Pioneer, 7, 16);
  std::vector<RenderedFrame> frames = test::render(rc, true);
  BasisFlowField basis = test::meanDepthBasis(rc, frames, pioneerDofs());
  double stamp(int k) const { return frames[static_cast<size_t>(k)].stamp; }
};


EstimatorConfig priorConfig()
{
  EstimatorConfig c = test::testConfig();
  c.process_noise_translation = 0.05;  // the constant-velocity prior on: state that reset clears
  c.process_noise_rotation = 0.5;
  return c;
}

/// Feeds frame k of the scene stamped `stamp`.
PipelineResult feed(const PipelineScene& s, EgomotionPipeline& p, int k, double stamp)
{
  FramePyramid f;
  buildSchedulePyramid(p.estimatorConfig(), s.frames[static_cast<size_t>(k)].intensity, f);
  return p.process(stamp, f);
}

/// Forward speed error of an estimate of frames a -> b against the ground truth, m/s.
double forwardSpeedError(const PipelineScene& s, const PipelineResult& r, int a, int b)
{
  const RenderedFrame& fa = s.frames[static_cast<size_t>(a)];
  const RenderedFrame& fb = s.frames[static_cast<size_t>(b)];
  const Vector6d truth = relativeMotion(fa.T_odom_base, fb.T_odom_base) / (fb.stamp - fa.stamp);
  return std::abs(r.velocity[0] - truth[0]);
}
}  // namespace

TEST(Pipeline, ResetRestartsTheMotionPriorThePreviousFrameAndTheOdometry)
{
  const PipelineScene sc;
  EgomotionPipeline p(priorConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  for (int k = 0; k < 8; ++k)
    feed(sc, p, k, sc.stamp(k));
  ASSERT_EQ(p.counts().estimated, 7u);
  ASSERT_GT(p.pose().translation().norm(), 1e-4);
  p.reset();
  EXPECT_EQ(p.pose().translation().norm(), 0.0);
  EXPECT_EQ(p.poseCovariance().norm(), 0.0);
  EXPECT_EQ(p.counts().resets, 1u);
  EXPECT_EQ(feed(sc, p, 8, sc.stamp(8)).outcome, FrameOutcome::Started);
  const PipelineResult after = feed(sc, p, 9, sc.stamp(9));

  // A new pipeline on the same pair: the estimate after reset() is its estimate exactly, so
  // nothing of the prior (or the depth of the frames before) survived.
  EgomotionPipeline fresh(priorConfig(), PipelineConfig());
  fresh.setBasis(sc.basis);
  feed(sc, fresh, 8, sc.stamp(8));
  const PipelineResult first = feed(sc, fresh, 9, sc.stamp(9));
  ASSERT_EQ(after.outcome, FrameOutcome::Estimated);
  ASSERT_EQ(first.outcome, FrameOutcome::Estimated);
  EXPECT_EQ((after.estimate.y - first.estimate.y).norm(), 0.0);
  EXPECT_EQ((after.estimate.covariance - first.estimate.covariance).norm(), 0.0);

  // Negative control: without the reset, the prior of frames 0-7 changes the same pair's
  // estimate (so the equality above can fail).
  EgomotionPipeline kept(priorConfig(), PipelineConfig());
  kept.setBasis(sc.basis);
  for (int k = 0; k < 9; ++k)
    feed(sc, kept, k, sc.stamp(k));
  const PipelineResult with_prior = feed(sc, kept, 9, sc.stamp(9));
  EXPECT_GT((with_prior.estimate.y - first.estimate.y).norm(), 1e-9);
}

TEST(Pipeline, AnIntervalFarUnderTheNominalIsMergedNotAVelocity)
{
  const PipelineScene sc;
  EgomotionPipeline p(test::testConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  for (int k = 0; k < 6; ++k)
    ASSERT_NE(feed(sc, p, k, sc.stamp(k)).outcome, FrameOutcome::Merged);
  // Frame 6's image 1 µs after frame 5: before the time rules it became a twist over 1 µs
  // (thousands of m/s); now it is merged with the next frame.
  const PipelineResult tiny = feed(sc, p, 6, sc.stamp(5) + 1e-6);
  EXPECT_EQ(tiny.outcome, FrameOutcome::Merged);
  EXPECT_EQ(p.counts().merged, 1u);
  // The next frame is estimated against frame 5, over the whole interval.
  const PipelineResult next = feed(sc, p, 7, sc.stamp(7));
  ASSERT_EQ(next.outcome, FrameOutcome::Estimated);
  EXPECT_NEAR(next.dt, sc.stamp(7) - sc.stamp(5), 1e-12);
  std::cout << "[ measured ] forward speed error over the merged interval "
            << forwardSpeedError(sc, next, 5, 7) << " m/s" << std::endl;
  EXPECT_LT(forwardSpeedError(sc, next, 5, 7), 0.1);
  EXPECT_LT(next.velocity.norm(), 5.0);
}

TEST(Pipeline, AGapOverTheRestartFactorRestartsInsteadOfAVelocity)
{
  const PipelineScene sc;
  EgomotionPipeline p(priorConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  for (int k = 0; k < 6; ++k)
    feed(sc, p, k, sc.stamp(k));
  const Eigen::Isometry3d before = p.pose();
  // 10 s after frame 5: before the rules, one frame's motion divided by 10 s.
  const double t = sc.stamp(5) + 10.0;
  const PipelineResult gap = feed(sc, p, 6, t);
  EXPECT_EQ(gap.outcome, FrameOutcome::RestartGap);
  EXPECT_EQ(p.counts().restarts_gap, 1u);
  EXPECT_TRUE(p.pose().isApprox(before));  // the pose is kept
  // The frame after the gap is the new start: the next is estimated against it, with no prior.
  const PipelineResult next = feed(sc, p, 7, t + (sc.stamp(7) - sc.stamp(6)));
  ASSERT_EQ(next.outcome, FrameOutcome::Estimated);
  EXPECT_NEAR(next.dt, sc.stamp(7) - sc.stamp(6), 1e-9);
  EXPECT_LT(forwardSpeedError(sc, next, 6, 7), 0.1);
  // Frames at the camera's rate go on being estimated after the gap: the gap is no interval of
  // the nominal period (with one interval before it, a median over both was 5 s and merged
  // every frame after it).
  EgomotionPipeline few(test::testConfig(), PipelineConfig());
  few.setBasis(sc.basis);
  feed(sc, few, 0, 0.0);
  feed(sc, few, 1, 0.01);
  EXPECT_EQ(feed(sc, few, 2, 10.0).outcome, FrameOutcome::RestartGap);
  for (int k = 3; k < 7; ++k)
    EXPECT_EQ(feed(sc, few, k, 10.0 + 0.01 * (k - 2)).outcome, FrameOutcome::Estimated) << k;
  EXPECT_NEAR(few.nominalPeriod(), 0.01, 1e-9);
  // Exactly restart_factor periods (four frames lost upstream) is still a velocity.
  EgomotionPipeline q(test::testConfig(), PipelineConfig());
  q.setBasis(sc.basis);
  for (int k = 0; k < 4; ++k)
    feed(sc, q, k, 0.01 * k);
  EXPECT_EQ(feed(sc, q, 9, 0.03 + 0.05).outcome, FrameOutcome::Estimated);
}

TEST(Pipeline, TimeGoingBackRestartsAndResetsTheOdometry)
{
  const PipelineScene sc;
  EgomotionPipeline p(test::testConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  for (int k = 0; k < 6; ++k)
    feed(sc, p, k, sc.stamp(k));
  ASSERT_GT(p.pose().translation().norm(), 1e-4);
  const PipelineResult back = feed(sc, p, 6, sc.stamp(0));  // a bag loop
  EXPECT_EQ(back.outcome, FrameOutcome::RestartBackwards);
  EXPECT_EQ(p.counts().restarts_backwards, 1u);
  EXPECT_EQ(p.pose().translation().norm(), 0.0);
  // The frame after the jump is the new start, and the nominal period is learnt again.
  EXPECT_EQ(p.nominalPeriod(), 0.0);
  const PipelineResult next = feed(sc, p, 7, sc.stamp(0) + (sc.stamp(7) - sc.stamp(6)));
  ASSERT_EQ(next.outcome, FrameOutcome::Estimated);
  EXPECT_LT(forwardSpeedError(sc, next, 6, 7), 0.1);
  // The same stamp twice is no interval: merged, not a restart.
  EXPECT_EQ(feed(sc, p, 8, sc.stamp(0) + (sc.stamp(7) - sc.stamp(6))).outcome, FrameOutcome::Merged);
}

TEST(Pipeline, ARepeatedFrameIsSkippedAndTheNextSpansTheMergedInterval)
{
  const PipelineScene sc;
  EgomotionPipeline p(test::testConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  for (int k = 0; k < 5; ++k)
    feed(sc, p, k, sc.stamp(k));
  // The camera repeats frame 4's image at frame 5's stamp.
  const PipelineResult copy = feed(sc, p, 4, sc.stamp(5));
  EXPECT_EQ(copy.outcome, FrameOutcome::Duplicate);
  EXPECT_EQ(p.counts().duplicates, 1u);
  const PipelineResult next = feed(sc, p, 6, sc.stamp(6));
  ASSERT_EQ(next.outcome, FrameOutcome::Estimated);
  EXPECT_NEAR(next.dt, sc.stamp(6) - sc.stamp(4), 1e-12);
  EXPECT_LT(forwardSpeedError(sc, next, 4, 6), 0.1);
}

TEST(Pipeline, TheNominalPeriodIsTheMedianIntervalOrTheExpectedRate)
{
  const PipelineScene sc;
  EgomotionPipeline p(test::testConfig(), PipelineConfig());
  p.setBasis(sc.basis);
  EXPECT_EQ(p.nominalPeriod(), 0.0);
  feed(sc, p, 0, 0.0);
  feed(sc, p, 1, 0.01);
  feed(sc, p, 2, 0.02);
  feed(sc, p, 3, 0.05);  // a lost frame or two: the median does not follow it
  EXPECT_NEAR(p.nominalPeriod(), 0.01, 1e-12);
  PipelineConfig c;
  c.expected_rate = 50.0;
  EgomotionPipeline q(test::testConfig(), c);
  q.setBasis(sc.basis);
  EXPECT_NEAR(q.nominalPeriod(), 0.02, 1e-15);
  // With 50 Hz expected, 0.01 s is above 0.2 × 0.02 s: estimated, and 0.2 s restarts.
  feed(sc, q, 0, 0.0);
  EXPECT_EQ(feed(sc, q, 1, 0.01).outcome, FrameOutcome::Estimated);
  EXPECT_EQ(feed(sc, q, 2, 0.21).outcome, FrameOutcome::RestartGap);
}

TEST(Pipeline, TheTwistHasSixDofWithTheUnestimatedVariance)
{
  const PipelineScene sc;
  PipelineConfig c;
  c.unestimated_variance = 123.0;
  EgomotionPipeline p(test::testConfig(), c);
  p.setBasis(sc.basis);  // vx, wy, wz
  feed(sc, p, 0, sc.stamp(0));
  const PipelineResult r = feed(sc, p, 1, sc.stamp(1));
  ASSERT_EQ(r.outcome, FrameOutcome::Estimated);
  for (int a : { 1, 2, 3 })
  {
    EXPECT_EQ(r.velocity[a], 0.0);
    EXPECT_EQ(r.velocity_covariance(a, a), 123.0);
  }
  EXPECT_NEAR(r.velocity[0], r.estimate.y[0] / r.dt, 1e-12);
  EXPECT_NEAR(r.velocity_covariance(5, 5), r.estimate.covariance(2, 2) / (r.dt * r.dt), 1e-15);
  EXPECT_GT(r.velocity_covariance(0, 0), 0.0);
  EXPECT_GT(p.poseCovariance()(0, 0), 0.0);

  // The camera's view of the same motion: T_bc^-1 exp(y) T_bc, its twist's covariance through
  // the mounting's adjoint (rotation blocks keep their trace), near the true camera motion.
  const Eigen::Isometry3d& T_bc = sc.basis.baseToCamera();
  EXPECT_TRUE(r.camera_motion.isApprox(cameraMotion(r.estimate.y, sc.basis.dofs(), T_bc), 1e-12));
  const Matrix6d& cov_cam = r.camera_covariance;
  EXPECT_LT((cov_cam - cov_cam.transpose()).norm(), 1e-18);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Matrix6d>(cov_cam).eigenvalues().minCoeff(), -1e-18);
  const double rotation_trace = cov_cam.bottomRightCorner<3, 3>().trace();
  EXPECT_NEAR(rotation_trace, r.estimate.covariance(1, 1) + r.estimate.covariance(2, 2), 1e-15);  // wy, wz
  const Eigen::Isometry3d truth = T_bc.inverse() * sc.frames[0].T_odom_base.inverse() * sc.frames[1].T_odom_base * T_bc;
  const double moved = truth.translation().norm();
  std::cout << "[ measured ] camera translation error " << (r.camera_motion.translation() - truth.translation()).norm()
            << " m of " << moved << " m" << std::endl;
  EXPECT_GT(moved, 1e-3);
  EXPECT_LT((r.camera_motion.translation() - truth.translation()).norm(), 0.05 * moved);  // measured 0.016
}

TEST(Pipeline, BadTimeRuleParametersAreRefusedByName)
{
  const PipelineScene sc;
  PipelineConfig c;
  c.merge_factor = 1.5;
  EXPECT_NE(c.validate().find("merge_factor"), std::string::npos);
  c = PipelineConfig();
  c.restart_factor = 0.5;
  EXPECT_NE(c.validate().find("restart_factor"), std::string::npos);
  c = PipelineConfig();
  c.expected_rate = -1.0;
  EXPECT_NE(c.validate().find("expected_rate"), std::string::npos);
  EXPECT_THROW(EgomotionPipeline(test::testConfig(), c), std::invalid_argument);
  EXPECT_TRUE(PipelineConfig().validate().empty());
  // No basis yet: nothing is estimated, nothing crashes.
  EgomotionPipeline p(test::testConfig(), PipelineConfig());
  EXPECT_EQ(feed(sc, p, 0, 0.0).outcome, FrameOutcome::NotReady);
}
