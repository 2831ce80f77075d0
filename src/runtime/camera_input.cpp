#include "hfr_egomotion/runtime/camera_input.h"

#include <cmath>
#include <cstdint>

namespace hfr_egomotion
{
std::string checkCameraInput(const ImageDescription& img, const IntrinsicsDescription& info, PixelEncoding& enc,
                             std::string* kind)
{
  auto refuse = [kind](const char* k, const std::string& why) {
    if (kind)
      *kind = k;
    return why;
  };
  if (img.encoding.empty())
    return refuse("empty encoding", "the image has no encoding (accepted: mono8, mono16, bgr8, rgb8, bgra8, rgba8)");
  if (!parseEncoding(img.encoding, enc))
    return refuse("unsupported encoding", "unsupported encoding '" + img.encoding +
                                              "' (accepted: mono8, mono16, bgr8, rgb8, bgra8, rgba8)");
  if (img.width == 0 || img.height == 0)
    return refuse("empty image", "the image is " + std::to_string(img.width) + "x" + std::to_string(img.height));
  if (img.width < 16 || img.height < 16 || img.width > 16384 || img.height > 16384)
    return refuse("image size", "image size " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                                    " outside 16..16384");
  uint64_t bpp = 1;
  switch (enc)
  {
    case PixelEncoding::Mono8:
      bpp = 1;
      break;
    case PixelEncoding::Mono16:
      bpp = 2;
      break;
    case PixelEncoding::Bgr8:
    case PixelEncoding::Rgb8:
      bpp = 3;
      break;
    case PixelEncoding::Bgra8:
    case PixelEncoding::Rgba8:
      bpp = 4;
      break;
  }
  const uint64_t row = static_cast<uint64_t>(img.width) * bpp;
  if (static_cast<uint64_t>(img.step) < row)
    return refuse("step too small", "step " + std::to_string(img.step) + " is smaller than a row of " +
                                        std::to_string(row) + " bytes");
  const uint64_t need = static_cast<uint64_t>(img.step) * (img.height - 1) + row;
  // A buffer no message can hold (sensor_msgs' data has a 32-bit length): the step times the
  // height wraps in 32-bit arithmetic, which a reader that multiplies them in 32 bits would
  // take for a small image.
  if (need > 0xffffffffULL)
    return refuse("size over 4 GiB", "step " + std::to_string(img.step) + " x height " + std::to_string(img.height) +
                                         " is over 4 GiB");
  if (static_cast<uint64_t>(img.bytes) < need)
    return refuse("truncated data",
                  "truncated image: " + std::to_string(img.bytes) + " bytes, need " + std::to_string(need));
  if (info.width != img.width || info.height != img.height)
    return refuse("camera_info size mismatch", "camera_info is for " + std::to_string(info.width) + "x" +
                                                   std::to_string(info.height) + ", the image is " +
                                                   std::to_string(img.width) + "x" + std::to_string(img.height));
  const double fx = info.fx, fy = info.fy, cx = info.cx, cy = info.cy;
  if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
    return refuse("non-finite intrinsics", "camera_info's K has a NaN or an infinity");
  if (!(fx > 0.0 && fy > 0.0))
    return refuse("non-positive focal length", "camera_info's K has a focal length of zero or less");
  return "";
}
}  // namespace hfr_egomotion
