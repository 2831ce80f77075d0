/// @file simd.h
/// @brief Which vector instructions the per-frame kernels use.
///
/// The per-frame kernels (the moment accumulation's per-row pass and its combination, and the
/// pyramid's blur, Sobel and 2×2 mean) are built for the architecture's baseline
/// (SSE2 on x86-64, NEON on ARM: four floats) and, on x86-64, also for AVX2 with FMA (eight)
/// and AVX-512F (sixteen). The first estimator picks the widest one the CPU reports, unless the
/// environment variable HFR_EGOMOTION_SIMD names another (sse2|neon|generic, avx2, avx512). The
/// choice is process-wide. Results agree between targets to float rounding (FMA contraction).
#pragma once

#include <string>
#include <vector>

namespace hfr_egomotion
{
/// The targets this build has and this CPU runs, narrowest first.
std::vector<std::string> availableSimdTargets();
/// The target in use.
std::string simdTarget();
/// Selects a target by name; false (nothing changed) when it is not available here.
bool setSimdTarget(const std::string& name);
}  // namespace hfr_egomotion
