// The moment accumulation's per-row pass for AVX-512F (sixteen floats); built with -mavx512f
// and called only when the CPU reports it (simd.h).
#define HFR_MOMENT_LANES 16
#define HFR_MOMENT_NAMESPACE avx512
#include "moment_kernel.inc"
