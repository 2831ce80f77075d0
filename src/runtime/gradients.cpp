#include "hfr_egomotion/runtime/gradients.h"

#include <opencv2/imgproc.hpp>

#include <cstdint>

#include <vector>

#include "moment_kernel.h"

namespace hfr_egomotion
{
bool parseEncoding(const std::string& name, PixelEncoding& out)
{
  static const std::pair<const char*, PixelEncoding> table[] = {
    { "mono8", PixelEncoding::Mono8 }, { "mono16", PixelEncoding::Mono16 }, { "bgr8", PixelEncoding::Bgr8 },
    { "rgb8", PixelEncoding::Rgb8 },   { "bgra8", PixelEncoding::Bgra8 },   { "rgba8", PixelEncoding::Rgba8 },
  };
  for (const auto& e : table)
  {
    if (name == e.first)
    {
      out = e.second;
      return true;
    }
  }
  return false;
}

bool toGrayFloat(const cv::Mat& in, PixelEncoding enc, cv::Mat& out, bool big_endian)
{
  const uint16_t one = 1;
  const bool host_big_endian = *reinterpret_cast<const uint8_t*>(&one) == 0;
  switch (enc)
  {
    case PixelEncoding::Mono8:
      if (in.type() != CV_8UC1)
        return false;
      in.convertTo(out, CV_32F, 1.0 / 255.0);
      return true;
    case PixelEncoding::Mono16:
      if (in.type() != CV_16UC1)
        return false;
      if (big_endian != host_big_endian)
      {
        // The other byte order: each pixel's two bytes swapped on the way to float.
        out.create(in.size(), CV_32F);
        for (int r = 0; r < in.rows; ++r)
        {
          const uint16_t* src = in.ptr<uint16_t>(r);
          float* dst = out.ptr<float>(r);
          for (int c = 0; c < in.cols; ++c)
            dst[c] = static_cast<float>(static_cast<uint16_t>((src[c] >> 8) | (src[c] << 8))) * (1.0f / 65535.0f);
        }
        return true;
      }
      in.convertTo(out, CV_32F, 1.0 / 65535.0);
      return true;
    case PixelEncoding::Bgr8:
    case PixelEncoding::Rgb8:
    {
      if (in.type() != CV_8UC3)
        return false;
      cv::Mat g;
      cv::cvtColor(in, g, enc == PixelEncoding::Bgr8 ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY);
      g.convertTo(out, CV_32F, 1.0 / 255.0);
      return true;
    }
    case PixelEncoding::Bgra8:
    case PixelEncoding::Rgba8:
    {
      if (in.type() != CV_8UC4)
        return false;
      cv::Mat g;
      cv::cvtColor(in, g, enc == PixelEncoding::Bgra8 ? cv::COLOR_BGRA2GRAY : cv::COLOR_RGBA2GRAY);
      g.convertTo(out, CV_32F, 1.0 / 255.0);
      return true;
    }
  }
  return false;
}

void blur3x3(const cv::Mat& in, cv::Mat& out, std::vector<float>& row)
{
  CV_Assert(in.type() == CV_32FC1 && in.rows >= 2 && in.cols >= 2 && in.data != out.data);
  const int h = in.rows, w = in.cols;
  out.create(h, w, CV_32F);
  row.resize(static_cast<size_t>(w) + 2);  // vertical sums with one replicated column each side
  detail::activeKernels().blur(in.ptr<float>(), in.step1(), out.ptr<float>(), out.step1(), w, h, row.data());
}

void blur3x3(const cv::Mat& in, cv::Mat& out)
{
  std::vector<float> row;
  blur3x3(in, out, row);
}

void sobelGradients(const cv::Mat& in, cv::Mat& gx, cv::Mat& gy, std::vector<float>& rows)
{
  CV_Assert(in.type() == CV_32FC1 && in.rows >= 2 && in.cols >= 2);
  const int h = in.rows, w = in.cols;
  gx.create(h, w, CV_32F);
  gy.create(h, w, CV_32F);
  CV_Assert(gx.step1() == gy.step1());
  rows.resize(2 * (static_cast<size_t>(w) + 2));  // vertical [1 2 1] and [-1 0 1], edges replicated
  detail::activeKernels().sobel(in.ptr<float>(), in.step1(), gx.ptr<float>(), gy.ptr<float>(), gx.step1(), w, h,
                                rows.data());
}

void sobelGradients(const cv::Mat& in, cv::Mat& gx, cv::Mat& gy)
{
  std::vector<float> rows;
  sobelGradients(in, gx, gy, rows);
}

void temporalGradient(const PyramidLevel& prev, const PyramidLevel& cur, cv::Mat& dt)
{
  cv::subtract(cur.blurred, prev.blurred, dt);
}

void downsample2x2(const cv::Mat& in, cv::Mat& out)
{
  CV_Assert(in.type() == CV_32FC1 && in.data != out.data);
  out.create(in.rows / 2, in.cols / 2, CV_32F);
  detail::activeKernels().downsample(in.ptr<float>(), in.step1(), out.ptr<float>(), out.step1(), in.cols, in.rows);
}

void buildPyramid(const cv::Mat& gray, std::vector<PyramidLevel>& levels, PyramidScratch& scratch,
                  int first_gradient_level, int first_level)
{
  CV_Assert((gray.type() == CV_32FC1 || gray.type() == CV_8UC1) && !levels.empty() && first_level >= 0 &&
            first_level < static_cast<int>(levels.size()));
  const float scale8 = 1.f / 255.f;
  // Levels below first_level stay empty: the frame goes down to first_level's image (before
  // its blur) by the 2×2 mean of the 3×3 blur in one pass per level, from the 8-bit pixels
  // where the frame has them. The same filter as blurring, then downsampling.
  const cv::Mat* src = &gray;
  for (int l = 0; l < first_level; ++l)
  {
    PyramidLevel& L = levels[static_cast<size_t>(l)];
    L.blurred.release();
    L.gx.release();
    L.gy.release();
    cv::Mat& dst = scratch.down[l % 2];
    dst.create(src->rows / 2, src->cols / 2, CV_32F);
    scratch.rows.resize(static_cast<size_t>(src->cols) + 2);
    if (src->type() == CV_8UC1)
      detail::activeKernels().blur_down8(src->ptr<unsigned char>(), src->step1(), dst.ptr<float>(), dst.step1(),
                                         src->cols, src->rows, scale8, scratch.rows.data());
    else
      detail::activeKernels().blur_downf(src->ptr<float>(), src->step1(), dst.ptr<float>(), dst.step1(), src->cols,
                                         src->rows, 1.f, scratch.rows.data());
    src = &dst;
  }
  for (size_t l = static_cast<size_t>(first_level); l < levels.size(); ++l)
  {
    PyramidLevel& L = levels[l];
    if (static_cast<int>(l) == first_level)
    {
      if (src->type() == CV_8UC1)
      {
        src->convertTo(scratch.small, CV_32F, scale8);
        src = &scratch.small;
      }
      blur3x3(*src, L.blurred, scratch.rows);
    }
    else
    {
      downsample2x2(levels[l - 1].blurred, scratch.small);
      blur3x3(scratch.small, L.blurred, scratch.rows);
    }
    if (static_cast<int>(l) >= first_gradient_level)
      sobelGradients(L.blurred, L.gx, L.gy, scratch.rows);
  }
}

void FramePyramid::build(const cv::Mat& gray, int levels, int first_gradient_level, int first_level)
{
  CV_Assert(levels >= 1);
  levels_.resize(static_cast<size_t>(levels));
  buildPyramid(gray, levels_, scratch_, first_gradient_level, first_level);
}

void FramePyramid::setViews(int levels, const std::function<void(int, PyramidLevel&)>& fill)
{
  levels_.resize(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l)
    fill(l, levels_[static_cast<size_t>(l)]);
}

bool FramePyramid::compatible(const FramePyramid& o) const
{
  if (empty() || levels() != o.levels())
    return false;
  for (int l = 0; l < levels(); ++l)
    if (level(l).blurred.size() != o.level(l).blurred.size())
      return false;
  return true;
}

}  // namespace hfr_egomotion
