/// @file evaluation.h
/// @brief Scoring estimates against ground truth, covariance calibration, and a small JSON
/// writer for summaries.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hfr_egomotion/basis_flow.h"
#include "hfr_egomotion/geometry.h"

namespace hfr_egomotion
{
/// One estimated frame next to its ground truth.
struct FrameResult
{
  double dt = 0.0;              ///< frame interval, s
  Eigen::VectorXd y;            ///< K, estimated per-frame motion
  Eigen::MatrixXd information;  ///< K×K, estimator information (data + prior)
  Eigen::MatrixXd covariance;   ///< K×K, as published
  Vector6d truth = Vector6d::Zero();  ///< ground-truth per-frame motion, all six DOF
  bool valid = false;
  double ms = 0.0;              ///< processing time of the frame
};

/// Accuracy and consistency figures of a run (keys documented in the README).
struct Summary
{
  int frames = 0;
  int valid_frames = 0;
  double rotation_rate_rmse_rel = -1.0;     ///< −1 when no rotational DOF is estimated
  double forward_velocity_rmse_rel = -1.0;  ///< −1 when vx is not estimated
  double nees_per_dof_mean = 0.0;           ///< mean over frames of eᵀΣ⁻¹e / K
  std::vector<double> nees_by_dof;          ///< mean of e_d² / Σ_dd per DOF
  std::vector<double> rmse_by_dof;          ///< RMS velocity error per DOF (m/s, rad/s)
  std::vector<double> rms_truth_by_dof;     ///< RMS ground-truth velocity per DOF
  double ms_per_frame_median = 0.0;
};

/// Scores `results` (valid frames only for accuracy and NEES).
Summary summarize(const std::vector<FrameResult>& results, const std::vector<Dof>& dofs);

/// Ground truth restricted to the estimated DOF.
Eigen::VectorXd truthOnDofs(const Vector6d& truth, const std::vector<Dof>& dofs);

/// Fits the covariance model to estimation errors on a calibration sequence: per DOF a
/// non-negative least-squares fit of e_d² against (P_dd, y_1², …, y_K², 1), P = information⁻¹,
/// then one common factor making the mean NEES 1. Needs at least 20 valid frames.
CovarianceModel calibrateCovariance(const std::vector<FrameResult>& results, const std::vector<Dof>& dofs,
                                    const std::string& source);

/// Minimal JSON object writer (numbers, strings, number arrays, nested objects).
class JsonObject
{
public:
  JsonObject& set(const std::string& key, double v);
  JsonObject& set(const std::string& key, int v);
  JsonObject& set(const std::string& key, const std::string& v);
  JsonObject& set(const std::string& key, const char* v);
  JsonObject& set(const std::string& key, const std::vector<double>& v);
  JsonObject& set(const std::string& key, const std::vector<std::string>& v);
  JsonObject& set(const std::string& key, const JsonObject& v);
  void write(std::ostream& os, int indent = 0) const;
  std::string str() const;

private:
  std::vector<std::pair<std::string, std::string>> items_;  // key, serialised value
};

/// Summary as JSON with the documented keys.
JsonObject toJson(const Summary& s, const std::vector<Dof>& dofs);

}  // namespace hfr_egomotion
