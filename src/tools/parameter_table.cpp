// parameter_table: prints the package's parameter table (doc/ros_api.md's parameters; the one
// source of names, types, defaults, units and ranges) as JSON, or one nodelet's as a Markdown
// table. test/check_configs.py checks the shipped config files against it.
#include <cmath>
#include <iostream>

#include "cli.h"
#include "hfr_egomotion/dds/frontend_config.h"
#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/ros/parameter_tables.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: parameter_table [--markdown TABLE]
  TABLE: egomotion, gradients, translational_flow, depth, dds_bridge, estimator_file, depth_file
  or frontend_file
  without options: every table as JSON {"egomotion": {NAME: {...}}, "gradients": ...,
  "estimator_file": ..., "depth_file": ...} (estimator_file: the keys of
  config/estimator_*.yaml; depth_file: those of config/depth.yaml; frontend_file: those of
  config/egomotion_dds.yaml)
)";

JsonObject json(const std::vector<ParameterSpec>& table)
{
  JsonObject out;
  for (const ParameterSpec& p : table)
  {
    JsonObject j;
    j.set("type", parameterTypeName(p.type)).set("default", p.default_value).set("unit", p.unit);
    j.set("range", p.range()).set("description", p.description).set("runtime_safe", p.runtime_safe ? 1 : 0);
    if (p.type == ParameterType::Real || p.type == ParameterType::Integer)
    {
      if (std::isfinite(p.min))
        j.set("min", p.min);
      if (std::isfinite(p.max))
        j.set("max", p.max);
      j.set("min_open", p.min_open ? 1 : 0).set("max_open", p.max_open ? 1 : 0);
    }
    if (!p.choices.empty())
      j.set("choices", p.choices);
    out.set(p.name, j);
  }
  return out;
}

void markdown(const std::vector<ParameterSpec>& table)
{
  std::cout << "| parameter | type | default | unit | range | meaning |\n|---|---|---|---|---|---|\n";
  for (const ParameterSpec& p : table)
    std::cout << "| `" << p.name << "` | " << parameterTypeName(p.type) << " | `" << p.default_value << "` | "
              << p.unit << " | " << p.range() << " | " << p.description << (p.runtime_safe ? " (reconfigurable)" : "")
              << " |\n";
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, { "markdown" }, {});
    if (args.help() || !args.positional().empty())
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const std::vector<ParameterSpec> file = estimatorParameters();
    if (args.has("markdown"))
    {
      const std::string which = args.str("markdown");
      if (which == "egomotion")
        markdown(egomotionNodeletParameters());
      else if (which == "gradients")
        markdown(gradientNodeletParameters());
      else if (which == "translational_flow")
        markdown(translationalFlowNodeletParameters());
      else if (which == "depth")
        markdown(depthMapNodeletParameters());
      else if (which == "dds_bridge")
        markdown(ddsBridgeNodeletParameters());
      else if (which == "estimator_file")
        markdown(file);
      else if (which == "depth_file")
        markdown(depthParameters());
      else if (which == "frontend_file")
        markdown(frontendParameters());
      else
        throw std::invalid_argument("--markdown takes egomotion, gradients, translational_flow, depth, dds_bridge, "
                                    "estimator_file, depth_file or frontend_file");
      return 0;
    }
    JsonObject root;
    root.set("egomotion", json(egomotionNodeletParameters()))
        .set("gradients", json(gradientNodeletParameters()))
        .set("translational_flow", json(translationalFlowNodeletParameters()))
        .set("depth", json(depthMapNodeletParameters()))
        .set("dds_bridge", json(ddsBridgeNodeletParameters()))
        .set("estimator_file", json(file))
        .set("depth_file", json(depthParameters()))
        .set("frontend_file", json(frontendParameters()));
    root.write(std::cout);
    std::cout << "\n";
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "parameter_table: " << e.what() << "\n";
    return 1;
  }
}
