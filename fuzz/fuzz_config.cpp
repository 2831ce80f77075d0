// libFuzzer harness: the config readers. The input's first byte picks a reader: the estimator's
// config (loadEstimatorConfig: run_sequence --config, evaluate), the depth stages' file
// (loadDepthConfig: ~depth_config, evaluate_depth) or the DDS front end's parameter file
// (loadFrontendConfig: egomotion_dds --params); the rest is the file. A file a reader refuses
// throws std::exception naming the key (strict reading); anything else is a finding, and so is
// a config it accepts whose validate() then finds wrong.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_files.h"
#include "hfr_egomotion/dds/frontend_config.h"
#include "hfr_egomotion/depth/depth_config.h"
#include "hfr_egomotion/runtime/estimator.h"

using namespace hfr_egomotion;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  if (size < 1)
    return 0;
  static const std::string path = fuzzScratchDir() + "/config.yaml";
  writeFile(path, data + 1, size - 1);
  try
  {
    switch (data[0] % 3)
    {
      case 0:
        if (!loadEstimatorConfig(path).validate().empty())
          __builtin_trap();
        break;
      case 1:
        if (!loadDepthConfig(path).validate().empty())
          __builtin_trap();
        break;
      default:
        loadFrontendConfig(path);
        break;
    }
  }
  catch (const std::exception&)
  {
  }
  return 0;
}
