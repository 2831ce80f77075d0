// libFuzzer harness: the DDS front end's decoding (egomotion_dds). The input is a CDR payload of
// sensor_msgs::msg::Image and one of CameraInfo (a 4-byte little-endian length of the image's
// first), each with its encapsulation, as Fast DDS hands them to the type support. Each is
// decoded by the type support the package's readers register (CheckedPubSubType of fastddsgen's:
// a payload it refuses is dropped), validated by checkCameraInput as the front end does, and,
// when accepted, taken down the core path (fuzz_core_path.h). The image is at most what
// libFuzzer's -max_len allows (scripts/fuzz: 65536 bytes, a 256x256 mono8 frame); a declared
// size beyond the payload must be refused, not allocated.
#include <cstdint>
#include <cstring>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "fuzz_core_path.h"
#include "hfr_egomotion/dds/camera_description.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "ros2_sensor_msgsPubSubTypes.h"

using namespace hfr_egomotion;

namespace
{
template <typename PubSub, typename T>
bool decode(const uint8_t* data, size_t size, T& out)
{
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size)
    std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  CheckedPubSubType<PubSub> type;
  return type.deserialize(&payload, &out);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  uint32_t n = 0;
  if (!splitCameraInput(data, size, n))
    return 0;
  sensor_msgs::msg::Image img;
  sensor_msgs::msg::CameraInfo info;
  if (!decode<sensor_msgs::msg::ImagePubSubType>(data + 4, n, img) ||
      !decode<sensor_msgs::msg::CameraInfoPubSubType>(data + 4 + n, size - 4 - n, info))
    return 0;
  const ImageDescription d = describeImage(img);
  const IntrinsicsDescription k = describeIntrinsics(info);
  PixelEncoding enc;
  if (!checkCameraInput(d, k, enc).empty())
    return 0;
  runCorePath(enc, img.width(), img.height(), img.step(), d.big_endian, img.data().data(), k.fx, k.fy, k.cx, k.cy);
  return 0;
}
