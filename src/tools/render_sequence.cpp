// render_sequence: renders a synthetic sequence with exact ground truth into the sequence
// folder format (include/hfr_egomotion/data/sequence_io.h) and optionally a rosbag.
#include <iostream>
#include <memory>

#include "bag_writer.h"
#include "cli.h"
#include "hfr_egomotion/data/renderer.h"
#include "hfr_egomotion/data/sequence_io.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: render_sequence --out DIR [options]
  --scene corridor|room|street   scene (default corridor)
  --trajectory pioneer|6dof|rotation|forward|car   (default pioneer; the street's: car)
  --frames N                     number of frames (default 480)
  --fps F                        frame rate, Hz (default 120)
  --width W --height H           image size (default 512x512; the street's 1024x320)
  --hfov DEG                     horizontal field of view (default 90; the street's 80)
  --seed S                       trajectory and texture seed (default 1)
  --noise DN                     sensor noise std, 8-bit DN (default 1.0)
  --jitter X                     per-frame brightness gain std (default 0)
  --supersample N                samples per pixel per axis (default 2)
  --mount F,L,U,PITCH_DEG        camera on base_link: forward, left, up (m), pitch down (deg)
                                 (default 0.15,0,0.4,0; the street's 1.0,0,1.6,0)
  --rig-height M                 base height for 6dof/rotation trajectories (default 0.6)
  --no-depth                     do not write ground-truth depth (folder and bag)
  --no-bag-depth                 ground-truth depth in the folder only, not in the bag
  --bag FILE                     also write a rosbag (image, camera_info, depth, ground truth)
)";
}

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         { "out", "scene", "trajectory", "frames", "fps", "width", "height", "hfov", "seed", "noise",
                           "jitter", "supersample", "mount", "rig-height", "bag" },
                         { "no-depth", "no-bag-depth" });
    if (args.help() || !args.has("out"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    SceneType scene;
    if (!parseScene(args.str("scene", "corridor"), scene))
      throw std::invalid_argument("unknown --scene '" + args.str("scene") + "'");
    RenderConfig c = RenderConfig::forScene(scene);
    if (!parseTrajectory(args.str("trajectory", trajectoryName(c.trajectory)), c.trajectory))
      throw std::invalid_argument("unknown --trajectory '" + args.str("trajectory") + "'");
    c.frames = args.integer("frames", c.frames);
    c.fps = args.num("fps", c.fps);
    c.width = args.integer("width", c.width);
    c.height = args.integer("height", c.height);
    c.hfov_deg = args.num("hfov", c.hfov_deg);
    c.seed = static_cast<uint64_t>(args.integer("seed", 1));
    c.noise_sigma_dn = args.num("noise", c.noise_sigma_dn);
    c.brightness_jitter = args.num("jitter", c.brightness_jitter);
    c.supersample = args.integer("supersample", c.supersample);
    c.rig_height_m = args.num("rig-height", c.rig_height_m);
    if (args.has("mount"))
    {
      double m[4];
      if (std::sscanf(args.str("mount").c_str(), "%lf,%lf,%lf,%lf", &m[0], &m[1], &m[2], &m[3]) != 4)
        throw std::invalid_argument("--mount expects F,L,U,PITCH_DEG");
      c.mount_forward_m = m[0];
      c.mount_left_m = m[1];
      c.mount_up_m = m[2];
      c.mount_pitch_down_rad = m[3] * M_PI / 180.0;
    }
    const bool with_depth = !args.has("no-depth");
    const SequenceRenderer renderer(c);

    SequenceInfo info;
    info.camera = renderer.camera();
    info.T_base_camera = renderer.baseToCamera();
    info.fps = c.fps;
    info.scene = sceneName(c.scene);
    info.trajectory = trajectoryName(c.trajectory);
    info.seed = c.seed;
    info.noise_sigma_dn = c.noise_sigma_dn;
    info.brightness_jitter = c.brightness_jitter;
    info.has_depth = with_depth;
    // The ground robot's and the car's base_link is on the floor or the road; the 6-DOF and
    // rotation rigs' is in the air.
    info.base_on_ground = c.trajectory == TrajectoryType::Pioneer || c.trajectory == TrajectoryType::PureForward ||
                          c.trajectory == TrajectoryType::Car;
    const std::string out = args.str("out");
    SequenceWriter writer(out, info);
    std::unique_ptr<BagWriter> bag;
    if (args.has("bag"))
      bag.reset(new BagWriter(args.str("bag"), renderer.camera(), renderer.baseToCamera()));

    cli::Progress progress("rendering " + info.scene + "/" + info.trajectory, c.frames);
    RenderedFrame f;
    for (int k = 0; k < c.frames; ++k)
    {
      renderer.render(k, f, with_depth);
      const SequenceFrame sf = groundTruth(f);
      writer.add(sf, f.image, f.depth);
      if (bag)
        bag->write(sf, f.image, args.has("no-bag-depth") ? cv::Mat() : f.depth, k > 0 ? 1.0 / c.fps : 0.0);
      progress.update(k + 1);
    }
    writer.finish();
    std::cout << "wrote " << c.frames << " frames to " << out << (bag ? " and " + args.str("bag") : "") << "\n";
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "render_sequence: " << e.what() << "\n";
    return 1;
  }
}
