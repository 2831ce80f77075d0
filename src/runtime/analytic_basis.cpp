#include "hfr_egomotion/runtime/analytic_basis.h"

#include <limits>
#include <sstream>
#include <stdexcept>

namespace hfr_egomotion
{
std::vector<ParameterSpec> analyticBasisParameters(const AnalyticBasisConfig& d)
{
  const double kInf = std::numeric_limits<double>::infinity();
  using T = ParameterType;
  return {
    textParameter("dofs", d.dofs, {}, "estimated DOF of base_link: pioneer (vx, wy, wz), ground_vehicle (all but vy), 6dof, or a list such as vx,wz"),
    textParameter("translation_model", d.translation_model, { "constant_depth", "ground_plane" },
                  "scene of the analytic translational basis"),
    numberParameter("assumed_depth", T::Real, d.assumed_depth, "m", 0, kInf, true, true,
                    "depth of the constant_depth scene"),
    numberParameter("max_range", T::Real, d.max_range, "m", 0, kInf, true, true,
                    "ground_plane: how far the ground's depth is known from the mounting"),
    numberParameter("far_depth", T::Real, d.far_depth, "m", 0, kInf, true, true,
                    "ground_plane: depth of rays above the horizon and of the ground beyond max_range "
                    "(at least max_range)"),
    numberParameter("depth_spread", T::Real, d.depth_spread, "", 0, kInf, false, true,
                    "relative std of the analytic scene's inverse depth (a basis uncertainty)"),
    numberParameter("ground_spread", T::Real, d.ground_spread, "", 0, kInf, false, true,
                    "ground_plane: depth_spread of the nodes that see the ground within max_range"),
    numberParameter("grid_cols", T::Integer, d.grid_cols, "nodes", 2, 1024, false, false,
                    "columns of the analytic basis grid"),
    numberParameter("grid_rows", T::Integer, d.grid_rows, "nodes", 2, 1024, false, false,
                    "rows of the analytic basis grid"),
  };
}

ParameterSpec cameraMountParameter(const std::string& unset)
{
  ParameterSpec mount = textParameter("camera_mount", "", {}, "[forward, left, up, pitch_down] of the camera on "
                                      "base_link; unset: " + unset);
  mount.type = ParameterType::RealList;
  mount.unit = "m, m, m, deg";
  return mount;
}

void checkAnalyticBasisConfig(const AnalyticBasisConfig& c)
{
  parseDofs(c.dofs);
  if (c.translation_model == "ground_plane" && !(c.far_depth >= c.max_range))
  {
    std::ostringstream os;
    os << "far_depth (" << c.far_depth << " m) must be at least max_range (" << c.max_range
       << " m): the ground is known to max_range, the rest of the scene starts farther";
    throw std::invalid_argument(os.str());
  }
}

BasisFlowField makeAnalyticBasis(const PinholeCamera& cam, const Eigen::Isometry3d& T_bc, const AnalyticBasisConfig& c,
                                 const std::string& source)
{
  checkAnalyticBasisConfig(c);
  const bool ground = c.translation_model == "ground_plane";
  // The start's scene: the ground to far_depth, the rest of the scene at far_depth. Where the
  // mounting knows the depth, within max_range, the nodes get ground_spread.
  const auto rho = ground ? groundPlaneInverseDepth(cam, T_bc, c.far_depth) : constantInverseDepth(c.assumed_depth);
  BasisFlowField basis = BasisFlowField::analytic(cam, T_bc, parseDofs(c.dofs), c.grid_cols, c.grid_rows, rho,
                                                  "analytic, " + c.translation_model + " (" + source + ")");
  if (c.depth_spread > 0.0)  // the scene's depth is not known: its uncertainty weighs the pixels
  {
    basis.translation_rel_var.assign(static_cast<size_t>(c.grid_cols) * c.grid_rows,
                                     static_cast<float>(c.depth_spread * c.depth_spread));
    if (ground)  // but the ground's is, near the robot
      for (int j = 0; j < c.grid_rows; ++j)
        for (int i = 0; i < c.grid_cols; ++i)
          if (rho(basis.nodeX(i), basis.nodeY(j)) > 1.0 / c.max_range)
            basis.translation_rel_var[static_cast<size_t>(j) * c.grid_cols + i] =
                static_cast<float>(c.ground_spread * c.ground_spread);
  }
  return basis;
}
}  // namespace hfr_egomotion
