#include "hfr_egomotion/runtime/camera_input.h"

#include <cmath>
#include <cstdint>

namespace hfr_egomotion
{
std::string checkCameraInput(const ImageDescription& img, const IntrinsicsDescription& info, PixelEncoding& enc)
{
  if (!parseEncoding(img.encoding, enc))
    return "unsupported encoding '" + img.encoding + "' (accepted: mono8, mono16, bgr8, rgb8, bgra8, rgba8)";
  if (img.width < 16 || img.height < 16 || img.width > 16384 || img.height > 16384)
    return "image size " + std::to_string(img.width) + "x" + std::to_string(img.height) + " outside 16..16384";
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
    return "step " + std::to_string(img.step) + " is smaller than a row of " + std::to_string(row) + " bytes";
  const uint64_t need = static_cast<uint64_t>(img.step) * (img.height - 1) + row;
  if (static_cast<uint64_t>(img.bytes) < need)
    return "truncated image: " + std::to_string(img.bytes) + " bytes, need " + std::to_string(need);
  if (info.width != img.width || info.height != img.height)
    return "camera_info is for " + std::to_string(info.width) + "x" + std::to_string(info.height) +
           ", the image is " + std::to_string(img.width) + "x" + std::to_string(img.height);
  const double fx = info.fx, fy = info.fy, cx = info.cx, cy = info.cy;
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0.0 && fy > 0.0 && std::isfinite(cx) && std::isfinite(cy)))
    return "camera_info has no valid intrinsics (K)";
  return "";
}
}  // namespace hfr_egomotion
