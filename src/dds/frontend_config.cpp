#include "hfr_egomotion/dds/frontend_config.h"

#include <stdexcept>

#include <opencv2/core/persistence.hpp>

namespace hfr_egomotion
{
std::vector<ParameterSpec> frontendParameters()
{
  const FrontendConfig d;
  std::vector<ParameterSpec> t;
  t.push_back(textParameter("basis_file", d.basis_file, {}, "basis flow file (learn_basis, make_basis); empty: analytic bases"));
  for (ParameterSpec& p : analyticBasisParameters(d.analytic))
    t.push_back(std::move(p));
  t.push_back(cameraMountParameter("from rt/tf_static"));
  t.push_back(textParameter("base_frame", d.base_frame, {}, "the robot's frame (REP 105): the twist's frame"));
  t.push_back(textParameter("odom_frame", d.odom_frame, {}, "the odometry's frame"));
  t.push_back(textParameter("camera", d.camera, {}, "the camera's topic prefix: rt/<camera>/image_raw and camera_info"));
  for (const auto& group : { pipelineParameters(), estimatorParameters() })
    t.insert(t.end(), group.begin(), group.end());
  return t;
}

FrontendConfig loadFrontendConfig(const std::string& path)
{
  FrontendConfig c;
  cv::FileStorage fs;
  openParameterFile(fs, path, "front end");
  const std::vector<ParameterSpec> table = frontendParameters();
  for (const auto& n : fs.root())
  {
    const std::string key = n.name();
    if (setEstimatorParameter(c.estimator, n, path))
      continue;
    const ParameterSpec* p = findParameter(table, key);
    if (!p)
      throw std::invalid_argument("unknown parameter '" + key + "' in " + path);
    if (key == "camera_mount")
    {
      if (!n.isSeq() || n.size() != 4)
        throw std::invalid_argument("camera_mount in " + path + " must be [forward, left, up, pitch_down_deg]");
      for (int i = 0; i < 4; ++i)
      {
        if (!n[i].isInt() && !n[i].isReal())
          throw std::invalid_argument("camera_mount in " + path + " must hold 4 numbers");
        c.camera_mount[i] = static_cast<double>(n[i]);
      }
      c.have_mount = true;
      continue;
    }
    std::string bad;
    if (p->type == ParameterType::Text)
    {
      if (!n.isString())
        throw std::invalid_argument(key + " in " + path + " must be a string");
      const std::string v = static_cast<std::string>(n);
      bad = p->checkText(v);
      std::string* target = key == "basis_file"          ? &c.basis_file
                            : key == "dofs"              ? &c.analytic.dofs
                            : key == "translation_model" ? &c.analytic.translation_model
                            : key == "base_frame"        ? &c.base_frame
                            : key == "odom_frame"        ? &c.odom_frame
                                                         : &c.camera;
      if (bad.empty())
        *target = v;
    }
    else
    {
      if (!(n.isInt() || (p->type == ParameterType::Real && n.isReal())))
        throw std::invalid_argument(key + " in " + path + " must be " +
                                    (p->type == ParameterType::Real ? "a number" : "an integer"));
      const double v = n.isInt() ? static_cast<double>(static_cast<int>(n)) : static_cast<double>(n);
      bad = p->check(v);
      if (bad.empty())
      {
        if (key == "grid_cols" || key == "grid_rows")
          (key == "grid_cols" ? c.analytic.grid_cols : c.analytic.grid_rows) = static_cast<int>(v);
        else
          *(key == "assumed_depth"          ? &c.analytic.assumed_depth
            : key == "max_range"            ? &c.analytic.max_range
            : key == "far_depth"            ? &c.analytic.far_depth
            : key == "depth_spread"         ? &c.analytic.depth_spread
            : key == "ground_spread"        ? &c.analytic.ground_spread
            : key == "expected_rate"        ? &c.pipeline.expected_rate
            : key == "merge_factor"         ? &c.pipeline.merge_factor
            : key == "restart_factor"       ? &c.pipeline.restart_factor
                                            : &c.pipeline.unestimated_variance) = v;
      }
    }
    if (!bad.empty())
      throw std::invalid_argument(bad + " in " + path);
  }
  checkAnalyticBasisConfig(c.analytic);  // a bad DOF list is refused here
  for (const std::string& err : { c.estimator.validate(), c.pipeline.validate() })
    if (!err.empty())
      throw std::invalid_argument("invalid parameters in " + path + ": " + err);
  return c;
}
}  // namespace hfr_egomotion
