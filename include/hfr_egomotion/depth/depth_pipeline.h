/// @file depth_pipeline.h
/// @brief The dense depth stages in one process, frame by frame, as the ROS nodelets chain them
/// (TranslationalFlowNodelet, then DepthMapNodelet): for the tools, the tests and the benchmark.
#pragma once

#include <memory>

#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/depth/inverse_depth_map.h"
#include "hfr_egomotion/depth/translational_flow.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// What one frame did.
struct DepthFrameResult
{
  bool updated = false;     ///< the map was updated (or, with a flagged motion, moved) at this frame
  bool restarted = false;   ///< no motion from the previous frame: the map starts again here
  bool measured = false;    ///< the update measured (false: a flagged motion only moved the map)
  FlowCounts flow;
  DepthCounts depth;
  double ms_flow = 0.0;      ///< dense flow (direct: the direct measurement)
  double ms_subtract = 0.0;  ///< rotational flow subtracted, pixels masked (direct: 0)
  double ms_refine = 0.0;    ///< the flow refined along its epipolar lines (epipolar_iterations)
  double ms_filter = 0.0;    ///< measurement, move and update of the map
};

/// Reference-frame policy, translational flow (dense flow, or direct: direct_measurement.h)
/// and per-pixel filter. Not thread-safe.
class DepthPipeline
{
public:
  /// Throws std::invalid_argument on an invalid configuration.
  explicit DepthPipeline(DepthConfig config);
  /// One frame stamped `stamp` (s): its pyramid level config.level (blurred image and
  /// gradients) with that level's intrinsics `cam`, and its camera motion from the previous
  /// frame given (null: the first frame, or a restart).
  DepthFrameResult process(double stamp, const PyramidLevel& level, const PinholeCamera& cam,
                           const RelativeMotion* motion);
  void reset();
  const InverseDepthMap& map() const { return map_; }
  /// The translational flow of the last update (CV_32FC2, NaN: not measured).
  const cv::Mat& translationalFlow() const { return translational_; }
  const DepthConfig& config() const { return config_; }

private:
  DepthConfig config_;
  std::unique_ptr<DenseFlow> flow_;  ///< measurement: flow only
  ReferenceChain chain_;
  ReferencePolicy policy_;
  InverseDepthMap map_;
  cv::Mat cur8_, dense_, translational_, sigma_;
};
}  // namespace hfr_egomotion
