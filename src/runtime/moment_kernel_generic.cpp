// The moment accumulation's per-row pass for the architecture's baseline vectors (four floats:
// SSE2 on x86-64, NEON on ARM); the library's flags, no -m option.
#define HFR_MOMENT_LANES 4
#define HFR_MOMENT_NAMESPACE generic
#include "moment_kernel.inc"
