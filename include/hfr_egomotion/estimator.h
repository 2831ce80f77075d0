/// @file estimator.h
/// @brief Direct egomotion from spatio-temporal gradients and basis flows (MAP, one K×K solve
/// per iteration, iterative warping over a pyramid schedule).
///
/// Model (DESIGN.md): Dt_i | y ~ N(−Dx_i W_i y, J_i), J_i = Σu,i |Dx_i|² + σ_I² (Σu,i isotropic:
/// the configured flow variance plus the basis's own uncertainty, rel_var_i·|u_translation,i|²);
/// with prior N(y0, Λ0⁻¹) the estimate solves (Σ g_iᵀ g_i / J_i + Λ0) y = −Σ g_iᵀ Dt_i / J_i + Λ0 y0,
/// g_i = Dx_i W_i. Iterative warping: the current frame is resampled (bilinear, floating point)
/// at x + W(x) y and the increment solved for, coarse level first.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "hfr_egomotion/basis_flow.h"
#include "hfr_egomotion/gradients.h"

namespace hfr_egomotion
{
/// Iterations at one pyramid level (0 = full resolution).
struct LevelIterations
{
  int level = 0;
  int iterations = 1;
};

/// Estimator parameters; defaults are the package's 120 Hz configuration.
struct EstimatorConfig
{
  double sigma_intensity = 0.02;    ///< σ_I, std of Dt noise, intensity in [0, 1]
  double sigma_flow_px = 1.0;       ///< √Σu, flow uncertainty of the basis, full-res pixels
  /// Schedule, coarse to fine. The finest level listed gives the published information.
  /// Default: two iterations at half resolution, the best of the schedules tried on the
  /// demo's training sequence (README) and among the cheapest.
  std::vector<LevelIterations> schedule = std::vector<LevelIterations>(1, LevelIterations{ 1, 2 });
  double prior_sigma_translation = 0.1;  ///< prior std of per-frame translation, m
  double prior_sigma_rotation = 0.1;     ///< prior std of per-frame rotation, rad
  int border_px = 2;                     ///< pixels ignored at the image border, per level
  double min_textured_fraction = 0.01;   ///< below this share of textured pixels: flagged
  double texture_gradient = 1.0 / 255.0; ///< |∇I| (intensity per pixel) counted as textured
  double max_condition = 1e7;            ///< condition number of the scaled H above which: flagged

  /// Number of pyramid levels the schedule needs.
  int pyramidLevels() const;
  /// Empty string when valid, else what is wrong.
  std::string validate() const;
};

/// Quality figures of one estimate.
struct EstimateQuality
{
  int pixels_used = 0;          ///< pixels accumulated at the finest level
  int textured_pixels = 0;      ///< pixels with |∇I| ≥ texture_gradient at the finest level
  double residual_rms = 0.0;    ///< RMS of Dt after warping by the estimate (intensity)
  double condition_number = 0.0;///< of the Jacobi-scaled data Hessian
  int iterations = 0;
};

/// One frame's estimate: per-frame motion y of base_link over the configured DOF.
struct MotionEstimate
{
  VectorK y;            ///< K, metres and radians per frame
  MatrixK covariance;   ///< K×K, consistency model applied (never zero, never NaN)
  MatrixK information;  ///< K×K, data Hessian plus prior at the finest level
  EstimateQuality quality;
  bool valid = false;           ///< false: texture-less or ill-conditioned (see reason)
  std::string reason;           ///< why the estimate is flagged; empty when valid
};

/// Estimates per-frame motion from two frame pyramids. Allocates nothing per frame. Not
/// thread-safe: one instance per thread.
class EgomotionEstimator
{
public:
  /// Throws std::invalid_argument on an invalid config.
  EgomotionEstimator(BasisFlowField basis, EstimatorConfig config);

  const BasisFlowField& basis() const { return basis_; }
  const EstimatorConfig& config() const { return config_; }

  /// Motion from `prev` to `cur`. `prior_mean` (size K) defaults to zero motion.
  MotionEstimate estimate(const FramePyramid& prev, const FramePyramid& cur,
                          const VectorK* prior_mean = nullptr);

private:
  struct Accumulation
  {
    MatrixK H;
    VectorK b;
    int pixels = 0;
    int textured = 0;
    double dt2 = 0.0;
  };
  void accumulate(int level, const PyramidLevel& prev, const PyramidLevel& cur, const VectorK& y,
                  Accumulation& acc) const;

  BasisFlowField basis_;
  EstimatorConfig config_;
  std::vector<std::vector<float>> level_basis_;  ///< per level: h·w·2K floats
  std::vector<std::vector<float>> level_relvar_; ///< per level: h·w basis uncertainty (or empty)
  std::vector<int> translation_dofs_;            ///< indices of translational DOF in y
  std::vector<cv::Size> level_size_;
  MatrixK prior_info_;
};

}  // namespace hfr_egomotion

namespace hfr_egomotion
{
/// Parses a schedule such as "1:3,0:1" (level:iterations, coarse to fine).
std::vector<LevelIterations> parseSchedule(const std::string& s);
/// Formats a schedule as parseSchedule reads it.
std::string formatSchedule(const std::vector<LevelIterations>& s);
/// Reads an estimator parameter file (YAML, keys as in config/*.yaml); unknown keys and
/// invalid values throw std::invalid_argument naming them.
EstimatorConfig loadEstimatorConfig(const std::string& path);
}  // namespace hfr_egomotion
