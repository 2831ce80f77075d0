/// @file gradients.h
/// @brief Grey conversion, blurred image pyramid and spatio-temporal gradients.
///
/// Spatial gradients are 3×3 Sobel of the 3×3-Gaussian-blurred frame divided by 8 (intensity
/// per pixel); the temporal gradient is the difference of adjacent blurred frames. Intensities
/// are scaled to [0, 1].
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace hfr_egomotion
{
/// Pixel encodings accepted as input (sensor_msgs/image_encodings names).
enum class PixelEncoding
{
  Mono8,
  Mono16,
  Bgr8,
  Rgb8,
  Bgra8,
  Rgba8
};

/// Parses an encoding name; returns false for one not on the allow-list.
bool parseEncoding(const std::string& name, PixelEncoding& out);

/// Converts an image of the given encoding to single-channel float in [0, 1]; a 16-bit image
/// whose bytes are big-endian (`big_endian`, sensor_msgs/Image's is_bigendian) is read as such
/// on any host. Returns false (and leaves `out` untouched) when the Mat's depth or channel count
/// contradicts `enc`.
bool toGrayFloat(const cv::Mat& in, PixelEncoding enc, cv::Mat& out, bool big_endian = false);

/// One pyramid level: blurred image and its spatial gradients (intensity per pixel).
struct PyramidLevel
{
  cv::Mat blurred;  ///< CV_32F, 3×3 Gaussian of this level's image
  cv::Mat gx;       ///< CV_32F, Sobel x / 8 of blurred
  cv::Mat gy;       ///< CV_32F, Sobel y / 8 of blurred
};

/// Working memory of buildPyramid, kept between frames so that nothing is allocated per frame.
struct PyramidScratch
{
  cv::Mat small;
  cv::Mat down[2];  ///< the frame filtered down to the first computed level
  std::vector<float> rows;
};

/// Blurred pyramid of one frame. Level l+1 is the 2×2 mean of level l's blurred image,
/// blurred again, so pixel centres of level l sit at (i + 0.5)·2^l − 0.5 at full resolution.
class FramePyramid
{
public:
  /// Builds `levels` levels (≥ 1) from a grey frame, CV_32F in [0, 1] or CV_8U (scaled by
  /// 1/255); reuses this object's buffers. Spatial gradients are computed from level
  /// `first_gradient_level` on (the levels below keep only their blurred image), images from
  /// level `first_level` on (the levels below stay empty: an estimator whose schedule stops
  /// above them never reads them, and the frame goes down to `first_level` in one pass per
  /// level, from its 8-bit pixels when it has them).
  void build(const cv::Mat& gray, int levels, int first_gradient_level = 0, int first_level = 0);
  /// Makes this pyramid a view of existing level images (e.g. a message's buffers), no copy;
  /// reuses its level array, so nothing is allocated when the level count stays the same. The
  /// caller keeps the memory alive and consistent (level l+1 half the size of level l).
  void setViews(int levels, const std::function<void(int, PyramidLevel&)>& fill);
  int levels() const { return static_cast<int>(levels_.size()); }
  const PyramidLevel& level(int l) const { return levels_.at(static_cast<size_t>(l)); }
  bool empty() const { return levels_.empty(); }
  /// True when two pyramids have the same level count and the same image size at every level.
  bool compatible(const FramePyramid& o) const;

private:
  std::vector<PyramidLevel> levels_;
  PyramidScratch scratch_;
};

/// Fills `levels` (its size is the level count) from a grey frame (CV_32F in [0, 1] or CV_8U),
/// as FramePyramid::build. Mats that already have the right size and type are written in place,
/// so they may wrap external memory; with the same scratch and sizes as the frame before,
/// nothing is allocated.
void buildPyramid(const cv::Mat& gray, std::vector<PyramidLevel>& levels, PyramidScratch& scratch,
                  int first_gradient_level = 0, int first_level = 0);

/// 3×3 binomial blur ([1 2 1]/4 separable) with replicated borders; `row` is working memory.
void blur3x3(const cv::Mat& in, cv::Mat& out, std::vector<float>& row);
void blur3x3(const cv::Mat& in, cv::Mat& out);

/// Exact 2×2 mean (odd trailing row or column dropped): level l+1 of the pyramid.
void downsample2x2(const cv::Mat& in, cv::Mat& out);

/// Sobel/8 gradients of `in` (intensity per pixel), replicated borders; `rows` is working memory.
void sobelGradients(const cv::Mat& in, cv::Mat& gx, cv::Mat& gy, std::vector<float>& rows);
void sobelGradients(const cv::Mat& in, cv::Mat& gx, cv::Mat& gy);

/// Temporal gradient Dt = cur.blurred − prev.blurred at a level.
void temporalGradient(const PyramidLevel& prev, const PyramidLevel& cur, cv::Mat& dt);

/// Bilinear weights at (x, y), x ∈ [0, w − 1], y ∈ [0, h − 1], computed once and applied to
/// several CV_32F images of the same size and row step (floating point, no quantisation).
struct BilinearTap
{
  BilinearTap(float x, float y, int w, int h, size_t step) : step_(step)
  {
    int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    x0 = x0 < w - 1 ? x0 : w - 2;
    y0 = y0 < h - 1 ? y0 : h - 2;
    const float a = x - x0, b = y - y0;
    w00_ = (1.f - a) * (1.f - b);
    w10_ = a * (1.f - b);
    w01_ = (1.f - a) * b;
    w11_ = a * b;
    offset_ = static_cast<size_t>(y0) * step + x0;
  }
  float operator()(const cv::Mat& m) const
  {
    const float* p = m.ptr<float>() + offset_;
    return w00_ * p[0] + w10_ * p[1] + w01_ * p[step_] + w11_ * p[step_ + 1];
  }

private:
  size_t step_, offset_;
  float w00_, w10_, w01_, w11_;
};

/// Bilinear sample of a CV_32F image in floating point (no 1/32-pixel quantisation).
/// Caller guarantees 0 ≤ x ≤ cols−1 and 0 ≤ y ≤ rows−1.
inline float bilinear(const cv::Mat& img, float x, float y)
{
  int x0 = static_cast<int>(x);
  int y0 = static_cast<int>(y);
  if (x0 >= img.cols - 1)
    x0 = img.cols - 2;
  if (y0 >= img.rows - 1)
    y0 = img.rows - 2;
  const float a = x - x0;
  const float b = y - y0;
  const float* r0 = img.ptr<float>(y0) + x0;
  const float* r1 = img.ptr<float>(y0 + 1) + x0;
  return (1.f - b) * ((1.f - a) * r0[0] + a * r0[1]) + b * ((1.f - a) * r1[0] + a * r1[1]);
}

}  // namespace hfr_egomotion
