// Reading ROS parameters against the nodelets' parameter tables.
#pragma once

#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "hfr_egomotion/ros/parameter_tables.h"
#include "ros_common.h"

namespace hfr_egomotion
{
/// Reads ~name (readParam: its type is checked) and checks the value against its entry of
/// `table`; throws std::invalid_argument naming the parameter when either fails. Returns
/// whether the parameter was set.
template <typename T>
bool readChecked(const ros::NodeHandle& pnh, const std::vector<ParameterSpec>& table, const std::string& name, T& out)
{
  const ParameterSpec* p = findParameter(table, name);
  if (!p)
    throw std::logic_error("parameter '" + name + "' is not in the table");
  const bool set = readParam(pnh, name, out);
  std::string bad;
  if constexpr (std::is_same<T, std::string>::value)
    bad = p->checkText(out);
  else
    bad = p->check(static_cast<double>(out));
  if (!bad.empty())
    throw std::invalid_argument("~" + bad);
  return set;
}

/// Warns (once, at start) about each parameter in pnh's namespace that `table` does not
/// know: a misspelt name would otherwise be ignored.
void warnUnknownParameters(const ros::NodeHandle& pnh, const std::vector<ParameterSpec>& table, const std::string& who);
}  // namespace hfr_egomotion
