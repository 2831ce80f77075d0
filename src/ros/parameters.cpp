#include "parameters.h"

#include <limits>

#include <ros/console.h>

namespace hfr_egomotion
{
namespace
{
const double kInf = std::numeric_limits<double>::infinity();

ParameterSpec spec(const std::string& name, ParameterType type, const std::string& def, const std::string& unit,
                   double lo, double hi, bool lo_open, bool hi_open, const std::string& what)
{
  ParameterSpec p;
  p.name = name;
  p.type = type;
  p.default_value = def;
  p.unit = unit;
  p.min = lo;
  p.max = hi;
  p.min_open = lo_open;
  p.max_open = hi_open;
  p.description = what;
  return p;
}

ParameterSpec text(const std::string& name, const std::string& def, std::vector<std::string> choices,
                   const std::string& what)
{
  ParameterSpec p = spec(name, ParameterType::Text, def, "", 0, 0, false, false, what);
  p.choices = std::move(choices);
  return p;
}

ParameterSpec flag(const std::string& name, bool def, const std::string& what)
{
  return spec(name, ParameterType::Boolean, def ? "true" : "false", "", 0, 1, false, false, what);
}

// Diagnostics' expected rate window, shared by both nodelets.
void addRates(std::vector<ParameterSpec>& t)
{
  t.push_back(spec("expected_min_rate", ParameterType::Real, "1", "Hz", 0, kInf, true, true,
                   "diagnostics warn below this input and output rate"));
  t.push_back(spec("expected_max_rate", ParameterType::Real, "1000", "Hz", 0, kInf, true, true,
                   "diagnostics warn above this rate (at least expected_min_rate)"));
  t.push_back(flag("debug_pointers", false, "publish each message's address (tests of zero-copy)"));
}
}  // namespace

const std::vector<ParameterSpec>& egomotionNodeletParameters()
{
  static const std::vector<ParameterSpec> table = [] {
    std::vector<ParameterSpec> t;
    t.push_back(text("basis_file", "", {}, "basis flow file (learn_basis, make_basis); empty: analytic bases"));
    t.push_back(text("dofs", "6dof", {}, "estimated DOF of base_link: pioneer (vx, wy, wz), 6dof, or a list such as vx,wz"));
    t.push_back(text("translation_model", "constant_depth", { "constant_depth", "ground_plane" },
                     "scene of the analytic translational basis"));
    t.push_back(spec("assumed_depth", ParameterType::Real, "2", "m", 0, kInf, true, true,
                     "depth of the constant_depth scene"));
    t.push_back(spec("max_range", ParameterType::Real, "10", "m", 0, kInf, true, true,
                     "ground_plane: how far rays above the horizon see"));
    t.push_back(spec("depth_spread", ParameterType::Real, "0", "", 0, kInf, false, true,
                     "relative std of the analytic scene's inverse depth (a basis uncertainty)"));
    t.push_back(spec("grid_cols", ParameterType::Integer, "33", "nodes", 2, 1024, false, false,
                     "columns of the analytic basis grid"));
    t.push_back(spec("grid_rows", ParameterType::Integer, "33", "nodes", 2, 1024, false, false,
                     "rows of the analytic basis grid"));
    t.push_back(spec("camera_mount", ParameterType::RealList, "", "m, m, m, deg", 0, 0, false, false,
                     "[forward, left, up, pitch_down] of the camera on base_link; unset: from tf"));
    t.push_back(text("base_frame", "base_link", {}, "the robot's frame (REP 105): the twist's frame"));
    t.push_back(text("odom_frame", "odom", {}, "the odometry's frame"));
    t.push_back(flag("publish_tf", true, "broadcast odom_frame -> base_frame"));
    t.push_back(spec("path_max_poses", ParameterType::Integer, "1000", "poses", 0, 1e9, false, false,
                     "poses kept in egomotion/path (0: no path)"));
    addRates(t);
    for (const auto& group : { pipelineParameters(), motionBoundParameters(), estimatorParameters() })
      t.insert(t.end(), group.begin(), group.end());
    return t;
  }();
  return table;
}

const std::vector<ParameterSpec>& gradientNodeletParameters()
{
  static const std::vector<ParameterSpec> table = [] {
    std::vector<ParameterSpec> t;
    t.push_back(spec("downsample", ParameterType::Integer, "1", "", 1, 8, false, false,
                     "integer reduction of the camera image before the pyramid"));
    t.push_back(spec("pyramid_levels", ParameterType::Integer, "2", "levels", 1, 6, false, false,
                     "levels built; must cover the estimator's schedule"));
    t.push_back(spec("first_gradient_level", ParameterType::Integer, "0", "", 0, 5, false, false,
                     "images and gradients from this level on (below pyramid_levels; the schedule's finest level)"));
    t.push_back(flag("rectify", false, "undistort with camera_info's D, R, P before the gradients"));
    addRates(t);
    return t;
  }();
  return table;
}

void warnUnknownParameters(const ros::NodeHandle& pnh, const std::vector<ParameterSpec>& table, const std::string& who)
{
  std::vector<std::string> names;
  if (!pnh.getParamNames(names))
    return;
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& n : names)
  {
    if (n.compare(0, prefix.size(), prefix) != 0)
      continue;
    const std::string key = n.substr(prefix.size());
    if (key.find('/') != std::string::npos)
      continue;  // a sub-namespace (another node's)
    if (!findParameter(table, key))
      ROS_WARN_STREAM("hfr_egomotion " << who << ": unknown parameter ~" << key << " (ignored; doc/ros_api.md "
                                       "lists the parameters)");
  }
}
}  // namespace hfr_egomotion
