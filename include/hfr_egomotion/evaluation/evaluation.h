/// @file evaluation.h
/// @brief Scoring estimates against ground truth, covariance calibration, and a small JSON
/// writer for summaries.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/geometry.h"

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

/// Relative camera motion estimated from a frame pair.
struct PairMotion
{
  bool ok = false;                                      ///< false: the method found no answer
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();      ///< orientation of cur in prev (optical)
  Eigen::Vector3d t = Eigen::Vector3d::Zero();          ///< position of cur in prev (optical)
  bool metric = false;                                  ///< t in metres; else a unit direction
  int support = 0;                                      ///< inliers, tracks or pixels behind it
};

/// One method's figures over a set of frame pairs (keys of `scripts/evaluate`'s JSON, README).
struct PairScores
{
  int frames = 0;                        ///< pairs scored
  int failures = 0;                      ///< pairs without an answer (scored as no motion)
  double rotation_error_deg_median = 0.0;
  double rotation_error_deg_mean = 0.0;
  double rotation_error_deg_rmse = 0.0;
  double rotation_fail_fraction = 0.0;   ///< share of pairs above 1°
  double translation_direction_deg_median = -1.0;  ///< −1: no pair qualifies
  double translation_rmse_mm = -1.0;     ///< −1: the method has no metric translation
  /// RMS error of the forward translation (the optical axis) over its true RMS: the metric
  /// speed's relative error; −1 as translation_rmse_mm.
  double forward_velocity_rmse_rel = -1.0;
  double ms_per_frame_median = 0.0;
};

/// Rotation error (degrees) of an estimated relative rotation: angle of R_estᵀ R_gt.
double rotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt);

/// Angle (degrees) between an estimated and the true translation; 90 when the estimate is zero
/// (no direction).
double directionErrorDeg(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt);

/// Scores `est[i]` against ground truth `truth[i]` (T_prev_cur, optical frame). The direction
/// is scored on the pairs whose true translation is at least `min_translation_m`; metric
/// translation only when every answered pair is metric (or the method is `always_metric`,
/// such as zero motion). A failed pair counts as the identity.
PairScores scorePairs(const std::vector<PairMotion>& est, const std::vector<Eigen::Isometry3d>& truth,
                      const std::vector<double>& ms, double min_translation_m = 0.005,
                      bool always_metric = false);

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

/// The median of `v` (the upper one of an even count), or `empty` when `v` has no element.
double medianOf(std::vector<double> v, double empty);

/// Summary as JSON with the documented keys.
JsonObject toJson(const Summary& s, const std::vector<Dof>& dofs);
JsonObject toJson(const PairScores& s);

}  // namespace hfr_egomotion
