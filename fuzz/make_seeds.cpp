// Writes the binary seeds of the camera harnesses into fuzz/corpus (run by hand after a change
// to the message layouts; scripts/fuzz builds it): for each of a few small valid frames (mono8,
// big-endian mono16, rgb8, bgra8, padded rows), an image and its camera_info serialized as
// roscpp serializes them (camera_message) and as CDR payloads from the fastddsgen type support
// (dds_camera), each input a 4-byte little-endian length of the image's bytes, then both.
// Usage: make_seeds CORPUS_DIR
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <ros/serialization.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "ros2_sensor_msgsPubSubTypes.h"

namespace
{
struct Frame
{
  std::string encoding;
  uint32_t width, height, channels, bytes_per_channel, padding;
  bool big_endian;
};

std::vector<uint8_t> pixels(const Frame& f)
{
  const uint32_t step = f.width * f.channels * f.bytes_per_channel + f.padding;
  std::vector<uint8_t> d(static_cast<size_t>(step) * f.height, 0);
  for (uint32_t y = 0; y < f.height; ++y)
    for (uint32_t x = 0; x < f.width * f.channels; ++x)
    {
      const double v = 0.5 + 0.4 * std::sin(0.7 * x / f.channels) * std::cos(0.45 * y);
      for (uint32_t b = 0; b < f.bytes_per_channel; ++b)
        d[y * step + x * f.bytes_per_channel + b] = static_cast<uint8_t>(255.0 * v) ^ static_cast<uint8_t>(b * 17);
    }
  return d;
}

void write(const std::string& path, const std::vector<uint8_t>& a, const std::vector<uint8_t>& b)
{
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f)
  {
    std::perror(path.c_str());
    std::exit(1);
  }
  const uint32_t n = static_cast<uint32_t>(a.size());
  std::fwrite(&n, 4, 1, f);
  std::fwrite(a.data(), 1, a.size(), f);
  std::fwrite(b.data(), 1, b.size(), f);
  std::fclose(f);
}

template <typename M>
std::vector<uint8_t> rosBytes(const M& m)
{
  std::vector<uint8_t> out(ros::serialization::serializationLength(m));
  ros::serialization::OStream s(out.data(), static_cast<uint32_t>(out.size()));
  ros::serialization::serialize(s, m);
  return out;
}

template <typename PubSub, typename T>
std::vector<uint8_t> cdrBytes(T& m)
{
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  if (!type.serialize(&m, &payload))
    std::exit(1);
  return std::vector<uint8_t>(payload.data, payload.data + payload.length);
}
}  // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf(stderr, "usage: make_seeds CORPUS_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const std::vector<Frame> frames = { { "mono8", 32, 24, 1, 1, 0, false },   { "mono16", 32, 24, 1, 2, 0, true },
                                      { "rgb8", 24, 20, 3, 1, 0, false },    { "bgra8", 20, 20, 4, 1, 0, false },
                                      { "mono8", 40, 20, 1, 1, 8, false } };
  int k = 0;
  for (const Frame& f : frames)
  {
    const std::vector<uint8_t> data = pixels(f);
    const uint32_t step = f.width * f.channels * f.bytes_per_channel + f.padding;
    const double fx = 0.8 * f.width, cx = 0.5 * (f.width - 1.0), cy = 0.5 * (f.height - 1.0);
    sensor_msgs::Image img;
    img.header.stamp.fromSec(10.0);
    img.header.frame_id = "camera_optical_frame";
    img.width = f.width;
    img.height = f.height;
    img.encoding = f.encoding;
    img.is_bigendian = f.big_endian;
    img.step = step;
    img.data = data;
    sensor_msgs::CameraInfo info;
    info.header = img.header;
    info.width = f.width;
    info.height = f.height;
    info.distortion_model = "plumb_bob";
    info.D = { 0, 0, 0, 0, 0 };
    info.K = { fx, 0, cx, 0, fx, cy, 0, 0, 1 };
    info.R = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    info.P = { fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0 };
    write(dir + "/camera_message/seed_" + std::to_string(k) + "_" + f.encoding, rosBytes(img), rosBytes(info));

    sensor_msgs::msg::Image di;
    di.header().stamp().sec(10);
    di.header().frame_id("camera_optical_frame");
    di.width(f.width);
    di.height(f.height);
    di.encoding(f.encoding);
    di.is_bigendian(f.big_endian);
    di.step(step);
    di.data(data);
    sensor_msgs::msg::CameraInfo dc;
    dc.header(di.header());
    dc.width(f.width);
    dc.height(f.height);
    dc.distortion_model("plumb_bob");
    dc.d({ 0, 0, 0, 0, 0 });
    dc.k({ fx, 0, cx, 0, fx, cy, 0, 0, 1 });
    dc.r({ 1, 0, 0, 0, 1, 0, 0, 0, 1 });
    dc.p({ fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0 });
    write(dir + "/dds_camera/seed_" + std::to_string(k) + "_" + f.encoding,
          cdrBytes<sensor_msgs::msg::ImagePubSubType>(di), cdrBytes<sensor_msgs::msg::CameraInfoPubSubType>(dc));
    ++k;
  }
  std::printf("make_seeds: %d frames into %s/camera_message and %s/dds_camera\n", k, dir.c_str(), dir.c_str());
  return 0;
}
