#include "parameters.h"

#include <limits>

#include <ros/console.h>

#include "hfr_egomotion/runtime/analytic_basis.h"

namespace hfr_egomotion
{
namespace
{
const double kInf = std::numeric_limits<double>::infinity();

// Diagnostics' expected rate window, shared by both nodelets.
void addRates(std::vector<ParameterSpec>& t)
{
  t.push_back(numberParameter("expected_min_rate", ParameterType::Real, 1.0, "Hz", 0, kInf, true, true,
                              "diagnostics warn below this input and output rate"));
  t.push_back(numberParameter("expected_max_rate", ParameterType::Real, 1000.0, "Hz", 0, kInf, true, true,
                              "diagnostics warn above this rate (at least expected_min_rate)"));
  t.push_back(flagParameter("debug_pointers", false, "publish each message's address (tests of zero-copy)"));
}
}  // namespace

const std::vector<ParameterSpec>& egomotionNodeletParameters()
{
  static const std::vector<ParameterSpec> table = [] {
    std::vector<ParameterSpec> t;
    t.push_back(textParameter("basis_file", "", {}, "basis flow file (learn_basis, make_basis); empty: analytic bases"));
    for (ParameterSpec& p : analyticBasisParameters())
      t.push_back(std::move(p));
    t.push_back(cameraMountParameter("from tf"));
    t.push_back(textParameter("base_frame", "base_link", {}, "the robot's frame (REP 105): the twist's frame"));
    t.push_back(textParameter("odom_frame", "odom", {}, "the odometry's frame"));
    t.push_back(flagParameter("publish_tf", true, "broadcast odom_frame -> base_frame"));
    t.push_back(numberParameter("path_max_poses", ParameterType::Integer, 1000, "poses", 0, 1e9, false, false,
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
    t.push_back(numberParameter("downsample", ParameterType::Integer, 1, "", 1, 8, false, false,
                     "integer reduction of the camera image before the pyramid"));
    t.push_back(numberParameter("pyramid_levels", ParameterType::Integer, 2, "levels", 1, 6, false, false,
                     "levels built; must cover the estimator's schedule"));
    t.push_back(numberParameter("first_gradient_level", ParameterType::Integer, 0, "", 0, 5, false, false,
                     "images and gradients from this level on (below pyramid_levels; the schedule's finest level)"));
    t.push_back(flagParameter("rectify", false, "undistort with camera_info's D, R, P before the gradients"));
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
