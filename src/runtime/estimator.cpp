#include "hfr_egomotion/runtime/estimator.h"

#include "hfr_egomotion/runtime/depth_filter.h"
#include "hfr_egomotion/runtime/parameters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <Eigen/Eigenvalues>

#include "moment_accumulation.h"

namespace hfr_egomotion
{
struct EgomotionEstimator::MomentState
{
  std::vector<detail::MomentLayout> layout;  // per level
  std::vector<detail::MomentScratch> band;   // per thread band
  std::vector<float> np;     // the bands' cell sums
  std::vector<double> work;  // the combination's per-node-row buffers
};

int EstimatorConfig::pyramidLevels() const
{
  int m = 0;
  for (const auto& s : schedule)
    m = std::max(m, s.level);
  return m + 1;
}

RobustLoss parseRobustLoss(const std::string& s)
{
  if (s == "l2" || s == "none")
    return RobustLoss::L2;
  if (s == "cauchy")
    return RobustLoss::Cauchy;
  if (s == "tukey")
    return RobustLoss::Tukey;
  throw std::invalid_argument("unknown robust loss '" + s + "' (l2, cauchy or tukey)");
}

std::string robustLossName(RobustLoss l)
{
  return l == RobustLoss::Cauchy ? "cauchy" : l == RobustLoss::Tukey ? "tukey" : "l2";
}

NodeDepthFilterConfig NodeDepthFilterConfig::from(const EstimatorConfig& c)
{
  NodeDepthFilterConfig d;
  d.level = c.finestLevel();
  d.sigma_intensity = c.sigma_intensity;
  d.sigma_flow_px = c.sigma_flow_px;
  d.loss_scale = c.loss_scale;
  d.min_gradient = c.texture_gradient * 2.0;
  d.depth_filter_inflation = c.depth_filter_inflation;
  d.depth_filter_process_noise = c.depth_filter_process_noise;
  d.depth_filter_prior = c.depth_filter_prior;
  d.depth_filter_floor = c.depth_filter_floor;
  d.depth_filter_min_factor = c.depth_filter_min_factor;
  d.depth_filter_pixel_step = c.depth_filter_pixel_step;
  d.depth_filter_ground_speed = c.depth_filter_ground_speed;
  d.depth_filter_restart_ratio = c.depth_filter_restart_ratio;
  d.depth_filter_ground_pitch_frames = c.depth_filter_ground_pitch_frames;
  d.warp_integration_steps = c.warp_integration_steps;
  return d;
}

EstimatorConfig EstimatorConfig::forFrameRate(double fps, bool learned_translation)
{
  EstimatorConfig c;
  if (fps >= 90.0)
    return c;
  c.schedule = parseSchedule("2:3,1:3");
  c.loss = RobustLoss::Cauchy;
  c.gain_compensation = true;
  // Far below the true per-frame translation (about 8 mm at 30 Hz hand-held): with an analytic
  // constant-depth basis the pixels' errors are correlated, the data are overconfident, and
  // vertical translation and pitch (lateral and yaw) trade off freely; the prior keeps the
  // rotation. A learned basis needs no such help: its prior is the true scale of hand-held
  // motion. Both chosen on 7-Scenes RedKitchen frames 0-349 (doc/accuracy.md).
  c.prior_sigma_translation = learned_translation ? 0.01 : 0.001;
  if (learned_translation)
  {
    // Hand-held motion is smooth: the constant-velocity prior (chosen on frames 0-249 -> 250-349
    // of the same sequence: translation RMSE 6.57 -> 5.77 mm, rotation unchanged).
    c.process_noise_translation = 0.01;
    c.process_noise_rotation = 1.0;
  }
  // The scene's depth, filtered from the images, in the translational basis: on frames 0-349
  // rotation 0.180 -> 0.121 deg median, direction 39.4 -> 21.4 deg (analytic basis; doc/accuracy.md).
  c.depth_filter = true;
  return c;
}

std::string EstimatorConfig::validate() const
{
  std::ostringstream os;
  for (const ConfigField& f : estimatorConfigFields())  // each parameter against its range, by name
  {
    const double v = f.real ? this->*(f.real) : f.integer ? this->*(f.integer) : (this->*(f.flag) ? 1.0 : 0.0);
    const std::string bad = checkConfigField(f, v);
    if (!bad.empty())
      os << bad << "; ";
  }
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
  if (!(depth_filter_process_noise >= 0.0) || !(depth_filter_process_noise <= 10.0) ||
      !(depth_filter_inflation > 0.0) || !std::isfinite(depth_filter_inflation) || !(depth_filter_prior > 0.0) ||
      !std::isfinite(depth_filter_prior) || !(depth_filter_floor >= 0.0) || !std::isfinite(depth_filter_floor) ||
      depth_filter_pixel_step < 1 || depth_filter_pixel_step > 8)
    os << "depth_filter_process_noise must be in [0, 10], depth_filter_inflation and depth_filter_prior > 0, "
          "depth_filter_floor >= 0, depth_filter_pixel_step in [1, 8]; ";
  if (!(prior_sigma_translation > 0.0) || !(prior_sigma_rotation > 0.0))
    os << "prior sigmas must be > 0; ";
  if (border_px < 1)
    os << "border_px must be >= 1; ";
  if (!(min_textured_fraction >= 0.0 && min_textured_fraction <= 1.0))
    os << "min_textured_fraction must be in [0, 1]; ";
  if (!(max_condition > 1.0))
    os << "max_condition must be > 1; ";
  if (threads < 0 || threads > 16)
    os << "threads must be in [0, 16] (0: all hardware threads); ";
  if (basis_block_px < 0 || basis_block_px > 64)
    os << "basis_block_px must be in [0, 64] (0: bilinear); ";
  if (warp_integration_steps < 0 || warp_integration_steps > 8)
    os << "warp_integration_steps must be in [0, 8] (0: the flow at each point's start); ";
  if (warp_integration_steps > 0 && !moment_accumulation)
    os << "warp_integration_steps needs accumulation: moments (the direct sum warps by the flow at each pixel); ";
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale))
    os << "loss_scale must be > 0; ";
  if (!(prior_sigma_gain > 0.0) || !(prior_sigma_offset > 0.0))
    os << "prior_sigma_gain and prior_sigma_offset must be > 0; ";
  if (!(process_noise_translation >= 0.0) || !(process_noise_rotation >= 0.0) ||
      !std::isfinite(process_noise_translation + process_noise_rotation))
    os << "process noises must be >= 0; ";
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
    level_size_[static_cast<size_t>(l)] = cv::Size(basis_.imageWidth() >> l, basis_.imageHeight() >> l);
  threads_ = config_.threads > 0 ? config_.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  threads_ = std::min(threads_, 16);
  if (config_.moment_accumulation)
  {
    moments_ = std::make_shared<MomentState>();
    moments_->layout.resize(static_cast<size_t>(levels));
    moments_->band.resize(static_cast<size_t>(threads_));
  }
  prepareBasis();
  if (config_.depth_filter && std::any_of(basis_.dofs().begin(), basis_.dofs().end(), isTranslation))
    depth_ = std::make_unique<NodeDepthFilter>(basis_, NodeDepthFilterConfig::from(config_));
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

void EgomotionEstimator::prepareBasis()
{
  // Per-pixel bases (h·w·2K floats) only for the direct sum, and per-level data only for the
  // levels the schedule uses: the moment path reads the grid's nodes instead.
  const bool direct = !config_.moment_accumulation;
  for (const auto& step : config_.schedule)
  {
    const int l = step.level;
    const int w = level_size_[static_cast<size_t>(l)].width, h = level_size_[static_cast<size_t>(l)].height;
    if (direct && config_.basis_block_px > 0)
    {
      detail::MomentLayout blocks;
      blocks.build(basis_, l, config_.basis_block_px);
      blocks.blockBasisPerPixel(level_basis_[static_cast<size_t>(l)]);
    }
    else if (direct)
    {
      int bw = 0, bh = 0;
      basis_.sampleLevel(l, level_basis_[static_cast<size_t>(l)], bw, bh);
    }
    // The basis uncertainty per pixel: bilinear between the nodes, as BasisFlowField::sampleRelVar.
    auto& rv = level_relvar_[static_cast<size_t>(l)];
    if (basis_.translation_rel_var.empty())
      rv.clear();
    else
    {
      rv.resize(static_cast<size_t>(w) * h);
      const double s = std::ldexp(1.0, l);
      const int cols = basis_.gridCols(), rows = basis_.gridRows();
      auto locate = [s](int p, double step, int n, int& cell, float& t) {
        const GridCoordinate q = gridCoordinate((p + 0.5) * s - 0.5, step, n);
        cell = q.cell;
        t = static_cast<float>(q.frac);
      };
      std::vector<int>& ci = relvar_col_cell_;
      std::vector<float>& ca = relvar_col_a_;
      ci.resize(static_cast<size_t>(w));  // the finest level comes last: no growth after the first basis
      ca.resize(static_cast<size_t>(w));
      for (int c = 0; c < w; ++c)
        locate(c, basis_.nodeX(1), cols, ci[static_cast<size_t>(c)], ca[static_cast<size_t>(c)]);
      const float* nv = basis_.translation_rel_var.data();
      for (int r = 0; r < h; ++r)
      {
        int rj = 0;
        float b = 0.f;
        locate(r, basis_.nodeY(1), rows, rj, b);
        const float* p0 = nv + static_cast<size_t>(rj) * cols;
        const float* p1 = p0 + cols;
        float* o = &rv[static_cast<size_t>(r) * w];
        for (int c = 0; c < w; ++c)
        {
          const int i = ci[static_cast<size_t>(c)];
          const float a = ca[static_cast<size_t>(c)];
          o[c] = (1 - a) * (1 - b) * p0[i] + a * (1 - b) * p0[i + 1] + (1 - a) * b * p1[i] + a * b * p1[i + 1];
        }
      }
    }
  }
  if (config_.moment_accumulation)
  {
    // Working memory for every level of the schedule and every band, allocated once; a new
    // basis of the same grid only refreshes the layouts' basis values.
    for (const auto& step : config_.schedule)
    {
      detail::MomentLayout& L = moments_->layout[static_cast<size_t>(step.level)];
      if (L.w != 0)
      {
        L.setNodes(basis_);
        continue;
      }
      L.build(basis_, step.level, config_.basis_block_px);
      for (auto& b : moments_->band)
        b.resize(L);
      moments_->np.reserve(L.sums(true));  // never shrinks: the largest of the levels
    }
    const size_t K = static_cast<size_t>(basis_.numDofs());
    moments_->work.reserve(static_cast<size_t>(detail::momentCombineWork(static_cast<int>(K), basis_.gridCols())));
  }
}

EgomotionEstimator::~EgomotionEstimator() = default;
EgomotionEstimator::EgomotionEstimator(EgomotionEstimator&&) noexcept = default;
EgomotionEstimator& EgomotionEstimator::operator=(EgomotionEstimator&&) noexcept = default;

void EgomotionEstimator::setBasis(BasisFlowField basis)
{
  if (basis.imageWidth() != basis_.imageWidth() || basis.imageHeight() != basis_.imageHeight() ||
      basis.gridCols() != basis_.gridCols() || basis.gridRows() != basis_.gridRows() || basis.dofs() != basis_.dofs())
    throw std::invalid_argument("setBasis needs a basis of the same image size, grid and DOF");
  basis_ = std::move(basis);
  if (depth_)
    depth_ = std::make_unique<NodeDepthFilter>(basis_, NodeDepthFilterConfig::from(config_));
  prepareBasis();
}

void EgomotionEstimator::resetDepth()
{
  if (!depth_)
    return;
  depth_->reset();
  // The basis as given, as after construction (not the filter's reset map, whose uncertainty
  // is its prior's): the next pair is estimated as by a new estimator.
  basis_ = depth_->startingBasis();
  prepareBasis();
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
  float gain, offset;   // current a, b of I_cur ≈ a·I_prev + b
  RobustLoss loss;      // L2 on a frame's first pass
  float inv_c2;         // 1 / loss_scale²
  float* weights;       // h·w robust weights out, or null
  int r0, r1;           // rows [r0, r1) of this band
};

constexpr int kMaxN = 8;
struct PassOutput
{
  double H[kMaxN * (kMaxN + 1) / 2] = {};
  double b[kMaxN] = {};
  int pixels = 0, textured = 0;
  double dt2 = 0.0, wsum = 0.0;
};

// One pass over the pixels: warp, residual, weight, and the normal equations. K is a
// compile-time constant so the K×K updates unroll; each row is summed in float and rows in
// double, which keeps the inner loop cheap without losing precision over the image. Without
// Warp (y = 0, the first pass of a frame) every sample falls on a pixel centre, where the
// bilinear weights are (1, 0, 0, 0): the pass reads the pixels directly, with the same result.
// With E = 2 the unknowns gain and offset increments follow the motion: the model
// Dt ≈ −g·Δy + Δa·I_prev + Δb is the motion model with g extended by (−I_prev, −1).
template <int K, bool Warp, int E>
void accumulateK(const PassInput& in, const float* y, PassOutput& out)
{
  constexpr int N = K + E;
  constexpr int NH = N * (N + 1) / 2;
  const int w = in.size.width, h = in.size.height, B = in.border;
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  const cv::Mat &cb = in.cur->blurred, &cgx = in.cur->gx, &cgy = in.cur->gy;
  const size_t cstep = cb.step1();
  const float ga = in.gain, gb = in.offset;
  double H[NH] = {}, b[N] = {}, dt2 = 0.0, wsum = 0.0;
  int pixels = 0, textured = 0;
  (void)B;
  const int r0 = in.r0, r1 = in.r1;
  for (int r = r0; r < r1; ++r)
  {
    const float* pb = in.prev->blurred.ptr<float>(r);
    const float* pgx = in.prev->gx.ptr<float>(r);
    const float* pgy = in.prev->gy.ptr<float>(r);
    const float* qb = cb.ptr<float>(r);
    const float* qgx = cgx.ptr<float>(r);
    const float* qgy = cgy.ptr<float>(r);
    float* wrow = in.weights ? in.weights + static_cast<size_t>(r) * w : nullptr;
    float Hr[NH] = {}, br[N] = {}, dtr = 0.f, wr = 0.f;
    for (int c = B; c < w - B; ++c)
    {
      const float* wp = in.W + (static_cast<size_t>(r) * w + c) * 2 * K;
      float gx, gy, cur;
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
        const BilinearTap sample(xs, ys, w, h, cstep);
        // Symmetric gradient: mean of the previous frame's and the warped current frame's.
        gx = 0.5f * (pgx[c] + sample(cgx));
        gy = 0.5f * (pgy[c] + sample(cgy));
        cur = sample(cb);
      }
      else
      {
        gx = 0.5f * (pgx[c] + qgx[c]);
        gy = 0.5f * (pgy[c] + qgy[c]);
        cur = qb[c];
      }
      const float dt = E ? cur - (ga * pb[c] + gb) : cur - pb[c];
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
      float inv_j = 1.f / (flow_var * grad2 + in.si2);
      float wt = 1.f;
      if (in.loss != RobustLoss::L2)
      {
        const float e2 = dt * dt * inv_j * in.inv_c2;
        if (in.loss == RobustLoss::Cauchy)
          wt = 1.f / (1.f + e2);
        else
          wt = e2 < 1.f ? (1.f - e2) * (1.f - e2) : 0.f;
        inv_j *= wt;
      }
      if (wrow)
        wrow[c] = wt;
      float g[N];
      #pragma GCC unroll 6
      for (int d = 0; d < K; ++d)
        g[d] = gx * wp[2 * d] + gy * wp[2 * d + 1];
      if (E)
      {
        g[K] = -pb[c];
        g[N - 1] = -1.f;
      }
      int n = 0;
      #pragma GCC unroll 8
      for (int i = 0; i < N; ++i)
      {
        const float gi = g[i] * inv_j;
        br[i] -= gi * dt;
        #pragma GCC unroll 8
        for (int j = 0; j <= i; ++j)
          Hr[n++] += gi * g[j];
      }
      ++pixels;
      textured += grad2 >= in.tex2 ? 1 : 0;
      dtr += dt * dt;
      wr += wt;
    }
    for (int i = 0; i < NH; ++i)
      H[i] += Hr[i];
    #pragma GCC unroll 8
    for (int i = 0; i < N; ++i)
      b[i] += br[i];
    dt2 += dtr;
    wsum += wr;
  }
  std::copy(H, H + NH, out.H);
  std::copy(b, b + N, out.b);
  out.pixels = pixels;
  out.textured = textured;
  out.dt2 = dt2;
  out.wsum = wsum;
}

using Kernel = void (*)(const PassInput&, const float*, PassOutput&);
template <int K>
Kernel kernelFor(bool warp, bool gain)
{
  if (gain)
    return warp ? &accumulateK<K, true, 2> : &accumulateK<K, false, 2>;
  return warp ? &accumulateK<K, true, 0> : &accumulateK<K, false, 0>;
}

constexpr int kMaxBands = 16;

// Splits rows [r0, r1) into bands, at most one per thread and at least 8 rows each, and runs
// f(band, first_row, end_row) for each, in parallel when there are several. Returns the count.
// The callers reduce the bands in band order: the same result on every run for a given thread
// count (different counts change only the order of the sums).
template <typename F>
int forEachBand(int threads, int r0, int r1, const F& f)
{
  const int bands = std::max(1, std::min({ threads, kMaxBands, (r1 - r0) / 8 }));
  const int rows = r1 - r0;
  if (bands == 1)
  {
    f(0, r0, r1);
    return 1;
  }
#pragma omp parallel for num_threads(bands) schedule(static, 1)
  for (int t = 0; t < bands; ++t)
    f(t, r0 + (rows * t) / bands, r0 + (rows * (t + 1)) / bands);
  return bands;
}

// The symmetric n×n H from its packed lower triangle (row by row) and b.
template <typename M, typename V>
void unpack(const double* Hp, const double* bp, int n, M& H, V& b)
{
  H.resize(n, n);
  b.resize(n);
  int m = 0;
  for (int i = 0; i < n; ++i)
  {
    b[i] = bp[i];
    for (int j = 0; j <= i; ++j, ++m)
      H(i, j) = H(j, i) = Hp[m];
  }
}
}  // namespace

void EgomotionEstimator::accumulate(int level, const PyramidLevel& prev, const PyramidLevel& cur, const VectorK& y,
                                    double gain, double offset, bool robust, float* weights,
                                    Accumulation& acc) const
{
  const int k = basis_.numDofs();
  const double s = std::ldexp(1.0, -level);
  const std::vector<float>& relvar = level_relvar_[static_cast<size_t>(level)];
  const bool with_gain = config_.gain_compensation;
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
                static_cast<int>(translation_dofs_.size()),
                static_cast<float>(gain),
                static_cast<float>(offset),
                robust ? config_.loss : RobustLoss::L2,
                static_cast<float>(1.0 / (config_.loss_scale * config_.loss_scale)),
                weights,
                config_.border_px,
                level_size_[static_cast<size_t>(level)].height - config_.border_px };
  float yf[6];
  bool warp = false;
  for (int d = 0; d < k; ++d)
  {
    yf[d] = static_cast<float>(y[d]);
    warp = warp || yf[d] != 0.f;
  }
  const int warp_steps = config_.warp_integration_steps;
  if (moments_)
  {
    const detail::MomentLayout& L = moments_->layout[static_cast<size_t>(level)];
    const int nb = forEachBand(threads_, in.r0, in.r1, [&](int t, int r0, int r1) {
      detail::MomentInput mi{ &prev, &cur, &L, in.relvar, in.su2,   in.si2,   in.tex2,  in.border, r0,   r1,
                              yf,    in.trans, in.ntrans, in.loss, in.inv_c2, in.weights, warp, warp_steps, with_gain,
                              in.gain, in.offset };
      detail::accumulateMoments(mi, moments_->band[static_cast<size_t>(t)]);
    });
    double Hy[21], by[6], Hg[6], Ho[6];
    detail::combineMoments(L, moments_->band, nb, with_gain, Hy, by, Hg, Ho, moments_->np, moments_->work);
    double px = 0, tx = 0, d2 = 0, ws = 0, gs[5] = {};
    for (int t = 0; t < nb; ++t)
    {
      const detail::MomentScratch& b = moments_->band[static_cast<size_t>(t)];
      px += b.pixels;
      tx += b.textured;
      d2 += b.dt2;
      ws += b.wsum;
      for (int q = 0; q < 5; ++q)
        gs[q] += b.gain_sums[q];
    }
    if (with_gain)
    {
      // Unknowns (y, gain, offset), g = (∇I·W, −I_prev, −1): rows K and K + 1 of the packed H.
      double Hp[36], bp[8];
      const int nh = k * (k + 1) / 2;
      std::copy(Hy, Hy + nh, Hp);
      std::copy(Hg, Hg + k, Hp + nh);
      Hp[nh + k] = gs[0];
      std::copy(Ho, Ho + k, Hp + nh + k + 1);
      Hp[nh + 2 * k + 1] = gs[1];
      Hp[nh + 2 * k + 2] = gs[2];
      std::copy(by, by + k, bp);
      bp[k] = gs[3];
      bp[k + 1] = gs[4];
      unpack(Hp, bp, k + 2, acc.H, acc.b);
    }
    else
    {
      unpack(Hy, by, k, acc.H, acc.b);
    }
    acc.pixels = static_cast<int>(px);
    acc.textured = static_cast<int>(tx);
    acc.dt2 = d2;
    acc.weight_sum = ws;
    return;
  }
  Kernel kernel = nullptr;
  switch (k)
  {
    case 1: kernel = kernelFor<1>(warp, with_gain); break;
    case 2: kernel = kernelFor<2>(warp, with_gain); break;
    case 3: kernel = kernelFor<3>(warp, with_gain); break;
    case 4: kernel = kernelFor<4>(warp, with_gain); break;
    case 5: kernel = kernelFor<5>(warp, with_gain); break;
    default: kernel = kernelFor<6>(warp, with_gain); break;
  }
  PassOutput band[kMaxBands];
  const int bands = forEachBand(threads_, in.r0, in.r1, [&](int t, int r0, int r1) {
    PassInput bi = in;
    bi.r0 = r0;
    bi.r1 = r1;
    kernel(bi, yf, band[t]);
  });
  PassOutput& out = band[0];
  for (int t = 1; t < bands; ++t)
  {
    for (int i = 0; i < kMaxN * (kMaxN + 1) / 2; ++i)
      out.H[i] += band[t].H[i];
    for (int i = 0; i < kMaxN; ++i)
      out.b[i] += band[t].b[i];
    out.pixels += band[t].pixels;
    out.textured += band[t].textured;
    out.dt2 += band[t].dt2;
    out.wsum += band[t].wsum;
  }
  unpack(out.H, out.b, k + (with_gain ? 2 : 0), acc.H, acc.b);
  acc.pixels = out.pixels;
  acc.textured = out.textured;
  acc.dt2 = out.dt2;
  acc.weight_sum = out.wsum;
}

int EgomotionEstimator::levelWithoutGradients(const FramePyramid& p) const
{
  for (const auto& step : config_.schedule)
  {
    const PyramidLevel& L = p.level(step.level);
    if (L.blurred.empty() || L.gx.size() != L.blurred.size() || L.gy.size() != L.blurred.size())
      return step.level;
  }
  return -1;
}

MotionEstimate EgomotionEstimator::estimate(const FramePyramid& prev, const FramePyramid& cur,
                                            const VectorK* prior_mean, const MatrixK* prior_information)
{
  const int k = basis_.numDofs();
  const int levels = config_.pyramidLevels();
  bool sizes = prev.levels() >= levels && cur.levels() >= levels && prev.compatible(cur);
  for (const auto& step : config_.schedule)  // the levels the schedule reads, at the basis's size
    sizes = sizes && prev.level(step.level).blurred.size() == level_size_[static_cast<size_t>(step.level)];
  if (!sizes)
    throw std::invalid_argument("frame pyramids do not match the basis image size or the schedule's levels");
  for (const FramePyramid* p : { &prev, &cur })
  {
    const int missing = levelWithoutGradients(*p);
    if (missing >= 0)
      throw std::invalid_argument("frame pyramid has no gradients at level " + std::to_string(missing) +
                                  ", which the schedule uses");
  }
  const VectorK y0 = prior_mean ? *prior_mean : VectorK(VectorK::Zero(k));
  const MatrixK& prior = prior_information ? *prior_information : prior_info_;
  // The unknowns: motion, then (with gain compensation) gain and offset.
  const bool with_gain = config_.gain_compensation;
  const int n = k + (with_gain ? 2 : 0);
  MatrixN P = MatrixN::Zero(n, n);
  P.topLeftCorner(k, k) = prior;
  VectorN z = VectorN::Zero(n), z0 = VectorN::Zero(n);
  z.head(k) = y0;
  z0.head(k) = y0;
  if (with_gain)
  {
    P(k, k) = 1.0 / (config_.prior_sigma_gain * config_.prior_sigma_gain);
    P(k + 1, k + 1) = 1.0 / (config_.prior_sigma_offset * config_.prior_sigma_offset);
    z[k] = z0[k] = 1.0;
  }
  const int finest = config_.schedule.back().level;
  int passes = 0;
  for (const auto& step : config_.schedule)
    passes += step.iterations;
  float* weights = nullptr;
  if (keep_weights_)
  {
    weights_.create(level_size_[static_cast<size_t>(finest)], CV_32F);
    weights_.setTo(0.f);
  }
  Accumulation acc;
  MotionEstimate out;
  int iterations = 0;
  for (const auto& step : config_.schedule)
  {
    for (int it = 0; it < step.iterations; ++it)
    {
      if (keep_weights_ && iterations == passes - 1)
        weights = weights_.ptr<float>();
      accumulate(step.level, prev.level(step.level), cur.level(step.level), z.head(k), with_gain ? z[k] : 1.0,
                 with_gain ? z[k + 1] : 0.0, iterations > 0, weights, acc);
      const MatrixN A = acc.H + P;
      const VectorN rhs = acc.b - P * (z - z0);
      z += Eigen::LDLT<MatrixN>(A).solve(rhs);
      ++iterations;
    }
  }
  VectorK y = z.head(k);
  // Published figures come from the last accumulation (finest level, the estimate before its
  // last, smallest increment): a further pass would change them only at second order. The
  // gain and offset are nuisance parameters: their uncertainty is marginalised (Schur
  // complement), which removes the information they share with the motion.
  const MatrixN A = acc.H + P;
  if (with_gain)
  {
    const Eigen::Matrix2d Agg = A.bottomRightCorner(2, 2);
    out.information = A.topLeftCorner(k, k) - A.topRightCorner(k, 2) * Agg.inverse() * A.bottomLeftCorner(2, k);
    out.quality.gain = z[k];
    out.quality.offset = z[k + 1];
  }
  else
  {
    out.information = A;
  }
  const MatrixK Hy = acc.H.topLeftCorner(k, k);
  out.quality.pixels_used = acc.pixels;
  out.quality.textured_pixels = acc.textured;
  out.quality.residual_rms = acc.pixels > 0 ? std::sqrt(acc.dt2 / acc.pixels) : 0.0;
  out.quality.inlier_fraction = acc.pixels > 0 ? acc.weight_sum / acc.pixels : 0.0;
  out.quality.iterations = iterations;

  const VectorK d = Hy.diagonal();
  double cond = std::numeric_limits<double>::infinity();
  if ((d.array() > 0.0).all())
  {
    const VectorK is = d.cwiseSqrt().cwiseInverse();
    const MatrixK Hs = is.asDiagonal() * Hy * is.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<MatrixK> es(Hs, Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
    cond = lmin > 0.0 ? lmax / lmin : std::numeric_limits<double>::infinity();
  }
  out.quality.condition_number = std::isfinite(cond) ? cond : 1e300;

  const cv::Size fs = level_size_[static_cast<size_t>(finest)];
  const double textured_fraction = static_cast<double>(acc.textured) / std::max(1, fs.area());
  out.valid = true;
  if (!y.allFinite() || !out.information.allFinite())
  {
    out.valid = false;
    out.reason = "non-finite solution";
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
    out.information = prior;
  }
  out.y = y;
  out.covariance = basis_.covariance_model.covariance(out.information, y);
  if (!out.covariance.allFinite())
  {
    out.covariance = prior.inverse();
  }
  if (depth_)
  {
    // The next frame's basis follows the depth this pair measured (a flagged pair only makes
    // the map less certain).
    depth_->update(prev, cur, out);
    depth_->applyGroundScale(out);  // the speed's scale from the ground (a ground-plane start)
    depth_->writeBasis(basis_);
    prepareBasis();
  }
  return out;
}

MotionPrior::MotionPrior(const std::vector<Dof>& dofs, const EstimatorConfig& config,
                         const MatrixK& default_information)
  : default_info_(default_information)
{
  const int k = static_cast<int>(dofs.size());
  q_.resize(k);
  for (int d = 0; d < k; ++d)
  {
    const double s = isTranslation(dofs[static_cast<size_t>(d)]) ? config.process_noise_translation
                                                                 : config.process_noise_rotation;
    q_[d] = s * s;
  }
  enabled_ = (q_.array() > 0.0).all();
}

bool MotionPrior::predict(double dt, VectorK& mean, MatrixK& information) const
{
  if (!enabled_ || !have_ || !(dt > 0.0) || !std::isfinite(dt))
    return false;
  MatrixK cov = velocity_cov_;
  cov.diagonal() += q_ * dt;
  cov *= dt * dt;
  const MatrixK predicted = cov.inverse();
  information = predicted + default_info_;
  mean = information.ldlt().solve(predicted * (velocity_ * dt));
  return information.allFinite() && mean.allFinite();
}

void MotionPrior::update(const MotionEstimate& est, double dt)
{
  if (!enabled_ || !est.valid || !(dt > 0.0) || !std::isfinite(dt))
  {
    have_ = false;
    return;
  }
  velocity_ = est.y / dt;
  velocity_cov_ = est.covariance / (dt * dt);
  have_ = true;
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

void buildSchedulePyramid(const EstimatorConfig& c, const cv::Mat& frame, FramePyramid& p)
{
  p.build(frame, c.pyramidLevels(), c.finestLevel(), c.finestLevel());
}

std::string formatSchedule(const std::vector<LevelIterations>& s)
{
  std::string o;
  for (size_t i = 0; i < s.size(); ++i)
    o += (i ? "," : "") + std::to_string(s[i].level) + ":" + std::to_string(s[i].iterations);
  return o;
}

double largestFlowPx(const MotionBounds& b, const PinholeCamera& cam, double fps)
{
  const double dt = 1.0 / fps;
  const double xe = std::max(cam.cx, cam.width - cam.cx) / cam.fx;
  const double step = b.max_speed * dt;
  if (step >= b.min_depth)
    return std::numeric_limits<double>::infinity();
  return cam.fx * b.max_yaw_rate * dt * (1.0 + xe * xe) + cam.fx * xe * step / (b.min_depth - step);
}

std::vector<LevelIterations> motionBoundSchedule(const std::vector<LevelIterations>& base, const MotionBounds& b,
                                                 const PinholeCamera& cam, double fps, int max_level)
{
  if (base.empty())
    return base;
  int coarsest = 0;
  while (coarsest < std::min(6, max_level) && (std::min(cam.width, cam.height) >> (coarsest + 1)) >= 16)
    ++coarsest;
  const double flow = largestFlowPx(b, cam, fps);
  const int wanted = std::isfinite(flow) ? static_cast<int>(std::ceil(std::log2(std::max(flow, 1.0) / kFirstLevelFlowPx)))
                                         : coarsest;
  const int first = std::min(wanted, coarsest);
  if (first <= base.front().level)
    return base;
  std::vector<LevelIterations> out;
  for (int l = first; l > base.front().level; --l)
    out.push_back(LevelIterations{ l, 3 });
  out.insert(out.end(), base.begin(), base.end());
  return out;
}

const std::vector<ConfigField>& estimatorConfigFields()
{
  using C = EstimatorConfig;
  const double inf = std::numeric_limits<double>::infinity();
  auto real = [](const char* name, double C::*m, const char* unit, double lo, double hi, bool lo_open, bool hi_open,
                 const char* what, bool safe) {
    return ConfigField{ name, m, nullptr, nullptr, unit, lo, hi, lo_open, hi_open, what, safe };
  };
  auto integer = [](const char* name, int C::*m, const char* unit, double lo, double hi, const char* what) {
    return ConfigField{ name, nullptr, m, nullptr, unit, lo, hi, false, false, what, false };
  };
  auto flag = [](const char* name, bool C::*m, const char* what) {
    return ConfigField{ name, nullptr, nullptr, m, "", 0.0, 1.0, false, false, what, false };
  };
  static const std::vector<ConfigField> fields = {
    real("sigma_intensity", &C::sigma_intensity, "intensity in [0, 1]", 0.0, inf, true, true,
         "std of the temporal gradient's noise (sigma_I); the floor of every pixel's weight", true),
    real("sigma_flow_px", &C::sigma_flow_px, "px (full resolution)", 0.0, inf, false, true,
         "flow uncertainty of the basis (sqrt of Sigma_u), isotropic", true),
    real("prior_sigma_translation", &C::prior_sigma_translation, "m per frame", 0.0, inf, true, true,
         "std of the zero-motion prior on per-frame translation", true),
    real("prior_sigma_rotation", &C::prior_sigma_rotation, "rad per frame", 0.0, inf, true, true,
         "std of the zero-motion prior on per-frame rotation", true),
    integer("border_px", &C::border_px, "px per level", 1, 1e6, "pixels ignored at each border of every level"),
    real("min_textured_fraction", &C::min_textured_fraction, "", 0.0, 1.0, false, false,
         "share of textured pixels below which a frame is flagged", true),
    real("texture_gradient", &C::texture_gradient, "intensity per px", 0.0, inf, false, true,
         "|grad I| counted as textured", true),
    real("max_condition", &C::max_condition, "", 1.0, inf, true, true,
         "condition number of the scaled Hessian above which a frame is flagged", true),
    real("loss_scale", &C::loss_scale, "residual std", 0.0, inf, true, true,
         "scale c of the robust loss, in units of the residual's modelled std", true),
    flag("gain_compensation", &C::gain_compensation,
         "estimate a global gain and offset per frame pair (auto-exposure) with the motion"),
    real("prior_sigma_gain", &C::prior_sigma_gain, "", 0.0, inf, true, true, "prior std of the gain minus 1", true),
    real("prior_sigma_offset", &C::prior_sigma_offset, "intensity in [0, 1]", 0.0, inf, true, true,
         "prior std of the offset", true),
    real("process_noise_translation", &C::process_noise_translation, "m/s per sqrt(s)", 0.0, inf, false, true,
         "constant-velocity prior: random-walk std of the velocity (0: off)", true),
    real("process_noise_rotation", &C::process_noise_rotation, "rad/s per sqrt(s)", 0.0, inf, false, true,
         "constant-velocity prior: random-walk std of the rotation rate (0: off)", true),
    integer("threads", &C::threads, "", 0, 16, "row-band threads of each accumulation pass (0: all cores)"),
    integer("basis_block_px", &C::basis_block_px, "px", 0, 64,
            "basis constant over blocks of at most this many pixels square (0: bilinear per pixel)"),
    integer("warp_integration_steps", &C::warp_integration_steps, "steps", 0, 8,
            "the warp's displacement over a frame: the basis's flow integrated along each point's path in this many "
            "midpoint steps (large motion per frame: a car at 10-30 Hz); 0: the flow at the point's start"),
    flag("depth_filter", &C::depth_filter,
         "depth feedback: the translational basis follows the scene's filtered inverse depth"),
    real("depth_filter_process_noise", &C::depth_filter_process_noise, "relative std per frame", 0.0, 10.0, false,
         false, "added to a node's inverse depth every frame", true),
    real("depth_filter_inflation", &C::depth_filter_inflation, "", 0.0, inf, true, true,
         "measurement variance factor of the depth feedback (correlated pixels)", true),
    real("depth_filter_prior", &C::depth_filter_prior, "relative std", 0.0, inf, true, true,
         "uncertainty of the starting basis's inverse depth", false),
    real("depth_filter_floor", &C::depth_filter_floor, "relative std", 0.0, inf, false, true,
         "uncertainty of each node's depth that the basis keeps at least", true),
    real("depth_filter_min_factor", &C::depth_filter_min_factor, "", 0.0, 1.0, true, false,
         "smallest factor on the start's inverse depth a node reaches (0.02: 50 times the start's depth)", false),
    integer("depth_filter_pixel_step", &C::depth_filter_pixel_step, "px", 1, 8,
            "every n-th row and column of the level is measured by the depth feedback"),
    flag("depth_filter_ground_speed", &C::depth_filter_ground_speed,
         "ground-plane start: each translation scaled by the ground nodes' median measured inverse depth over "
         "the map's, and its vertical speed measured on the ground"),
    real("depth_filter_restart_ratio", &C::depth_filter_restart_ratio, "", 0.0, 1.0, false, false,
         "a node whose pixels the start's depth fits better than this fraction of the map's fit (a bounded "
         "photometric loss) starts again from the start; 0: never", true),
    real("depth_filter_ground_pitch_frames", &C::depth_filter_ground_pitch_frames, "frames", 0.0, inf, false, true,
         "ground-plane start: the body's pitch over the road, the estimated pitch rate integrated and returning to "
         "the mounting's with this time constant, pitches the ground that holds the map's scale; 0: the mounting's",
         true),
  };
  return fields;
}

std::string configFieldRange(const ConfigField& f)
{
  std::ostringstream os;
  auto num = [&os](double v) {
    if (std::isinf(v))
      os << (v < 0 ? "-inf" : "inf");
    else
      os << v;
  };
  os << (f.min_open ? "(" : "[");
  num(f.min);
  os << ", ";
  num(f.max);
  os << (f.max_open ? ")" : "]");
  return os.str();
}

std::string checkConfigField(const ConfigField& f, double v)
{
  const bool whole = std::isfinite(v) && v == std::floor(v);
  const bool in = std::isfinite(v) && (f.min_open ? v > f.min : v >= f.min) && (f.max_open ? v < f.max : v <= f.max);
  std::ostringstream os;
  if ((f.integer || f.flag) && !whole)
    os << f.name << " must be " << (f.flag ? "true or false (1 or 0)" : "an integer") << ", got " << v;
  else if (!in)
    os << f.name << " = " << v << " is outside " << configFieldRange(f);
  return os.str();
}

bool setEstimatorParameter(EstimatorConfig& c, const cv::FileNode& n, const std::string& path)
{
  const std::string key = n.name();
  if ((key == "schedule" || key == "accumulation" || key == "loss") && !n.isString())
    throw std::invalid_argument(key + " in " + path + " must be a string");
  if (key == "schedule")
    c.schedule = parseSchedule(static_cast<std::string>(n));
  else if (key == "accumulation")
  {
    const std::string v = static_cast<std::string>(n);
    if (v != "moments" && v != "direct")
      throw std::invalid_argument("accumulation must be moments or direct in " + path);
    c.moment_accumulation = v == "moments";
  }
  else if (key == "loss")
    c.loss = parseRobustLoss(static_cast<std::string>(n));
  else
  {
    const auto& fields = estimatorConfigFields();
    const auto f = std::find_if(fields.begin(), fields.end(), [&key](const ConfigField& x) { return key == x.name; });
    if (f == fields.end())
      return false;
    // A value of the wrong type is refused by name, never read as a default.
    if (!(n.isInt() || (f->real && n.isReal())))
      throw std::invalid_argument(key + " in " + path + " must be " +
                                  (f->real ? "a number" : f->integer ? "an integer" : "0 or 1"));
    const double v = n.isInt() ? static_cast<double>(static_cast<int>(n)) : static_cast<double>(n);
    const std::string bad = checkConfigField(*f, v);
    if (!bad.empty())
      throw std::invalid_argument(bad + " in " + path);
    if (f->real)
      c.*(f->real) = v;
    else if (f->integer)
      c.*(f->integer) = static_cast<int>(v);
    else
      c.*(f->flag) = v != 0.0;
  }
  return true;
}

EstimatorConfig loadEstimatorConfig(const std::string& path)
{
  EstimatorConfig c;
  cv::FileStorage fs;
  openParameterFile(fs, path, "estimator");
  for (const auto& n : fs.root())
    if (!setEstimatorParameter(c, n, path))
      throw std::invalid_argument("unknown estimator parameter '" + n.name() + "' in " + path);
  const std::string err = c.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid estimator parameters in " + path + ": " + err);
  return c;
}
}  // namespace hfr_egomotion
