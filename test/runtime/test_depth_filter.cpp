// The depth feedback: NodeDepthFilter's map against the rendered scene's depth, the estimator
// with and without it, and its handling of bad input.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/depth_filter.h"
#include "../test_support.h"

using namespace hfr_egomotion;

namespace
{
/// A 30 Hz hand-held-like sequence in the room (boxes, walls at 2–4 m: a depth that varies).
RenderConfig roomConfig(int frames)
{
  RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 5, frames);
  c.scene = SceneType::Room;
  c.fps = 30.0;
  return c;
}

/// Per node, the scene's inverse depth in `f` (InverseDepthGrid) divided by its mean over the
/// nodes, and the same for `map`: the RMS of their difference (0 for the right shape).
double shapeError(const std::vector<double>& map, const RenderedFrame& f, int cols, int rows, const RenderConfig& c)
{
  InverseDepthGrid grid(cols, rows, c.width, c.height);
  grid.add(f.depth);
  const auto truth = grid.field();
  const double step_x = (c.width - 1.0) / (cols - 1), step_y = (c.height - 1.0) / (rows - 1);
  double mt = 0.0, mm = 0.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      mt += truth(i * step_x, j * step_y);
      mm += map[static_cast<size_t>(j) * cols + i];
    }
  const double n = static_cast<double>(cols) * rows;
  mt /= n;
  mm /= n;
  double e2 = 0.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const double d = map[static_cast<size_t>(j) * cols + i] / mm - truth(i * step_x, j * step_y) / mt;
      e2 += d * d;
    }
  return std::sqrt(e2 / n);
}

/// The estimator tests' start: a constant depth of 3 m (the room is at 2-4 m), uncertain by
/// 200%, on a 33x33 grid.
BasisFlowField farStart(const RenderConfig& c)
{
  BasisFlowField b =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 33, 33, constantInverseDepth(3.0), "test");
  b.translation_rel_var.assign(33 * 33, 4.0f);
  return b;
}

/// The street from the car at 512x160, 30 Hz, seed 1, and an analytic start for it (the
/// translation model `model`, a relative spread of 2 where it does not know the depth).
RenderConfig streetConfig(int frames)
{
  RenderConfig c = RenderConfig::forScene(SceneType::Street);
  c.width = 512;
  c.height = 160;
  c.fps = 30.0;
  c.frames = frames;
  c.seed = 1;
  return c;
}

BasisFlowField streetStart(const RenderConfig& c, const std::string& model)
{
  AnalyticBasisConfig ac;
  ac.translation_model = model;
  ac.depth_spread = 2.0;
  return makeAnalyticBasis(c.camera(), c.baseToCamera(), ac, "test");
}

/// Two blank frames of c's size through ec's pyramid: nothing to measure, so an update only
/// moves the map.
void blankPair(const RenderConfig& c, const EstimatorConfig& ec, FramePyramid& prev, FramePyramid& cur)
{
  const cv::Mat blank(c.height, c.width, CV_8UC1, cv::Scalar(128));
  buildSchedulePyramid(ec, blank, prev);
  buildSchedulePyramid(ec, blank, cur);
}

MotionEstimate trueMotion(const RenderedFrame& f)
{
  MotionEstimate e;
  e.y = f.motion;
  e.valid = true;
  return e;
}

/// The street's first `frames` frames from the car (streetConfig), its ground-plane start, and
/// the depth feedback's parameters of the 30 Hz set twice, for a test to set one way and the other.
struct StreetCase
{
  std::vector<RenderedFrame> frames;
  BasisFlowField ground;
  EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  NodeDepthFilterConfig on = NodeDepthFilterConfig::from(ec), off = on;
};

StreetCase streetCase(int frames, bool with_depth)
{
  const RenderConfig c = streetConfig(frames);
  StreetCase s;
  s.frames = test::render(c, with_depth);
  s.ground = streetStart(c, "ground_plane");
  return s;
}
}  // namespace

TEST(DepthFilter, MapLearnsTheShapeOfTheScenesDepthFromTheTrueMotion)
{
  const RenderConfig c = roomConfig(40);
  const auto frames = test::render(c, true);
  const BasisFlowField start =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 17, 17, constantInverseDepth(3.0), "test");
  NodeDepthFilter filter(start, NodeDepthFilterConfig());
  EXPECT_EQ(filter.measuredFraction(), 0.0);
  EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  FramePyramid prev, cur;
  buildSchedulePyramid(ec, frames[0].image, prev);
  const double before = shapeError(filter.inverseDepth(), frames[0], 17, 17, c);
  for (size_t k = 1; k < frames.size(); ++k)
  {
    buildSchedulePyramid(ec, frames[k].image, cur);
    filter.update(prev, cur, trueMotion(frames[k]));
    std::swap(prev, cur);
  }
  // The map is in the last frame's camera after its move.
  const double after = shapeError(filter.inverseDepth(), frames.back(), 17, 17, c);
  std::cerr << "relative RMS error of the map's shape: constant " << before << ", filtered " << after
            << ", measured " << filter.measuredFraction() << "\n";
  EXPECT_GT(before, 0.15);  // the room's depth is not constant
  EXPECT_LT(after, 0.4 * before);
  EXPECT_GT(filter.measuredFraction(), 0.5);
  // The mean factor stays 1: the scale is the starting basis's.
  double mean = 0.0;
  for (double f : filter.factor())
    mean += f;
  EXPECT_NEAR(mean / static_cast<double>(filter.factor().size()), 1.0, 1e-9);
}

TEST(DepthFilter, AGroundPlaneStartKeepsTheScaleWithObstaclesWhereItPutTheGround)
{
  // The street from the car (512x160, 30 Hz): parked cars and the facades' lower floors stand
  // below the horizon, where the ground-plane start puts the road, and are nearer. The map's
  // scale is held by the anchor nodes' median, which the obstacles among them do not move.
  const RenderConfig c = streetConfig(45);
  const auto frames = test::render(c, true);
  const BasisFlowField start = streetStart(c, "ground_plane");
  NodeDepthFilter filter(start, NodeDepthFilterConfig::from(EstimatorConfig::forFrameRate(30.0)));
  EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  FramePyramid prev, cur;
  buildSchedulePyramid(ec, frames[0].image, prev);
  for (size_t k = 1; k < frames.size(); ++k)
  {
    buildSchedulePyramid(ec, frames[k].image, cur);
    filter.update(prev, cur, trueMotion(frames[k]));
    std::swap(prev, cur);
  }
  // Per node, the map's inverse depth over the scene's at the node's pixel in the last frame
  // (the map is in its camera); the sky (no depth) left out. Anchors: the start's sure nodes.
  const cv::Mat& depth = frames.back().depth;
  const std::vector<double> rho = filter.inverseDepth(), rho0 = NodeDepthFilter(start, {}).inverseDepth();
  std::vector<double> ratio;
  int anchors = 0, obstacles = 0;
  for (int j = 0; j < start.gridRows(); ++j)
    for (int i = 0; i < start.gridCols(); ++i)
    {
      const size_t n = static_cast<size_t>(j) * start.gridCols() + i;
      const int x = std::min(c.width - 1, static_cast<int>(std::lround(start.nodeX(i))));
      const int y = std::min(c.height - 1, static_cast<int>(std::lround(start.nodeY(j))));
      const float z = depth.at<float>(y, x);
      if (!(z > 0.f))
        continue;
      ratio.push_back(rho[n] * z);
      if (start.translation_rel_var[n] < 0.1f)
      {
        ++anchors;
        obstacles += rho0[n] * z < 1.0 / 1.3 ? 1 : 0;  // the scene 30% nearer than the start's road
      }
    }
  std::nth_element(ratio.begin(), ratio.begin() + static_cast<std::ptrdiff_t>(ratio.size() / 2), ratio.end());
  const double scale = ratio[ratio.size() / 2];
  std::cerr << "anchor nodes " << anchors << ", of them nearer than the road " << obstacles
            << "; the map's inverse depth over the scene's, median over " << ratio.size() << " nodes: " << scale << "\n";
  EXPECT_GT(obstacles, anchors / 20);  // the case this is about: obstacles among the anchors
  EXPECT_NEAR(scale, 1.0, 0.1);
}

TEST(DepthFilter, TheGroundGivesTheSpeedOfAnEstimateShortOfIt)
{
  // The street from the car as above, each pair's true motion with its translation at 60 %, or
  // at its scale with ±5 mm per frame of vertical speed it does not have: the far scene would
  // let an estimator explain the flow so, the road below the camera does not.
  const RenderConfig c = streetConfig(30);
  const auto frames = test::render(c, false);
  const BasisFlowField ground = streetStart(c, "ground_plane"), constant = streetStart(c, "constant_depth");
  const EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  NodeDepthFilterConfig off = NodeDepthFilterConfig::from(ec);
  ASSERT_TRUE(off.depth_filter_ground_speed);  // the default
  off.depth_filter_ground_speed = false;
  ASSERT_EQ(ground.numDofs(), 6);  // vx, vy, vz, then the rotation
  ASSERT_EQ(ground.dofs()[0], Dof::Vx);
  ASSERT_EQ(ground.dofs()[2], Dof::Vz);
  struct Result
  {
    std::vector<double> ratio;     // corrected forward speed over the true one
    std::vector<double> vertical;  // the corrected vertical speed's error, m per frame
  };
  auto run = [&](double scale, double vz_bias) {
    NodeDepthFilter filter(ground, NodeDepthFilterConfig::from(ec)), without(ground, off),
        no_anchors(constant, NodeDepthFilterConfig::from(ec));
    Result out;
    FramePyramid prev, cur;
    buildSchedulePyramid(ec, frames[0].image, prev);
    for (size_t k = 1; k < frames.size(); ++k)
    {
      buildSchedulePyramid(ec, frames[k].image, cur);
      MotionEstimate e = trueMotion(frames[k]);
      for (int d = 0; d < 3; ++d)
        e.y[d] *= scale;
      e.y[2] += vz_bias;
      e.covariance = MatrixK::Identity(6, 6) * 1e-6;
      e.information = MatrixK::Identity(6, 6) * 1e6;
      const MotionEstimate given = e;
      filter.update(prev, cur, e);
      without.update(prev, cur, e);
      no_anchors.update(prev, cur, e);
      MotionEstimate same = e;
      without.applyGroundScale(same);
      no_anchors.applyGroundScale(same);
      EXPECT_EQ(same.y, given.y);
      EXPECT_EQ(same.covariance, given.covariance);
      EXPECT_EQ(without.groundScale(), 1.0);
      EXPECT_EQ(no_anchors.groundScale(), 1.0);
      filter.applyGroundScale(e);
      EXPECT_TRUE(e.y.allFinite() && e.covariance.allFinite() && e.information.allFinite());
      for (int d = 3; d < 6; ++d)
        EXPECT_EQ(e.y[d], given.y[d]);  // the rotation as it was
      EXPECT_NEAR(e.y[0] / given.y[0], filter.groundScale(), 1e-12);
      EXPECT_NEAR(e.y[2], given.y[2] * filter.groundScale() + filter.groundVerticalStep(), 1e-12);
      // The speed's variance grew by more than s² (the scale's own uncertainty); the rotation's not.
      EXPECT_GT(e.covariance(0, 0), filter.groundScale() * filter.groundScale() * 1e-6);
      EXPECT_GT(filter.groundScaleVariance(), 0.0);
      EXPECT_EQ(e.covariance(5, 5), 1e-6);
      out.ratio.push_back(e.y[0] / frames[k].motion[0]);
      out.vertical.push_back(std::abs(e.y[2] - frames[k].motion[2]));
      std::swap(prev, cur);
    }
    std::sort(out.ratio.begin(), out.ratio.end());
    std::sort(out.vertical.begin(), out.vertical.end());
    std::cerr << "translation at " << scale << ", vertical speed " << vz_bias << " m per frame off: forward speed over "
              << "the truth " << out.ratio.front() << " to " << out.ratio.back() << ", median "
              << out.ratio[out.ratio.size() / 2] << "; vertical error median " << out.vertical[out.vertical.size() / 2]
              << " m\n";
    return out;
  };
  const Result short_of_it = run(0.6, 0.0);
  EXPECT_NEAR(short_of_it.ratio[short_of_it.ratio.size() / 2], 1.0, 0.1);  // 1.06 (obstacles among the anchors)
  EXPECT_GT(short_of_it.ratio.front(), 0.85);
  EXPECT_LT(short_of_it.ratio.back(), 1.15);
  // A scale correction that large leaves the vertical speed as it was (its true value, ~0).
  EXPECT_LT(short_of_it.vertical[short_of_it.vertical.size() / 2], 0.001);
  for (double bias : { 0.005, -0.005 })
  {
    const Result r = run(1.0, bias);
    EXPECT_LT(r.vertical[r.vertical.size() / 2], 0.6 * std::abs(bias)) << bias;  // 2.3 and 1.8 mm
    EXPECT_NEAR(r.ratio[r.ratio.size() / 2], 1.0, 0.15) << bias;
  }
}

TEST(DepthFilter, TheGroundFollowsTheBodysPitchWhenTheCarBrakes)
{
  // The street from the car, the true motion: frames 100-150 of seed 1 brake from 12.9 to 8.7
  // m/s and the body dives by up to 1.3 deg, so the road below the camera is nearer than the
  // mounting puts it. Given the true translation, the ground's scale should be 1; with the
  // mounting's pitch it takes the dive for a speed too low (measured: median |scale - 1| 0.132
  // there), with the integrated pitch (the car set's 90 frames) under half that (0.060). The
  // pitch it integrates is the body's (0.87 deg on median) within 0.12 deg (0.24 with 60 frames):
  // the return to the mounting's pitch lags a dive that lasts.
  StreetCase sc = streetCase(151, false);
  const auto& frames = sc.frames;
  const EstimatorConfig& ec = sc.ec;
  ASSERT_EQ(sc.off.depth_filter_ground_pitch_frames, 0.0);  // the default
  sc.on.depth_filter_ground_pitch_frames = 90.0;
  NodeDepthFilter with(sc.ground, sc.on), without(sc.ground, sc.off);
  std::vector<double> err_with, err_without, pitch_err, pitch;
  FramePyramid prev, cur;
  buildSchedulePyramid(ec, frames[0].image, prev);
  for (size_t k = 1; k < frames.size(); ++k)
  {
    buildSchedulePyramid(ec, frames[k].image, cur);
    with.update(prev, cur, trueMotion(frames[k]));
    without.update(prev, cur, trueMotion(frames[k]));
    EXPECT_EQ(without.groundPitch(), 0.0);
    EXPECT_TRUE(std::isfinite(with.groundPitch()));
    if (k >= 100)
    {
      // The body's pitch over the flat road (nose down positive: about base_link's y).
      const Eigen::Matrix3d R = frames[k].T_odom_base.linear();
      const double truth = std::asin(-R(2, 0));
      pitch.push_back(std::abs(truth) * 180.0 / M_PI);
      pitch_err.push_back(std::abs(with.groundPitch() - truth) * 180.0 / M_PI);
      err_with.push_back(std::abs(with.groundScale() - 1.0));
      err_without.push_back(std::abs(without.groundScale() - 1.0));
    }
    std::swap(prev, cur);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::cerr << "frames 100-150: the body's pitch " << median(pitch) << " deg on median, integrated within "
            << median(pitch_err) << " deg; median |ground scale - 1| " << median(err_without)
            << " with the mounting's pitch, " << median(err_with) << " with the integrated pitch\n";
  ASSERT_GT(median(pitch), 0.5);  // the car dives there
  EXPECT_LT(median(pitch_err), 0.5 * median(pitch));
  EXPECT_GT(median(err_without), 0.05);
  EXPECT_LT(median(err_with), 0.6 * median(err_without));
}

TEST(DepthFilter, ANodeTheStartFitsBetterThanItsMapValueStartsAgain)
{
  // The street from the car, the true motion: after 15 frames, every third node that sees a
  // facade more than 15 m away is set five times too near and sure of it (10 %), as a run of bad
  // moves left facade nodes on a rendered street (doc/outdoors.md). The restart test, which also
  // scores each node's pixels at the start's depth (10 m there), starts many of them again over
  // the next six updates, and the measurements take those to their depth; without it the nodes
  // stay near (measured: 78 more restarts than six updates before took on median, and 1.42
  // against 4.15 times the true inverse depth). A node started again is at the start's 10 m, 2.8
  // times too near on median, so the update that starts it does not show it: the six do.
  StreetCase sc = streetCase(22, true);
  const auto& frames = sc.frames;
  const BasisFlowField& ground = sc.ground;
  const EstimatorConfig& ec = sc.ec;
  sc.on.depth_filter_restart_ratio = 0.7;  // the car set's (config/car_30hz.yaml)
  sc.off.depth_filter_restart_ratio = 0.0;
  NodeDepthFilter with(ground, sc.on), without(ground, sc.off);
  const int cols = ground.gridCols();
  // A node's true inverse depth at frame k (0 where it sees the sky).
  auto truth = [&](size_t k, size_t n) {
    const int i = static_cast<int>(n % cols), j = static_cast<int>(n / cols);
    const float z = frames[k].depth.at<float>(static_cast<int>(std::lround(ground.nodeY(j))),
                                              static_cast<int>(std::lround(ground.nodeX(i))));
    return z > 0.0f ? 1.0 / z : 0.0;
  };
  std::vector<size_t> far;
  std::vector<int> before;  // restarts per update before the nodes are set wrong
  FramePyramid prev, cur;
  buildSchedulePyramid(ec, frames[0].image, prev);
  const size_t last = frames.size() - 1, set_at = 16;
  int restarts_after = 0;  // restarts over the updates from the one after the nodes are set
  for (size_t k = 1; k <= last; ++k)
  {
    if (k == set_at)
    {
      const std::vector<double> map = with.inverseDepth();
      for (size_t n = 0; n < map.size(); ++n)
      {
        // Not an anchor (those start from the road): a facade beyond 15 m.
        const double rho = truth(k - 1, n), rho0 = map[n] / with.factor()[n];
        if (ground.translation_rel_var[n] > 1.0f && rho > 0.0 && rho < 1.0 / 15.0 && n % 3 == 0)
        {
          far.push_back(n);
          for (NodeDepthFilter* f : { &with, &without })
            f->setNode(n, 5.0 * rho / rho0, std::pow(0.5 * rho / rho0, 2));
        }
      }
    }
    buildSchedulePyramid(ec, frames[k].image, cur);
    with.update(prev, cur, trueMotion(frames[k]));
    without.update(prev, cur, trueMotion(frames[k]));
    EXPECT_EQ(without.restartedNodes(), 0);
    if (k > 1 && k < set_at)
      before.push_back(with.restartedNodes());
    if (k >= set_at)
      restarts_after += with.restartedNodes();
    std::swap(prev, cur);
  }
  ASSERT_GT(far.size(), 50u);
  std::sort(before.begin(), before.end());
  const int usual = before[before.size() / 2], updates = static_cast<int>(last - set_at + 1);
  // After those updates: the set nodes' median map over true inverse depth.
  auto ratio = [&](const NodeDepthFilter& f) {
    const std::vector<double> map = f.inverseDepth();
    std::vector<double> r;
    for (size_t n : far)
    {
      const double t = truth(last, n);
      if (t > 0.0 && t < 1.0 / 10.0)
        r.push_back(map[n] / t);
    }
    std::sort(r.begin(), r.end());
    return r.empty() ? 0.0 : r[r.size() / 2];
  };
  const double kept = ratio(without), restarted = ratio(with);
  std::cerr << far.size() << " far nodes set 5x too near; the next " << updates << " updates started " << restarts_after
            << " nodes again (" << usual << " per update on median before); their median map over true inverse depth "
            << kept << " without the restart test, " << restarted << " with it\n";
  EXPECT_GT(restarts_after - updates * usual, static_cast<int>(far.size() / 3));
  EXPECT_GT(kept, 3.0);
  EXPECT_LT(restarted, 0.6 * kept);
}

TEST(DepthFilter, FeedbackMakesTheEstimateMoreAccurateThanTheFixedBasis)
{
  const RenderConfig c = roomConfig(60);
  const auto frames = test::render(c, false);
  const BasisFlowField basis = farStart(c);
  EstimatorConfig on = EstimatorConfig::forFrameRate(30.0, true);
  ASSERT_TRUE(on.depth_filter);
  EstimatorConfig off = on;
  off.depth_filter = false;
  // RMS errors per frame of the rotation and of the translation's direction (its scale is the
  // starting basis's, 3 m, with or without the filter, and the room's mean depth is another),
  // over the first 20 pairs (the map starting) and over the rest.
  struct Errors
  {
    double rot[2] = { 0, 0 }, dir[2] = { 0, 0 };
  };
  auto errors = [&](const EstimatorConfig& config) {
    EgomotionEstimator est(basis, config);
    FramePyramid prev, cur;
    buildSchedulePyramid(config, frames[0].image, prev);
    Errors out;
    int n[2] = { 0, 0 };
    for (size_t k = 1; k < frames.size(); ++k)
    {
      buildSchedulePyramid(config, frames[k].image, cur);
      const MotionEstimate e = est.estimate(prev, cur);
      std::swap(prev, cur);
      const int phase = k < 20 ? 0 : 1;
      const Vector6d y(e.y), truth = frames[k].motion;
      out.rot[phase] += (y.tail<3>() - truth.tail<3>()).squaredNorm();
      const double cosine = y.head<3>().normalized().dot(truth.head<3>().normalized());
      out.dir[phase] += std::pow(std::acos(std::min(1.0, std::max(-1.0, cosine))), 2);
      ++n[phase];
    }
    for (int p = 0; p < 2; ++p)
    {
      out.rot[p] = std::sqrt(out.rot[p] / n[p]) * 180.0 / M_PI;
      out.dir[p] = std::sqrt(out.dir[p] / n[p]) * 180.0 / M_PI;
    }
    return out;
  };
  const Errors a = errors(on), b = errors(off);
  for (int p = 0; p < 2; ++p)
    std::cerr << (p ? "pairs 20-59" : "pairs 1-19") << ", RMS error of rotation / translation direction: fixed basis "
              << b.rot[p] << " / " << b.dir[p] << " deg, depth feedback " << a.rot[p] << " / " << a.dir[p] << " deg\n";
  // Once the map has formed: measured 0.055 / 13.2 against 0.150 / 23.3 deg.
  EXPECT_LT(a.rot[1], 0.6 * b.rot[1]);
  EXPECT_LT(a.dir[1], 0.8 * b.dir[1]);
  // While it forms, rotation is a little worse (pairs 2-6 reach 0.28-0.37 deg as the first
  // measurements settle; measured 0.196 against 0.174 deg) and the direction already better.
  EXPECT_LT(a.rot[0], 1.3 * b.rot[0]);
  EXPECT_LT(a.dir[0], b.dir[0]);
}

TEST(DepthFilter, ANodeComingIntoViewTakesItsRowsDepthWhereTheStartOnlyBoundsIt)
{
  // The street's camera turning left by 3 deg, one node column's worth: the left column comes
  // into view. Off the ground the map holds four times the start's depth (40 m against the
  // ground-plane start's far bound of 10 m; 8 m against the constant-depth start's 2 m); the
  // images are blank, so nothing is measured and the update only moves the map. With a
  // ground-plane start the column's nodes above the ground take their row's 40 m, its ground
  // nodes the plane's depth; with a constant-depth start every node it brings in takes the
  // start's depth, the scene's typical one.
  const RenderConfig c = streetConfig(1);
  const EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  FramePyramid prev, cur;
  blankPair(c, ec, prev, cur);
  for (const std::string model : { "ground_plane", "constant_depth" })
  {
    const BasisFlowField start = streetStart(c, model);
    NodeDepthFilter filter(start, NodeDepthFilterConfig::from(ec));
    const int cols = start.gridCols(), rows = start.gridRows();
    // The start's own uncertainty tells the ground (0.1) from the rest (2).
    std::vector<bool> ground(static_cast<size_t>(cols) * rows, false);
    for (size_t n = 0; n < ground.size(); ++n)
    {
      ground[n] = start.translation_rel_var[n] < 0.1f;
      if (!ground[n])
        filter.setNode(n, 0.25, 0.01 * 0.25 * 0.25);
    }
    MotionEstimate e;
    e.y = VectorK::Zero(start.numDofs());
    for (int d = 0; d < start.numDofs(); ++d)
      if (start.dofs()[static_cast<size_t>(d)] == Dof::Wz)
        e.y[d] = 3.0 * M_PI / 180.0;
    e.valid = true;
    filter.update(prev, cur, e);
    // The map's scale is held after the move (a constant-depth start holds its mean factor at
    // 1, so there every factor is scaled alike): the column's node against the map's value at
    // the row's middle tells which depth it took.
    int above = 0, on_ground = 0;
    for (int j = 0; j < rows; ++j)
    {
      const size_t n = static_cast<size_t>(j) * cols;  // the column coming into view
      const double ratio = filter.factor()[n] / filter.factor()[n + static_cast<size_t>(cols / 2)];
      const double g = model == "constant_depth" ? filter.factor()[n] : 1.0;  // the held scale
      EXPECT_NEAR(filter.variance()[n], 4.0 * g * g, 0.02 * g * g) << model << ", row " << j << ": the prior's";
      if (start.nodeY(j) < c.camera().cy - 10.0)  // above the horizon: none of it is ground
      {
        ASSERT_FALSE(ground[n]);
        const double expected = model == "ground_plane" ? 1.0 : 4.0;
        EXPECT_NEAR(ratio, expected, 0.05 * expected) << model << ", row " << j;
        ++above;
      }
      else if (ground[n])
      {
        EXPECT_NEAR(filter.factor()[n], 1.0, 0.01) << model << ", row " << j << ": the plane's";
        ++on_ground;
      }
    }
    EXPECT_GT(above, 5);
    if (model == "ground_plane")
    {
      EXPECT_GT(on_ground, 3);
    }
  }
}

TEST(DepthFilter, AFarNodeGoesAsFarAsTheMinFactorLetsIt)
{
  // The far scene's nodes at 0.005 of the start's inverse depth (200 times its depth: 2 km from
  // the street start's 10 m), over blank images and a pair without motion, so that the update
  // only moves the map onto itself: the factors' floor of 0.02 (the default) takes them to 0.02,
  // one of 0.001 (the car set's) leaves them where they are.
  const RenderConfig c = streetConfig(1);
  const EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  FramePyramid prev, cur;
  blankPair(c, ec, prev, cur);
  const BasisFlowField start = streetStart(c, "ground_plane");
  for (double floor : { 0.02, 0.001 })
  {
    NodeDepthFilterConfig fc = NodeDepthFilterConfig::from(ec);
    fc.depth_filter_min_factor = floor;
    NodeDepthFilter filter(start, fc);
    std::vector<size_t> far;
    for (size_t n = 0; n < start.translation_rel_var.size(); ++n)
      if (start.translation_rel_var[n] > 1.0f)  // not the ground the mounting knows
      {
        filter.setNode(n, 0.005, 0.01 * 0.005 * 0.005);
        far.push_back(n);
      }
    ASSERT_GT(far.size(), 100u);
    MotionEstimate e;
    e.y = VectorK::Zero(start.numDofs());
    e.valid = true;
    filter.update(prev, cur, e);
    const double expected = std::max(floor, 0.005);
    for (size_t n : far)
      ASSERT_NEAR(filter.factor()[n], expected, 1e-3 * expected) << "floor " << floor << ", node " << n;
  }
}

TEST(DepthFilter, BadInputOnlyInflatesTheMapAndBadParametersAreRefused)
{
  const RenderConfig c = roomConfig(3);
  const auto frames = test::render(c, false);
  const BasisFlowField start =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 9, 9, constantInverseDepth(2.0), "test");
  NodeDepthFilterConfig fc;
  NodeDepthFilter filter(start, fc);
  EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  FramePyramid a, b;
  buildSchedulePyramid(ec, frames[0].image, a);
  buildSchedulePyramid(ec, frames[1].image, b);
  filter.update(a, b, trueMotion(frames[1]));
  const std::vector<double> f = filter.factor(), v = filter.variance();

  MotionEstimate flagged = trueMotion(frames[2]);
  flagged.valid = false;
  filter.update(b, a, flagged);
  MotionEstimate nan = trueMotion(frames[2]);
  nan.y[0] = std::nan("");
  filter.update(b, a, nan);
  FramePyramid small;  // frames of another size than the basis's
  cv::Mat half;
  cv::resize(frames[2].image, half, cv::Size(128, 128));
  buildSchedulePyramid(ec, half, small);
  filter.update(small, small, trueMotion(frames[2]));
  FramePyramid shallow;  // without the measured level
  shallow.build(frames[2].image, 1);
  filter.update(shallow, shallow, trueMotion(frames[2]));
  for (size_t n = 0; n < f.size(); ++n)
  {
    EXPECT_DOUBLE_EQ(filter.factor()[n], f[n]);
    EXPECT_GT(filter.variance()[n], v[n]);
    EXPECT_TRUE(std::isfinite(filter.variance()[n]));
  }
  filter.reset();
  for (double x : filter.factor())
    EXPECT_EQ(x, 1.0);
  EXPECT_TRUE(filter.basis().data() == start.data());  // the starting basis again

  for (auto bad : { &NodeDepthFilterConfig::sigma_intensity, &NodeDepthFilterConfig::depth_filter_inflation,
                    &NodeDepthFilterConfig::depth_filter_prior, &NodeDepthFilterConfig::loss_scale })
  {
    NodeDepthFilterConfig w = fc;
    w.*bad = 0.0;
    EXPECT_THROW(NodeDepthFilter(start, w), std::invalid_argument);
    w.*bad = std::nan("");
    EXPECT_THROW(NodeDepthFilter(start, w), std::invalid_argument);
  }
  NodeDepthFilterConfig w = fc;
  w.depth_filter_process_noise = -1.0;
  EXPECT_THROW(NodeDepthFilter(start, w), std::invalid_argument);
  for (double m : { 0.0, -0.01, 1.5, std::nan("") })
  {
    w = fc;
    w.depth_filter_min_factor = m;
    EXPECT_THROW(NodeDepthFilter(start, w), std::invalid_argument) << m;
  }
  const BasisFlowField rotation = BasisFlowField::analytic(c.camera(), c.baseToCamera(), parseDofs("wx,wy,wz"), 9, 9,
                                                           constantInverseDepth(2.0), "t");
  EXPECT_THROW(NodeDepthFilter(rotation, fc), std::invalid_argument);

  // The estimator: without translational DOF there is nothing to follow, and it runs without.
  EgomotionEstimator est(rotation, ec);
  EXPECT_EQ(est.depthFilter(), nullptr);
  EXPECT_TRUE(est.estimate(a, b).valid);
  EstimatorConfig bad = ec;
  bad.depth_filter_inflation = 0.0;
  EXPECT_FALSE(bad.validate().empty());
  bad = ec;
  bad.depth_filter_process_noise = std::nan("");
  EXPECT_FALSE(bad.validate().empty());
  bad = ec;
  bad.depth_filter_min_factor = 0.0;
  EXPECT_NE(bad.validate().find("depth_filter_min_factor"), std::string::npos) << bad.validate();
}

TEST(DepthFilter, SetBasisGivesWhatANewEstimatorWithThatBasisGives)
{
  const RenderConfig c = roomConfig(3);
  const auto frames = test::render(c, false);
  const BasisFlowField near =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 33, 33, constantInverseDepth(1.0), "near");
  BasisFlowField far =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 33, 33, constantInverseDepth(3.0), "far");
  far.translation_rel_var.assign(33 * 33, 0.25f);
  EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0);
  ec.depth_filter = false;
  FramePyramid a, b;
  buildSchedulePyramid(ec, frames[0].image, a);
  buildSchedulePyramid(ec, frames[1].image, b);
  EgomotionEstimator changed(near, ec);
  changed.estimate(a, b);
  changed.setBasis(far);
  EgomotionEstimator fresh(far, ec);
  const MotionEstimate x = changed.estimate(a, b), y = fresh.estimate(a, b);
  EXPECT_TRUE(x.y == y.y);
  EXPECT_TRUE(x.information == y.information);
  const BasisFlowField other =
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 17, 17, constantInverseDepth(3.0), "grid");
  EXPECT_THROW(changed.setBasis(other), std::invalid_argument);
}

TEST(DepthFilter, ResetDepthReturnsToTheStartingBasis)
{
  // What the nodelet does on a time jump or ~reset: after frames that moved the map, the next
  // pair is estimated exactly as by a new estimator with the starting basis.
  const RenderConfig c = roomConfig(12);
  const auto frames = test::render(c, false);
  const BasisFlowField basis = farStart(c);
  const EstimatorConfig ec = EstimatorConfig::forFrameRate(30.0, true);
  ASSERT_TRUE(ec.depth_filter);
  std::vector<FramePyramid> p(frames.size());
  for (size_t k = 0; k < frames.size(); ++k)
    buildSchedulePyramid(ec, frames[k].image, p[k]);
  EgomotionEstimator used(basis, ec);
  for (size_t k = 1; k + 1 < frames.size(); ++k)
    used.estimate(p[k - 1], p[k]);
  const size_t last = frames.size() - 1;
  EgomotionEstimator fresh(basis, ec);
  const MotionEstimate before = used.estimate(p[last - 1], p[last]);
  const MotionEstimate first = fresh.estimate(p[last - 1], p[last]);
  ASSERT_FALSE(before.y == first.y) << "the map did not change the basis: nothing to reset";
  EgomotionEstimator again(basis, ec);
  for (size_t k = 1; k + 1 < frames.size(); ++k)
    again.estimate(p[k - 1], p[k]);
  again.resetDepth();
  const MotionEstimate after = again.estimate(p[last - 1], p[last]);
  EXPECT_TRUE(after.y == first.y);
  EXPECT_TRUE(after.information == first.information);
}
