/// @file frontend_config.h
/// @brief The native DDS front end's parameter file (egomotion_dds --params FILE): the
/// estimator's keys (config/estimator_*.yaml), the per-frame pipeline's time rules, the basis
/// (a basis file, or the analytic basis's keys and camera_mount), the frames and the camera's
/// topic, all of the same names and ranges as the egomotion nodelet's parameters, read strictly
/// (%YAML:1.0, OpenCV's reader): an unknown key, a value of the wrong type or out of range is
/// refused by name.
#pragma once

#include <string>
#include <vector>

#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/parameters.h"
#include "hfr_egomotion/runtime/pipeline.h"

namespace hfr_egomotion
{
struct FrontendConfig
{
  EstimatorConfig estimator;
  PipelineConfig pipeline;
  std::string basis_file;        ///< empty: the analytic basis, built from the first camera_info
  AnalyticBasisConfig analytic;
  bool have_mount = false;       ///< camera_mount given; else the mount comes from rt/tf_static
  double camera_mount[4] = { 0, 0, 0, 0 };  ///< forward, left, up (m), pitch down (deg) on base_link
  std::string base_frame = "base_link", odom_frame = "odom";
  std::string camera = "camera";  ///< rt/<camera>/image_raw, rt/<camera>/camera_info
};

/// Every key of the file: the front end's own, the analytic basis's, the pipeline's and the
/// estimator's.
std::vector<ParameterSpec> frontendParameters();

/// Reads a front end parameter file; throws std::invalid_argument naming what is wrong.
FrontendConfig loadFrontendConfig(const std::string& path);
}  // namespace hfr_egomotion
