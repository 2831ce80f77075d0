/// @file scalar_kalman.h
/// @brief The scalar Kalman steps of the package's inverse-depth filters (Matthies, Kanade and
/// Szeliski 1989): the per-node filter inside the estimator (NodeDepthFilter) and the per-pixel
/// depth map (InverseDepthMap) both predict, gate and update with these, so the two cannot
/// drift apart.
#pragma once

namespace hfr_egomotion
{
namespace scalar_kalman
{
/// Predict: the variance of a state `mean` grows by a relative process noise (std `rel_std` of
/// the state per step).
template <typename T>
inline T predictVariance(T mean, T var, T rel_std)
{
  return var + rel_std * rel_std * mean * mean;
}

/// Mahalanobis gate: false when a measurement `z` of variance `r` lies more than `sigmas`
/// standard deviations of the innovation from the state (mean, var). A NaN innovation passes
/// (callers reject non-finite measurements before).
inline bool passesGate(double mean, double var, double z, double r, double sigmas)
{
  const double nu = z - mean;
  return !(nu * nu > sigmas * sigmas * (var + r));
}

/// Update: fuses a measurement `z` of variance `r` into the state (mean, var).
inline void update(double& mean, double& var, double z, double r)
{
  const double k = var / (var + r);
  mean += k * (z - mean);
  var *= 1.0 - k;
}
}  // namespace scalar_kalman
}  // namespace hfr_egomotion
