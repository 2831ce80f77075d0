#include "hfr_egomotion/runtime/depth_filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/scalar_kalman.h"

namespace hfr_egomotion
{
namespace
{
constexpr int kBorder = 2;  ///< pixels left out at each border of the measured level
/// The ground scale: at most this many measurements of it (each a pass over the level with the
/// translation scaled by the scale so far: a ratio far from 1 is linearised too far out), until
/// a step below kGroundScaleTolerance; and the range it is held to.
constexpr int kGroundScalePasses = 3;
constexpr double kGroundScaleTolerance = 0.003;
constexpr double kGroundScaleMin = 0.1, kGroundScaleMax = 10.0;
/// The vertical speed from the ground: at most this many passes, until a step below this (m).
constexpr int kGroundVerticalPasses = 2;
constexpr double kGroundVerticalTolerance = 1e-4;
constexpr double kGroundVerticalMaxScaleStep = 0.25;
/// The largest factor on the start's inverse depth: 0.5 m from a 10 m start (the smallest is
/// depth_filter_min_factor).
constexpr double kMaxFactor = 20.0;

/// A node's factor held to [min_factor, kMaxFactor].
double clampFactor(double f, double min_factor)
{
  return std::min(std::max(f, min_factor), kMaxFactor);
}

/// The fewest measured anchors the ground's scale or vertical speed is taken from: 20, or half
/// of the anchors when there are fewer than 40 (at least 3).
size_t minGroundNodes(size_t anchors)
{
  return std::max<size_t>(3, std::min<size_t>(20, anchors / 2));
}

/// The median of `v`, which it reorders (not empty).
double medianInPlace(std::vector<double>& v)
{
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The median of v (non-empty) and its variance from the spread (1.4826 MAD, a normal's σ):
/// π/2 σ² / n. Reorders v and leaves it overwritten.
void medianAndVariance(std::vector<double>& v, double& median, double& variance)
{
  const size_t n = v.size();
  median = medianInPlace(v);
  for (double& r : v)
    r = std::abs(r - median);
  const double sigma = 1.4826 * medianInPlace(v);
  variance = 1.5707963 * sigma * sigma / static_cast<double>(n);
}
}  // namespace

NodeDepthFilter::NodeDepthFilter(const BasisFlowField& start, NodeDepthFilterConfig config)
  : start_(start), config_(config)
{
  const NodeDepthFilterConfig& c = config_;
  const double sum = c.sigma_intensity + c.sigma_flow_px + c.loss_scale + c.depth_filter_inflation +
                     c.depth_filter_process_noise + c.depth_filter_prior + c.depth_filter_floor + c.min_gradient;
  if (c.level < 0 || c.level > 8 || c.depth_filter_pixel_step < 1 || c.depth_filter_pixel_step > 8 || !(c.sigma_intensity > 0.0) || !(c.sigma_flow_px >= 0.0) || !(c.loss_scale > 0.0) ||
      !(c.depth_filter_inflation > 0.0) || !(c.depth_filter_process_noise >= 0.0) || !(c.depth_filter_prior > 0.0) ||
      !(c.depth_filter_floor >= 0.0) || !(c.min_gradient >= 0.0) || !std::isfinite(sum) ||
      !(c.depth_filter_restart_ratio >= 0.0 && c.depth_filter_restart_ratio <= 1.0) ||
      !(c.depth_filter_min_factor > 0.0 && c.depth_filter_min_factor <= 1.0) ||
      !(c.depth_filter_ground_pitch_frames >= 0.0) || !std::isfinite(c.depth_filter_ground_pitch_frames))
    throw std::invalid_argument("invalid depth filter parameters (level in [0, 8]; pixel_step in [1, 8]; sigma_intensity, loss_scale, "
                                "depth_filter_inflation and depth_filter_prior > 0; restart_ratio in [0, 1]; min_factor in (0, 1]; the others >= 0; "
                                "all finite)");
  for (int d = 0; d < start_.numDofs(); ++d)
  {
    (isTranslation(start_.dofs()[static_cast<size_t>(d)]) ? trans_ : rot_).push_back(d);
    if (start_.dofs()[static_cast<size_t>(d)] == Dof::Vz)
      vz_ = d;
    if (start_.dofs()[static_cast<size_t>(d)] == Dof::Wy)
      wy_ = d;
    if (start_.dofs()[static_cast<size_t>(d)] == Dof::Wx)
      wx_ = d;
    if (start_.dofs()[static_cast<size_t>(d)] == Dof::Wz)
      wz_ = d;
  }
  if (trans_.empty())
    throw std::invalid_argument("the depth filter needs a basis with translational DOF");

  // The inverse depth each node's translational flows stand for: their projection on the flows
  // of the same motion at unit inverse depth (exact for an analytic basis).
  const Eigen::Matrix<double, 6, 6> ad = adjoint(start_.baseToCamera().inverse());
  const int cols = start_.gridCols(), rows = start_.gridRows();
  rho_start_.assign(static_cast<size_t>(cols) * rows, 0.0);
  std::vector<double> positive;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const Eigen::Matrix<double, 2, 6> A = flowJacobian(start_.camera(), start_.nodeX(i), start_.nodeY(j), 1.0) * ad;
      const auto W = start_.node(i, j);
      double num = 0.0, den = 0.0;
      for (int d : trans_)
      {
        const Eigen::Vector2d a = A.col(static_cast<int>(start_.dofs()[static_cast<size_t>(d)]));
        num += a.dot(W.col(d).cast<double>());
        den += a.squaredNorm();
      }
      const double rho = den > 0.0 ? num / den : 0.0;
      rho_start_[static_cast<size_t>(j) * cols + i] = rho;
      if (rho > 0.0 && std::isfinite(rho))
        positive.push_back(rho);
    }
  if (positive.empty())
    throw std::invalid_argument("the basis's translational flows imply no positive inverse depth");
  const double median = medianInPlace(positive);
  for (double& r : rho_start_)
    r = (r > 0.0 && std::isfinite(r)) ? std::min(std::max(r, median / 20.0), median * 20.0) : median;
  // The map's scale (holdMean): the anchors, when the start knows some nodes' depth and not the
  // rest's (a relative std a tenth of the largest or less: the ground plane's 0.1 against 2), are
  // the nodes within 4x the smallest variance; otherwise every node, weighted by the start's
  // certainty (a learned basis's spread varies 16-fold on 7-Scenes and has no such nodes).
  const std::vector<float>& v = start_.translation_rel_var;
  if (v.size() == rho_start_.size())
  {
    const float lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
    if (hi >= 100.f * lo)
      for (size_t n = 0; n < v.size(); ++n)
        if (v[n] <= 4.f * lo)
          anchors_.push_back(n);
    if (!anchors_.empty())
      anchor_row0_ = static_cast<int>(anchors_.front() / static_cast<size_t>(cols));
    if (anchors_.empty())
      for (float x : v)
        scale_weight_.push_back(1.0 / (std::max(0.0, static_cast<double>(x)) + 0.01));
  }
  // A node started again by the restart test takes the start's own uncertainty where the start
  // knows the depth (the anchors: the ground's spread), the prior elsewhere.
  const double prior2 = config_.depth_filter_prior * config_.depth_filter_prior;
  restart_var_.assign(rho_start_.size(), prior2);
  const PinholeCamera& cam = start_.camera();
  for (size_t n : anchors_)
  {
    restart_var_[n] = std::min(prior2, static_cast<double>(v[n]));
    const Eigen::Vector3d ray((start_.nodeX(static_cast<int>(n % cols)) - cam.cx) / cam.fx,
                              (start_.nodeY(static_cast<int>(n / cols)) - cam.cy) / cam.fy, 1.0);
    anchor_ray_.push_back(start_.baseToCamera().linear() * ray);
  }
  splat_.reserve(4 * rho_start_.size());  // each node's point lands on four nodes at most
  reached_.reserve(rho_start_.size());
  reset();
}

void NodeDepthFilter::reset()
{
  pitch_ = roll_ = 0.0;
  f_.assign(rho_start_.size(), 1.0);
  var_.assign(rho_start_.size(), config_.depth_filter_prior * config_.depth_filter_prior);
}

void NodeDepthFilter::setNode(size_t n, double factor, double variance)
{
  if (n >= f_.size() || !(factor > 0.0) || !(variance >= 0.0) || !std::isfinite(factor) || !std::isfinite(variance))
    throw std::invalid_argument("setNode: a node of the grid, a positive factor and a variance >= 0");
  f_[n] = factor;
  var_[n] = variance;
}

double NodeDepthFilter::measuredFraction() const
{
  const double known = 0.1 * config_.depth_filter_prior * config_.depth_filter_prior;
  size_t n = 0;
  for (size_t i = 0; i < f_.size(); ++i)
    n += var_[i] < known * f_[i] * f_[i] ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(f_.size());
}

std::vector<double> NodeDepthFilter::inverseDepth() const
{
  std::vector<double> r(f_.size());
  for (size_t n = 0; n < f_.size(); ++n)
    r[n] = f_[n] * rho_start_[n];
  return r;
}

void NodeDepthFilter::update(const FramePyramid& prev, const FramePyramid& cur, const MotionEstimate& e)
{
  restarted_ = 0;
  ground_measured_ = false;
  ground_scale_ = 1.0;
  ground_scale_var_ = 0.0;
  ground_vz_ = 0.0;
  ground_vz_var_ = 0.0;
  const int l = config_.level;
  const bool usable = e.valid && e.y.size() == start_.numDofs() && e.y.allFinite() && l < prev.levels() &&
                      l < cur.levels() && !prev.level(l).gx.empty() && !cur.level(l).blurred.empty() &&
                      prev.level(l).blurred.size() == cur.level(l).blurred.size() &&
                      prev.level(l).blurred.cols == (start_.imageWidth() >> l) &&
                      prev.level(l).blurred.rows == (start_.imageHeight() >> l);
  if (usable)
  {
    measure(prev.level(l), cur.level(l), e);
    move(e);
  }
  for (size_t n = 0; n < f_.size(); ++n)
    var_[n] = scalar_kalman::predictVariance(f_[n], var_[n], config_.depth_filter_process_noise);
  if (usable)
  {
    trackPitch(e);
    holdMean();
  }
}

void NodeDepthFilter::trackPitch(const MotionEstimate& e)
{
  // The body's pitch over the road: a car's nose dives when it brakes and rises when it
  // accelerates (about 0.4 deg per m/s²), and the road's bumps pitch it by some tenths of a
  // degree. The road below the camera then lies at another depth than the mounting puts it, by
  // the pitch over the ray's angle below the horizon: 1 deg is 6-11 % at the anchors' rows, and
  // the ground's scale carried it into the forward speed. The estimates' pitch rate, integrated,
  // follows it; returning to the mounting's pitch with the time constant bounds the drift of
  // the integrated rate's bias. The pitch's rate is the body's pitch rate less the yaw rate's
  // share the roll turns into it (ZYX angles: dθ = ωy cos φ − ωz sin φ): in a turn at 29 deg/s
  // a car rolls 1.4 deg, and the pitch rate alone, integrated, rose to 1.8 deg over a road the
  // body did not pitch on. The roll, integrated the same way, serves that only: the ground is
  // not rolled (its effect on the anchors' median cancels between the image's halves, and the
  // integrated roll rate drifted more than the roll it would follow; doc/outdoors.md).
  const double tau = config_.depth_filter_ground_pitch_frames;
  if (!(tau > 0.0) || anchors_.empty() || wy_ < 0)
    return;
  const double wx = wx_ >= 0 ? e.y[wx_] : 0.0, wz = wz_ >= 0 ? e.y[wz_] : 0.0;
  roll_ += wx + wz * std::tan(pitch_) * std::cos(roll_);
  roll_ -= roll_ / std::max(tau, 1.0);
  pitch_ += e.y[wy_] * std::cos(roll_) - wz * std::sin(roll_);
  pitch_ -= pitch_ / std::max(tau, 1.0);
  if (!std::isfinite(pitch_) || !std::isfinite(roll_))
    pitch_ = roll_ = 0.0;
}

void NodeDepthFilter::prepareLevel(int w, int h)
{
  if (w == level_w_ && h == level_h_)
    return;
  level_w_ = w;
  level_h_ = h;
  const double s = std::ldexp(1.0, config_.level);
  auto axis = [s](int n, int nodes, double step, std::vector<Tap>& taps) {
    taps.resize(static_cast<size_t>(n));
    for (int p = 0; p < n; ++p)
    {
      const GridCoordinate q = gridCoordinate((p + 0.5) * s - 0.5, step, nodes);
      Tap& t = taps[static_cast<size_t>(p)];
      t.node = q.cell;
      t.frac = q.frac;
      t.nearest = static_cast<int>(std::lround(q.g));
    }
  };
  std::vector<Tap> col_taps;
  axis(w, start_.gridCols(), start_.nodeX(1), col_taps);
  axis(h, start_.gridRows(), start_.nodeY(1), row_taps_);
  col_node_.resize(static_cast<size_t>(w));
  col_frac_.resize(static_cast<size_t>(w));
  near_begin_.assign(static_cast<size_t>(start_.gridCols()) + 1, w - kBorder);
  for (int c = w - 1; c >= 0; --c)
  {
    const Tap& t = col_taps[static_cast<size_t>(c)];
    col_node_[static_cast<size_t>(c)] = t.node;
    col_frac_[static_cast<size_t>(c)] = static_cast<float>(t.frac);
    if (c >= kBorder && c < w - kBorder)
      near_begin_[static_cast<size_t>(t.nearest)] = c;
  }
  // Nodes no column is nearest to start where the next one does (empty runs).
  for (int i = start_.gridCols() - 1; i >= 0; --i)
    near_begin_[static_cast<size_t>(i)] =
        std::min(near_begin_[static_cast<size_t>(i)], near_begin_[static_cast<size_t>(i) + 1]);
}

template <bool kGround>
void NodeDepthFilter::accumulatePass(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e,
                                     int first_node_row, bool score_start)
{
  const int w = prev.blurred.cols, h = prev.blurred.rows;  // the basis's size at this level (update)
  const double s = std::ldexp(1.0, config_.level);
  prepareLevel(w, h);
  const int cols = start_.gridCols(), rows = start_.gridRows();
  // Per node, in this level's pixels: the flow of the estimate with the current map (U), then
  // the map's pass: the flow of its translation at unit factor (V); the ground's: the flow of
  // its translation at the map's factor (f V) and of one m of vertical speed (f W_vz). Between
  // nodes all are bilinear, as the estimator's W.
  constexpr int S = 6;
  constexpr int M = kGround ? 5 : 4;  // sums per node
  const bool alt = !kGround && score_start;
  node_uv_.resize(static_cast<size_t>(cols) * rows * S);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const size_t n = static_cast<size_t>(j) * cols + i;
      const auto W = start_.node(i, j);
      Eigen::Vector2d uw = Eigen::Vector2d::Zero(), uv = Eigen::Vector2d::Zero();
      for (int d : rot_)
        uw += W.col(d).cast<double>() * e.y[d];
      for (int d : trans_)
        uv += W.col(d).cast<double>() * e.y[d];
      float* o = &node_uv_[n * S];
      o[0] = static_cast<float>((uw.x() + f_[n] * uv.x()) / s);
      o[1] = static_cast<float>((uw.y() + f_[n] * uv.y()) / s);
      const double k = kGround ? f_[n] : 1.0;
      o[2] = static_cast<float>(k * uv.x() / s);
      o[3] = static_cast<float>(k * uv.y() / s);
      if constexpr (kGround)
      {
        const Eigen::Vector2d uz = vz_ >= 0 ? Eigen::Vector2d(W.col(vz_).cast<double>()) : Eigen::Vector2d::Zero();
        o[4] = static_cast<float>(f_[n] * uz.x() / s);
        o[5] = static_cast<float>(f_[n] * uz.y() / s);
      }
      else
      {
        // The start's depth as a second hypothesis (score_start): the flow at factor 1.
        o[4] = static_cast<float>((uw.x() + uv.x()) / s);
        o[5] = static_cast<float>((uw.y() + uv.y()) / s);
      }
    }
  if (config_.warp_integration_steps > 0)
  {
    // The warps follow the field along each point's path (NodeFlowField): the estimate's with the
    // map (o[0], o[1]) and, scoring the start, the start's (o[4], o[5]).
    const size_t nodes = static_cast<size_t>(cols) * rows;
    node_warp_.resize(nodes * 4);
    NodeFlowField field;
    field.stride = S;
    field.cols = cols;
    field.rows = rows;
    field.step_x = start_.nodeX(1);
    field.step_y = start_.nodeY(1);
    field.scale = s;
    for (int hyp = 0; hyp < (alt ? 2 : 1); ++hyp)
    {
      field.uv = node_uv_.data() + 4 * hyp;
      for (size_t n = 0; n < nodes; ++n)
      {
        double dx, dy;
        field.displacement(static_cast<double>(n % cols) * field.step_x, static_cast<double>(n / cols) * field.step_y,
                           config_.warp_integration_steps, dx, dy);
        node_warp_[n * 4 + 2 * hyp] = static_cast<float>(dx / s);
        node_warp_[n * 4 + 2 * hyp + 1] = static_cast<float>(dy / s);
      }
    }
    for (size_t n = 0; n < nodes; ++n)
      for (int hyp = 0; hyp < (alt ? 2 : 1); ++hyp)
      {
        node_uv_[n * S + 4 * hyp] = node_warp_[n * 4 + 2 * hyp];
        node_uv_[n * S + 4 * hyp + 1] = node_warp_[n * 4 + 2 * hyp + 1];
      }
  }
  std::vector<double>& sums = kGround ? ground_sums_ : h_;
  sums.assign(f_.size() * (kGround ? M : 1), 0.0);
  if constexpr (!kGround)
  {
    b_.assign(f_.size(), 0.0);
    if (alt)
    {
      loss_cur_.assign(f_.size(), 0.0);
      loss_alt_.assign(f_.size(), 0.0);
    }
  }

  row_uv_.resize(static_cast<size_t>(cols) * S);
  const float su2 = static_cast<float>(std::pow(config_.sigma_flow_px / s, 2));
  const float si2 = static_cast<float>(config_.sigma_intensity * config_.sigma_intensity);
  const float inv_c2 = static_cast<float>(1.0 / (config_.loss_scale * config_.loss_scale));
  const float gain = static_cast<float>(e.quality.gain), offset = static_cast<float>(e.quality.offset);
  const float min_g2 = static_cast<float>(config_.min_gradient * config_.min_gradient);
  const float xmax = static_cast<float>(w - 1), ymax = static_cast<float>(h - 1);
  const int step = config_.depth_filter_pixel_step;
  for (int r = kBorder; r < h - kBorder; r += step)
  {
    const Tap& rt = row_taps_[static_cast<size_t>(r)];
    if (rt.nearest < first_node_row)
      continue;
    const float* i1 = prev.blurred.ptr<float>(r);
    const float* gxr = prev.gx.ptr<float>(r);
    const float* gyr = prev.gy.ptr<float>(r);
    const float b = static_cast<float>(rt.frac);
    const float* n0 = &node_uv_[static_cast<size_t>(rt.node) * cols * S];
    const float* n1 = n0 + static_cast<size_t>(cols) * S;
    for (int q = 0; q < cols * S; ++q)
      row_uv_[static_cast<size_t>(q)] = (1.f - b) * n0[q] + b * n1[q];
    const size_t near_row = static_cast<size_t>(rt.nearest) * cols;
    // Column runs that share their nearest node: the sums stay in registers along a run.
    for (int i = 0; i < cols; ++i)
    {
      float acc[M] = {};
      for (int c = near_begin_[static_cast<size_t>(i)]; c < near_begin_[static_cast<size_t>(i) + 1]; c += step)
      {
        const float dx = gxr[c], dy = gyr[c];
        const float g2 = dx * dx + dy * dy;
        if (g2 < min_g2)
          continue;  // no texture: no information on the depth, and most of a scene's pixels
        const float a = col_frac_[static_cast<size_t>(c)];
        const float* p = &row_uv_[static_cast<size_t>(col_node_[static_cast<size_t>(c)]) * S];
        float v[S];
        for (int q = 0; q < S; ++q)
          v[q] = p[q] + a * (p[S + q] - p[q]);
        const float xw = c + v[0], yw = r + v[1];
        if (!(xw >= 0.f && yw >= 0.f && xw <= xmax && yw <= ymax))
          continue;
        const float g = dx * v[2] + dy * v[3];
        const float res = bilinear(cur.blurred, xw, yw) - (gain * i1[c] + offset);
        // Cauchy weight over J: (1/J) / (1 + res²/(c² J)) = 1 / (J + res²/c²).
        const float wj = 1.f / (si2 + su2 * g2 + res * res * inv_c2);
        acc[0] += wj * g * g;
        acc[1] -= wj * g * res;
        if constexpr (kGround)
        {
          const float gz = dx * v[4] + dy * v[5];
          acc[2] += wj * g * gz;
          acc[3] += wj * gz * gz;
          acc[4] -= wj * gz * res;
        }
        else if (alt)
        {
          const float xa = c + v[4], ya = r + v[5];
          if (xa >= 0.f && ya >= 0.f && xa <= xmax && ya <= ymax)
          {
            const float ra = bilinear(cur.blurred, xa, ya) - (gain * i1[c] + offset);
            // A bounded loss (Geman-McClure) of each hypothesis's residual.
            const float iJ = inv_c2 / (si2 + su2 * g2);
            const float q = res * res * iJ, qa = ra * ra * iJ;
            acc[2] += q / (1.f + q);
            acc[3] += qa / (1.f + qa);
          }
        }
      }
      const size_t n = near_row + static_cast<size_t>(i);
      if constexpr (kGround)
        for (int q = 0; q < M; ++q)
          ground_sums_[n * M + static_cast<size_t>(q)] += acc[q];
      else
      {
        h_[n] += acc[0];
        b_[n] += acc[1];
        if (alt)
        {
          loss_cur_[n] += acc[2];
          loss_alt_[n] += acc[3];
        }
      }
    }
  }
}

void NodeDepthFilter::accumulate(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e,
                                 int first_node_row)
{
  accumulatePass<false>(prev, cur, e, first_node_row);
}

void NodeDepthFilter::measure(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e)
{
  // With the restart test the map's pass also scores each node's pixels at the start's depth.
  const bool restart = config_.depth_filter_restart_ratio > 0.0;
  accumulatePass<false>(prev, cur, e, 0, restart);
  if (config_.depth_filter_ground_speed && !anchors_.empty())
  {
    // Its further passes overwrite h_ and b_: the map is measured with this pair's own.
    h0_ = h_;
    b0_ = b_;
    measureGroundScale(prev, cur, e);
    h_.swap(h0_);
    b_.swap(b0_);
  }
  for (size_t n = 0; n < f_.size(); ++n)
  {
    if (!(h_[n] > 0.0) || !std::isfinite(b_[n]))
      continue;  // no textured pixel, or no translation that moves this node's pixels
    if (restart && loss_alt_[n] < config_.depth_filter_restart_ratio * loss_cur_[n])
    {
      // The start's depth fits the node's pixels better than the map's: the map's value is out
      // of the measurement's reach (one Gauss-Newton step from a warp whose pixels do not
      // correspond agrees with whatever it started from), so the node starts again.
      f_[n] = 1.0;
      var_[n] = restart_var_[n];
      ++restarted_;
      continue;
    }
    const double z = f_[n] + b_[n] / h_[n];
    const double R = config_.depth_filter_inflation / h_[n];
    if (!scalar_kalman::passesGate(f_[n], var_[n], z, R, 3.0))
      continue;  // gate: one pair's measurement far outside the map's uncertainty
    scalar_kalman::update(f_[n], var_[n], z, R);
    f_[n] = clampFactor(f_[n], config_.depth_filter_min_factor);
  }
}

bool NodeDepthFilter::anchorRatio(double& median, double& variance)
{
  // Each anchor's measured factor over the map's: the factor the pair's translation needs there.
  anchor_f_.clear();
  for (size_t n : anchors_)
    if (h_[n] > 0.0 && std::isfinite(b_[n]))
      anchor_f_.push_back(1.0 + b_[n] / (h_[n] * f_[n]));
  if (anchor_f_.size() < minGroundNodes(anchors_.size()))
    return false;  // too little ground seen (occluded, or no texture)
  medianAndVariance(anchor_f_, median, variance);
  return median > 0.0 && std::isfinite(median) && std::isfinite(variance);
}

void NodeDepthFilter::measureGroundScale(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e)
{
  // The ground is where the start puts it (the mounting gives its depth), so the anchors' median
  // ratio is the true translation over the estimated one; the far scene, whose depth the map
  // only guesses, has no say in it. A median, since obstacles stand on some anchors (measured
  // nearer). h_ and b_ hold the pass with e's own translation.
  double S = 1.0, ratio = 1.0, var = 0.0;
  for (int pass = 0; pass < kGroundScalePasses; ++pass)
  {
    if (pass > 0)
    {
      scaled_.y = e.y;
      for (int d : trans_)
        scaled_.y[d] *= S;
      scaled_.quality = e.quality;
      accumulate(prev, cur, scaled_, anchor_row0_);  // the rows the anchors' sums come from
    }
    if (!anchorRatio(ratio, var))
      break;
    const double before = S;
    S = std::min(std::max(S * ratio, kGroundScaleMin), kGroundScaleMax);
    ground_measured_ = true;
    ground_scale_ = S;
    ground_scale_var_ = var * before * before;
    if (std::abs(ratio - 1.0) < kGroundScaleTolerance)
      break;
  }
  // The vertical speed from the ground too, and the scale again with it: the map's ground can
  // tilt (its nodes start as unsure as the rest), and on the ground a vertical speed and a
  // scale step of the translation move the pixels nearly alike (vertically; only the scale moves
  // them sideways). A median ratio of one factor per anchor takes a translation that is short and
  // climbs for one that is nearly right: at 10 Hz, braking to a crossing, the anchors' ratio
  // said 1.02-1.05 where the speed was 15-20 % short and the vertical speed 0.2 m/s off. The
  // joint step (scale and vertical speed, robustly weighted) gives the vertical step, and the
  // scale is read again as above, each anchor's own step with the vertical step's share taken
  // out, their median. Only where the median's scale is near 1: after a larger correction the
  // map's ground, which the step is measured against, was built with a translation that far
  // off (5.6 mm per frame of vertical error added in the test).
  if (vz_ < 0 || !ground_measured_ || std::abs(ground_scale_ - 1.0) > kGroundVerticalMaxScaleStep)
    return;
  scaled_.y = e.y;
  for (int d : trans_)
    scaled_.y[d] *= ground_scale_;
  scaled_.quality = e.quality;
  for (int pass = 0; pass < kGroundVerticalPasses; ++pass)
  {
    accumulatePass<true>(prev, cur, scaled_, anchor_row0_);
    double ds = 0.0, dz = 0.0, var_s = 0.0, var_z = 0.0;
    if (!solveGroundVertical(ds, dz, var_s, var_z))
      break;
    const double before = ground_scale_;
    ground_scale_ = std::min(std::max(before * (1.0 + ds), kGroundScaleMin), kGroundScaleMax);
    for (int d : trans_)
      scaled_.y[d] *= ground_scale_ / before;
    scaled_.y[vz_] += dz;
    ground_vz_ = scaled_.y[vz_] - ground_scale_ * e.y[vz_];
    ground_scale_var_ = var_s * before * before;
    ground_vz_var_ = var_z;
    if (std::abs(dz) < kGroundVerticalTolerance && std::abs(ds) < kGroundScaleTolerance)
      break;
  }
}

bool NodeDepthFilter::solveGroundVertical(double& ds, double& dz, double& var_s, double& var_z)
{
  // Per anchor n, the sums of its pixels for a relative scale step ds and a vertical step dz
  // (a_ss, b_s, a_sz, a_zz, b_z). Weighted least squares over the anchors, each weighted by a
  // Cauchy weight of its own scale step given dz (an obstacle's is far off), from the median.
  constexpr size_t M = 5;
  auto ownScale = [this](size_t n, double z) {
    const double* g = &ground_sums_[n * M];
    return (g[1] - g[2] * z) / g[0];
  };
  auto measured = [this](size_t n) {
    const double* g = &ground_sums_[n * M];
    return g[0] > 0.0 && g[3] > 0.0 && std::isfinite(g[1]) && std::isfinite(g[4]);
  };
  ds = 0.0;
  dz = 0.0;
  // The spread of the anchors' own scale steps around ds (1.4826 MAD), and their count.
  auto spread = [&]() {
    anchor_f_.clear();
    for (size_t n : anchors_)
      if (measured(n))
        anchor_f_.push_back(std::abs(ownScale(n, dz) - ds));
    return anchor_f_.empty() ? 0.0 : 1.4826 * medianInPlace(anchor_f_);
  };
  if (spread() == 0.0 || anchor_f_.size() < minGroundNodes(anchors_.size()))
    return false;
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  for (int it = 0; it < 4; ++it)
  {
    const double c = 2.385 * std::max(spread(), 1e-9);
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    A.setZero();
    for (size_t n : anchors_)
    {
      if (!measured(n))
        continue;
      const double* g = &ground_sums_[n * M];
      const double u = (ownScale(n, dz) - ds) / c;
      const double w = 1.0 / (1.0 + u * u);
      A(0, 0) += w * g[0];
      A(0, 1) += w * g[2];
      A(1, 1) += w * g[3];
      rhs += w * Eigen::Vector2d(g[1], g[4]);
    }
    A(1, 0) = A(0, 1);
    if (!(A.determinant() > 1e-9 * A(0, 0) * A(1, 1)))
      return false;  // the ground does not tell the two apart (no vertical flow seen)
    const Eigen::Vector2d x = A.ldlt().solve(rhs);
    ds = x[0];
    dz = x[1];
  }
  // The scale step: the anchors' median of their own, given the vertical step (robust to the
  // obstacles among them, as anchorRatio's), its variance from their spread as there.
  anchor_f_.clear();
  for (size_t n : anchors_)
    if (measured(n))
      anchor_f_.push_back(ownScale(n, dz));
  medianAndVariance(anchor_f_, ds, var_s);
  // The vertical step's variance in the measurement convention of the map (inflation over the
  // information).
  var_z = config_.depth_filter_inflation * A.inverse()(1, 1);
  return std::isfinite(ds) && std::isfinite(dz) && std::isfinite(var_s) && std::isfinite(var_z);
}

void NodeDepthFilter::applyGroundScale(MotionEstimate& e) const
{
  if (!ground_measured_ || e.y.size() != start_.numDofs())
    return;
  // v' = s v + dz e_z: Cov(v') = s² Cov(v) + var(s) v vᵀ + var(dz) e_z e_zᵀ, Cov(v', ω) =
  // s Cov(v, ω); the same for the data's own covariance, the information's inverse.
  const double s = ground_scale_;
  const int k = static_cast<int>(e.y.size());
  VectorK v = VectorK::Zero(k), J = VectorK::Ones(k), z = VectorK::Zero(k);
  for (int d : trans_)
  {
    v[d] = e.y[d];
    J[d] = s;
  }
  if (vz_ >= 0)
    z[vz_] = 1.0;
  auto scaled = [&](const MatrixK& C) -> MatrixK {
    return MatrixK(J.asDiagonal() * C * J.asDiagonal() + ground_scale_var_ * v * v.transpose() +
                   ground_vz_var_ * z * z.transpose());
  };
  e.covariance = scaled(e.covariance);
  const Eigen::LDLT<MatrixK> info(e.information);
  if (info.info() == Eigen::Success && info.isPositive())
  {
    const MatrixK data_cov = scaled(info.solve(MatrixK::Identity(k, k)));
    const Eigen::LDLT<MatrixK> back(data_cov);
    if (back.info() == Eigen::Success)
      e.information = back.solve(MatrixK::Identity(k, k));
  }
  for (int d : trans_)
    e.y[d] *= s;
  if (vz_ >= 0)
    e.y[vz_] += ground_vz_;
}

void NodeDepthFilter::move(const MotionEstimate& e)
{
  // Each node's point, seen from the new camera, splatted bilinearly onto the grid; each node
  // then takes the mean of the points that land on it near their weighted median: within a
  // factor of 1.5 of it, or within the two points' combined relative std where that is wider (a
  // map still forming is smoothed as before). A mean of everything that lands on a node mixes
  // depths across an occluding edge: a facade node 40 m away that a near neighbour's point
  // reaches with a quarter of its weight came out near 4 m, and the measurements, linearised at
  // that depth, kept it there (doc/outdoors.md).
  const Eigen::Isometry3d T = cameraMotion(e.y, start_.dofs(), start_.baseToCamera()).inverse();
  const PinholeCamera& cam = start_.camera();
  const int cols = start_.gridCols(), rows = start_.gridRows();
  splat_.clear();
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const size_t n = static_cast<size_t>(j) * cols + i;
      const double z = 1.0 / (f_[n] * rho_start_[n]);
      const Eigen::Vector3d X((start_.nodeX(i) - cam.cx) / cam.fx * z, (start_.nodeY(j) - cam.cy) / cam.fy * z, z);
      const Eigen::Vector3d Xc = T * X;
      if (!(Xc.z() > 1e-6))
        continue;
      const double gx = (cam.fx * Xc.x() / Xc.z() + cam.cx) / start_.nodeX(1);
      const double gy = (cam.fy * Xc.y() / Xc.z() + cam.cy) / start_.nodeY(1);
      if (!(gx > -1.0 && gy > -1.0 && gx < cols && gy < rows))
        continue;
      const double rel = var_[n] / (f_[n] * f_[n]);
      const int i0 = static_cast<int>(std::floor(gx)), j0 = static_cast<int>(std::floor(gy));
      const double a = gx - i0, b = gy - j0;
      const double wts[4] = { (1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b };
      for (int k = 0; k < 4; ++k)
      {
        const int ii = i0 + (k & 1), jj = j0 + (k >> 1);
        if (ii < 0 || jj < 0 || ii >= cols || jj >= rows || !(wts[k] > 0.0))
          continue;
        const size_t m = static_cast<size_t>(jj) * cols + ii;
        splat_.push_back({ m, wts[k], 1.0 / (Xc.z() * rho_start_[m]), rel });
      }
    }
  std::sort(splat_.begin(), splat_.end(),
            [](const Splat& x, const Splat& y) { return x.node < y.node || (x.node == y.node && x.f < y.f); });
  reached_.assign(f_.size(), false);
  const double tolerance = std::log(1.5);
  for (size_t a = 0; a < splat_.size();)
  {
    const size_t m = splat_[a].node;
    size_t b = a;
    double total = 0.0;
    for (; b < splat_.size() && splat_[b].node == m; ++b)
      total += splat_[b].w;
    if (total > 0.25)
    {
      size_t mid = b - 1;  // the weighted median (the points are in order of their factor)
      double c = 0.0;
      for (size_t k = a; k < b; ++k)
        if ((c += splat_[k].w) >= 0.5 * total)
        {
          mid = k;
          break;
        }
      const double median = splat_[mid].f, median_rel = splat_[mid].rel;
      double w = 0.0, fs = 0.0, vs = 0.0;
      for (size_t k = a; k < b; ++k)
        if (std::abs(std::log(splat_[k].f / median)) <= std::max(tolerance, std::sqrt(splat_[k].rel + median_rel)))
        {
          w += splat_[k].w;
          fs += splat_[k].w * splat_[k].f;
          vs += splat_[k].w * splat_[k].rel * splat_[k].f * splat_[k].f;
        }
      f_[m] = clampFactor(fs / w, config_.depth_filter_min_factor);
      var_[m] = vs / w;
      reached_[m] = true;
    }
    a = b;
  }
  // A node no point reaches (the part of the scene coming into view) starts again, as unsure as
  // the start. Where the start knows some nodes' depth and not the rest's (the anchors: a
  // ground-plane start, whose rays above the horizon get a far bound, not a depth), a node it
  // does not know takes the inverse depth of the farther of the nearest reached nodes on its
  // row's two sides (what comes into view behind an occluding edge is the farther surface). In a
  // turn the scene coming in from the side goes on from what the image's edge shows: a car
  // turning at 2.9 deg a frame brings in a node column a frame, and with the start's 10 m for
  // each (facades at 4-40 m), seed 1 at 10 Hz was 21 % slow over its first turn; from the row's
  // neighbour, 6 %. Elsewhere the start's depth is the scene's typical one, and a node takes it:
  // on the rendered room (a constant-depth start) the neighbour's made the rotation 40 % worse.
  for (size_t m = 0; m < f_.size(); ++m)
  {
    if (reached_[m])
      continue;
    f_[m] = 1.0;
    var_[m] = config_.depth_filter_prior * config_.depth_filter_prior;
    if (anchors_.empty() || std::binary_search(anchors_.begin(), anchors_.end(), m))
      continue;
    const size_t row0 = m - m % static_cast<size_t>(cols), row1 = row0 + static_cast<size_t>(cols);
    double rho = 0.0;  // the farther side's inverse depth (0: none reached)
    for (size_t n = m; n-- > row0;)
      if (reached_[n])
      {
        rho = f_[n] * rho_start_[n];
        break;
      }
    for (size_t n = m + 1; n < row1; ++n)
      if (reached_[n])
      {
        const double r = f_[n] * rho_start_[n];
        rho = rho > 0.0 ? std::min(rho, r) : r;
        break;
      }
    if (rho > 0.0)
      f_[m] = clampFactor(rho / rho_start_[m], config_.depth_filter_min_factor);
  }
}

void NodeDepthFilter::holdMean()
{
  // The map keeps the start's scale where the start is sure of it. Without anchors, the mean
  // factor weighted by the start's certainty per node (1 / (relative variance + 0.01); a start
  // of one certainty everywhere, a constant depth, weighs all nodes alike) is held at 1. A start
  // that knows some nodes only (the ground plane: the mounting gives the road's depth) holds the
  // median factor of those anchors at 1: an obstacle standing where the start put the road (a
  // parked car, a facade below the horizon) is measured nearer, and a median ignores it where a
  // mean would scale the whole map by it.
  double g = 0.0;
  if (anchors_.empty())
  {
    double sum = 0.0, wsum = 0.0;
    for (size_t n = 0; n < f_.size(); ++n)
    {
      const double w = scale_weight_.empty() ? 1.0 : scale_weight_[n];
      sum += w * f_[n];
      wsum += w;
    }
    g = wsum / sum;
  }
  else
  {
    // The road pitched by the body's pitch (about base_link's origin on the road): each
    // anchor's inverse depth there over the unpitched plane's, -(n·d)/(n·c) over -d_z/c_z.
    anchor_f_.clear();
    const Eigen::Vector3d c = start_.baseToCamera().translation();
    const Eigen::Vector3d normal(-std::sin(pitch_), 0.0, std::cos(pitch_));
    for (size_t k = 0; k < anchors_.size(); ++k)
    {
      const Eigen::Vector3d& d = anchor_ray_[k];
      const double pitched = pitch_ == 0.0 ? 1.0 : (normal.dot(d) / normal.dot(c)) / (d.z() / c.z());
      anchor_f_.push_back(pitched > 0.0 ? f_[anchors_[k]] / pitched : f_[anchors_[k]]);
    }
    g = 1.0 / medianInPlace(anchor_f_);
  }
  if (!(g > 0.0) || !std::isfinite(g))
  {
    reset();
    return;
  }
  for (size_t n = 0; n < f_.size(); ++n)
  {
    f_[n] *= g;
    var_[n] *= g * g;
  }
}

BasisFlowField NodeDepthFilter::basis() const
{
  BasisFlowField b;
  writeBasis(b);
  return b;
}

void NodeDepthFilter::writeBasis(BasisFlowField& b) const
{
  const bool same = b.gridCols() == start_.gridCols() && b.gridRows() == start_.gridRows() &&
                    b.numDofs() == start_.numDofs() && b.data().size() == start_.data().size();
  if (!same)
  {
    b = start_;
    b.provenance = start_.provenance + ", translational flows scaled by the inverse depth filtered from the images";
  }
  const int cols = start_.gridCols();
  const double floor2 = config_.depth_filter_floor * config_.depth_filter_floor;
  b.translation_rel_var.resize(f_.size());
  for (int j = 0; j < start_.gridRows(); ++j)
    for (int i = 0; i < cols; ++i)
    {
      const size_t n = static_cast<size_t>(j) * cols + i;
      auto W = b.node(i, j);
      const auto W0 = start_.node(i, j);
      W = W0;
      for (int d : trans_)
        W.col(d) *= static_cast<float>(f_[n]);
      b.translation_rel_var[n] = static_cast<float>(var_[n] / (f_[n] * f_[n]) + floor2);
    }
}
}  // namespace hfr_egomotion
