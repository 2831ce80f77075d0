// run_sequence: runs the estimator frame by frame over a sequence folder or a rosbag, writes
// the estimates and, where the recording has ground truth, a summary (documented JSON keys).
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>

#include "cli.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/pipeline.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/data/sequence_io.h"
#include "learn_source.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: run_sequence RECORDING --basis FILE [options]
  RECORDING            a sequence folder (--format) or a rosbag (FILE.bag) with images,
                       camera_info and a pose source, as learn_basis reads it
  --format F           render (default), 7scenes, tum, kitti or euroc (folders)
  --fps N              frame rate of formats without stamps (default 30)
  --image-topic T      bag: sensor_msgs/Image topic (default /camera/image_raw)
  --info-topic T       bag: sensor_msgs/CameraInfo topic (default /camera/camera_info)
  --odom-topic T       bag: nav_msgs/Odometry ground truth (default /ground_truth/odom), or tf
  --camera-mount F,L,U,PITCH_DEG   camera on base_link when the bag has no /tf_static
  --config FILE        estimator parameters (YAML, see config/); default: built-in 120 Hz set
  --schedule S         override the level schedule, e.g. 1:3,0:1
  --frames A:B         frame range (inclusive; default all)
  --csv FILE           per-frame estimates: velocity, standard deviation, flags
  --tum FILE           integrated trajectory of base_link (TUM: stamp tx ty tz qx qy qz qw)
  --json FILE          summary against ground truth
  --calibrate-into F   fit the covariance model on this sequence and save the basis as F
)";
}

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, { "format", "fps", "basis", "config", "schedule", "frames", "csv", "tum", "json", "calibrate-into",
                                           "image-topic", "info-topic", "odom-topic", "camera-mount" },
                         {});
    if (args.help() || args.positional().size() != 1 || !args.has("basis"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const std::string dir = args.positional()[0];
    const std::unique_ptr<FrameSource> source = openLearnSource(dir, learnSourceOptions(args));
    const FrameSource& seq = *source;
    BasisFlowField basis = BasisFlowField::load(args.str("basis"));
    const PinholeCamera& sc = seq.info().camera;
    if (basis.imageWidth() != sc.width || basis.imageHeight() != sc.height)
      throw std::invalid_argument("basis is for " + std::to_string(basis.imageWidth()) + "x" +
                                  std::to_string(basis.imageHeight()) + " images, the sequence has " +
                                  std::to_string(sc.width) + "x" + std::to_string(sc.height));
    EstimatorConfig config = args.has("config") ? loadEstimatorConfig(args.str("config")) : EstimatorConfig();
    if (args.has("schedule"))
      config.schedule = parseSchedule(args.str("schedule"));
    const std::vector<Dof> dofs = basis.dofs();
    // The per-frame policy of the nodelet: motion prior, duplicate frames, the time rules.
    EgomotionPipeline pipeline(config, PipelineConfig());
    pipeline.setBasis(basis);
    int a = 0, b = 0;
    cli::frameRange(args, "frames", seq.size(), a, b);

    std::ofstream csv, tum;
    if (args.has("csv"))
    {
      csv.open(args.str("csv"));
      csv << "index,stamp,valid";
      for (Dof d : dofs)
        csv << "," << dofName(d);
      for (Dof d : dofs)
        csv << ",std_" << dofName(d);
      csv << ",pixels_used,residual_rms,condition_number,ms\n" << std::setprecision(10);
    }
    if (args.has("tum"))
      tum.open(args.str("tum"));
    tum << std::setprecision(12);

    std::vector<FrameResult> results;
    FramePyramid frame;
    int prev = a;  // the last frame the pipeline kept
    cli::Progress progress("estimating " + dir, b - a);
    for (int k = a; k <= b; ++k)
    {
      const cv::Mat img = seq.image(k);
      const SequenceFrame& f = seq.info().frames[static_cast<size_t>(k)];
      const auto t0 = std::chrono::steady_clock::now();
      buildSchedulePyramid(config, img, frame);
      const PipelineResult out = pipeline.process(f.stamp, frame);
      const auto t1 = std::chrono::steady_clock::now();
      if (k == a)
      {
        pipeline.setPose(f.T_odom_base);  // the trajectory starts at the recording's pose
        if (tum)
          tum << f.stamp << " " << f.T_odom_base.translation().transpose() << " "
              << Eigen::Quaterniond(f.T_odom_base.linear()).coeffs().transpose() << "\n";
      }
      if (out.outcome != FrameOutcome::Estimated)
      {
        if (out.outcome != FrameOutcome::Duplicate && out.outcome != FrameOutcome::Merged)
          prev = k;  // a (re)start: the next pair begins here
        progress.update(k - a);
        continue;
      }
      const MotionEstimate& est = out.estimate;
      FrameResult r;
      r.dt = out.dt;
      r.y = est.y;
      r.information = est.information;
      r.covariance = est.covariance;
      // The true motion over the pair (a skipped frame widens it).
      r.truth = prev == k - 1 ? f.motion
                              : relativeMotion(seq.info().frames[static_cast<size_t>(prev)].T_odom_base, f.T_odom_base);
      r.valid = est.valid;
      r.ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
      results.push_back(r);
      prev = k;
      if (csv)
      {
        csv << k << "," << f.stamp << "," << (est.valid ? 1 : 0);
        for (int d = 0; d < est.y.size(); ++d)
          csv << "," << est.y[d] / r.dt;
        for (int d = 0; d < est.y.size(); ++d)
          csv << "," << std::sqrt(est.covariance(d, d)) / r.dt;
        csv << "," << est.quality.pixels_used << "," << est.quality.residual_rms << "," << est.quality.condition_number
            << "," << r.ms << "\n";
      }
      if (tum)
      {
        const Eigen::Isometry3d& pose = pipeline.pose();
        tum << f.stamp << " " << pose.translation().transpose() << " "
            << Eigen::Quaterniond(pose.linear()).coeffs().transpose() << "\n";
      }
      progress.update(k - a);
    }
    const PipelineCounts& n = pipeline.counts();
    if (n.duplicates + n.merged + n.restarts_gap + n.restarts_backwards > 0)
      std::cerr << "run_sequence: " << n.duplicates << " duplicate frames and " << n.merged
                << " merged intervals skipped; " << n.restarts_gap << " restarts on a gap, " << n.restarts_backwards
                << " on time going back\n";

    if (args.has("calibrate-into"))
    {
      basis.covariance_model = calibrateCovariance(results, dofs, "calibrated on frames " + std::to_string(a) + "-" +
                                                                      std::to_string(b) + " of " + dir);
      for (auto& r : results)
        r.covariance = basis.covariance_model.covariance(r.information, r.y);
      basis.save(args.str("calibrate-into"));
      std::cout << "calibrated covariance model saved in " << args.str("calibrate-into") << "\n";
    }

    const Summary s = summarize(results, dofs);
    std::cout << std::setprecision(4) << "frames " << s.frames << " (valid " << s.valid_frames << ")"
              << "  rotation_rate_rmse_rel " << s.rotation_rate_rmse_rel << "  forward_velocity_rmse_rel "
              << s.forward_velocity_rmse_rel << "  nees_per_dof_mean " << s.nees_per_dof_mean
              << "  ms_per_frame_median " << s.ms_per_frame_median << "\n";
    for (size_t d = 0; d < dofs.size(); ++d)
      std::cout << "  " << dofName(dofs[d]) << ": rmse " << s.rmse_by_dof[d] << " (truth rms "
                << s.rms_truth_by_dof[d] << ")  nees " << s.nees_by_dof[d] << "\n";
    if (args.has("json"))
    {
      JsonObject j = toJson(s, dofs);
      j.set("sequence", dir)
          .set("basis", args.str("basis"))
          .set("basis_provenance", basis.provenance)
          .set("covariance_model", basis.covariance_model.source)
          .set("schedule", formatSchedule(config.schedule))
          .set("sigma_intensity", config.sigma_intensity)
          .set("sigma_flow_px", config.sigma_flow_px);
      std::ofstream js(args.str("json"));
      js << j.str();
      if (!js)
        throw std::runtime_error("cannot write " + args.str("json"));
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "run_sequence: " << e.what() << "\n";
    return 1;
  }
}
