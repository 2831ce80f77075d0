#include "gradient_ros.h"
#include "parameters.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstring>

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>

#include "hfr_egomotion/runtime/rectification.h"
#include "image_checks.h"

namespace hfr_egomotion
{
GradientRos::GradientRos(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh), it_(nh), diag_(nh, pnh, diagnosticsName(pnh, "gradients"))
{
  // Each parameter by the table (doc/ros_api.md): a wrong type or a value out of range is
  // refused by name, never replaced by the default.
  const std::vector<ParameterSpec>& T = gradientNodeletParameters();
  warnUnknownParameters(pnh_, T, "gradients");
  readChecked(pnh_, T, "downsample", downsample_);
  readChecked(pnh_, T, "pyramid_levels", levels_);
  readChecked(pnh_, T, "first_gradient_level", first_gradient_level_);
  readChecked(pnh_, T, "debug_pointers", debug_pointers_);
  readChecked(pnh_, T, "rectify", rectify_);
  readChecked(pnh_, T, "expected_min_rate", min_freq_);
  readChecked(pnh_, T, "expected_max_rate", max_freq_);
  if (first_gradient_level_ >= levels_)
    throw std::invalid_argument("~first_gradient_level must be in [0, pyramid_levels - 1], got " +
                                std::to_string(first_gradient_level_));
  if (!(max_freq_ >= min_freq_))
    throw std::invalid_argument("~expected_max_rate must be at least ~expected_min_rate");

  diag_.setHardwareID("none");
  rates_.reset(new RateDiagnostics(min_freq_, max_freq_, diag_));
  diag_.add("frames", this, &GradientRos::diagnose);

  pub_ = nh_.advertise<SpatioTemporalGradients>("gradients", 5);
  if (debug_pointers_)
    debug_pub_ = nh_.advertise<std_msgs::String>("debug/gradient_pointers", 100);
  {
    // The visualisation is computed only while someone subscribes (lock before advertise).
    std::lock_guard<std::mutex> lock(connect_mutex_);
    auto cb = [this](const image_transport::SingleSubscriberPublisher&) { connectVisualisation(); };
    vis_pub_ = it_.advertise("gradients/image", 1, cb, cb);
  }
  image_sub_ = it_.subscribe("image_raw", 20, &GradientRos::onImageOnly, this);
  info_sub_ = nh_.subscribe(image_transport::getCameraInfoTopic(image_sub_.getTopic()), 20, &GradientRos::onInfo, this);
  // Diagnostics also go out when no frames arrive (a stalled camera is worth reporting).
  diag_timer_ = diagnosticsTimer(nh_, diag_);
}

void GradientRos::onImageOnly(const sensor_msgs::ImageConstPtr& img)
{
  ++image_arrivals_;
  while (!unpaired_images_.empty() && unpaired_images_.front().first + kPairing < image_arrivals_)
  {
    rates_->in.tick();
    ++received_;
    drops_.drop("no camera_info", "no camera_info with the image's stamp " +
                                      std::to_string(unpaired_images_.front().second->header.stamp.toSec()) + " on " +
                                      info_sub_.getTopic());
    unpaired_images_.pop_front();
  }
  for (auto it = unpaired_infos_.begin(); it != unpaired_infos_.end(); ++it)
    if ((*it)->header.stamp == img->header.stamp)
    {
      const sensor_msgs::CameraInfoConstPtr info = *it;
      unpaired_infos_.erase(it);
      onImage(img, info);
      return;
    }
  unpaired_images_.emplace_back(image_arrivals_, img);
}

void GradientRos::onInfo(const sensor_msgs::CameraInfoConstPtr& info)
{
  for (auto it = unpaired_images_.begin(); it != unpaired_images_.end(); ++it)
    if (it->second->header.stamp == info->header.stamp)
    {
      const sensor_msgs::ImageConstPtr img = it->second;
      unpaired_images_.erase(it);
      onImage(img, info);
      return;
    }
  unpaired_infos_.push_back(info);  // a camera_info without its image is no loss
  if (unpaired_infos_.size() > kPairing)
    unpaired_infos_.pop_front();
}

void GradientRos::connectVisualisation()
{
  std::lock_guard<std::mutex> lock(connect_mutex_);
  vis_wanted_ = vis_pub_.getNumSubscribers() > 0;
}

void GradientRos::onImage(const sensor_msgs::ImageConstPtr& img, const sensor_msgs::CameraInfoConstPtr& info)
{
  const uint64_t receipt = steadyNs();
  rates_->in.tick();
  ++received_;
  try
  {
    PixelEncoding enc;
    std::string kind;
    const std::string why = checkCameraInput(*img, *info, enc, &kind);
    if (!why.empty())
    {
      drops_.drop("invalid input: " + kind, why);
      diag_.update();
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    // Validated above, so this shares the buffer without surprises. A big-endian 16-bit image
    // is viewed as it is and read in its byte order by toGrayFloat: cv_bridge would copy it,
    // swapped, into a Mat of two 8-bit channels.
    cv_bridge::CvImageConstPtr bridged;
    cv::Mat pixels;
    if (enc == PixelEncoding::Mono16 && img->is_bigendian)
      pixels = cv::Mat(static_cast<int>(img->height), static_cast<int>(img->width), encodingCvType(enc),
                       const_cast<uint8_t*>(img->data.data()), img->step);
    else
    {
      bridged = cv_bridge::toCvShare(img, img->encoding);
      pixels = bridged->image;
    }
    // An 8-bit grey image that needs no resampling goes into the pyramid as it is (scaled on
    // the way); every other one is converted to float first.
    const bool direct8 = enc == PixelEncoding::Mono8 && !rectify_ && downsample_ == 1;
    if (direct8 ? pixels.type() != CV_8UC1 : !toGrayFloat(pixels, enc, gray_, img->is_bigendian != 0))
    {
      drops_.drop("invalid input: pixel layout", "pixel layout does not match encoding " + img->encoding);
      return;
    }
    // Intrinsics of the image the pyramid is built from (full size, before downsampling).
    PinholeCamera full;
    full.width = pixels.cols;
    full.height = pixels.rows;
    full.fx = info->K[0];
    full.fy = info->K[4];
    full.cx = info->K[2];
    full.cy = info->K[5];
    const cv::Mat* level0 = direct8 ? &pixels : &gray_;
    if (rectify_)
    {
      std::string why;
      if (!rectifyInto(*info, full, why))
      {
        drops_.drop("invalid input: rectification", why);
        return;
      }
      level0 = &rectified_;
    }
    else if (!warned_distortion_ && std::any_of(info->D.begin(), info->D.end(), [](double d) { return d != 0.0; }))
    {
      warned_distortion_ = true;
      ROS_WARN("hfr_egomotion gradients: camera_info has lens distortion but ~rectify is false; "
               "the pinhole model will be off (launch with rectify:=true)");
    }
    if (downsample_ > 1)
    {
      cv::resize(*level0, small_, cv::Size(level0->cols / downsample_, level0->rows / downsample_), 0, 0,
                 cv::INTER_AREA);
      level0 = &small_;
    }
    if ((level0->cols >> (levels_ - 1)) < 8 || (level0->rows >> (levels_ - 1)) < 8)
    {
      drops_.drop("invalid input: too small for the pyramid",
                  "image too small for " + std::to_string(levels_) + " pyramid levels");
      return;
    }

    SpatioTemporalGradients::Ptr msg = pooledMessage();
    msg->header = img->header;
    msg->downsample = static_cast<uint32_t>(downsample_);
    msg->source_width = img->width;
    msg->source_height = img->height;
    msg->source_intrinsics = { full.fx, full.fy, full.cx, full.cy };
    msg->receipt_steady_ns = receipt;
    // A first frame, a repeated stamp or a jump back in time (a bag loop) restarts the consumer.
    const double dt = last_stamp_.isZero() ? 0.0 : (img->header.stamp - last_stamp_).toSec();
    if (!last_stamp_.isZero() && dt <= 0.0)
      drops_.warn("time did not advance (" + std::to_string(dt) + " s): the estimator restarts");
    msg->frame_interval = dt > 0.0 ? dt : 0.0;
    last_stamp_ = img->header.stamp;

    // Build the pyramid straight into the message's buffers.
    PinholeCamera cam;
    cam.width = level0->cols;
    cam.height = level0->rows;
    cam.fx = full.fx / downsample_;
    cam.fy = full.fy / downsample_;
    cam.cx = (full.cx + 0.5) / downsample_ - 0.5;
    cam.cy = (full.cy + 0.5) / downsample_ - 0.5;
    msg->levels.resize(static_cast<size_t>(levels_));
    views_.resize(static_cast<size_t>(levels_));
    for (int l = 0; l < levels_; ++l)
    {
      const PinholeCamera c = cam.atLevel(l);
      GradientLevel& L = msg->levels[static_cast<size_t>(l)];
      L.width = static_cast<uint32_t>(c.width);
      L.height = static_cast<uint32_t>(c.height);
      L.fx = c.fx;
      L.fy = c.fy;
      L.cx = c.cx;
      L.cy = c.cy;
      const size_t n = static_cast<size_t>(c.width) * c.height;
      // Levels below ~first_gradient_level are not computed: no images (their size and
      // intrinsics are still given).
      const size_t m = l >= first_gradient_level_ ? n : 0;
      L.blurred.resize(m);
      L.gx.resize(m);
      L.gy.resize(m);
      PyramidLevel& V = views_[static_cast<size_t>(l)];
      V.blurred = m ? cv::Mat(c.height, c.width, CV_32F, L.blurred.data()) : cv::Mat();
      V.gx = m ? cv::Mat(c.height, c.width, CV_32F, L.gx.data()) : cv::Mat();
      V.gy = m ? cv::Mat(c.height, c.width, CV_32F, L.gy.data()) : cv::Mat();
    }
    buildPyramid(*level0, views_, scratch_, first_gradient_level_, first_gradient_level_);
    last_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    if (vis_wanted_)
      publishVisualisation(*msg);
    if (debug_pointers_)
    {
      std_msgs::String s;
      s.data = std::to_string(msg->header.stamp.toNSec()) + " " + std::to_string(reinterpret_cast<uintptr_t>(msg.get()));
      debug_pub_.publish(s);
    }
    last_ = msg;
    pub_.publish(SpatioTemporalGradients::ConstPtr(msg));  // not touched while anyone else holds it
    ++published_;
    rates_->out.tick();
  }
  catch (const std::exception& e)
  {
    drops_.drop("internal error", e.what());
  }
  diag_.update();
}

bool GradientRos::rectifyInto(const sensor_msgs::CameraInfo& info, PinholeCamera& cam, std::string& why)
{
  if (info.distortion_model != "plumb_bob" && info.distortion_model != "rational_polynomial" &&
      !(info.distortion_model.empty() && info.D.empty()))
  {
    why = "cannot rectify distortion model '" + info.distortion_model + "'";
    return false;
  }
  const double fx = info.P[0], fy = info.P[5], cx = info.P[2], cy = info.P[6];
  if (!(fx > 0.0 && fy > 0.0 && std::isfinite(cx) && std::isfinite(cy)))
  {
    why = "camera_info has no valid projection matrix P for rectification";
    return false;
  }
  // Maps are made once per camera_info (K, D, R, P): a moving camera model is rare.
  if (map_x_.empty() || info.K != map_info_.K || info.D != map_info_.D || info.R != map_info_.R ||
      info.P != map_info_.P || map_x_.cols != gray_.cols || map_x_.rows != gray_.rows)
  {
    const cv::Matx33d K(info.K.data()), R(info.R.data());
    const cv::Matx33d P(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0);
    undistortRectifyMap(K, info.D, R, P, gray_.size(), map_x_, map_y_);
    map_info_ = info;
  }
  cv::remap(gray_, rectified_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cam.fx = fx;
  cam.fy = fy;
  cam.cx = cx;
  cam.cy = cy;
  return true;
}

SpatioTemporalGradients::Ptr GradientRos::pooledMessage()
{
  // A message nobody but the pool holds any more (subscribers and last_ released it) is
  // refilled in place: its buffers keep their size, so nothing is allocated or zeroed per frame.
  for (const auto& m : pool_)
    if (m.use_count() == 1)
      return m;
  SpatioTemporalGradients::Ptr m(new SpatioTemporalGradients);
  if (pool_.size() < kPoolSize)
    pool_.push_back(m);
  else
    ++pool_misses_;  // every pooled message is still held (a consumer's queue is backing up)
  return m;
}

void GradientRos::publishVisualisation(const SpatioTemporalGradients& cur)
{
  // r = Dx, g = Dy, b = Dt around mid-grey (as the paper's figure 1), of the finest level that
  // has gradients (~first_gradient_level: the levels below carry none).
  const size_t lv = static_cast<size_t>(first_gradient_level_);
  const GradientLevel& L = cur.levels[lv];
  sensor_msgs::ImagePtr out(new sensor_msgs::Image);
  out->header = cur.header;
  out->width = L.width;
  out->height = L.height;
  out->encoding = sensor_msgs::image_encodings::RGB8;
  out->step = L.width * 3;
  out->data.resize(static_cast<size_t>(out->step) * L.height);
  const bool have_prev = last_ && last_->levels.size() == cur.levels.size() && last_->levels[lv].width == L.width &&
                         last_->levels[lv].height == L.height && cur.frame_interval > 0.0;
  const float gain = 4.0f * 255.0f;
  auto to8 = [gain](float v) { return static_cast<uint8_t>(std::max(0.0f, std::min(255.0f, 128.0f + gain * v))); };
  for (size_t i = 0; i < L.blurred.size(); ++i)
  {
    out->data[3 * i] = to8(L.gx[i]);
    out->data[3 * i + 1] = to8(L.gy[i]);
    out->data[3 * i + 2] = have_prev ? to8(L.blurred[i] - last_->levels[lv].blurred[i]) : 128;
  }
  vis_pub_.publish(out);
}

void GradientRos::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  drops_.report(stat);
  stat.add("received", received_);
  stat.add("published", published_);
  stat.add("processing time (ms)", last_ms_);
  stat.add("downsample", downsample_);
  stat.add("pyramid levels", levels_);
  stat.add("gradients from level", first_gradient_level_);
  stat.add("messages allocated beyond the pool", pool_misses_);
}
}  // namespace hfr_egomotion
