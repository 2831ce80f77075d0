// sequence_to_bag: converts a sequence folder (the renderer's format or a public dataset's:
// 7-Scenes, TUM RGB-D, KITTI odometry, EuRoC MAV) into a rosbag with Image (mono8),
// CameraInfo, ground-truth Odometry, depth where present and the static base-to-camera
// transform, so that any sequence can be replayed through the chain.
#include <iostream>

#include "bag_writer.h"
#include "cli.h"
#include "hfr_egomotion/data/sequence_io.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: sequence_to_bag SEQUENCE_DIR --bag FILE [options]
  --format F                render (default), 7scenes, tum, kitti or euroc
  --fps N                   frame rate of formats without stamps (default 30)
  --frames A:B              frame range, inclusive (default all)
  --no-depth                leave depth out of the bag
)";
}

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, { "bag", "format", "fps", "frames" }, { "no-depth" });
    if (args.help() || args.positional().size() != 1 || !args.has("bag"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const std::unique_ptr<FrameSource> seq =
        openSequence(args.positional()[0], args.str("format", "render"), args.num("fps", 30.0));
    int a = 0, b = seq->size() - 1;
    if (args.has("frames"))
      cli::parseRange(args.str("frames"), a, b);
    b = std::min(b, seq->size() - 1);
    const bool depth = seq->info().has_depth && !args.has("no-depth");
    BagWriter bag(args.str("bag"), seq->info().camera, seq->info().T_base_camera);
    cli::Progress progress("writing " + args.str("bag"), b - a + 1);
    for (int k = a; k <= b; ++k)
    {
      const SequenceFrame& f = seq->info().frames[static_cast<size_t>(k)];
      const double dt = k > a ? f.stamp - seq->info().frames[static_cast<size_t>(k - 1)].stamp : 0.0;
      bag.write(f, seq->image(k), depth ? seq->depth(k) : cv::Mat(), dt);
      progress.update(k - a + 1);
    }
    std::cout << "wrote frames " << a << "-" << b << " to " << args.str("bag") << "\n";
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "sequence_to_bag: " << e.what() << "\n";
    return 1;
  }
}
