#include "hfr_egomotion/gradients.h"

#include <opencv2/imgproc.hpp>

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

bool toGrayFloat(const cv::Mat& in, PixelEncoding enc, cv::Mat& out)
{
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

void blur3x3(const cv::Mat& in, cv::Mat& out)
{
  static const float k[3] = { 0.25f, 0.5f, 0.25f };
  const cv::Mat kernel(3, 1, CV_32F, const_cast<float*>(k));
  cv::sepFilter2D(in, out, CV_32F, kernel, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
}

void sobelGradients(const cv::Mat& in, cv::Mat& gx, cv::Mat& gy)
{
  cv::Sobel(in, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(in, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
}

void temporalGradient(const PyramidLevel& prev, const PyramidLevel& cur, cv::Mat& dt)
{
  cv::subtract(cur.blurred, prev.blurred, dt);
}

void downsample2x2(const cv::Mat& in, cv::Mat& out)
{
  out.create(in.rows / 2, in.cols / 2, CV_32F);
  for (int r = 0; r < out.rows; ++r)
  {
    const float* a = in.ptr<float>(2 * r);
    const float* b = in.ptr<float>(2 * r + 1);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < out.cols; ++c)
    {
      o[c] = 0.25f * (a[2 * c] + a[2 * c + 1] + b[2 * c] + b[2 * c + 1]);
    }
  }
}

void buildPyramid(const cv::Mat& gray, std::vector<PyramidLevel>& levels, cv::Mat& scratch)
{
  CV_Assert(gray.type() == CV_32FC1 && !levels.empty());
  for (size_t l = 0; l < levels.size(); ++l)
  {
    PyramidLevel& L = levels[l];
    if (l == 0)
    {
      blur3x3(gray, L.blurred);
    }
    else
    {
      downsample2x2(levels[l - 1].blurred, scratch);
      blur3x3(scratch, L.blurred);
    }
    sobelGradients(L.blurred, L.gx, L.gy);
  }
}

void FramePyramid::build(const cv::Mat& gray, int levels)
{
  CV_Assert(levels >= 1);
  levels_.resize(static_cast<size_t>(levels));
  buildPyramid(gray, levels_, scratch_);
}

FramePyramid FramePyramid::view(std::vector<PyramidLevel> levels)
{
  FramePyramid p;
  p.levels_ = std::move(levels);
  return p;
}

bool FramePyramid::compatible(const FramePyramid& o) const
{
  return !empty() && levels() == o.levels() && level(0).blurred.size() == o.level(0).blurred.size();
}

}  // namespace hfr_egomotion
