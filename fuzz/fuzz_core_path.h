// The core path after a camera message is decoded and accepted by checkCameraInput, shared by
// the ROS and the DDS harnesses: the pixels viewed as the gradient nodelet and the DDS front
// end view them, converted to grey, built into the estimator's pyramid and estimated twice (the
// frame against itself, then against a copy shifted by a pixel) by an EgomotionPipeline with the
// analytic basis for those intrinsics. A non-finite estimate is a finding (a trap).
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/camera_input.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/gradients.h"
#include "hfr_egomotion/runtime/pipeline.h"

/// The camera harnesses' input: a 4-byte little-endian length of the image's bytes, the image,
/// then the camera_info. Sets `image_bytes`; false when the input is too short for its length.
inline bool splitCameraInput(const uint8_t* data, size_t size, uint32_t& image_bytes)
{
  if (size < 4)
    return false;
  std::memcpy(&image_bytes, data, 4);
  return image_bytes <= size - 4;
}

inline void runCorePath(hfr_egomotion::PixelEncoding enc, uint32_t width, uint32_t height, uint32_t step,
                        bool big_endian, const uint8_t* data, double fx, double fy, double cx, double cy)
{
  using namespace hfr_egomotion;
  uint8_t* pixels_data = const_cast<uint8_t*>(data);  // read only: cv::Mat has no const view
  const cv::Mat pixels(static_cast<int>(height), static_cast<int>(width), encodingCvType(enc), pixels_data, step);
  // An 8-bit grey frame goes in as it is; the others through the runtime's conversion.
  cv::Mat converted;
  if (enc != PixelEncoding::Mono8 && !toGrayFloat(pixels, enc, converted, big_endian))
    return;
  const cv::Mat& gray = enc == PixelEncoding::Mono8 ? pixels : converted;
  const EstimatorConfig ec;  // the default schedule: level 1
  if ((gray.cols >> (ec.pyramidLevels() - 1)) < 8 || (gray.rows >> (ec.pyramidLevels() - 1)) < 8)
    return;  // the gradient nodelet refuses an image too small for the pyramid
  PinholeCamera cam;
  cam.width = gray.cols;
  cam.height = gray.rows;
  cam.fx = fx;
  cam.fy = fy;
  cam.cx = cx;
  cam.cy = cy;
  try
  {
    EgomotionPipeline pipeline(ec, PipelineConfig());
    pipeline.setBasis(makeAnalyticBasis(cam, cameraMount(0.1, 0.0, 0.4, 0.0), AnalyticBasisConfig(), "fuzz"));
    FramePyramid a, b;
    buildSchedulePyramid(ec, gray, a);
    cv::Mat shifted;
    cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 1, 0, 1, 0);
    cv::warpAffine(gray, shifted, m, gray.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    buildSchedulePyramid(ec, shifted, b);
    pipeline.process(0.0, a);
    const PipelineResult r = pipeline.process(1.0 / 120, b);
    if (r.outcome == FrameOutcome::Estimated && !(r.velocity.allFinite() && r.velocity_covariance.allFinite()))
      __builtin_trap();  // a non-finite estimate is a finding
  }
  catch (const std::invalid_argument&)
  {
    // intrinsics the basis refuses (the nodelet reports "no basis")
  }
}
