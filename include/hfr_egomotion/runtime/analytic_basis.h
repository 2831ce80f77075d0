/// @file analytic_basis.h
/// @brief The analytic basis a front end builds when it has no basis file: the DOF, the scene
/// of the translational basis (a constant depth or a flat floor) and the grid, with their
/// parameter table (the egomotion nodelet's and the DDS front end's entries of the same names).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/parameters.h"

namespace hfr_egomotion
{
struct AnalyticBasisConfig
{
  std::string dofs = "6dof";                       ///< pioneer, 6dof, or a list such as vx,wz
  std::string translation_model = "constant_depth";  ///< constant_depth or ground_plane
  double assumed_depth = 2.0;                      ///< m: the constant_depth scene
  /// m: ground_plane, how far the ground's depth is known from the mounting (ground_spread).
  double max_range = 10.0;
  /// m: ground_plane, the start's depth of rays above the horizon and of the ground beyond
  /// max_range (at least max_range): the scene's typical far depth, which the map then measures.
  double far_depth = 10.0;
  double depth_spread = 0.0;                       ///< relative std of the scene's inverse depth (0: none)
  /// ground_plane: the relative std of the nodes that see the ground within max_range, in place
  /// of depth_spread (the plane is known from the mounting; the rest of the scene is not).
  double ground_spread = 0.1;
  int grid_cols = 33, grid_rows = 33;
};

/// dofs, translation_model, assumed_depth, max_range, far_depth, depth_spread, ground_spread,
/// grid_cols, grid_rows.
std::vector<ParameterSpec> analyticBasisParameters(const AnalyticBasisConfig& defaults = AnalyticBasisConfig());

/// camera_mount, [forward, left, up, pitch_down] (m, m, m, deg) of the camera on base_link;
/// `unset` says where the mount comes from without it.
ParameterSpec cameraMountParameter(const std::string& unset);

/// Throws std::invalid_argument on what no single entry of the table refuses: a bad DOF list,
/// or a ground_plane far_depth below max_range.
void checkAnalyticBasisConfig(const AnalyticBasisConfig& c);

/// The analytic basis of `camera` mounted at T_base_camera; throws std::invalid_argument as
/// checkAnalyticBasisConfig does. `source` goes into the provenance ("analytic, constant_depth (SOURCE)").
BasisFlowField makeAnalyticBasis(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                 const AnalyticBasisConfig& c, const std::string& source);
}  // namespace hfr_egomotion
