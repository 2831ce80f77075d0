// evaluate_depth: the dense depth stages (config/depth.yaml) on a sequence with depth images,
// scored against them after a given number of frames from each segment's start: with the
// sequence's poses, or with the package's own estimates (then also after a per-segment median
// scale alignment: a monocular map's scale is the basis's).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "hfr_egomotion/data/sequence_io.h"
#include "hfr_egomotion/depth/depth_pipeline.h"
#include "hfr_egomotion/evaluation/depth_evaluation.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/pipeline.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: evaluate_depth SEQUENCE_DIR --depth-config FILE [options]
  --format F             render (default) or 7scenes (any format with depth images)
  --fps F                frame rate of formats without stamps (default 30)
  --segments A,B,...     segment start frames (default 0)
  --frames N             frames per segment; the map is scored after its last, against the ground truth
                         of the frame of its last update (default 100)
  --motion truth|estimates   the sequence's poses (default) or the package's own estimates
  --estimator-config F   estimator parameters for --motion estimates (default: forFrameRate)
  --assumed-depth M      depth of the analytic constant-depth basis of --motion estimates (2 m)
  --pose-sigma DEG,M     the sequence's poses' error per frame, rotation (degrees) and translation (m)
                         per axis: the covariance of --motion truth (default 0,0: exact poses)
  --focal F              the colour camera's focal length in px (7-Scenes: 525; default: the file's)
  --register-7scenes     register 7-Scenes depth to colour: depth pixel = c + 1.114 (p - c) + (10, 2)
  --json FILE            writes the figures
)";

/// 7-Scenes' depth images sampled at the colour pixels (nearest neighbour): the depth camera's
/// pixel of colour pixel p is c + 1.114 (p − c) + (10, 2), c = (320, 240) (measured; the
/// dataset's README).
cv::Mat registerSevenScenes(const cv::Mat& depth)
{
  cv::Mat out(depth.size(), CV_32F, cv::Scalar(0));
  const double cx = 320.0, cy = 240.0, s = 1.114;
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u)
    {
      const long du = std::lround(cx + s * (u - cx) + 10.0), dv = std::lround(cy + s * (v - cy) + 2.0);
      if (du >= 0 && dv >= 0 && du < depth.cols && dv < depth.rows)
        out.at<float>(v, u) = depth.at<float>(static_cast<int>(dv), static_cast<int>(du));
    }
  return out;
}

std::vector<int> parseList(const std::string& s)
{
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    out.push_back(std::stoi(item));
  if (out.empty())
    throw std::invalid_argument("--segments needs at least one start frame");
  return out;
}

JsonObject toJson(const DepthScore& s)
{
  JsonObject j;
  j.set("depth_rel_error_median", s.rel_error_median)
      .set("confident_fraction", s.confident_fraction)
      .set("within_10pct", s.within_10pct)
      .set("depth_rel_error_edges_median", s.rel_error_edges_median)
      .set("inverse_depth_nees_mean", s.nees_mean)
      .set("valid_pixels", s.valid)
      .set("scale", s.scale);
  return j;
}

double medianOf(const std::vector<double>& v)
{
  return hfr_egomotion::medianOf(v, std::nan(""));
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         { "depth-config", "format", "fps", "segments", "frames", "motion", "estimator-config",
                           "assumed-depth", "focal", "json", "pose-sigma" },
                         { "register-7scenes" });
    if (args.help() || args.positional().size() != 1 || !args.has("depth-config"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    auto seq = openSequence(args.positional()[0], args.str("format", "render"), args.num("fps", 30.0));
    SequenceInfo info = seq->info();
    if (!info.has_depth)
      throw std::invalid_argument("the sequence has no depth images");
    PinholeCamera cam = info.camera;
    if (args.has("focal"))
      cam.fx = cam.fy = args.num("focal", cam.fx);
    const DepthConfig dc = loadDepthConfig(args.str("depth-config"));
    const std::string motion = args.str("motion", "truth");
    if (motion != "truth" && motion != "estimates")
      throw std::invalid_argument("--motion takes truth or estimates");
    const bool estimates = motion == "estimates";
    const int frames = args.integer("frames", 100);
    const std::vector<int> segments = parseList(args.str("segments", "0"));
    const PinholeCamera lcam = cam.atLevel(dc.level);
    const EstimatorConfig ec = args.has("estimator-config") ? loadEstimatorConfig(args.str("estimator-config"))
                                                            : EstimatorConfig::forFrameRate(info.fps);
    const double assumed = args.num("assumed-depth", 2.0);
    Matrix6d pose_covariance = Matrix6d::Zero();
    if (args.has("pose-sigma"))
    {
      const std::string ps = args.str("pose-sigma");
      const size_t comma = ps.find(',');
      const double rot = std::stod(ps.substr(0, comma)) * M_PI / 180.0,
                   trans = comma == std::string::npos ? 0.0 : std::stod(ps.substr(comma + 1));
      if (!(rot >= 0.0) || !(trans >= 0.0))
        throw std::invalid_argument("--pose-sigma takes DEG,M, both >= 0");
      pose_covariance.diagonal() << trans * trans, trans * trans, trans * trans, rot * rot, rot * rot, rot * rot;
    }

    JsonObject root, per;
    std::vector<double> err, conf, aligned_err, aligned_conf;
    for (int s0 : segments)
    {
      const int last = s0 + frames - 1;
      if (s0 < 0 || last >= seq->size())
        throw std::invalid_argument("segment " + std::to_string(s0) + "+" + std::to_string(frames) +
                                    " runs past the sequence's " + std::to_string(seq->size()) + " frames");
      DepthPipeline dp(dc);
      std::unique_ptr<EgomotionPipeline> ego;
      if (estimates)
      {
        ego.reset(new EgomotionPipeline(ec, PipelineConfig()));
        ego->setBasis(BasisFlowField::analytic(cam, info.T_base_camera, allDofs(), 33, 33,
                                               [assumed](double, double) { return 1.0 / assumed; },
                                               "evaluate_depth constant depth"));
      }
      FramePyramid p, e;
      int skipped = 0, restarts = 0, map_frame = last;
      for (int k = s0; k <= last; ++k)
      {
        const cv::Mat img = seq->image(k);
        p.build(img, dc.level + 1, dc.level, dc.level);
        RelativeMotion m;
        bool have = k > s0;
        if (estimates)
        {
          buildSchedulePyramid(ec, img, e);
          const PipelineResult r = ego->process(info.frames[static_cast<size_t>(k)].stamp, e);
          // A skipped frame (a duplicate, a merged interval) has no estimate: the next one spans
          // it, as in the nodelet chain. A start or restart starts the map again.
          if (r.outcome == FrameOutcome::Duplicate || r.outcome == FrameOutcome::Merged)
          {
            ++skipped;
            continue;
          }
          have = r.outcome == FrameOutcome::Estimated;
          m.T = r.camera_motion;
          m.covariance = r.camera_covariance;
          m.dt = r.dt;
          m.valid = r.estimate.valid;
        }
        else if (have)
        {
          const auto& f0 = info.frames[static_cast<size_t>(k - 1)];
          const auto& f1 = info.frames[static_cast<size_t>(k)];
          m.T = (f0.T_odom_base * info.T_base_camera).inverse() * (f1.T_odom_base * info.T_base_camera);
          m.dt = f1.stamp - f0.stamp;
          m.covariance = pose_covariance;
        }
        m.frames = 1;
        const DepthFrameResult r =
            dp.process(info.frames[static_cast<size_t>(k)].stamp, p.level(dc.level), lcam, have ? &m : nullptr);
        restarts += r.restarted && k > s0 ? 1 : 0;
        if (r.updated)
          map_frame = k;
      }
      // The map is in the frame of its last update (its depth image is stamped with that frame).
      cv::Mat gt = seq->depth(map_frame);
      if (args.has("register-7scenes"))
        gt = registerSevenScenes(gt);
      gt = depthAtLevel(gt, 1 << dc.level);
      cv::Mat depth;
      dp.map().depthImage(depth);
      const DepthScore sc = scoreDepth(depth, gt, dp.map().inverseDepth(), dp.map().variance());
      JsonObject seg = toJson(sc);
      const double ratio = medianScale(depth, gt);
      seg.set("median_ground_truth_to_estimate_ratio", ratio).set("frames_skipped", skipped).set("restarts", restarts);
      err.push_back(sc.rel_error_median);
      conf.push_back(sc.confident_fraction);
      std::cout << "segment " << s0 << "-" << last << ": median relative error " << sc.rel_error_median
                << ", confident " << sc.confident_fraction << ", within 10% " << sc.within_10pct << ", NEES "
                << sc.nees_mean << ", median z_gt/z " << ratio << ", frames skipped " << skipped << ", restarts "
                << restarts;
      if (estimates)
      {
        const double k = ratio;
        const DepthScore al = scoreDepth(depth, gt, dp.map().inverseDepth(), dp.map().variance(), k);
        JsonObject a = toJson(al);
        a.set("scale_aligned", "true");
        seg.set("scale_aligned", a);
        aligned_err.push_back(al.rel_error_median);
        aligned_conf.push_back(al.confident_fraction);
        std::cout << "; scale-aligned (x" << k << "): " << al.rel_error_median;
      }
      std::cout << "\n";
      per.set(std::to_string(s0), seg);
    }
    root.set("motion", motion).set("frames_per_segment", frames).set("segments", per);
    root.set("depth_rel_error_median", medianOf(err))
        .set("depth_rel_error_worst_segment", *std::max_element(err.begin(), err.end()))
        .set("confident_fraction", medianOf(conf));
    std::cout << "over " << segments.size() << " segments: median " << medianOf(err) << " (worst "
              << *std::max_element(err.begin(), err.end()) << "), confident " << medianOf(conf) << "\n";
    if (estimates)
    {
      root.set("scale_aligned_depth_rel_error_median", medianOf(aligned_err))
          .set("scale_aligned_depth_rel_error_worst_segment", *std::max_element(aligned_err.begin(), aligned_err.end()))
          .set("scale_aligned_confident_fraction", medianOf(aligned_conf));
      std::cout << "scale-aligned: median " << medianOf(aligned_err) << " (worst "
                << *std::max_element(aligned_err.begin(), aligned_err.end()) << ")\n";
    }
    if (args.has("json"))
    {
      std::ofstream js(args.str("json"));
      root.write(js);
      js << "\n";
      if (!js)
        throw std::runtime_error("cannot write " + args.str("json"));
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "evaluate_depth: " << e.what() << "\n";
    return 1;
  }
}
