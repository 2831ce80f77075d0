// libFuzzer harness: the sequence and dataset readers. The input's first byte picks a format
// (render, tum, kitti, euroc, 7scenes); the rest, split at each NUL byte, becomes that format's
// text files (below) in a scratch folder, which openSequence then reads, as run_sequence,
// evaluate and learn_basis do. The images are absent, so a reader that accepts the folder
// must refuse frame 0's image with SequenceError. Refusals are std::exception with the reason;
// anything else is a finding.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz_files.h"
#include "hfr_egomotion/data/sequence_io.h"

namespace
{
struct Format
{
  const char* name;
  std::vector<const char*> files;
};

const std::vector<Format>& formats()
{
  static const std::vector<Format> f = {
    { "render", { "sequence.json", "frames.csv" } },
    { "tum", { "rgb.txt", "groundtruth.txt", "depth.txt", "camera.txt" } },
    { "kitti", { "calib.txt", "times.txt", "poses.txt" } },
    { "euroc", { "mav0/cam0/sensor.yaml", "mav0/cam0/data.csv", "mav0/state_groundtruth_estimate0/data.csv" } },
    { "7scenes", { "camera-intrinsics.txt", "frame-000000.pose.txt", "frame-000001.pose.txt" } },
  };
  return f;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  if (size < 1)
    return 0;
  const Format& f = formats()[data[0] % formats().size()];
  static const std::string root = fuzzScratchDir();
  const std::string dir = root + "/" + f.name;
  for (const char* sub : { "", "/mav0", "/mav0/cam0", "/mav0/cam0/data", "/mav0/state_groundtruth_estimate0" })
    mkdir((dir + sub).c_str(), 0700);
  size_t start = 1;
  for (const char* file : f.files)
  {
    size_t end = start;
    while (end < size && data[end] != 0)
      ++end;
    const std::string path = dir + "/" + file;
    if (start <= size)
      writeFile(path, data + start, end - start);
    start = end + 1;
  }
  try
  {
    std::unique_ptr<hfr_egomotion::FrameSource> s = hfr_egomotion::openSequence(dir, f.name, 30.0);
    if (s->size() > 0)
      s->image(0);
  }
  catch (const std::exception&)
  {
  }
  return 0;
}
