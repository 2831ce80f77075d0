#include "hfr_egomotion/evaluation/evaluation.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace hfr_egomotion
{
Eigen::VectorXd truthOnDofs(const Vector6d& truth, const std::vector<Dof>& dofs)
{
  Eigen::VectorXd t(static_cast<int>(dofs.size()));
  for (size_t d = 0; d < dofs.size(); ++d)
    t[static_cast<int>(d)] = truth[static_cast<int>(dofs[d])];
  return t;
}

Summary summarize(const std::vector<FrameResult>& results, const std::vector<Dof>& dofs)
{
  const int k = static_cast<int>(dofs.size());
  Summary s;
  s.frames = static_cast<int>(results.size());
  std::vector<double> se(static_cast<size_t>(k), 0.0), st(static_cast<size_t>(k), 0.0), nd(static_cast<size_t>(k), 0.0);
  double nees = 0.0;
  std::vector<double> ms;
  for (const auto& r : results)
  {
    ms.push_back(r.ms);
    if (!r.valid || !(r.dt > 0.0))
      continue;
    ++s.valid_frames;
    const Eigen::VectorXd t = truthOnDofs(r.truth, dofs);
    const Eigen::VectorXd e = r.y - t;
    nees += e.dot(r.covariance.ldlt().solve(e)) / k;
    for (int d = 0; d < k; ++d)
    {
      se[static_cast<size_t>(d)] += e[d] * e[d] / (r.dt * r.dt);
      st[static_cast<size_t>(d)] += t[d] * t[d] / (r.dt * r.dt);
      nd[static_cast<size_t>(d)] += e[d] * e[d] / r.covariance(d, d);
    }
  }
  const double n = std::max(1, s.valid_frames);
  double rot_e = 0, rot_t = 0, fwd_e = 0, fwd_t = 0;
  bool has_rot = false, has_fwd = false;
  for (int d = 0; d < k; ++d)
  {
    const size_t i = static_cast<size_t>(d);
    s.rmse_by_dof.push_back(std::sqrt(se[i] / n));
    s.rms_truth_by_dof.push_back(std::sqrt(st[i] / n));
    s.nees_by_dof.push_back(nd[i] / n);
    if (!isTranslation(dofs[i]))
    {
      has_rot = true;
      rot_e += se[i];
      rot_t += st[i];
    }
    if (dofs[i] == Dof::Vx)
    {
      has_fwd = true;
      fwd_e += se[i];
      fwd_t += st[i];
    }
  }
  if (has_rot && rot_t > 0.0)
    s.rotation_rate_rmse_rel = std::sqrt(rot_e / rot_t);
  if (has_fwd && fwd_t > 0.0)
    s.forward_velocity_rmse_rel = std::sqrt(fwd_e / fwd_t);
  s.nees_per_dof_mean = nees / n;
  if (!ms.empty())
  {
    std::nth_element(ms.begin(), ms.begin() + static_cast<long>(ms.size() / 2), ms.end());
    s.ms_per_frame_median = ms[ms.size() / 2];
  }
  return s;
}

namespace
{
// Non-negative least squares min ‖A x − b‖² by cyclic coordinate descent on normalised columns.
Eigen::VectorXd nnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b)
{
  const int m = static_cast<int>(A.cols());
  Eigen::VectorXd scale(m);
  for (int j = 0; j < m; ++j)
    scale[j] = std::max(A.col(j).norm(), 1e-300);
  const Eigen::MatrixXd An = A * scale.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd G = An.transpose() * An;
  const Eigen::VectorXd c = An.transpose() * b;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
  for (int sweep = 0; sweep < 2000; ++sweep)
  {
    double change = 0.0;
    for (int j = 0; j < m; ++j)
    {
      if (G(j, j) <= 0.0)
        continue;
      const double r = c[j] - G.row(j).dot(x) + G(j, j) * x[j];
      const double nx = std::max(0.0, r / G(j, j));
      change = std::max(change, std::abs(nx - x[j]));
      x[j] = nx;
    }
    if (change < 1e-12)
      break;
  }
  return x.cwiseProduct(scale.cwiseInverse());
}
}  // namespace

CovarianceModel calibrateCovariance(const std::vector<FrameResult>& results, const std::vector<Dof>& dofs,
                                    const std::string& source)
{
  const int k = static_cast<int>(dofs.size());
  std::vector<const FrameResult*> use;
  for (const auto& r : results)
    if (r.valid)
      use.push_back(&r);
  if (use.size() < 20)
    throw std::runtime_error("covariance calibration needs at least 20 valid frames, got " + std::to_string(use.size()));
  const int n = static_cast<int>(use.size());
  CovarianceModel m = CovarianceModel::defaults(k);
  m.source = source;
  std::vector<Eigen::MatrixXd> P(use.size());
  for (int f = 0; f < n; ++f)
    P[static_cast<size_t>(f)] = use[static_cast<size_t>(f)]->information.inverse();
  for (int d = 0; d < k; ++d)
  {
    Eigen::MatrixXd A(n, k + 2);
    Eigen::VectorXd b(n);
    for (int f = 0; f < n; ++f)
    {
      const FrameResult& r = *use[static_cast<size_t>(f)];
      const double e = r.y[d] - r.truth[static_cast<int>(dofs[static_cast<size_t>(d)])];
      A(f, 0) = P[static_cast<size_t>(f)](d, d);
      for (int j = 0; j < k; ++j)
        A(f, 1 + j) = r.y[j] * r.y[j];
      A(f, k + 1) = 1.0;
      b[f] = e * e;
    }
    const Eigen::VectorXd x = nnls(A, b);
    // Keep the data term no smaller than the raw information says (correlation only inflates).
    m.hessian_scale[d] = std::max(1.0, x[0]);
    for (int j = 0; j < k; ++j)
      m.motion_coeff(d, j) = x[1 + j];
    m.floor[d] = std::max(x[k + 1], 1e-14);
  }
  // One common factor so that the full NEES (with correlations) averages to one.
  double nees = 0.0;
  for (int f = 0; f < n; ++f)
  {
    const FrameResult& r = *use[static_cast<size_t>(f)];
    const Eigen::VectorXd e = r.y - truthOnDofs(r.truth, dofs);
    nees += e.dot(m.covariance(r.information, r.y).ldlt().solve(e)) / k;
  }
  const double c = nees / n;
  m.hessian_scale *= c;
  m.motion_coeff *= c;
  m.floor *= c;
  return m;
}

// --------------------------------------------------------------------------------- JSON

namespace
{
std::string quote(const std::string& s)
{
  std::string o = "\"";
  for (char ch : s)
  {
    if (ch == '"' || ch == '\\')
      o += '\\';
    if (ch == '\n')
    {
      o += "\\n";
      continue;
    }
    o += ch;
  }
  return o + "\"";
}

std::string number(double v)
{
  if (!std::isfinite(v))
    return "null";
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}
}  // namespace

JsonObject& JsonObject::set(const std::string& key, double v)
{
  items_.emplace_back(key, number(v));
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, int v)
{
  items_.emplace_back(key, std::to_string(v));
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, const std::string& v)
{
  items_.emplace_back(key, quote(v));
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, const char* v)
{
  return set(key, std::string(v));
}

JsonObject& JsonObject::set(const std::string& key, const std::vector<double>& v)
{
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i)
    s += (i ? ", " : "") + number(v[i]);
  items_.emplace_back(key, s + "]");
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, const std::vector<std::string>& v)
{
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i)
    s += (i ? ", " : "") + quote(v[i]);
  items_.emplace_back(key, s + "]");
  return *this;
}

JsonObject& JsonObject::set(const std::string& key, const JsonObject& v)
{
  std::ostringstream os;
  v.write(os, 0);
  items_.emplace_back(key, os.str());
  return *this;
}

void JsonObject::write(std::ostream& os, int indent) const
{
  const std::string pad(static_cast<size_t>(2 * indent), ' ');
  os << "{\n";
  for (size_t i = 0; i < items_.size(); ++i)
  {
    // Nested objects are serialised at indent 0; shift their lines to this depth.
    std::string v = items_[i].second;
    std::string out;
    for (char ch : v)
    {
      out += ch;
      if (ch == '\n')
        out += pad + "  ";
    }
    os << pad << "  " << quote(items_[i].first) << ": " << out << (i + 1 < items_.size() ? ",\n" : "\n");
  }
  os << pad << "}";
}

std::string JsonObject::str() const
{
  std::ostringstream os;
  write(os);
  os << "\n";
  return os.str();
}

JsonObject toJson(const Summary& s, const std::vector<Dof>& dofs)
{
  std::vector<std::string> names;
  for (Dof d : dofs)
    names.push_back(dofName(d));
  JsonObject j;
  j.set("frames", s.frames)
      .set("valid_frames", s.valid_frames)
      .set("dofs", names)
      .set("rotation_rate_rmse_rel", s.rotation_rate_rmse_rel < 0 ? NAN : s.rotation_rate_rmse_rel)
      .set("forward_velocity_rmse_rel", s.forward_velocity_rmse_rel < 0 ? NAN : s.forward_velocity_rmse_rel)
      .set("nees_per_dof_mean", s.nees_per_dof_mean)
      .set("nees_by_dof", s.nees_by_dof)
      .set("velocity_rmse_by_dof", s.rmse_by_dof)
      .set("velocity_rms_truth_by_dof", s.rms_truth_by_dof)
      .set("ms_per_frame_median", s.ms_per_frame_median);
  return j;
}

double medianOf(std::vector<double> v, double empty)
{
  if (v.empty())
    return empty;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double rotationErrorDeg(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt)
{
  return logSO3(R_est.transpose() * R_gt).norm() * 180.0 / M_PI;
}

double directionErrorDeg(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt)
{
  const double c = t_est.norm() > 0.0 && t_gt.norm() > 0.0 ? t_est.normalized().dot(t_gt.normalized()) : 0.0;
  return std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / M_PI;
}

PairScores scorePairs(const std::vector<PairMotion>& est, const std::vector<Eigen::Isometry3d>& truth,
                      const std::vector<double>& ms, double min_translation_m, bool always_metric)
{
  if (est.size() != truth.size())
    throw std::invalid_argument("scorePairs: estimates and ground truth differ in number");
  PairScores s;
  s.frames = static_cast<int>(est.size());
  std::vector<double> rot, dir;
  double rot2 = 0.0, trans2 = 0.0, forward2 = 0.0, true_forward2 = 0.0;
  bool metric = always_metric;
  int answered = 0, metric_answers = 0;
  for (size_t i = 0; i < est.size(); ++i)
  {
    const PairMotion& e = est[i];
    const Eigen::Matrix3d R = e.ok ? e.R : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d t = e.ok ? e.t : Eigen::Vector3d::Zero();
    s.failures += e.ok ? 0 : 1;
    answered += e.ok ? 1 : 0;
    metric_answers += e.ok && e.metric ? 1 : 0;
    const double r = rotationErrorDeg(R, truth[i].linear());
    rot.push_back(r);
    rot2 += r * r;
    s.rotation_error_deg_mean += r;
    s.rotation_fail_fraction += r > 1.0 ? 1.0 : 0.0;
    const Eigen::Vector3d tg = truth[i].translation();
    if (tg.norm() >= min_translation_m && !always_metric)
    {
      // A failed pair or a zero translation has no direction: scored as 90°.
      dir.push_back(directionErrorDeg(t, tg));
    }
    trans2 += (t - tg).squaredNorm();
    forward2 += (t.z() - tg.z()) * (t.z() - tg.z());
    true_forward2 += tg.z() * tg.z();
  }
  metric = metric || (answered > 0 && metric_answers == answered);
  if (s.frames > 0)
  {
    s.rotation_error_deg_median = medianOf(rot, -1.0);
    s.rotation_error_deg_mean /= s.frames;
    s.rotation_error_deg_rmse = std::sqrt(rot2 / s.frames);
    s.rotation_fail_fraction /= s.frames;
    if (!dir.empty())
      s.translation_direction_deg_median = medianOf(dir, -1.0);
    if (metric)
      s.translation_rmse_mm = 1e3 * std::sqrt(trans2 / s.frames);
    if (metric && true_forward2 > 0.0)
      s.forward_velocity_rmse_rel = std::sqrt(forward2 / true_forward2);
  }
  s.ms_per_frame_median = medianOf(ms, 0.0);
  return s;
}

JsonObject toJson(const PairScores& s)
{
  JsonObject j;
  j.set("frames", s.frames)
      .set("failures", s.failures)
      .set("rotation_error_deg_median", s.rotation_error_deg_median)
      .set("rotation_error_deg_mean", s.rotation_error_deg_mean)
      .set("rotation_error_deg_rmse", s.rotation_error_deg_rmse)
      .set("rotation_fail_fraction", s.rotation_fail_fraction)
      .set("translation_direction_deg_median",
           s.translation_direction_deg_median < 0 ? NAN : s.translation_direction_deg_median)
      .set("translation_rmse_mm", s.translation_rmse_mm < 0 ? NAN : s.translation_rmse_mm)
      .set("forward_velocity_rmse_rel", s.forward_velocity_rmse_rel < 0 ? NAN : s.forward_velocity_rmse_rel)
      .set("ms_per_frame_median", s.ms_per_frame_median);
  return j;
}

}  // namespace hfr_egomotion
