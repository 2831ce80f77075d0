#include <limits>

#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/ros/parameter_tables.h"

namespace hfr_egomotion
{
namespace
{
std::vector<ParameterSpec> depthStageTable(double expected_min, double expected_max)
{
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<ParameterSpec> t = depthParameters();
  t.push_back(textParameter("depth_config", "", {},
                            "depth parameter file (config/depth.yaml); the parameters set here override it"));
  t.push_back(numberParameter("expected_min_rate", ParameterType::Real, expected_min, "Hz", 0, kInf, true, true,
                              "diagnostics warn below this output rate (the camera's rate / reference_gap)"));
  t.push_back(numberParameter("expected_max_rate", ParameterType::Real, expected_max, "Hz", 0, kInf, true, true,
                              "diagnostics warn above this rate (at least expected_min_rate)"));
  return t;
}
}  // namespace

const std::vector<ParameterSpec>& translationalFlowNodeletParameters()
{
  static const std::vector<ParameterSpec> table = depthStageTable(1.0, 1000.0);
  return table;
}

const std::vector<ParameterSpec>& depthMapNodeletParameters()
{
  static const std::vector<ParameterSpec> table = [] {
    std::vector<ParameterSpec> t = depthStageTable(1.0, 1000.0);
    t.push_back(numberParameter("voxel_leaf_size", ParameterType::Real, 0.0, "m", 0, 10, false, false,
                                "leaf of the VoxelGrid filter of depth/points_filtered (0: not published)"));
    return t;
  }();
  return table;
}
}  // namespace hfr_egomotion
