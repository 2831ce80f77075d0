/// @file depth_config.h
/// @brief Parameters of the dense depth stages (translational flow, per-pixel inverse-depth
/// filter) and their table: name, default, unit, range and meaning, the one source that the
/// nodelets, the YAML files and the documentation follow.
#pragma once

#include <string>
#include <vector>

#include "hfr_egomotion/runtime/parameters.h"

namespace hfr_egomotion
{
/// What the depth stages do and with which noise model. Units: pixels are pixels of the
/// depth level (`level`), inverse depth is 1/m.
struct DepthConfig
{
  int level = 1;                    ///< pyramid level of the gradient message the map is computed at
  std::string measurement = "flow"; ///< "flow" (dense flow minus rotation) or "direct" (brightness along the epipolar line)
  std::string flow_method = "dis";  ///< dense flow: "dis" (OpenCV DIS) or "tvl1" (offline)
  std::string dis_preset = "fast";  ///< DIS preset: ultrafast, fast, medium
  int dis_finest_scale = -1;        ///< DIS finest scale (-1: the preset's)
  int dis_patch_size = -1;          ///< DIS patch size in pixels (-1: the preset's)
  int dis_patch_stride = -1;        ///< DIS patch stride in pixels (-1: the preset's)
  int dis_refinement_iterations = -1;  ///< DIS variational refinement iterations (-1: the preset's)
  double target_parallax_px = 0.0;  ///< update once the translational flow reaches this (0: every reference_gap)
  int reference_gap = 4;            ///< frames between the reference frame and the current one
  double max_update_rate = 0.0;     ///< updates per second at most (Hz; 0: no bound): the CPU the map takes
  double max_rotation_correction_deg = 0.0;  ///< the largest rotation correction the flow may make (0: none)
  int epipolar_iterations = 0;      ///< Gauss-Newton steps of each patch's inverse depth along the epipolar lines (0: none)
  int epipolar_patch_size = 8;      ///< its patches' side in pixels
  int epipolar_patch_stride = 4;    ///< and their spacing in pixels
  int epipolar_rotation_iterations = 0;  ///< Gauss-Newton steps of the rotation with the patches' inverse depths (0: none)
  double flow_sigma_px = 0.1;       ///< std of a dense-flow component
  double flow_sigma_rel = 0.0;      ///< and its part that grows with the translational flow (std per px of flow)
  double min_gradient = 0.02;       ///< |∇I·ê| below which a pixel has no texture along its epipolar line
  double max_epipolar_px = 0.5;     ///< flow further than this from its epipolar line: an outlier
  double max_measurement_rel_std = 0.5;  ///< a measurement less certain than this: near the focus of expansion
  double process_noise = 0.01;      ///< relative std added to each pixel's inverse depth per update
  double gate_sigma = 3.0;          ///< Mahalanobis gate on the innovation, in standard deviations
  int max_rejections = 3;           ///< consecutive gated-out measurements before a pixel starts again
  double confident_rel_std = 0.1;   ///< inverse depth known to this relative std: a confident pixel
  double direct_sigma_intensity = 0.0025;  ///< direct: std of a blurred intensity (in [0, 1])
  double direct_search_px = 4.0;    ///< direct: a pixel without depth is searched along its epipolar line this far
  int direct_iterations = 2;        ///< direct: Gauss-Newton steps from the pixel's predicted depth
  double direct_max_residual = 0.02;  ///< direct: rms photometric residual above which a pixel has no match
  double min_depth = 0.1;           ///< m; measurements nearer are refused
  double max_depth = 100.0;         ///< m; measurements further are refused

  /// Empty when valid, else what is wrong (naming the parameter).
  std::string validate() const;
};

/// The depth stages' parameters with the defaults of `defaults`.
std::vector<ParameterSpec> depthParameters(const DepthConfig& defaults = DepthConfig());

/// Sets the number (Real or Integer) or the text named `name` of `c`, checked against the
/// table: an empty string when done, else a message naming the parameter.
std::string setDepthParameter(DepthConfig& c, const std::string& name, double value);
std::string setDepthParameter(DepthConfig& c, const std::string& name, const std::string& value);

/// Reads a depth parameter file (YAML, keys as in config/depth.yaml); unknown keys, values of
/// the wrong type and values out of range throw std::invalid_argument naming them.
DepthConfig loadDepthConfig(const std::string& path);
}  // namespace hfr_egomotion
