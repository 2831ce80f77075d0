/// @file parameters.h
/// @brief The parameter table: name, type, default, unit, range and meaning of every parameter,
/// the one source that validation, the readers (YAML files, ROS parameters), the reconfigure
/// server and the documentation follow.
#pragma once

#include <string>
#include <vector>

#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/pipeline.h"

namespace cv
{
class FileStorage;
}

namespace hfr_egomotion
{
enum class ParameterType
{
  Real,
  Integer,
  Boolean,
  Text,
  RealList  ///< a list of numbers (e.g. camera_mount); its length is checked where it is read
};
const char* parameterTypeName(ParameterType t);

/// One parameter.
struct ParameterSpec
{
  std::string name;
  ParameterType type = ParameterType::Real;
  std::string default_value;  ///< as text ("0.02", "true", "1:2")
  std::string unit;           ///< "" for none
  double min = 0.0, max = 0.0;     ///< numbers: the range (±inf: unbounded)
  bool min_open = false, max_open = false;
  std::vector<std::string> choices;  ///< Text: the values accepted (empty: any, checked elsewhere)
  std::string description;
  bool runtime_safe = false;  ///< safe to change while running (dynamic_reconfigure)

  /// The range as text: "(0, inf)", "[1, 8]", "one of l2, cauchy, tukey", or "".
  std::string range() const;
  /// Empty when a number is acceptable (in range; whole for integers; 0 or 1 for booleans),
  /// else a message naming the parameter, the value and the range.
  std::string check(double value) const;
  /// The same for text.
  std::string checkText(const std::string& value) const;
};

/// A number (ParameterType::Real or Integer) with its default and range.
ParameterSpec numberParameter(const std::string& name, ParameterType type, double default_value,
                              const std::string& unit, double min, double max, bool min_open, bool max_open,
                              const std::string& description, bool runtime_safe = false);
/// A string, one of `choices` unless they are empty.
ParameterSpec textParameter(const std::string& name, const std::string& default_value,
                            std::vector<std::string> choices, const std::string& description,
                            bool runtime_safe = false);
/// A boolean.
ParameterSpec flagParameter(const std::string& name, bool default_value, const std::string& description);

/// The estimator's parameters (EstimatorConfig: the YAML files of config/estimator_*.yaml and
/// the egomotion nodelet's), with the defaults of `defaults`.
std::vector<ParameterSpec> estimatorParameters(const EstimatorConfig& defaults = EstimatorConfig());
/// The per-frame pipeline's time rules and twist (PipelineConfig).
std::vector<ParameterSpec> pipelineParameters();
/// The motion bounds of the scene and the robot that later stages plan with (largest image
/// motion, depth range): maximum speed and yaw rate, minimum scene depth.
std::vector<ParameterSpec> motionBoundParameters();
/// Opens a parameter file (YAML, OpenCV's FileStorage) for reading; throws std::invalid_argument
/// "cannot read WHAT parameters 'PATH'", or "WHAT parameters 'PATH' are malformed: …".
void openParameterFile(cv::FileStorage& fs, const std::string& path, const std::string& what);

/// The entry named `name`, or null.
const ParameterSpec* findParameter(const std::vector<ParameterSpec>& table, const std::string& name);
}  // namespace hfr_egomotion
