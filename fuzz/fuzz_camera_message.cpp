// libFuzzer harness: the message-to-core path. The input is a serialized sensor_msgs/Image and a
// serialized sensor_msgs/CameraInfo (a 4-byte little-endian length of the image's bytes first),
// as the ROS transport delivers them. Each is deserialized as roscpp does, validated by
// checkCameraInput (the gradient nodelet's check) and, when accepted, taken down the core path
// (fuzz_core_path.h). Refusals are fine; a crash, a sanitizer report or a non-finite estimate
// is a finding.
#include <cstdint>
#include <cstring>

#include <ros/serialization.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "fuzz_core_path.h"
#include "image_checks.h"

using namespace hfr_egomotion;

namespace
{
/// Whether every string and sequence that a serialized sensor_msgs/Image (or CameraInfo, with
/// `info`) declares fits in the `size` bytes of its frame. roscpp's deserializer resizes a
/// sequence to its declared length before it finds the frame too short (StreamOverrunException),
/// so a corrupt frame declaring gigabytes costs that much memory, or std::bad_alloc, which
/// roscpp's subscription catches and reports: a property of ROS's transport, not of the
/// package (the first finding of this harness). The harness refuses such frames first, so that
/// it fuzzes the package's code.
bool declaredSizesFit(const uint8_t* data, size_t size, bool info)
{
  size_t at = 0;
  auto u32 = [&](uint32_t& v) {
    if (size - at < 4)
      return false;
    std::memcpy(&v, data + at, 4);
    at += 4;
    return true;
  };
  auto skip = [&](size_t n) {
    if (size - at < n)
      return false;
    at += n;
    return true;
  };
  auto sequence = [&](size_t element) {
    uint32_t n = 0;
    return u32(n) && static_cast<uint64_t>(n) * element <= size - at && skip(static_cast<size_t>(n) * element);
  };
  // header: seq, stamp (2), frame_id; then height, width
  if (!skip(12) || !sequence(1) || !skip(8))
    return false;
  if (!info)  // encoding, is_bigendian, step, data
    return sequence(1) && skip(5) && sequence(1);
  return sequence(1) && sequence(8);  // distortion_model, D (the fixed arrays follow)
}

template <typename M>
bool deserialize(const uint8_t* data, size_t size, M& out)
{
  try
  {
    ros::serialization::IStream s(const_cast<uint8_t*>(data), static_cast<uint32_t>(size));
    ros::serialization::deserialize(s, out);
    return true;
  }
  catch (const ros::Exception&)
  {
    return false;  // roscpp's transport drops such a message (StreamOverrunException)
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  uint32_t n = 0;
  if (!splitCameraInput(data, size, n))
    return 0;
  sensor_msgs::Image img;
  sensor_msgs::CameraInfo info;
  if (!declaredSizesFit(data + 4, n, false) || !declaredSizesFit(data + 4 + n, size - 4 - n, true) ||
      !deserialize(data + 4, n, img) || !deserialize(data + 4 + n, size - 4 - n, info))
    return 0;
  PixelEncoding enc;
  if (!checkCameraInput(img, info, enc).empty())
    return 0;
  runCorePath(enc, img.width, img.height, img.step, img.is_bigendian != 0, img.data.data(), info.K[0], info.K[4],
              info.K[2], info.K[5]);
  return 0;
}
