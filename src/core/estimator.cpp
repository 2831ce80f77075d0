#include "hfr_egomotion/estimator.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace hfr_egomotion
{
int EstimatorConfig::pyramidLevels() const
{
  int m = 0;
  for (const auto& s : schedule)
    m = std::max(m, s.level);
  return m + 1;
}

std::string EstimatorConfig::validate() const
{
  std::ostringstream os;
  if (!(sigma_intensity > 0.0) || !std::isfinite(sigma_intensity))
    os << "sigma_intensity must be > 0; ";
  if (!(sigma_flow_px >= 0.0) || !std::isfinite(sigma_flow_px))
    os << "sigma_flow_px must be >= 0; ";
  if (schedule.empty())
    os << "the level schedule is empty; ";
  for (size_t i = 0; i < schedule.size(); ++i)
  {
    if (schedule[i].level < 0 || schedule[i].level > 6 || schedule[i].iterations < 1 || schedule[i].iterations > 50)
      os << "schedule entry " << i << " needs level in [0, 6] and iterations in [1, 50]; ";
    if (i > 0 && schedule[i].level > schedule[i - 1].level)
      os << "the schedule must go from coarse to fine; ";
  }
  if (!(prior_sigma_translation > 0.0) || !(prior_sigma_rotation > 0.0))
    os << "prior sigmas must be > 0; ";
  if (border_px < 1)
    os << "border_px must be >= 1; ";
  if (!(min_textured_fraction >= 0.0 && min_textured_fraction <= 1.0))
    os << "min_textured_fraction must be in [0, 1]; ";
  if (!(max_condition > 1.0))
    os << "max_condition must be > 1; ";
  return os.str();
}

EgomotionEstimator::EgomotionEstimator(BasisFlowField basis, EstimatorConfig config)
  : basis_(std::move(basis)), config_(std::move(config))
{
  const std::string err = config_.validate();
  if (!err.empty())
  {
    throw std::invalid_argument("invalid estimator configuration: " + err);
  }
  const int levels = config_.pyramidLevels();
  if ((basis_.imageWidth() >> (levels - 1)) < 8 || (basis_.imageHeight() >> (levels - 1)) < 8)
  {
    throw std::invalid_argument("pyramid too deep for a " + std::to_string(basis_.imageWidth()) + "x" +
                                std::to_string(basis_.imageHeight()) + " image");
  }
  level_basis_.resize(static_cast<size_t>(levels));
  level_relvar_.resize(static_cast<size_t>(levels));
  level_size_.resize(static_cast<size_t>(levels));
  for (int l = 0; l < levels; ++l)
  {
    int w = 0, h = 0;
    basis_.sampleLevel(l, level_basis_[static_cast<size_t>(l)], w, h);
    level_size_[static_cast<size_t>(l)] = cv::Size(w, h);
    if (!basis_.translation_rel_var.empty())
    {
      auto& rv = level_relvar_[static_cast<size_t>(l)];
      rv.resize(static_cast<size_t>(w) * h);
      const double s = std::ldexp(1.0, l);
      for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c)
          rv[static_cast<size_t>(r) * w + c] = basis_.sampleRelVar((c + 0.5) * s - 0.5, (r + 0.5) * s - 0.5);
    }
  }
  const int k = basis_.numDofs();
  for (int d = 0; d < k; ++d)
    if (isTranslation(basis_.dofs()[static_cast<size_t>(d)]))
      translation_dofs_.push_back(d);
  prior_info_ = Eigen::MatrixXd::Zero(k, k);
  for (int d = 0; d < k; ++d)
  {
    const double s = isTranslation(basis_.dofs()[static_cast<size_t>(d)]) ? config_.prior_sigma_translation
                                                                          : config_.prior_sigma_rotation;
    prior_info_(d, d) = 1.0 / (s * s);
  }
}

void EgomotionEstimator::accumulate(int level, const PyramidLevel& prev, const PyramidLevel& cur,
                                    const Eigen::VectorXd& y, Accumulation& acc) const
{
  const int k = basis_.numDofs();
  const int k2 = 2 * k;
  const cv::Size sz = level_size_[static_cast<size_t>(level)];
  const float* W = level_basis_[static_cast<size_t>(level)].data();
  const std::vector<float>& relvar = level_relvar_[static_cast<size_t>(level)];
  const float* RV = relvar.empty() ? nullptr : relvar.data();
  const double s = std::ldexp(1.0, -level);
  const double su2 = config_.sigma_flow_px * config_.sigma_flow_px * s * s;  // Σu in this level's px²
  const double si2 = config_.sigma_intensity * config_.sigma_intensity;
  const double tex2 = config_.texture_gradient * config_.texture_gradient;
  const int B = config_.border_px;
  const float xmax = static_cast<float>(sz.width - 1), ymax = static_cast<float>(sz.height - 1);
  float yf[6];
  for (int d = 0; d < k; ++d)
    yf[d] = static_cast<float>(y[d]);

  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  int pixels = 0, textured = 0;
  double dt2 = 0.0;
  for (int r = B; r < sz.height - B; ++r)
  {
    const float* pb = prev.blurred.ptr<float>(r);
    const float* pgx = prev.gx.ptr<float>(r);
    const float* pgy = prev.gy.ptr<float>(r);
    // Row accumulators in float keep the inner loop cheap; rows are summed in double.
    Eigen::Matrix<double, 6, 6> Hr = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> br = Eigen::Matrix<double, 6, 1>::Zero();
    for (int c = B; c < sz.width - B; ++c)
    {
      const float* w = W + (static_cast<size_t>(r) * sz.width + c) * k2;
      float u = 0.f, v = 0.f;
      for (int d = 0; d < k; ++d)
      {
        u += w[2 * d] * yf[d];
        v += w[2 * d + 1] * yf[d];
      }
      const float xs = c + u, ys = r + v;
      if (!(xs >= 0.f && xs <= xmax && ys >= 0.f && ys <= ymax))
        continue;
      // Symmetric gradient: mean of the previous frame's and the warped current frame's.
      const float gx = 0.5f * (pgx[c] + bilinear(cur.gx, xs, ys));
      const float gy = 0.5f * (pgy[c] + bilinear(cur.gy, xs, ys));
      const float dt = bilinear(cur.blurred, xs, ys) - pb[c];
      const double grad2 = static_cast<double>(gx) * gx + static_cast<double>(gy) * gy;
      double flow_var = su2;
      if (RV)
      {
        // Basis uncertainty grows with the translational flow it predicts.
        float ut = 0.f, vt = 0.f;
        for (int d : translation_dofs_)
        {
          ut += w[2 * d] * yf[d];
          vt += w[2 * d + 1] * yf[d];
        }
        flow_var += RV[static_cast<size_t>(r) * sz.width + c] * (ut * ut + vt * vt);
      }
      const double inv_j = 1.0 / (flow_var * grad2 + si2);
      double g[6];
      for (int d = 0; d < k; ++d)
        g[d] = gx * w[2 * d] + gy * w[2 * d + 1];
      for (int i = 0; i < k; ++i)
      {
        const double gi = g[i] * inv_j;
        br[i] -= gi * dt;
        for (int j = 0; j <= i; ++j)
          Hr(i, j) += gi * g[j];
      }
      ++pixels;
      textured += grad2 >= tex2 ? 1 : 0;
      dt2 += static_cast<double>(dt) * dt;
    }
    H += Hr;
    b += br;
  }
  acc.H = H.topLeftCorner(k, k).selfadjointView<Eigen::Lower>();
  acc.b = b.head(k);
  acc.pixels = pixels;
  acc.textured = textured;
  acc.dt2 = dt2;
}

MotionEstimate EgomotionEstimator::estimate(const FramePyramid& prev, const FramePyramid& cur,
                                            const Eigen::VectorXd* prior_mean)
{
  const int k = basis_.numDofs();
  const int levels = config_.pyramidLevels();
  if (prev.levels() < levels || cur.levels() < levels || !prev.compatible(cur) ||
      prev.level(0).blurred.cols != basis_.imageWidth() || prev.level(0).blurred.rows != basis_.imageHeight())
  {
    throw std::invalid_argument("frame pyramids do not match the basis image size or the schedule's levels");
  }
  const Eigen::VectorXd y0 = prior_mean ? *prior_mean : Eigen::VectorXd::Zero(k);
  Eigen::VectorXd y = y0;
  Accumulation acc;
  MotionEstimate out;
  int iterations = 0;
  for (const auto& step : config_.schedule)
  {
    for (int it = 0; it < step.iterations; ++it)
    {
      accumulate(step.level, prev.level(step.level), cur.level(step.level), y, acc);
      const Eigen::MatrixXd A = acc.H + prior_info_;
      const Eigen::VectorXd rhs = acc.b - prior_info_ * (y - y0);
      y += A.ldlt().solve(rhs);
      ++iterations;
    }
  }
  // Published figures come from the last accumulation (finest level, the estimate before its
  // last, smallest increment): a further pass would change them only at second order.
  const int finest = config_.schedule.back().level;
  out.information = acc.H + prior_info_;
  out.quality.pixels_used = acc.pixels;
  out.quality.textured_pixels = acc.textured;
  out.quality.residual_rms = acc.pixels > 0 ? std::sqrt(acc.dt2 / acc.pixels) : 0.0;
  out.quality.iterations = iterations;

  const Eigen::VectorXd d = acc.H.diagonal();
  double cond = std::numeric_limits<double>::infinity();
  if ((d.array() > 0.0).all())
  {
    const Eigen::VectorXd is = d.cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Hs = is.asDiagonal() * acc.H * is.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs, Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
    cond = lmin > 0.0 ? lmax / lmin : std::numeric_limits<double>::infinity();
  }
  out.quality.condition_number = std::isfinite(cond) ? cond : 1e300;

  const cv::Size fs = level_size_[static_cast<size_t>(finest)];
  const double textured_fraction = static_cast<double>(acc.textured) / std::max(1, fs.area());
  out.valid = true;
  if (!y.allFinite())
  {
    out.valid = false;
    out.reason = "non-finite solution";
    y = y0;
  }
  else if (textured_fraction < config_.min_textured_fraction)
  {
    out.valid = false;
    out.reason = "texture-less frame";
  }
  else if (!(cond <= config_.max_condition))
  {
    out.valid = false;
    out.reason = "ill-conditioned";
  }
  if (!out.valid)
  {
    // Flagged: fall back to the prior, whose covariance is large by construction.
    y = y0;
    out.information = prior_info_;
  }
  out.y = y;
  out.covariance = basis_.covariance_model.covariance(out.information, y);
  if (!out.covariance.allFinite())
  {
    out.covariance = prior_info_.inverse();
  }
  return out;
}

}  // namespace hfr_egomotion

#include <opencv2/core/persistence.hpp>

namespace hfr_egomotion
{
std::vector<LevelIterations> parseSchedule(const std::string& s)
{
  std::vector<LevelIterations> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
  {
    LevelIterations li;
    char extra = 0;
    if (std::sscanf(item.c_str(), " %d:%d %c", &li.level, &li.iterations, &extra) != 2)
      throw std::invalid_argument("schedule entry '" + item + "' is not LEVEL:ITERATIONS");
    out.push_back(li);
  }
  if (out.empty())
    throw std::invalid_argument("empty schedule");
  return out;
}

std::string formatSchedule(const std::vector<LevelIterations>& s)
{
  std::string o;
  for (size_t i = 0; i < s.size(); ++i)
    o += (i ? "," : "") + std::to_string(s[i].level) + ":" + std::to_string(s[i].iterations);
  return o;
}

EstimatorConfig loadEstimatorConfig(const std::string& path)
{
  EstimatorConfig c;
  cv::FileStorage fs;
  try
  {
    if (!fs.open(path, cv::FileStorage::READ))
      throw std::invalid_argument("cannot read estimator parameters '" + path + "'");
  }
  catch (const cv::Exception& e)
  {
    throw std::invalid_argument("estimator parameters '" + path + "' are malformed: " + e.msg);
  }
  const cv::FileNode root = fs.root();
  for (const auto& n : root)
  {
    const std::string key = n.name();
    if (key == "sigma_intensity")
      c.sigma_intensity = static_cast<double>(n);
    else if (key == "sigma_flow_px")
      c.sigma_flow_px = static_cast<double>(n);
    else if (key == "schedule")
      c.schedule = parseSchedule(static_cast<std::string>(n));
    else if (key == "prior_sigma_translation")
      c.prior_sigma_translation = static_cast<double>(n);
    else if (key == "prior_sigma_rotation")
      c.prior_sigma_rotation = static_cast<double>(n);
    else if (key == "border_px")
      c.border_px = static_cast<int>(n);
    else if (key == "min_textured_fraction")
      c.min_textured_fraction = static_cast<double>(n);
    else if (key == "texture_gradient")
      c.texture_gradient = static_cast<double>(n);
    else if (key == "max_condition")
      c.max_condition = static_cast<double>(n);
    else
      throw std::invalid_argument("unknown estimator parameter '" + key + "' in " + path);
  }
  const std::string err = c.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid estimator parameters in " + path + ": " + err);
  return c;
}
}  // namespace hfr_egomotion
