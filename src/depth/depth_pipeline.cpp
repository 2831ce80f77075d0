#include "hfr_egomotion/depth/depth_pipeline.h"

#include <chrono>

#include "hfr_egomotion/depth/direct_measurement.h"

namespace hfr_egomotion
{
namespace
{
double msSince(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

DepthPipeline::DepthPipeline(DepthConfig config) : config_(config), policy_(config), map_(config)
{
  if (config_.measurement != "direct")
    flow_.reset(new DenseFlow(config_));
}

void DepthPipeline::reset()
{
  chain_.clear();
  policy_.reset();
  map_.reset();
}

DepthFrameResult DepthPipeline::process(double stamp, const PyramidLevel& level, const PinholeCamera& cam,
                                        const RelativeMotion* motion)
{
  DepthFrameResult r;
  const bool direct = config_.measurement == "direct";
  // The reference frame's image (8 bits for the dense flow; the blurred level itself, direct),
  // made only where it is used: a new reference or an update.
  const auto image = [&] {
    if (direct)
      level.blurred.copyTo(cur8_);
    else
      toFlowImage(level.blurred, cur8_);
  };
  if (!motion || !chain_.add(stamp, *motion) || chain_.reference().size() != level.blurred.size())
  {
    image();
    chain_.start(stamp, cur8_);
    policy_.reset();
    map_.reset();
    r.restarted = true;
    return r;
  }
  if (!policy_.due(chain_))
    return r;
  image();
  const RelativeMotion& m = chain_.motion();
  r.updated = true;
  if (m.valid && direct)
  {
    auto t0 = std::chrono::steady_clock::now();
    map_.predict(cam, m.T);
    r.ms_filter = msSince(t0);
    t0 = std::chrono::steady_clock::now();
    r.flow = directTranslationalFlow(chain_.reference(), level, cam, m.T, map_.inverseDepth(), config_,
                                     translational_, sigma_);
    r.ms_flow = msSince(t0);
    policy_.measured(r.flow.median_px, m);
    t0 = std::chrono::steady_clock::now();
    r.depth = map_.fuse(translational_, cam, m.T, m.covariance, sigma_);
    r.ms_filter += msSince(t0);
    r.measured = true;
  }
  else if (m.valid)
  {
    auto t0 = std::chrono::steady_clock::now();
    flow_->compute(cur8_, chain_.reference(), dense_);
    r.ms_flow = msSince(t0);
    t0 = std::chrono::steady_clock::now();
    Eigen::Isometry3d T = m.T;  // with the flow's own rotation correction
    r.flow = hfr_egomotion::translationalFlow(dense_, level, cam, m.T, config_, translational_, &T);
    r.ms_subtract = msSince(t0);
    t0 = std::chrono::steady_clock::now();
    r.flow.refined = refineAlongEpipolar(cur8_, chain_.reference(), level, cam, T, config_, translational_, &T);
    r.ms_refine = msSince(t0);
    policy_.measured(r.flow.median_px, m);
    t0 = std::chrono::steady_clock::now();
    r.depth = map_.update(translational_, cam, T, m.covariance);
    r.ms_filter = msSince(t0);
    r.measured = true;
  }
  else
  {
    const auto t0 = std::chrono::steady_clock::now();
    map_.predict(cam, m.T);
    r.ms_filter = msSince(t0);
  }
  chain_.start(stamp, cur8_);
  return r;
}
}  // namespace hfr_egomotion
