// learn_basis: learns basis flows from a recording with known motion and writes a basis file,
// a picture of each basis flow (FILE.png) and a report (FILE.report.txt) next to it. Nothing
// is left at FILE unless learning succeeded: the file is written to a temporary name first.
#include <cstdio>
#include <fstream>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "hfr_egomotion/learning/learner.h"
#include "hfr_egomotion/data/sequence_io.h"
#include "learn_source.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: learn_basis RECORDING --out FILE [options]
  RECORDING            a sequence folder (--format) or a rosbag (FILE.bag)
  --format F           render (default), 7scenes, tum, kitti or euroc (folders)
  --fps N              frame rate of formats without stamps (default 30)
  --image-topic T      bag: sensor_msgs/Image topic (default /camera/image_raw)
  --info-topic T       bag: sensor_msgs/CameraInfo topic (default /camera/camera_info)
  --odom-topic T       bag: nav_msgs/Odometry pose source (default /ground_truth/odom);
                       --odom-topic tf reads odom_frame -> base_frame from /tf instead
  --camera-mount F,L,U,PITCH_DEG   camera on base_link when the bag has no /tf_static
  --dof D              pioneer (vx, wy, wz), 6dof (default) or a list such as vx,vy,vz,wz
  --learn-rotation     learn the rotational bases too (default: analytic from the intrinsics)
  --method M           flow (default: dense optical flow), gradients (no optical flow) or
                       combined (the mean of the two learners' maps)
  --flow F             dis (default) or tvl1 (about 2.5 s per 512x512 frame)
  --grid CxR           learning grid nodes (default 32x32)
  --frames A:B         frame subset (inclusive; default all)
  --time-offset S      pose time minus image time, s (the poses are interpolated; default 0)
  --step N             learn from frame pairs N frames apart (default 1; a 120 Hz recording
                       learns better from the larger flows of every 4th frame)
  --gradient-level L   pyramid level of the gradient learner (default 1)
)";
}

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         { "format", "fps", "out", "dof", "method", "flow", "grid", "frames", "time-offset",
                           "gradient-level", "step", "image-topic", "info-topic", "odom-topic", "camera-mount" },
                         { "learn-rotation" });
    if (args.help() || args.positional().size() != 1 || !args.has("out"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const std::string rec = args.positional()[0];
    const std::unique_ptr<FrameSource> source = openLearnSource(rec, learnSourceOptions(args));
    const FrameSource& seq = *source;
    const SequenceInfo& info = seq.info();

    LearnerConfig lc;
    lc.dofs = parseDofs(args.str("dof", "6dof"));
    lc.learn_rotation = args.has("learn-rotation");
    lc.flow = args.str("flow", "dis");
    lc.gradient_level = args.integer("gradient-level", 1);
    if (args.has("grid") && std::sscanf(args.str("grid").c_str(), "%dx%d", &lc.grid_cols, &lc.grid_rows) != 2)
      throw std::invalid_argument("--grid expects COLSxROWS");
    const std::string method = args.str("method", kDefaultLearner);
    const std::unique_ptr<BasisLearnerBase> learner = makeLearner(method, info.camera, info.T_base_camera, lc);

    int a = 0, b = 0;
    cli::frameRange(args, "frames", seq.size(), a, b);
    const double offset = args.num("time-offset", 0.0);
    cli::Progress progress(method == "gradients" ? "learning from gradients" : "measuring flow and learning", b - a);
    const int step = args.integer("step", 1);
    learnFromSequence(seq, a, b, offset, *learner, [&](int done, int) { progress.update(done); }, step);

    LearnReport report;
    const std::string provenance = "learned (" + method + ") from frames " + std::to_string(a) + "-" +
                                   std::to_string(b) + " of " + rec;
    const BasisFlowField basis = learner->finish(provenance, report);
    const std::string out = args.str("out");
    const std::string tmp = out + ".partial";
    basis.save(tmp);
    if (std::rename(tmp.c_str(), out.c_str()) != 0)
      throw std::runtime_error("cannot move " + tmp + " to " + out);
    cv::imwrite(out + ".png", basisPicture(basis, 0.01, 0.01));
    std::ofstream(out + ".report.txt") << "basis: " << out << "\nrecording: " << rec << " (frames " << a << "-" << b
                                       << ", step " << step << ", time offset " << offset << " s)\n"
                                       << report.text();
    std::cout << report.text() << "wrote " << out << ", " << out << ".png, " << out << ".report.txt\n";
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "learn_basis: " << e.what() << "\n";
    return 1;
  }
}
