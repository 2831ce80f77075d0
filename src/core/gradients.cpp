#include "hfr_egomotion/gradients.h"

#include <opencv2/imgproc.hpp>

#include <vector>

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

void blur3x3(const cv::Mat& in, cv::Mat& out, std::vector<float>& row)
{
  CV_Assert(in.type() == CV_32FC1 && in.rows >= 2 && in.cols >= 2 && in.data != out.data);
  const int h = in.rows, w = in.cols;
  out.create(h, w, CV_32F);
  row.resize(static_cast<size_t>(w) + 2);
  float* v = row.data() + 1;  // vertical sums with one replicated column each side
  for (int r = 0; r < h; ++r)
  {
    const float* a = in.ptr<float>(r > 0 ? r - 1 : 0);
    const float* b = in.ptr<float>(r);
    const float* d = in.ptr<float>(r < h - 1 ? r + 1 : h - 1);
    for (int c = 0; c < w; ++c)
      v[c] = a[c] + 2.f * b[c] + d[c];
    v[-1] = v[0];
    v[w] = v[w - 1];
    float* o = out.ptr<float>(r);
    for (int c = 0; c < w; ++c)
      o[c] = (v[c - 1] + 2.f * v[c] + v[c + 1]) * (1.f / 16.f);
  }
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
  rows.resize(2 * (static_cast<size_t>(w) + 2));
  float* vs = rows.data() + 1;      // vertical [1 2 1]
  float* vd = vs + w + 2;           // vertical [-1 0 1]
  for (int r = 0; r < h; ++r)
  {
    const float* a = in.ptr<float>(r > 0 ? r - 1 : 0);
    const float* b = in.ptr<float>(r);
    const float* d = in.ptr<float>(r < h - 1 ? r + 1 : h - 1);
    for (int c = 0; c < w; ++c)
    {
      vs[c] = a[c] + 2.f * b[c] + d[c];
      vd[c] = d[c] - a[c];
    }
    vs[-1] = vs[0];
    vs[w] = vs[w - 1];
    vd[-1] = vd[0];
    vd[w] = vd[w - 1];
    float* ox = gx.ptr<float>(r);
    float* oy = gy.ptr<float>(r);
    // Sobel divided by 8: intensity per pixel.
    for (int c = 0; c < w; ++c)
    {
      ox[c] = (vs[c + 1] - vs[c - 1]) * 0.125f;
      oy[c] = (vd[c - 1] + 2.f * vd[c] + vd[c + 1]) * 0.125f;
    }
  }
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

void buildPyramid(const cv::Mat& gray, std::vector<PyramidLevel>& levels, PyramidScratch& scratch,
                  int first_gradient_level)
{
  CV_Assert(gray.type() == CV_32FC1 && !levels.empty());
  for (size_t l = 0; l < levels.size(); ++l)
  {
    PyramidLevel& L = levels[l];
    if (l == 0)
    {
      blur3x3(gray, L.blurred, scratch.rows);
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

void FramePyramid::build(const cv::Mat& gray, int levels, int first_gradient_level)
{
  CV_Assert(levels >= 1);
  levels_.resize(static_cast<size_t>(levels));
  buildPyramid(gray, levels_, scratch_, first_gradient_level);
}

void FramePyramid::setViews(int levels, const std::function<void(int, PyramidLevel&)>& fill)
{
  levels_.resize(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l)
    fill(l, levels_[static_cast<size_t>(l)]);
}

bool FramePyramid::compatible(const FramePyramid& o) const
{
  return !empty() && levels() == o.levels() && level(0).blurred.size() == o.level(0).blurred.size();
}

}  // namespace hfr_egomotion
