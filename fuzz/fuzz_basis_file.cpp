// libFuzzer harness: the basis file reader. The input is written as a basis file and read by
// BasisFlowField::load, as the egomotion nodelet reads ~basis_file; a file it refuses throws
// std::exception with the reason (the nodelet reports it). Anything else is a finding. A basis
// it accepts is resampled to half size, as the nodelet does for a downsampled camera.
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "fuzz_files.h"
#include "hfr_egomotion/runtime/basis_flow.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  static const std::string path = fuzzScratchDir() + "/basis.json";
  writeFile(path, data, size);
  try
  {
    const hfr_egomotion::BasisFlowField b = hfr_egomotion::BasisFlowField::load(path);
    if (b.camera().width >= 2 && b.camera().height >= 2 && b.camera().width <= 1024 && b.camera().height <= 1024)
      b.resampled(2);
  }
  catch (const std::exception&)
  {
  }
  return 0;
}
