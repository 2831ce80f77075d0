/// @file parameter_tables.h
/// @brief The parameter tables of the chain's nodelets: their own parameters, and the
/// pipeline's and the estimator's from the runtime's table (runtime/parameters.h).
#pragma once

#include <vector>

#include "hfr_egomotion/runtime/parameters.h"

namespace hfr_egomotion
{
/// Every parameter of hfr_egomotion/EgomotionNodelet.
const std::vector<ParameterSpec>& egomotionNodeletParameters();
/// Every parameter of hfr_egomotion/GradientNodelet.
const std::vector<ParameterSpec>& gradientNodeletParameters();
/// Every parameter of hfr_egomotion/TranslationalFlowNodelet and hfr_egomotion/DepthMapNodelet
/// (the depth stages' table, depth_config.h, and their own); defined in
/// libhfr_egomotion_depth_nodelets, which links the depth library.
const std::vector<ParameterSpec>& translationalFlowNodeletParameters();
const std::vector<ParameterSpec>& depthMapNodeletParameters();
/// Every parameter of hfr_egomotion/DdsBridgeNodelet (the DDS link's table, dds_config.h, and
/// its own); defined in libhfr_egomotion_dds_nodelets, which links Fast DDS.
const std::vector<ParameterSpec>& ddsBridgeNodeletParameters();
}  // namespace hfr_egomotion
