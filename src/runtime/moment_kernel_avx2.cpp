// The moment accumulation's per-row pass for AVX2 with FMA (eight floats); built with
// -mavx2 -mfma and called only when the CPU reports both (simd.h).
#define HFR_MOMENT_LANES 8
#define HFR_MOMENT_NAMESPACE avx2
#include "moment_kernel.inc"
