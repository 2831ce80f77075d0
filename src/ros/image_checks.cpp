#include "image_checks.h"

namespace hfr_egomotion
{
std::string checkCameraInput(const sensor_msgs::Image& img, const sensor_msgs::CameraInfo& info, PixelEncoding& enc,
                             std::string* kind)
{
  ImageDescription i;
  i.encoding = img.encoding;
  i.width = img.width;
  i.height = img.height;
  i.step = img.step;
  i.big_endian = img.is_bigendian != 0;
  i.bytes = img.data.size();
  IntrinsicsDescription c;
  c.width = info.width;
  c.height = info.height;
  c.fx = info.K[0];
  c.fy = info.K[4];
  c.cx = info.K[2];
  c.cy = info.K[5];
  return checkCameraInput(i, c, enc, kind);
}
}  // namespace hfr_egomotion
