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
  prior_info_ = MatrixK::Zero(k, k);
  for (int d = 0; d < k; ++d)
  {
    const double s = isTranslation(basis_.dofs()[static_cast<size_t>(d)]) ? config_.prior_sigma_translation
                                                                          : config_.prior_sigma_rotation;
    prior_info_(d, d) = 1.0 / (s * s);
  }
}

namespace
{
// Everything one accumulation pass reads, for the K-specialised kernel below.
struct PassInput
{
  const PyramidLevel* prev;
  const PyramidLevel* cur;
  const float* W;       // h·w pixels × 2K basis values of this level
  const float* relvar;  // h·w basis uncertainty, or null
  cv::Size size;
  float su2, si2, tex2;
  int border;
  const int* trans;     // indices of translational DOF
  int ntrans;
};

struct PassOutput
{
  MatrixK H;
  VectorK b;
  int pixels = 0, textured = 0;
  double dt2 = 0.0;
};

// One pass over the pixels: warp, residual, weight, and the normal equations. K is a
// compile-time constant so the K×K updates unroll; each row is summed in float and rows in
// double, which keeps the inner loop cheap without losing precision over the image. Without
// Warp (y = 0, the first pass of a frame) every sample falls on a pixel centre, where the
// bilinear weights are (1, 0, 0, 0): the pass reads the pixels directly, with the same result.
template <int K, bool Warp>
void accumulateK(const PassInput& in, const float* y, PassOutput& out)
{
  constexpr int K2 = 2 * K;
  constexpr int NH = K * (K + 1) / 2;
  const int w = in.size.width, h = in.size.height, B = in.border;
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  const cv::Mat &cb = in.cur->blurred, &cgx = in.cur->gx, &cgy = in.cur->gy;
  const size_t cstep = cb.step1();
  double H[NH] = {}, b[K] = {}, dt2 = 0.0;
  int pixels = 0, textured = 0;
  for (int r = B; r < h - B; ++r)
  {
    const float* pb = in.prev->blurred.ptr<float>(r);
    const float* pgx = in.prev->gx.ptr<float>(r);
    const float* pgy = in.prev->gy.ptr<float>(r);
    const float* qb = cb.ptr<float>(r);
    const float* qgx = cgx.ptr<float>(r);
    const float* qgy = cgy.ptr<float>(r);
    float Hr[NH] = {}, br[K] = {}, dtr = 0.f;
    for (int c = B; c < w - B; ++c)
    {
      const float* wp = in.W + (static_cast<size_t>(r) * w + c) * K2;
      float gx, gy, dt;
      if (Warp)
      {
        float u = 0.f, v = 0.f;
#pragma GCC unroll 6
        for (int d = 0; d < K; ++d)
        {
          u += wp[2 * d] * y[d];
          v += wp[2 * d + 1] * y[d];
        }
        const float xs = c + u, ys = r + v;
        if (!(xs >= 0.f && xs <= xmax && ys >= 0.f && ys <= ymax))
          continue;
        // Bilinear weights once, for the three images of the current frame.
        int x0 = static_cast<int>(xs), y0 = static_cast<int>(ys);
        x0 = x0 < w - 1 ? x0 : w - 2;
        y0 = y0 < h - 1 ? y0 : h - 2;
        const float a = xs - x0, bb = ys - y0;
        const float w00 = (1.f - a) * (1.f - bb), w10 = a * (1.f - bb), w01 = (1.f - a) * bb, w11 = a * bb;
        const size_t o = static_cast<size_t>(y0) * cstep + x0;
        auto sample = [&](const cv::Mat& m) {
          const float* p = m.ptr<float>() + o;
          return w00 * p[0] + w10 * p[1] + w01 * p[cstep] + w11 * p[cstep + 1];
        };
        // Symmetric gradient: mean of the previous frame's and the warped current frame's.
        gx = 0.5f * (pgx[c] + sample(cgx));
        gy = 0.5f * (pgy[c] + sample(cgy));
        dt = sample(cb) - pb[c];
      }
      else
      {
        gx = 0.5f * (pgx[c] + qgx[c]);
        gy = 0.5f * (pgy[c] + qgy[c]);
        dt = qb[c] - pb[c];
      }
      const float grad2 = gx * gx + gy * gy;
      float flow_var = in.su2;
      if (Warp && in.relvar)
      {
        // Basis uncertainty grows with the translational flow it predicts.
        float ut = 0.f, vt = 0.f;
        for (int q = 0; q < in.ntrans; ++q)
        {
          const int d = in.trans[q];
          ut += wp[2 * d] * y[d];
          vt += wp[2 * d + 1] * y[d];
        }
        flow_var += in.relvar[static_cast<size_t>(r) * w + c] * (ut * ut + vt * vt);
      }
      const float inv_j = 1.f / (flow_var * grad2 + in.si2);
      float g[K];
      #pragma GCC unroll 6
      for (int d = 0; d < K; ++d)
        g[d] = gx * wp[2 * d] + gy * wp[2 * d + 1];
      int n = 0;
      #pragma GCC unroll 6
      for (int i = 0; i < K; ++i)
      {
        const float gi = g[i] * inv_j;
        br[i] -= gi * dt;
        #pragma GCC unroll 6
        for (int j = 0; j <= i; ++j)
          Hr[n++] += gi * g[j];
      }
      ++pixels;
      textured += grad2 >= in.tex2 ? 1 : 0;
      dtr += dt * dt;
    }
    for (int i = 0; i < NH; ++i)
      H[i] += Hr[i];
    #pragma GCC unroll 6
    for (int i = 0; i < K; ++i)
      b[i] += br[i];
    dt2 += dtr;
  }
  out.H.resize(K, K);
  out.b.resize(K);
  int n = 0;
  #pragma GCC unroll 6
  for (int i = 0; i < K; ++i)
  {
    out.b[i] = b[i];
    for (int j = 0; j <= i; ++j, ++n)
      out.H(i, j) = out.H(j, i) = H[n];
  }
  out.pixels = pixels;
  out.textured = textured;
  out.dt2 = dt2;
}
}  // namespace

void EgomotionEstimator::accumulate(int level, const PyramidLevel& prev, const PyramidLevel& cur,
                                    const VectorK& y, Accumulation& acc) const
{
  const int k = basis_.numDofs();
  const double s = std::ldexp(1.0, -level);
  const std::vector<float>& relvar = level_relvar_[static_cast<size_t>(level)];
  PassInput in{ &prev,
                &cur,
                level_basis_[static_cast<size_t>(level)].data(),
                relvar.empty() ? nullptr : relvar.data(),
                level_size_[static_cast<size_t>(level)],
                static_cast<float>(config_.sigma_flow_px * config_.sigma_flow_px * s * s),  // Σu in this level's px²
                static_cast<float>(config_.sigma_intensity * config_.sigma_intensity),
                static_cast<float>(config_.texture_gradient * config_.texture_gradient),
                config_.border_px,
                translation_dofs_.data(),
                static_cast<int>(translation_dofs_.size()) };
  float yf[6];
  for (int d = 0; d < k; ++d)
    yf[d] = static_cast<float>(y[d]);
  PassOutput out;
  bool warp = false;
  for (int d = 0; d < k; ++d)
    warp = warp || yf[d] != 0.f;
  switch (k * 2 + (warp ? 1 : 0))
  {
    case 2: accumulateK<1, false>(in, yf, out); break;
    case 3: accumulateK<1, true>(in, yf, out); break;
    case 4: accumulateK<2, false>(in, yf, out); break;
    case 5: accumulateK<2, true>(in, yf, out); break;
    case 6: accumulateK<3, false>(in, yf, out); break;
    case 7: accumulateK<3, true>(in, yf, out); break;
    case 8: accumulateK<4, false>(in, yf, out); break;
    case 9: accumulateK<4, true>(in, yf, out); break;
    case 10: accumulateK<5, false>(in, yf, out); break;
    case 11: accumulateK<5, true>(in, yf, out); break;
    case 12: accumulateK<6, false>(in, yf, out); break;
    default: accumulateK<6, true>(in, yf, out); break;
  }
  acc.H = std::move(out.H);
  acc.b = std::move(out.b);
  acc.pixels = out.pixels;
  acc.textured = out.textured;
  acc.dt2 = out.dt2;
}

MotionEstimate EgomotionEstimator::estimate(const FramePyramid& prev, const FramePyramid& cur,
                                            const VectorK* prior_mean)
{
  const int k = basis_.numDofs();
  const int levels = config_.pyramidLevels();
  if (prev.levels() < levels || cur.levels() < levels || !prev.compatible(cur) ||
      prev.level(0).blurred.cols != basis_.imageWidth() || prev.level(0).blurred.rows != basis_.imageHeight())
  {
    throw std::invalid_argument("frame pyramids do not match the basis image size or the schedule's levels");
  }
  const VectorK y0 = prior_mean ? *prior_mean : VectorK(VectorK::Zero(k));
  VectorK y = y0;
  Accumulation acc;
  MotionEstimate out;
  int iterations = 0;
  for (const auto& step : config_.schedule)
  {
    for (int it = 0; it < step.iterations; ++it)
    {
      accumulate(step.level, prev.level(step.level), cur.level(step.level), y, acc);
      const MatrixK A = acc.H + prior_info_;
      const VectorK rhs = acc.b - prior_info_ * (y - y0);
      y += Eigen::LDLT<MatrixK>(A).solve(rhs);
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

  const VectorK d = acc.H.diagonal();
  double cond = std::numeric_limits<double>::infinity();
  if ((d.array() > 0.0).all())
  {
    const VectorK is = d.cwiseSqrt().cwiseInverse();
    const MatrixK Hs = is.asDiagonal() * acc.H * is.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<MatrixK> es(Hs, Eigen::EigenvaluesOnly);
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
