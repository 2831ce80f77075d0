// Camera input validation of the ROS layer: everything is checked before a pixel is read.
#include <gtest/gtest.h>

#include "../../src/ros/image_checks.h"

using namespace hfr_egomotion;

namespace
{
void makePair(sensor_msgs::Image& img, sensor_msgs::CameraInfo& info, const std::string& enc, uint32_t bpp)
{
  img.width = 64;
  img.height = 48;
  img.encoding = enc;
  img.step = img.width * bpp;
  img.data.assign(static_cast<size_t>(img.step) * img.height, 0);
  info.width = 64;
  info.height = 48;
  info.K = { 50.0, 0.0, 31.5, 0.0, 50.0, 23.5, 0.0, 0.0, 1.0 };
}
}  // namespace

TEST(ImageChecks, GoodInputPassesForEveryAcceptedEncoding)
{
  const std::pair<const char*, uint32_t> encodings[] = { { "mono8", 1 }, { "mono16", 2 }, { "bgr8", 3 },
                                                         { "rgb8", 3 },  { "bgra8", 4 },  { "rgba8", 4 } };
  for (const auto& e : encodings)
  {
    sensor_msgs::Image img;
    sensor_msgs::CameraInfo info;
    makePair(img, info, e.first, e.second);
    PixelEncoding enc;
    EXPECT_EQ(checkCameraInput(img, info, enc), "") << e.first;
  }
}

TEST(ImageChecks, BigEndianMono16IsAccepted)
{
  sensor_msgs::Image img;
  sensor_msgs::CameraInfo info;
  makePair(img, info, "mono16", 2);
  img.is_bigendian = 1;  // the gradient nodelet reads it in its byte order
  PixelEncoding enc;
  EXPECT_EQ(checkCameraInput(img, info, enc), "");
  EXPECT_EQ(enc, PixelEncoding::Mono16);
}

TEST(ImageChecks, BadInputIsRefusedWithTheReasonAndItsClass)
{
  sensor_msgs::Image img;
  sensor_msgs::CameraInfo info;
  PixelEncoding enc;
  std::string kind;
  auto reason = [&](const std::function<void()>& spoil) {
    makePair(img, info, "mono8", 1);
    spoil();
    kind.clear();
    return checkCameraInput(img, info, enc, &kind);
  };
  EXPECT_NE(reason([&] { img.encoding = "yuv422"; }).find("unsupported encoding"), std::string::npos);
  EXPECT_EQ(kind, "unsupported encoding");
  EXPECT_NE(reason([&] { img.encoding = ""; }).find("no encoding"), std::string::npos);
  EXPECT_EQ(kind, "empty encoding");
  EXPECT_NE(reason([&] { img.data.resize(100); }).find("truncated"), std::string::npos);
  EXPECT_EQ(kind, "truncated data");
  EXPECT_NE(reason([&] { img.step = 10; }).find("step"), std::string::npos);
  EXPECT_EQ(kind, "step too small");
  // A step whose product with the height wraps in 32-bit arithmetic: refused, no huge read.
  EXPECT_NE(reason([&] { img.step = 0xFFFFFFF0u; }).find("over 4 GiB"), std::string::npos);
  EXPECT_EQ(kind, "size over 4 GiB");
  EXPECT_NE(reason([&] { info.width = 65; }).find("camera_info is for"), std::string::npos);
  EXPECT_EQ(kind, "camera_info size mismatch");
  EXPECT_NE(reason([&] { info.K[0] = std::numeric_limits<double>::quiet_NaN(); }).find("NaN"), std::string::npos);
  EXPECT_EQ(kind, "non-finite intrinsics");
  EXPECT_NE(reason([&] { info.K[4] = 0.0; }).find("focal length"), std::string::npos);
  EXPECT_EQ(kind, "non-positive focal length");
  EXPECT_NE(reason([&] { img.width = 8; info.width = 8; }).find("outside"), std::string::npos);
  EXPECT_EQ(kind, "image size");
  EXPECT_EQ(reason([] {}), "");
  EXPECT_EQ(kind, "");  // untouched when accepted
}
