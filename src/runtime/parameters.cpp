#include "hfr_egomotion/runtime/parameters.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/core/persistence.hpp>

namespace hfr_egomotion
{
namespace
{
std::string number(double v)
{
  if (std::isinf(v))
    return v < 0 ? "-inf" : "inf";
  // The shortest text that reads back as the same double (0.02, not 0.0200000000000000004).
  for (int digits = 6; digits <= 17; ++digits)
  {
    std::ostringstream os;
    os.precision(digits);
    os << v;
    if (std::stod(os.str()) == v)
      return os.str();
  }
  return std::to_string(v);
}

}  // namespace

ParameterSpec numberParameter(const std::string& name, ParameterType type, double def, const std::string& unit,
                              double lo, double hi, bool lo_open, bool hi_open, const std::string& what, bool safe)
{
  ParameterSpec p;
  p.name = name;
  p.type = type;
  p.default_value = number(def);
  p.unit = unit;
  p.min = lo;
  p.max = hi;
  p.min_open = lo_open;
  p.max_open = hi_open;
  p.description = what;
  p.runtime_safe = safe;
  return p;
}

ParameterSpec textParameter(const std::string& name, const std::string& def, std::vector<std::string> choices,
                            const std::string& what, bool safe)
{
  ParameterSpec p;
  p.name = name;
  p.type = ParameterType::Text;
  p.default_value = def;
  p.choices = std::move(choices);
  p.description = what;
  p.runtime_safe = safe;
  return p;
}

ParameterSpec flagParameter(const std::string& name, bool def, const std::string& what)
{
  ParameterSpec p = numberParameter(name, ParameterType::Boolean, 0.0, "", 0.0, 1.0, false, false, what);
  p.default_value = def ? "true" : "false";
  return p;
}

const char* parameterTypeName(ParameterType t)
{
  switch (t)
  {
    case ParameterType::Real:
      return "double";
    case ParameterType::Integer:
      return "int";
    case ParameterType::Boolean:
      return "bool";
    case ParameterType::Text:
      return "string";
    case ParameterType::RealList:
      return "double[]";
  }
  return "?";
}

std::string ParameterSpec::range() const
{
  if (type == ParameterType::Boolean)
    return "true or false";
  if (type == ParameterType::RealList)
    return "";
  if (type == ParameterType::Text)
  {
    std::string s;
    for (const std::string& c : choices)
      s += (s.empty() ? "one of " : ", ") + c;
    return s;
  }
  return std::string(min_open ? "(" : "[") + number(min) + ", " + number(max) + (max_open ? ")" : "]");
}

std::string ParameterSpec::check(double v) const
{
  const bool whole = std::isfinite(v) && v == std::floor(v);
  if (type == ParameterType::Text || type == ParameterType::RealList)
    return name + " must be a " + parameterTypeName(type);
  if (type == ParameterType::Boolean)
    return v == 0.0 || v == 1.0 ? "" : name + " must be true or false";
  if (type == ParameterType::Integer && !whole)
    return name + " must be an integer, got " + number(v);
  const bool in = std::isfinite(v) && (min_open ? v > min : v >= min) && (max_open ? v < max : v <= max);
  return in ? "" : name + " = " + number(v) + " is outside " + range();
}

std::string ParameterSpec::checkText(const std::string& v) const
{
  if (type != ParameterType::Text)
    return name + " must be a " + parameterTypeName(type) + ", got '" + v + "'";
  if (choices.empty())
    return "";
  for (const std::string& c : choices)
    if (c == v)
      return "";
  return name + " = '" + v + "' is not " + range();
}

std::vector<ParameterSpec> estimatorParameters(const EstimatorConfig& d)
{
  std::vector<ParameterSpec> out;
  out.push_back(textParameter("schedule", formatSchedule(d.schedule), {},
                              "coarse-to-fine LEVEL:ITERATIONS,... (level 0: full resolution; levels 0-6, "
                              "iterations 1-50, coarse first)"));
  out.push_back(textParameter("loss", robustLossName(d.loss), { "l2", "cauchy", "tukey" },
                              "robust loss on the normalised brightness residual", true));
  out.push_back(textParameter("accumulation", d.moment_accumulation ? "moments" : "direct", { "moments", "direct" },
                              "normal equations from per-cell moments (exact for the bilinear basis) or the direct "
                              "sum"));
  for (const ConfigField& f : estimatorConfigFields())
  {
    if (f.flag)
    {
      out.push_back(flagParameter(f.name, d.*(f.flag), f.description));
      continue;
    }
    out.push_back(numberParameter(f.name, f.real ? ParameterType::Real : ParameterType::Integer,
                                  f.real ? d.*(f.real) : d.*(f.integer), f.unit, f.min, f.max, f.min_open, f.max_open,
                                  f.description, f.runtime_safe));
  }
  return out;
}

namespace
{
ParameterSpec real(const std::string& name, double def, const std::string& unit, double lo, double hi, bool lo_open,
                   bool hi_open, const std::string& what)
{
  return numberParameter(name, ParameterType::Real, def, unit, lo, hi, lo_open, hi_open, what);
}
}  // namespace

std::vector<ParameterSpec> pipelineParameters()
{
  const PipelineConfig d;
  const double inf = std::numeric_limits<double>::infinity();
  return {
    real("expected_rate", d.expected_rate, "Hz", 0.0, inf, false, true,
         "nominal frame rate of the time rules (0: the median of the last 30 frame intervals)"),
    real("merge_factor", d.merge_factor, "nominal periods", 0.0, 1.0, false, true,
         "an interval under this is merged with the next (the frame is skipped)"),
    real("restart_factor", d.restart_factor, "nominal periods", 1.0, inf, true, true,
         "an interval over this restarts the estimator instead of producing a velocity"),
    real("unestimated_variance", d.unestimated_variance, "(m/s)^2 or (rad/s)^2", 0.0, inf, true, true,
         "variance published for the DOF not estimated (their value is 0)"),
  };
}

std::vector<ParameterSpec> motionBoundParameters()
{
  const double inf = std::numeric_limits<double>::infinity();
  const MotionBounds d;
  return {
    real("max_speed", d.max_speed, "m/s", 0.0, inf, true, true,
         "motion bound: the largest speed; with min_depth and max_yaw_rate it sets the coarse-to-fine start"),
    real("max_yaw_rate", d.max_yaw_rate, "rad/s", 0.0, inf, true, true, "motion bound: the largest yaw rate"),
    real("min_depth", d.min_depth, "m", 0.0, inf, true, true,
         "motion bound: the nearest depth at the image's side edges at max_speed"),
    flagParameter("schedule_from_bounds", d.schedule_from_bounds,
                  "start the schedule as coarse as the motion bounds need at the camera's size and the lowest "
                  "frame rate (expected_rate, else expected_min_rate), within the gradient messages' levels"),
  };
}

const ParameterSpec* findParameter(const std::vector<ParameterSpec>& table, const std::string& name)
{
  for (const ParameterSpec& p : table)
    if (p.name == name)
      return &p;
  return nullptr;
}
void openParameterFile(cv::FileStorage& fs, const std::string& path, const std::string& what)
{
  try
  {
    if (!fs.open(path, cv::FileStorage::READ))
      throw std::invalid_argument("cannot read " + what + " parameters '" + path + "'");
  }
  catch (const cv::Exception& e)
  {
    throw std::invalid_argument(what + " parameters '" + path + "' are malformed: " + e.msg);
  }
}
}  // namespace hfr_egomotion
