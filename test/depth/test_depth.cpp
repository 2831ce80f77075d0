// The dense depth stages on rendered sequences (ground truth known), with the shipped depth
// configuration (config/depth.yaml): translational flow, per-pixel inverse-depth filter,
// reference-frame policy.
#include <cmath>
#include <cstdio>
#include <limits>
#include <algorithm>
#include <functional>

#include <gtest/gtest.h>

#include "hfr_egomotion/depth/depth_pipeline.h"
#include "hfr_egomotion/depth/direct_measurement.h"
#include "hfr_egomotion/evaluation/depth_evaluation.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/pipeline.h"
#include "hfr_egomotion/runtime/scalar_kalman.h"
#include "hfr_egomotion/runtime/simd.h"
#include "../test_support.h"

namespace hfr_egomotion
{
namespace
{
DepthConfig shippedDepth()
{
  return loadDepthConfig(std::string(HFR_CONFIG_DIR) + "/depth.yaml");
}

Eigen::Isometry3d cameraPose(const SequenceRenderer& r, const RenderedFrame& f)
{
  return f.T_odom_base * r.baseToCamera();
}

/// The true camera motion of frame k from frame k−1 (zero covariance).
RelativeMotion trueMotion(const SequenceRenderer& r, const std::vector<RenderedFrame>& frames, int k)
{
  RelativeMotion m;
  m.T = cameraPose(r, frames[k - 1]).inverse() * cameraPose(r, frames[k]);
  m.dt = frames[k].stamp - frames[k - 1].stamp;
  m.frames = 1;
  return m;
}

struct DepthRun
{
  DepthScore score;
  cv::Mat depth, depth_var, gt;
  std::vector<DepthFrameResult> results;
  double updates = 0;
};

/// Runs the depth pipeline over frames 0..last with `motion(k)` (null for k = 0) and scores the
/// map after frame `last` against the ground truth of the frame it is in (the last update's: the
/// map moves at updates, and the depth image is stamped with that frame) at the depth level.
DepthRun runDepth(const RenderConfig& rc, const std::vector<RenderedFrame>& frames, const DepthConfig& dc, int last,
                  const std::function<RelativeMotion(int)>& motion)
{
  DepthPipeline dp(dc);
  const PinholeCamera cam = rc.camera().atLevel(dc.level);
  DepthRun run;
  FramePyramid p;
  int map_frame = last;
  for (int k = 0; k <= last; ++k)
  {
    p.build(frames[k].intensity, dc.level + 1, dc.level, dc.level);
    const RelativeMotion m = k > 0 ? motion(k) : RelativeMotion();
    run.results.push_back(dp.process(frames[k].stamp, p.level(dc.level), cam, k > 0 ? &m : nullptr));
    if (run.results.back().updated)
    {
      run.updates += 1;
      map_frame = k;
    }
  }
  dp.map().depthImage(run.depth, &run.depth_var);
  run.gt = depthAtLevel(frames[map_frame].depth, 1 << dc.level);
  run.score = scoreDepth(run.depth, run.gt, dp.map().inverseDepth(), dp.map().variance());
  const DepthScore& s = run.score;
  double median_px = 0;
  int measured = 0;
  for (const auto& res : run.results)
    if (res.measured)
    {
      median_px += res.flow.median_px;
      ++measured;
    }
  std::printf("[ depth    ] %d updates, mean translational flow median %.2f px\n", measured, measured ? median_px / measured : 0.0);
  std::printf("[ depth    ] rel err median %.4f, confident %.3f, within 10%% %.3f, edges %.4f (%d px), NEES %.2f "
              "(%d px), median z_gt/z %.4f\n",
              s.rel_error_median, s.confident_fraction, s.within_10pct, s.rel_error_edges_median, s.edge_pixels,
              s.nees_mean, s.nees_pixels, medianScale(run.depth, run.gt));
  return run;
}

RenderConfig config512(SceneType scene, double fps, int frames)
{
  RenderConfig c;
  c.scene = scene;
  c.fps = fps;
  c.frames = frames;
  return c;
}

// The least-squares inverse depth is exact for an exact flow, for any translation (forward,
// sideways, backwards, with rotation), and its variance grows as the pixel nears the epipole.
TEST(InverseDepthMeasurement, ExactForExactFlowAnyTranslation)
{
  const PinholeCamera cam = PinholeCamera::fromFov(256, 256, 90.0);
  const Vector6d motions[] = { (Vector6d() << 0, 0, 0.03, 0, 0, 0).finished(),
                               (Vector6d() << 0.02, 0, 0, 0, 0.01, 0).finished(),
                               (Vector6d() << -0.01, 0.01, -0.02, 0.004, -0.006, 0.01).finished() };
  for (const Vector6d& xi : motions)
  {
    const Eigen::Isometry3d T = expSE3(xi);  // T_ref_cur
    for (int v = 8; v < 256; v += 40)
      for (int u = 8; u < 256; u += 40)
      {
        const double z = 1.0 + 0.01 * (u + v);
        const Eigen::Vector3d X((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
        const Eigen::Vector3d Xr = T * X, Rx = T.linear() * (X / z);
        const double pu = cam.fx * Xr.x() / Xr.z() + cam.cx, pv = cam.fy * Xr.y() / Xr.z() + cam.cy;
        const double ru = cam.fx * Rx.x() / Rx.z() + cam.cx, rv = cam.fy * Rx.y() / Rx.z() + cam.cy;
        InverseDepthMeasurement m;
        ASSERT_TRUE(measureInverseDepth(cam, u, v, pu - ru, pv - rv, T, Matrix6d::Zero(), 0.1, m));
        EXPECT_NEAR(m.rho, 1.0 / z, 1e-9 / z) << u << "," << v;
        EXPECT_NEAR(m.epipolar_px, 0.0, 1e-9);
        EXPECT_GT(m.variance, 0.0);
      }
  }
}

/// Corridor, 120 Hz, the demo's 512×512 camera: 1 s (121 frames), rendered once for its tests.
// Issue 18's goals that the shipped configuration (DIS FAST at finest scale 1, patches every
// 4 px, no variational refinement, the flow then refined along its epipolar lines; a flow noise
// growing with the flow; at most 10 updates a second; the rotation corrected from the flow, then
// fitted on the brightness, the reference sampled bicubically) does not reach would be held at
// today's figure, so that they could not get worse; each says both. Today every one is met. The
// figures: doc/depth.md.
constexpr double kCorridorRelErrorGoal = 0.02, kCorridorRelErrorToday = 0.02;  // measured 0.0099: met
constexpr double kRoomRelErrorGoal = 0.01, kRoomRelErrorToday = 0.01;          // measured 0.0088: met
constexpr double kRoomConfidentGoal = 0.97, kRoomConfidentToday = 0.97;         // measured 0.983: met
constexpr double kRoomEdgesGoal = 0.10, kRoomEdgesToday = 0.10;                 // measured 0.077: met
constexpr double kRoomNeesGoal = 3.0, kRoomNeesToday = 3.0;                     // measured 2.66: met
constexpr double kPillarGoal = 0.05, kPillarToday = 0.05;                       // measured 0.015: met

const std::vector<RenderedFrame>& corridorFrames()
{
  static const std::vector<RenderedFrame> frames = test::render(config512(SceneType::Corridor, 120.0, 121), true);
  return frames;
}

TEST(DepthMap, CorridorTrueMotion)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const auto run = runDepth(rc, frames, shippedDepth(), 120, [&](int k) { return trueMotion(r, frames, k); });
  EXPECT_LE(run.score.rel_error_median, std::max(kCorridorRelErrorGoal, kCorridorRelErrorToday));
  EXPECT_GE(run.score.confident_fraction, 0.90);
  EXPECT_GE(run.score.nees_mean, 0.5);
  EXPECT_LE(run.score.nees_mean, 3.0);
  // The first frame is a start; here the flow stays under target_parallax_px for a whole
  // reference gap: an update per gap, or per 120 / max_update_rate frames where that is longer.
  const DepthConfig dc = shippedDepth();
  const long per = dc.max_update_rate > 0 ? std::max<long>(std::lround(120 / dc.max_update_rate), 1) : dc.reference_gap;
  EXPECT_EQ(run.updates, 120 / per);
  EXPECT_TRUE(run.results.front().restarted);
}

// A wrong motion (the translation's direction turned by 30 degrees) must show in the map: the
// test can fail. (Turned by 15 degrees the map is 6.7 % off: each update's rotation fit turns the
// rotation by 0.09-0.14 degrees, which explains part of a sideways translation's flow; at 20
// degrees the file before it, without that fit, gave 9.9 %. doc/depth.md.)
TEST(DepthMap, CorridorWrongMotionFails)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto run = runDepth(rc, frames, shippedDepth(), 120, [&](int k) {
    RelativeMotion m = trueMotion(r, frames, k);
    m.T.translation() = turn * m.T.translation();
    return m;
  });
  EXPECT_GT(run.score.rel_error_median, 0.10);
}

// The package's own estimates (the shipped 120 Hz estimator configuration, a basis of the
// scene's mean depth) with their covariances, as the nodelet chain passes them on.
TEST(DepthMap, CorridorOwnEstimates)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const auto& frames = corridorFrames();
  EgomotionPipeline pipe(loadEstimatorConfig(std::string(HFR_CONFIG_DIR) + "/estimator_120hz.yaml"), PipelineConfig());
  pipe.setBasis(test::meanDepthBasis(rc, frames, pioneerDofs()));
  std::vector<RelativeMotion> motions(frames.size());
  FramePyramid p;
  int estimated = 0;
  for (size_t k = 0; k < frames.size(); ++k)
  {
    buildSchedulePyramid(pipe.estimatorConfig(), frames[k].intensity, p);
    const PipelineResult res = pipe.process(frames[k].stamp, p);
    if (res.outcome != FrameOutcome::Estimated)
      continue;
    ++estimated;
    motions[k].T = res.camera_motion;
    motions[k].covariance = res.camera_covariance;
    motions[k].dt = res.dt;
    motions[k].valid = res.estimate.valid;
    motions[k].frames = 1;
  }
  ASSERT_EQ(estimated, 120);
  const auto run = runDepth(rc, frames, shippedDepth(), 120, [&](int k) { return motions[k]; });
  EXPECT_LE(run.score.rel_error_median, 0.05);
  EXPECT_GE(run.score.confident_fraction, 0.80);
}

// Room, 30 Hz, with a pillar 20 level pixels wide 1 m in front of the wall the camera faces
// after 1 s: the map is per pixel, so it resolves the pillar and the edges around it.
struct PillarRun
{
  DepthRun run;
  float centre = 0.0f, gt = 0.0f;
  double pillar_depth = 0.0;
};

PillarRun roomWithPillar(const DepthConfig& dc)
{
  RenderConfig rc = config512(SceneType::Room, 30.0, 31);
  const PinholeCamera lc = rc.camera().atLevel(dc.level);
  Eigen::Vector3d P;
  double pillar_depth = 0;
  {
    const SequenceRenderer r0(rc);
    RenderedFrame f;
    r0.render(30, f, true);
    const double wall = f.depth.at<float>(rc.height / 2, rc.width / 2);
    EXPECT_GT(wall, 2.0);
    pillar_depth = wall - 1.0;
    P = cameraPose(r0, f) * Eigen::Vector3d(0, 0, pillar_depth);
    const double half = 0.5 * 20.0 / lc.fx * pillar_depth;
    rc.extra_boxes.push_back({ Eigen::Vector3d(P.x() - half, P.y() - half, 0.0),
                               Eigen::Vector3d(P.x() + half, P.y() + half, P.z() + 0.5) });
  }
  const SequenceRenderer r(rc);
  const auto frames = test::render(rc, true);
  PillarRun out;
  out.run = runDepth(rc, frames, dc, 30, [&](int k) { return trueMotion(r, frames, k); });
  out.pillar_depth = pillar_depth;
  // The pillar's centre: the level pixel the image centre falls in, against the ground truth
  // there (its near face, about 1 m nearer than the wall; the face is flat, not the wall).
  const int cu = static_cast<int>(std::lround(lc.cx)), cv_ = static_cast<int>(std::lround(lc.cy));
  out.gt = out.run.gt.at<float>(cv_, cu);
  out.centre = out.run.depth.at<float>(cv_, cu);
  std::printf("[ depth    ] pillar centre: %.3f m, ground truth %.3f m\n", out.centre, out.gt);
  return out;
}

TEST(DepthMap, RoomTrueMotionResolvesAPillar)
{
  const PillarRun p = roomWithPillar(shippedDepth());
  const DepthRun& run = p.run;
  EXPECT_LE(run.score.rel_error_median, std::max(kRoomRelErrorGoal, kRoomRelErrorToday));
  EXPECT_GE(run.score.confident_fraction, std::min(kRoomConfidentGoal, kRoomConfidentToday));
  EXPECT_LE(run.score.rel_error_edges_median, std::max(kRoomEdgesGoal, kRoomEdgesToday));
  EXPECT_GE(run.score.nees_mean, 0.5);
  EXPECT_LE(run.score.nees_mean, std::max(kRoomNeesGoal, kRoomNeesToday));
  ASSERT_GT(p.gt, 0.0f);
  EXPECT_LT(p.gt, p.pillar_depth + 0.1);
  EXPECT_NEAR(p.centre, p.gt, std::max(kPillarGoal, kPillarToday) * p.gt);
}

// The direct measurement (measurement: direct, the shipped file's other parameters): no dense
// flow, each pixel's brightness matched along its epipolar line. Figures today (doc/depth.md):
// corridor 0.0277 median, 0.655 confident, NEES 0.86; room edges 0.059 (the goal, 0.10, met),
// median 0.029, 0.71 confident. Held at those figures; the goals are the shipped config's.
constexpr double kDirectCorridorRelErrorToday = 0.032, kDirectCorridorConfidentToday = 0.6;
constexpr double kDirectRoomRelErrorToday = 0.035, kDirectRoomConfidentToday = 0.65;

/// config/depth_direct.yaml: the shipped file with measurement direct, an update every 4 frames.
DepthConfig directDepth()
{
  return loadDepthConfig(std::string(HFR_CONFIG_DIR) + "/depth_direct.yaml");
}

TEST(DirectDepthMap, CorridorTrueMotion)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const auto run = runDepth(rc, frames, directDepth(), 120, [&](int k) { return trueMotion(r, frames, k); });
  EXPECT_LE(run.score.rel_error_median, kDirectCorridorRelErrorToday);
  EXPECT_GE(run.score.confident_fraction, kDirectCorridorConfidentToday);
  EXPECT_GE(run.score.nees_mean, 0.5);
  EXPECT_LE(run.score.nees_mean, 3.0);
  EXPECT_EQ(run.updates, 120 / directDepth().reference_gap);
  for (const auto& x : run.results)
    if (x.measured)
    {
      EXPECT_EQ(x.ms_subtract, 0.0);  // no dense flow to subtract the rotation from, nor to refine
      EXPECT_EQ(x.ms_refine, 0.0);
      EXPECT_GT(x.flow.measured, x.flow.pixels / 2);
    }
}

TEST(DirectDepthMap, CorridorWrongMotionFails)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(15.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto run = runDepth(rc, frames, directDepth(), 120, [&](int k) {
    RelativeMotion m = trueMotion(r, frames, k);
    m.T.translation() = turn * m.T.translation();
    return m;
  });
  EXPECT_GT(run.score.rel_error_median, 0.10);
}

// Per pixel, with no flow field's smoothing across a depth edge: the edges of the room's boxes
// and pillar within the goal the dense flow misses.
TEST(DirectDepthMap, RoomTrueMotionEdges)
{
  const PillarRun p = roomWithPillar(directDepth());
  EXPECT_LE(p.run.score.rel_error_median, kDirectRoomRelErrorToday);
  EXPECT_GE(p.run.score.confident_fraction, kDirectRoomConfidentToday);
  EXPECT_LE(p.run.score.rel_error_edges_median, kRoomEdgesGoal);
}

/// Median and robust std (1.4826 MAD) of `x`.
std::pair<double, double> medianAndRobustSigma(std::vector<double> x)
{
  std::sort(x.begin(), x.end());
  const double med = x[x.size() / 2];
  std::vector<double> ad;
  for (double e : x)
    ad.push_back(std::abs(e - med));
  std::sort(ad.begin(), ad.end());
  return { med, 1.4826 * ad[ad.size() / 2] };
}

/// For each pixel with a rendered depth and a finite translational flow in `flow`: `fn(n, e)`,
/// n the length of its true translational flow (px, from the depth `gt` and the motion T), e
/// the flow's error along it.
template <typename Fn>
void forEachFlowError(const cv::Mat& gt, const cv::Mat& flow, const PinholeCamera& cam, const Eigen::Isometry3d& T,
                      Fn fn)
{
  for (int v = 0; v < gt.rows; ++v)
    for (int u = 0; u < gt.cols; ++u)
    {
      const float z = gt.at<float>(v, u);
      const cv::Vec2f f = flow.at<cv::Vec2f>(v, u);
      if (!(z > 0) || !std::isfinite(f[0]))
        continue;
      const Eigen::Vector3d X((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
      const Eigen::Vector3d Xr = T * X, Rx = T.linear() * X;
      const double tu = cam.fx * (Xr.x() / Xr.z() - Rx.x() / Rx.z());
      const double tv = cam.fy * (Xr.y() / Xr.z() - Rx.y() / Rx.z());
      const double n = std::hypot(tu, tv);
      if (n > 0.0)
        fn(n, ((f[0] - tu) * tu + (f[1] - tv) * tv) / n);
    }
}

/// Frames a and b of a rendered sequence: their pyramids to the depth level, that level's 8-bit
/// images (the dense flow's input) and T_a_b.
struct CorridorPair
{
  CorridorPair(const SequenceRenderer& r, const std::vector<RenderedFrame>& frames, const DepthConfig& dc, int ia,
               int ib)
    : T_ab(cameraPose(r, frames[ia]).inverse() * cameraPose(r, frames[ib]))
  {
    a.build(frames[ia].intensity, dc.level + 1, dc.level, dc.level);
    b.build(frames[ib].intensity, dc.level + 1, dc.level, dc.level);
    toFlowImage(a.level(dc.level).blurred, a8);
    toFlowImage(b.level(dc.level).blurred, b8);
  }
  /// The dense flow of b to a, as the depth stages compute it.
  cv::Mat dense(DenseFlow& dis) const
  {
    cv::Mat f;
    dis.compute(b8, a8, f);
    return f;
  }
  FramePyramid a, b;
  cv::Mat a8, b8;
  Eigen::Isometry3d T_ab;
};

/// The 120 Hz corridor of the tests below, its renderer, the shipped depth file and the camera
/// at its level.
struct CorridorSetup
{
  RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  SequenceRenderer r{ rc };
  const std::vector<RenderedFrame>& frames = corridorFrames();
  DepthConfig dc = shippedDepth();
  PinholeCamera cam = rc.camera().atLevel(dc.level);
};

// One corridor pair 4 frames apart with the true motion: the direct translational flow's error
// along the epipolar line against the rendered depth's, from the true inverse depth, from one
// 10% off and from none (the search); the dense flow's (DIS, the shipped config) beside it.
TEST(DirectMeasurement, UnbiasedFromAnyStart)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const DepthConfig dc = directDepth();
  const PinholeCamera cam = rc.camera().atLevel(dc.level);
  const int a = 40, b = 44;
  const CorridorPair pair(r, frames, dc, a, b);
  const FramePyramid &pa = pair.a, &pb = pair.b;
  const Eigen::Isometry3d& T = pair.T_ab;
  const cv::Mat gt = depthAtLevel(frames[b].depth, 1 << dc.level);
  // Error along the true translational flow (px), at pixels whose flow is 0.2 px or more.
  auto errors = [&](const cv::Mat& F) {
    std::vector<double> err;
    forEachFlowError(gt, F, cam, T, [&](double n, double e) {
      if (n >= 0.2)
        err.push_back(e);
    });
    return err;
  };
  for (const float off : { 1.0f, 1.1f, 0.0f })
  {
    cv::Mat prior(gt.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    if (off > 0.0f)
      for (int v = 0; v < gt.rows; ++v)
        for (int u = 0; u < gt.cols; ++u)
          if (gt.at<float>(v, u) > 0)
            prior.at<float>(v, u) = off / gt.at<float>(v, u);
    cv::Mat flow, sigma;
    const FlowCounts n = directTranslationalFlow(pa.level(dc.level).blurred, pb.level(dc.level), cam, T, prior, dc,
                                                 flow, sigma);
    const auto e = errors(flow);
    const auto ms = medianAndRobustSigma(e);
    std::printf("[ direct   ] prior x%.1f: %zu px, error median %.4f px, robust std %.4f px, no match %d\n", off,
                e.size(), ms.first, ms.second, n.no_match);
    EXPECT_GT(e.size(), static_cast<size_t>(gt.total() / 2));
    // From a prior: measured 0.0036 and 0.0033 px. From the search: 0.015 px (a pixel's first
    // measurement; it is refined from its prior after). Robust std 0.11 to 0.13 px.
    EXPECT_LT(std::abs(ms.first), off > 0.0f ? 0.01 : 0.02);
    EXPECT_LT(ms.second, 0.15);
  }
  DenseFlow dis(shippedDepth());
  cv::Mat tflow;
  translationalFlow(pair.dense(dis), pb.level(dc.level), cam, T, shippedDepth(), tflow);
  const auto ms = medianAndRobustSigma(errors(tflow));
  std::printf("[ direct   ] dense flow (DIS) beside it: error median %.4f px, robust std %.4f px\n", ms.first,
              ms.second);
}

// The flow's own rotation correction: a corridor pair 10 frames apart with its true motion's
// rotation turned by 0.2° about each axis in turn; the corrected rotation is within 0.03° of the
// truth, the flow then as much on its epipolar lines as with the true motion, and the true
// motion is left as it is. Without the correction the turned motion puts several times as many
// pixels off them.
TEST(TranslationalFlow, CorrectsTheRotationFromTheFlow)
{
  const CorridorSetup c;
  const DepthConfig& dc = c.dc;
  const PinholeCamera& cam = c.cam;
  const CorridorPair pair(c.r, c.frames, dc, 40, 50);
  const FramePyramid& pb = pair.b;
  const Eigen::Isometry3d& T = pair.T_ab;
  DenseFlow dis(dc);
  const cv::Mat dense = pair.dense(dis);
  cv::Mat tflow;
  const double deg = M_PI / 180.0;
  Eigen::Isometry3d fixed;
  const FlowCounts exact = translationalFlow(dense, pb.level(dc.level), cam, T, dc, tflow, &fixed);
  EXPECT_LT(logSO3(fixed.linear().transpose() * T.linear()).norm(), 0.03 * deg);
  for (int axis = 0; axis < 3; ++axis)
  {
    Eigen::Isometry3d turned = T;
    turned.linear() = T.linear() * expSO3(0.2 * deg * Eigen::Vector3d::Unit(axis));
    const FlowCounts plain = translationalFlow(dense, pb.level(dc.level), cam, turned, dc, tflow);
    const FlowCounts corrected = translationalFlow(dense, pb.level(dc.level), cam, turned, dc, tflow, &fixed);
    EXPECT_LT(logSO3(fixed.linear().transpose() * T.linear()).norm(), 0.03 * deg) << axis;
    EXPECT_GT(plain.off_epipolar, 3 * exact.off_epipolar) << axis;
    EXPECT_LT(corrected.off_epipolar, 2 * exact.off_epipolar + exact.pixels / 100) << axis;
    EXPECT_EQ(fixed.translation(), T.translation());
  }
}

// The rotation fitted on the brightness with the patches' inverse depths (refineAlongEpipolar
// with `fitted`), on the same pair: from the flow's own correction of the true motion and of the
// motion turned by 0.2° about each axis, it ends nearer the truth than that correction; a turn
// over max_rotation_correction_deg is refused (the motion given back as it was), and without
// epipolar_rotation_iterations the motion is not changed.
TEST(TranslationalFlow, FitsTheRotationOnTheBrightness)
{
  const CorridorSetup c;
  const DepthConfig& dc = c.dc;
  ASSERT_GT(dc.epipolar_rotation_iterations, 0);
  const PinholeCamera& cam = c.cam;
  const CorridorPair pair(c.r, c.frames, dc, 40, 50);
  const Eigen::Isometry3d& T = pair.T_ab;
  const PyramidLevel& lb = pair.b.level(dc.level);
  DenseFlow dis(dc);
  const cv::Mat dense = pair.dense(dis);
  const double deg = M_PI / 180.0;
  const auto error = [&](const Eigen::Isometry3d& X) { return logSO3(X.linear().transpose() * T.linear()).norm() / deg; };
  double worst_flow = 0.0, worst_fit = 0.0;
  for (int axis = -1; axis < 3; ++axis)
  {
    Eigen::Isometry3d given = T;
    if (axis >= 0)
      given.linear() = T.linear() * expSO3(0.2 * deg * Eigen::Vector3d::Unit(axis));
    cv::Mat tflow;
    Eigen::Isometry3d by_flow, by_fit;
    translationalFlow(dense, lb, cam, given, dc, tflow, &by_flow);
    refineAlongEpipolar(pair.b8, pair.a8, lb, cam, by_flow, dc, tflow, &by_fit);
    std::printf("[ rotation ] turned about axis %d: the flow's correction %.4f deg off, the fit %.4f deg off\n", axis,
                error(by_flow), error(by_fit));
    EXPECT_EQ(by_fit.translation(), T.translation());
    worst_flow = std::max(worst_flow, error(by_flow));
    worst_fit = std::max(worst_fit, error(by_fit));
  }
  EXPECT_LT(worst_fit, 0.5 * worst_flow);
  EXPECT_LT(worst_fit, 0.01);
  // A turn the bound does not allow: refused.
  DepthConfig tight = dc;
  tight.max_rotation_correction_deg = 0.05;
  Eigen::Isometry3d turned = T, out;
  turned.linear() = T.linear() * expSO3(0.2 * deg * Eigen::Vector3d::UnitX());
  cv::Mat tflow;
  translationalFlow(dense, lb, cam, turned, tight, tflow);
  refineAlongEpipolar(pair.b8, pair.a8, lb, cam, turned, tight, tflow, &out);
  EXPECT_TRUE(out.isApprox(turned));
  DepthConfig off = dc;
  off.epipolar_rotation_iterations = 0;
  translationalFlow(dense, lb, cam, turned, off, tflow);
  refineAlongEpipolar(pair.b8, pair.a8, lb, cam, turned, off, tflow, &out);
  EXPECT_TRUE(out.isApprox(turned));
}

// The epipolar refinement on a corridor pair 10 frames apart (an update's gap) with the true
// motion: against the rendered depth's translational flow, its error along that flow is smaller
// than the dense flow's (robust std and median), every refined pixel lies on its epipolar line,
// a pixel without a flow stays without one, the AVX2 kernel agrees with the baseline's, and 0
// steps leave the flow as it is.
TEST(TranslationalFlow, EpipolarRefinementImprovesTheDenseFlow)
{
  const CorridorSetup c;
  const DepthConfig& dc = c.dc;
  ASSERT_GT(dc.epipolar_iterations, 0);
  const PinholeCamera& cam = c.cam;
  const int b = 70;
  const CorridorPair pair(c.r, c.frames, dc, 60, b);
  const Eigen::Isometry3d& T = pair.T_ab;
  const cv::Mat gt = depthAtLevel(c.frames[b].depth, 1 << dc.level);
  DenseFlow dis(dc);
  const cv::Mat &a8 = pair.a8, &b8 = pair.b8;
  cv::Mat tflow;
  const FlowCounts counts = translationalFlow(pair.dense(dis), pair.b.level(dc.level), cam, T, dc, tflow);
  auto errors = [&](const cv::Mat& f) {
    std::vector<double> e;
    forEachFlowError(gt, f, cam, T, [&](double, double x) { e.push_back(x); });
    return medianAndRobustSigma(e);
  };
  const auto before = errors(tflow);
  cv::Mat refined = tflow.clone();
  const int n = refineAlongEpipolar(b8, a8, pair.b.level(dc.level), cam, T, dc, refined);
  const auto after = errors(refined);
  std::printf("[ epipolar ] %d of %d measured pixels refined; error median %+.4f -> %+.4f px, robust std %.4f -> "
              "%.4f px\n",
              n, counts.measured, before.first, after.first, before.second, after.second);
  EXPECT_GT(n, 0.9 * counts.measured);
  EXPECT_LT(after.second, 0.75 * before.second);
  EXPECT_LT(std::abs(after.first), std::abs(before.first));
  // On the line through the rotational position and the epipole; NaN where the flow was.
  Eigen::Matrix3d KRKinv;
  Eigen::Vector3d m;
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  KRKinv = K * T.linear() * K.inverse();
  m = K * T.translation();
  double worst = 0.0;
  int nan_kept = 0, nan_before = 0;
  for (int v = 0; v < refined.rows; v += 2)
    for (int u = 0; u < refined.cols; u += 2)
    {
      const cv::Vec2f f0 = tflow.at<cv::Vec2f>(v, u), f = refined.at<cv::Vec2f>(v, u);
      if (!std::isfinite(f0[0]))
      {
        ++nan_before;
        nan_kept += !std::isfinite(f[0]);
        continue;
      }
      const Eigen::Vector3d q = KRKinv * Eigen::Vector3d(u, v, 1.0);
      const Eigen::Vector2d e = (m.head<2>() * q.z() - q.head<2>() * m.z()).normalized();
      worst = std::max(worst, std::abs(e.x() * f[1] - e.y() * f[0]));
    }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(nan_before, 0);
  EXPECT_EQ(nan_kept, nan_before);
  // The baseline's kernel gives the same flow (to float rounding).
  const std::string widest = simdTarget();
  cv::Mat baseline = tflow.clone();
  ASSERT_TRUE(setSimdTarget("generic"));
  EXPECT_EQ(refineAlongEpipolar(b8, a8, pair.b.level(dc.level), cam, T, dc, baseline), n);
  setSimdTarget(widest);
  cv::Mat diff;
  cv::absdiff(baseline, refined, diff);
  double max_diff = 0.0;
  cv::patchNaNs(diff, 0.0);
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  EXPECT_LT(max_diff, 1e-3);
  // No flow at all, or a level smaller than a patch: nothing refined, nothing thrown.
  cv::Mat none(tflow.size(), CV_32FC2, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(refineAlongEpipolar(b8, a8, pair.b.level(dc.level), cam, T, dc, none), 0);
  EXPECT_EQ(cv::countNonZero(cv::Mat(none == none).reshape(1)), 0);
  const cv::Rect tiny(0, 0, 6, 6);
  PyramidLevel small;
  small.gx = pair.b.level(dc.level).gx(tiny);
  small.gy = pair.b.level(dc.level).gy(tiny);
  cv::Mat small_flow = tflow(tiny).clone();
  EXPECT_EQ(refineAlongEpipolar(b8(tiny).clone(), a8(tiny).clone(), small, cam, T, dc, small_flow), 0);
  DepthConfig off = dc;
  off.epipolar_iterations = 0;
  cv::Mat same = tflow.clone();
  EXPECT_EQ(refineAlongEpipolar(b8, a8, pair.b.level(dc.level), cam, T, off, same), 0);
  cv::Mat ne;
  cv::compare(same, tflow, ne, cv::CMP_NE);  // NaN ≠ NaN: count the finite pixels only
  cv::Mat finite_mask = cv::Mat(tflow == tflow).reshape(1);
  EXPECT_EQ(cv::countNonZero(ne.reshape(1) & finite_mask), 0);
}

// The dense flow's error along the true translational flow, binned by that flow's length, on
// corridor pairs 1 to 8 frames apart (the shipped dense flow: DIS, then the epipolar
// refinement, as the filter fuses it): its spread grows with the flow, as the shipped noise
// model sqrt(flow_sigma_px² + (flow_sigma_rel |flow|)²) says. The
// model's own growth must not exceed the measured one, and the model must not claim less noise
// than one pair shows at an update's flow (its excess stands for the errors' correlation from
// update to update, which one pair cannot show). Figures: doc/depth.md.
TEST(DenseFlowNoise, GrowsWithTheFlowAsTheModelSays)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  const DepthConfig dc = shippedDepth();
  ASSERT_GT(dc.flow_sigma_rel, 0.0);
  const PinholeCamera cam = rc.camera().atLevel(dc.level);
  const std::vector<double> edges = { 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0 };
  std::vector<std::vector<double>> bins(edges.size() - 1);
  DenseFlow dis(dc);
  for (int gap : { 1, 2, 4, 8 })
    for (int a = 5; a + gap <= 120; a += 20)
    {
      const int b = a + gap;
      const CorridorPair pair(r, frames, dc, a, b);
      const FramePyramid& pb = pair.b;
      const Eigen::Isometry3d& T = pair.T_ab;
      const cv::Mat gt = depthAtLevel(frames[b].depth, 1 << dc.level);
      cv::Mat tflow;
      translationalFlow(pair.dense(dis), pb.level(dc.level), cam, T, dc, tflow);
      refineAlongEpipolar(pair.b8, pair.a8, pb.level(dc.level), cam, T, dc, tflow);  // as the shipped flow is
      forEachFlowError(gt, tflow, cam, T, [&](double n, double e) {
        const auto k = std::upper_bound(edges.begin(), edges.end(), n) - edges.begin() - 1;
        if (k >= 0 && k < static_cast<long>(bins.size()))
          bins[static_cast<size_t>(k)].push_back(e);
      });
    }
  auto model = [&](double n) { return std::hypot(dc.flow_sigma_px, dc.flow_sigma_rel * n); };
  std::vector<double> mid, measured;
  for (size_t k = 0; k < bins.size(); ++k)
  {
    ASSERT_GT(bins[k].size(), 1000u) << "bin " << k;
    const auto ms = medianAndRobustSigma(bins[k]);
    mid.push_back(0.5 * (edges[k] + edges[k + 1]));
    measured.push_back(ms.second);
    std::printf("[ noise    ] |flow| [%.1f, %.1f) px: %zu px, error median %+.4f, robust std %.4f; model %.4f\n",
                edges[k], edges[k + 1], bins[k].size(), ms.first, ms.second, model(mid.back()));
  }
  EXPECT_GE(measured.back() / measured.front(), model(mid.back()) / model(mid.front()));
  EXPECT_GE(model(1.25), measured[2]);  // [1, 1.5) px: the shipped target_parallax_px of 1.2
}

// The shipped configuration reads, and a bad one is refused by name.
TEST(DepthConfig, ShippedFileReadsAndBadValuesAreNamed)
{
  const DepthConfig c = shippedDepth();
  EXPECT_TRUE(c.validate().empty());
  for (const char* other : { "depth_light.yaml", "depth_direct.yaml", "depth_30hz.yaml", "depth_30hz_direct.yaml" })
    EXPECT_TRUE(loadDepthConfig(std::string(HFR_CONFIG_DIR) + "/" + other).validate().empty()) << other;
  DepthConfig bad = c;
  EXPECT_NE(setDepthParameter(bad, "reference_gap", 0.0).find("reference_gap"), std::string::npos);
  EXPECT_NE(setDepthParameter(bad, "dis_preset", std::string("slow")).find("dis_preset"), std::string::npos);
  EXPECT_FALSE(setDepthParameter(bad, "no_such_parameter", 1.0).empty());
  bad.min_depth = 5.0;
  bad.max_depth = 1.0;
  EXPECT_FALSE(bad.validate().empty());
  EXPECT_THROW(DepthPipeline{ bad }, std::invalid_argument);
}

// A missing frame estimate (its start is not the previous frame) restarts the map instead of
// composing a wrong motion.
TEST(DepthPipeline, MissingEstimateRestarts)
{
  const RenderConfig rc = config512(SceneType::Corridor, 120.0, 121);
  const SequenceRenderer r(rc);
  const auto& frames = corridorFrames();
  DepthConfig dc = shippedDepth();
  dc.max_update_rate = 0.0;  // an update every 4 frames: frame 4 is one
  dc.reference_gap = 4;
  DepthPipeline dp(dc);
  const PinholeCamera cam = rc.camera().atLevel(dc.level);
  FramePyramid p;
  for (int k = 0; k <= 8; ++k)
  {
    if (k == 6)
      continue;  // frame 6's estimate never comes: frame 7's motion starts at 6, not at 5
    p.build(frames[k].intensity, dc.level + 1, dc.level, dc.level);
    const RelativeMotion m = k > 0 ? trueMotion(r, frames, k) : RelativeMotion();
    const DepthFrameResult res = dp.process(frames[k].stamp, p.level(dc.level), cam, k > 0 ? &m : nullptr);
    if (k == 4)
    {
      EXPECT_TRUE(res.updated);
    }
    if (k == 7)
    {
      EXPECT_TRUE(res.restarted);
      EXPECT_TRUE(dp.map().empty());
    }
  }
}

// The update policy: with max_update_rate no update comes sooner than 1/rate after the
// reference frame (to the nearest frame, whatever the stamps' jitter), however soon
// target_parallax_px is reached; the reference gap still ends a wait when the flow stays small.
TEST(ReferencePolicy, MaxUpdateRateBoundsTheUpdates)
{
  DepthConfig dc;
  dc.reference_gap = 12;
  dc.target_parallax_px = 1.2;
  dc.max_update_rate = 12.0;
  // The first frame whose update is due, at `fps` with stamps jittered by up to a tenth of a
  // frame, after an update that saw `px_per_frame` px of flow in one frame's translation.
  auto firstDue = [&dc](double fps, double px_per_frame) {
    ReferencePolicy policy(dc);
    RelativeMotion one;
    one.T.translation() = Eigen::Vector3d(0, 0, 0.01);
    one.dt = 1.0 / fps;
    one.frames = 1;
    if (px_per_frame > 0)  // 0: no update has measured a flow yet
      policy.measured(px_per_frame, one);
    ReferenceChain chain;
    double stamp = 10.0;
    chain.start(stamp, cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
    for (int k = 1; k <= 20; ++k)
    {
      RelativeMotion m = one;
      m.dt = (k + 0.1 * std::sin(3.0 * k)) / fps - (stamp - 10.0);
      stamp += m.dt;
      EXPECT_TRUE(chain.add(stamp, m));
      if (policy.due(chain))
        return k;
    }
    return 0;
  };
  EXPECT_EQ(firstDue(120.0, 1.2), 10);  // the flow is there at once: the rate decides
  EXPECT_EQ(firstDue(30.0, 1.2), 3);
  EXPECT_EQ(firstDue(120.0, 0.2), 10);  // 1.2 px after 6 frames, the rate's 10 still
  EXPECT_EQ(firstDue(120.0, 0.01), 12);  // the gap
  EXPECT_EQ(firstDue(30.0, 0.2), 6);
  EXPECT_EQ(firstDue(120.0, 0.0), 10);  // no flow measured yet: as soon as the rate allows
  EXPECT_EQ(firstDue(30.0, 0.0), 3);
  dc.max_update_rate = 0.0;
  EXPECT_EQ(firstDue(120.0, 1.2), 1);
  EXPECT_EQ(firstDue(120.0, 0.0), 12);  // without a bound, the gap
}

// The scalar steps the two filters share.
TEST(ScalarKalman, GateAndUpdate)
{
  double mean = 1.0, var = 0.04;
  EXPECT_TRUE(scalar_kalman::passesGate(mean, var, 1.5, 0.04, 3.0));
  EXPECT_FALSE(scalar_kalman::passesGate(mean, var, 2.0, 0.04, 3.0));
  scalar_kalman::update(mean, var, 1.2, 0.04);
  EXPECT_DOUBLE_EQ(mean, 1.1);
  EXPECT_DOUBLE_EQ(var, 0.02);
  EXPECT_DOUBLE_EQ(scalar_kalman::predictVariance(2.0, 0.01, 0.1), 0.05);
}
}  // namespace
}  // namespace hfr_egomotion
