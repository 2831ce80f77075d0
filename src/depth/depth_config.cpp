#include "hfr_egomotion/depth/depth_config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/core/persistence.hpp>

namespace hfr_egomotion
{
namespace
{
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One member of DepthConfig with its table entry: exactly one member pointer is set.
struct DepthField
{
  ParameterSpec spec;
  double DepthConfig::*real = nullptr;
  int DepthConfig::*integer = nullptr;
  std::string DepthConfig::*text = nullptr;
};

std::vector<DepthField> depthFields(const DepthConfig& d)
{
  using T = ParameterType;
  std::vector<DepthField> f;
  auto real = [&f](double DepthConfig::*m, ParameterSpec s) { f.push_back({ std::move(s), m, nullptr, nullptr }); };
  auto integer = [&f](int DepthConfig::*m, ParameterSpec s) { f.push_back({ std::move(s), nullptr, m, nullptr }); };
  auto text = [&f](std::string DepthConfig::*m, ParameterSpec s) { f.push_back({ std::move(s), nullptr, nullptr, m }); };
  integer(&DepthConfig::level,
          numberParameter("level", T::Integer, d.level, "", 0, 6, false, false,
                          "pyramid level of the gradient message the depth map is computed at (it must carry "
                          "its blurred image and gradients); depth/camera_info is scaled to it"));
  text(&DepthConfig::measurement,
       textParameter("measurement", d.measurement, { "flow", "direct" },
                     "how a pixel's inverse depth is measured: flow (dense flow minus the rotational flow, "
                     "TranslationalFlowNodelet) or direct (its brightness searched along its epipolar line in "
                     "the reference frame, from its predicted depth; DepthMapNodelet reads the gradients itself)"));
  text(&DepthConfig::flow_method,
       textParameter("flow_method", d.flow_method, { "dis", "tvl1" },
                     "dense flow: dis (OpenCV DIS, real time) or tvl1 (TV-L1, about a second a frame: offline)"));
  text(&DepthConfig::dis_preset, textParameter("dis_preset", d.dis_preset, { "ultrafast", "fast", "medium" },
                                               "DIS preset (speed against accuracy)"));
  integer(&DepthConfig::dis_finest_scale,
          numberParameter("dis_finest_scale", T::Integer, d.dis_finest_scale, "", -1, 6, false, false,
                          "DIS finest scale (0: flow at every pixel of the level; -1: the preset's)"));
  integer(&DepthConfig::dis_patch_size, numberParameter("dis_patch_size", T::Integer, d.dis_patch_size, "px", -1, 64,
                                                        false, false, "DIS patch size (-1: the preset's)"));
  integer(&DepthConfig::dis_patch_stride,
          numberParameter("dis_patch_stride", T::Integer, d.dis_patch_stride, "px", -1, 64, false, false,
                          "DIS patch stride (-1: the preset's)"));
  integer(&DepthConfig::dis_refinement_iterations,
          numberParameter("dis_refinement_iterations", T::Integer, d.dis_refinement_iterations, "", -1, 100, false,
                          false, "DIS variational refinement iterations (-1: the preset's)"));
  integer(&DepthConfig::reference_gap,
          numberParameter("reference_gap", T::Integer, d.reference_gap, "frames", 1, 60, false, false,
                          "frames between the reference frame and the current one (the most, with "
                          "target_parallax_px): the map is updated against the frame that many estimates back"));
  real(&DepthConfig::target_parallax_px,
       numberParameter("target_parallax_px", T::Real, d.target_parallax_px, "px", 0, kInf, false, false,
                       "update as soon as the median translational flow is predicted to reach this (from the "
                       "last update's flow per metre of translation), at the latest every reference_gap frames; "
                       "0: every reference_gap frames"));
  real(&DepthConfig::max_update_rate,
       numberParameter("max_update_rate", T::Real, d.max_update_rate, "Hz", 0, kInf, false, false,
                       "the map is updated at most this often (the next update waits until 1/max_update_rate "
                       "has passed since the reference frame, whatever reference_gap and target_parallax_px "
                       "say): it bounds the CPU the depth stages take at any speed and frame rate; 0: no bound"));
  real(&DepthConfig::max_rotation_correction_deg,
       numberParameter("max_rotation_correction_deg", T::Real, d.max_rotation_correction_deg, "deg", 0, 10, false,
                       false,
                       "each update first corrects the motion's rotation from the dense flow (the correction that "
                       "brings the flow onto its epipolar lines), up to this angle; 0: no correction (the 30 Hz "
                       "7-Scenes files: there it made the map worse)"));
  integer(&DepthConfig::epipolar_iterations,
          numberParameter("epipolar_iterations", T::Integer, d.epipolar_iterations, "", 0, 20, false, false,
                          "each update refines the dense flow along the motion's epipolar lines: a patch of "
                          "epipolar_patch_size pixels every epipolar_patch_stride takes one inverse depth, this "
                          "many Gauss-Newton steps on the brightness from the flow's; each pixel's flow then "
                          "lies on its line (0: the dense flow as it is)"));
  integer(&DepthConfig::epipolar_patch_size,
          numberParameter("epipolar_patch_size", T::Integer, d.epipolar_patch_size, "px", 2, 32, false, false,
                          "side of the epipolar refinement's patches (level pixels)"));
  integer(&DepthConfig::epipolar_patch_stride,
          numberParameter("epipolar_patch_stride", T::Integer, d.epipolar_patch_stride, "px", 1, 32, false, false,
                          "spacing of the epipolar refinement's patches (level pixels)"));
  integer(&DepthConfig::epipolar_rotation_iterations,
          numberParameter("epipolar_rotation_iterations", T::Integer, d.epipolar_rotation_iterations, "", 0, 20,
                          false, false,
                          "before the epipolar refinement, this many Gauss-Newton steps of the motion's rotation "
                          "jointly with the inverse depths of patches every 2 epipolar_patch_size pixels, on the "
                          "brightness (the patches' unknowns eliminated); the map is updated with that rotation, "
                          "within max_rotation_correction_deg of the motion's (0: none)"));
  real(&DepthConfig::flow_sigma_px, numberParameter("flow_sigma_px", T::Real, d.flow_sigma_px, "px", 0, kInf, true,
                                                    false, "std of one component of the dense flow (level pixels)"));
  real(&DepthConfig::flow_sigma_rel,
       numberParameter("flow_sigma_rel", T::Real, d.flow_sigma_rel, "px/px", 0, kInf, false, false,
                       "the dense flow's std that grows with the translational flow, per px of it: a pixel's "
                       "flow std is sqrt(flow_sigma_px^2 + (flow_sigma_rel |flow|)^2)"));
  real(&DepthConfig::min_gradient,
       numberParameter("min_gradient", T::Real, d.min_gradient, "1/px", 0, kInf, false, false,
                       "image gradient along the epipolar line (intensity in [0, 1] per level pixel) below "
                       "which a pixel has no texture to measure"));
  real(&DepthConfig::max_epipolar_px,
       numberParameter("max_epipolar_px", T::Real, d.max_epipolar_px, "px", 0, kInf, true, false,
                       "translational flow further than this from the epipolar line is an outlier"));
  real(&DepthConfig::max_measurement_rel_std,
       numberParameter("max_measurement_rel_std", T::Real, d.max_measurement_rel_std, "", 0, kInf, true, false,
                       "a measurement of relative std above this says nothing (near the focus of "
                       "expansion, or too far): not used, counted"));
  real(&DepthConfig::process_noise,
       numberParameter("process_noise", T::Real, d.process_noise, "", 0, kInf, false, false,
                       "relative std added to each pixel's inverse depth per update"));
  real(&DepthConfig::gate_sigma, numberParameter("gate_sigma", T::Real, d.gate_sigma, "sigma", 0, kInf, true, false,
                                                 "Mahalanobis gate on a pixel's innovation"));
  integer(&DepthConfig::max_rejections,
          numberParameter("max_rejections", T::Integer, d.max_rejections, "", 1, 1000, false, false,
                          "consecutive gated-out measurements after which a pixel starts again from the "
                          "measurement (the scene moved, an occlusion)"));
  real(&DepthConfig::confident_rel_std,
       numberParameter("confident_rel_std", T::Real, d.confident_rel_std, "", 0, kInf, true, false,
                       "a pixel whose inverse depth is known to this relative std is confident: published "
                       "in depth/image and depth/points"));
  real(&DepthConfig::direct_sigma_intensity,
       numberParameter("direct_sigma_intensity", T::Real, d.direct_sigma_intensity, "", 0, kInf, true, false,
                       "direct: std of one blurred intensity (in [0, 1]) of either frame; sets each "
                       "measurement's variance with the image gradient along the epipolar line"));
  real(&DepthConfig::direct_search_px,
       numberParameter("direct_search_px", T::Real, d.direct_search_px, "px", 0, 64, true, false,
                       "direct: a pixel without a depth (or whose predicted depth does not match) is "
                       "searched along its epipolar line up to this far from its rotational position"));
  integer(&DepthConfig::direct_iterations,
          numberParameter("direct_iterations", T::Integer, d.direct_iterations, "", 1, 20, false, false,
                          "direct: Gauss-Newton steps along the epipolar line per measurement"));
  real(&DepthConfig::direct_max_residual,
       numberParameter("direct_max_residual", T::Real, d.direct_max_residual, "", 0, kInf, true, false,
                       "direct: rms photometric residual (intensity in [0, 1], mean removed) above which a "
                       "pixel has no match: an occlusion, a specularity; not measured, counted"));
  real(&DepthConfig::min_depth, numberParameter("min_depth", T::Real, d.min_depth, "m", 0, kInf, true, false,
                                                "measurements nearer than this are refused"));
  real(&DepthConfig::max_depth, numberParameter("max_depth", T::Real, d.max_depth, "m", 0, kInf, true, false,
                                                "measurements further than this are refused"));
  return f;
}

const DepthField* findField(const std::vector<DepthField>& fields, const std::string& name)
{
  const auto it = std::find_if(fields.begin(), fields.end(), [&name](const DepthField& x) { return x.spec.name == name; });
  return it == fields.end() ? nullptr : &*it;
}
}  // namespace

std::vector<ParameterSpec> depthParameters(const DepthConfig& defaults)
{
  std::vector<ParameterSpec> out;
  for (auto& f : depthFields(defaults))
    out.push_back(std::move(f.spec));
  return out;
}

std::string DepthConfig::validate() const
{
  for (const auto& f : depthFields(DepthConfig()))
  {
    const std::string bad = f.real ? f.spec.check(this->*(f.real))
                            : f.integer ? f.spec.check(this->*(f.integer))
                                        : f.spec.checkText(this->*(f.text));
    if (!bad.empty())
      return bad;
  }
  if (!(min_depth < max_depth))
    return "min_depth (" + std::to_string(min_depth) + ") must be below max_depth (" + std::to_string(max_depth) + ")";
  return "";
}

std::string setDepthParameter(DepthConfig& c, const std::string& name, double value)
{
  const auto fields = depthFields(DepthConfig());
  const DepthField* f = findField(fields, name);
  if (!f || f->text)
    return "'" + name + "' is not a numeric depth parameter";
  const std::string bad = f->spec.check(value);
  if (!bad.empty())
    return bad;
  if (f->real)
    c.*(f->real) = value;
  else
    c.*(f->integer) = static_cast<int>(value);
  return "";
}

std::string setDepthParameter(DepthConfig& c, const std::string& name, const std::string& value)
{
  const auto fields = depthFields(DepthConfig());
  const DepthField* f = findField(fields, name);
  if (!f || !f->text)
    return "'" + name + "' is not a text depth parameter";
  const std::string bad = f->spec.checkText(value);
  if (!bad.empty())
    return bad;
  c.*(f->text) = value;
  return "";
}

DepthConfig loadDepthConfig(const std::string& path)
{
  DepthConfig c;
  cv::FileStorage fs;
  openParameterFile(fs, path, "depth");
  const auto fields = depthFields(DepthConfig());
  for (const auto& n : fs.root())
  {
    const std::string key = n.name();
    const DepthField* f = findField(fields, key);
    if (!f)
      throw std::invalid_argument("unknown depth parameter '" + key + "' in " + path);
    std::string bad;
    if (f->text)
    {
      if (!n.isString())
        throw std::invalid_argument(key + " in " + path + " must be a string");
      bad = setDepthParameter(c, key, static_cast<std::string>(n));
    }
    else
    {
      if (!(n.isInt() || (f->real && n.isReal())))
        throw std::invalid_argument(key + " in " + path + " must be " + (f->real ? "a number" : "an integer"));
      bad = setDepthParameter(c, key, n.isInt() ? static_cast<double>(static_cast<int>(n)) : static_cast<double>(n));
    }
    if (!bad.empty())
      throw std::invalid_argument(bad + " in " + path);
  }
  const std::string err = c.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid depth parameters in " + path + ": " + err);
  return c;
}
}  // namespace hfr_egomotion
