#include "hfr_egomotion/learning/learner.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>
#include <opencv2/optflow.hpp>
#include <opencv2/video/tracking.hpp>

#include "hfr_egomotion/runtime/gradients.h"
#include "hfr_egomotion/data/sequence_io.h"

namespace hfr_egomotion
{
std::string LearnReport::text() const
{
  std::ostringstream o;
  o << "method: " << method << "\n"
    << "frame pairs used: " << pairs << "\n"
    << "learned DOF:";
  for (const auto& d : learned)
    o << " " << d;
  o << " (the others analytic)\nexcitation (RMS per-frame motion, m or rad):";
  for (size_t i = 0; i < learned.size(); ++i)
    o << " " << learned[i] << "=" << excitation[i];
  o << "\nresidual RMS after the fit: " << residual_rms << " " << residual_unit << "\n"
    << "grid nodes: " << nodes << ", filled from neighbours: " << nodes_filled << "\n";
  return o.str();
}

BasisLearnerBase::BasisLearnerBase(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                   LearnerConfig config)
  : camera_(camera), T_base_camera_(T_base_camera), config_(std::move(config))
{
  if (!camera_.valid())
    throw LearnerError("the camera's intrinsics are invalid");
  if (config_.grid_cols < 2 || config_.grid_rows < 2 || config_.grid_cols > 256 || config_.grid_rows > 256)
    throw LearnerError("the learning grid needs 2..256 nodes per axis");
  if (config_.dofs.empty())
    throw LearnerError("no DOF to learn");
  // The pure camera-rotation part of every DOF's flow is exact given the intrinsics: the analytic
  // field of a scene at infinity (inverse depth 0). What depends on the scene is the flow of
  // the camera's translation, which a base rotation also causes when the camera sits off its
  // axis (the lever arm): those DOF are learned too.
  analytic_ = BasisFlowField::analytic(camera_, T_base_camera_, config_.dofs, config_.grid_cols, config_.grid_rows,
                                       [](double, double) { return 0.0; }, "learning grid");
  const BasisFlowField near = BasisFlowField::analytic(camera_, T_base_camera_, config_.dofs, config_.grid_cols,
                                                       config_.grid_rows, constantInverseDepth(1.0), "");
  for (size_t d = 0; d < config_.dofs.size(); ++d)
  {
    double depth_part = 0.0;
    for (int j = 0; j < config_.grid_rows; ++j)
      for (int i = 0; i < config_.grid_cols; ++i)
        depth_part = std::max(depth_part, static_cast<double>((near.node(i, j).col(static_cast<long>(d)) -
                                                               analytic_.node(i, j).col(static_cast<long>(d)))
                                                                  .norm()));
    if (config_.learn_rotation || depth_part > 1e-6)
      learned_.push_back(static_cast<int>(d));
  }
  if (learned_.empty())
    throw LearnerError("nothing to learn: the DOF are all rotational and rotation stays analytic "
                       "(learn rotation too, or add translational DOF)");
  // Flows of the camera's own twist (optical frame): rotation columns exact, translation
  // columns zero (scene at infinity). The learner fits, per node, the map from the camera's
  // translation (or whole twist) to the remaining flow; every output DOF then follows from the
  // adjoint, so a base rotation's lever arm is covered without learning it separately.
  camera_rot_ = BasisFlowField::analytic(camera_, Eigen::Isometry3d::Identity(), allDofs(), config_.grid_cols,
                                         config_.grid_rows, [](double, double) { return 0.0; }, "camera rotation");
  regressors_ = config_.learn_rotation ? 6 : 3;
}

double BasisLearnerBase::nodeX(int i) const { return analytic_.nodeX(i); }
double BasisLearnerBase::nodeY(int j) const { return analytic_.nodeY(j); }

Vector6d BasisLearnerBase::cameraTwist(const Vector6d& motion) const
{
  return logSE3(T_base_camera_.inverse() * expSE3(motion) * T_base_camera_);
}

Eigen::Vector2d BasisLearnerBase::knownFlow(double x, double y, const Vector6d& motion) const
{
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
  if (config_.learn_rotation)
    return u;
  float w[12];
  camera_rot_.sample(x, y, w);
  const Vector6d xi = cameraTwist(motion);
  for (int d = 3; d < 6; ++d)
    u += Eigen::Vector2d(w[2 * d], w[2 * d + 1]) * xi[d];
  return u;
}

VectorK BasisLearnerBase::learnedMotion(const Vector6d& motion) const
{
  const Vector6d xi = cameraTwist(motion);
  return config_.learn_rotation ? VectorK(xi) : VectorK(xi.head<3>());
}

BasisFlowField BasisLearnerBase::finish(const std::string& provenance, LearnReport& report) const
{
  const int L = regressors_;
  const int n = static_cast<int>(ys_.size());
  if (n < std::max(10, 2 * L))
    throw LearnerError("too few frame pairs with motion to learn from: " + std::to_string(n) + " (needs at least " +
                       std::to_string(std::max(10, 2 * L)) + ")");
  report = LearnReport();
  report.pairs = n;
  double power = 0.0;
  for (const Vector6d& m : ys_)
    power += learnedMotion(m).squaredNorm() / n;
  for (int q : learned_)
  {
    const Dof dof = config_.dofs[static_cast<size_t>(q)];
    double s2 = 0.0;
    for (const Vector6d& y : ys_)
      s2 += y[static_cast<int>(dof)] * y[static_cast<int>(dof)];
    const double rms = std::sqrt(s2 / n);
    report.learned.push_back(dofName(dof));
    report.excitation.push_back(rms);
    const double need = isTranslation(dof) ? config_.min_excitation_translation : config_.min_excitation_rotation;
    if (!(rms >= need))
    {
      std::ostringstream o;
      o << "the recording has no motion on " << dofName(dof) << " (RMS " << rms << (isTranslation(dof) ? " m" : " rad")
        << " per frame, needs at least " << need << "): learn fewer DOF, or record motion on it";
      throw LearnerError(o.str());
    }
  }
  const int cols = config_.grid_cols, rows = config_.grid_rows, nodes = cols * rows;
  std::vector<Eigen::MatrixXd> W(static_cast<size_t>(nodes));
  std::vector<int> count(static_cast<size_t>(nodes), 0);
  std::vector<double> rms(static_cast<size_t>(nodes), 0.0);
  solveNodes(W, count, rms, config_.ridge * power);

  // Nodes without enough samples take the mean of their filled neighbours, ring by ring.
  std::vector<uchar> ok(static_cast<size_t>(nodes));
  int filled = 0;
  for (int i = 0; i < nodes; ++i)
  {
    ok[static_cast<size_t>(i)] = count[static_cast<size_t>(i)] >= config_.min_samples && W[static_cast<size_t>(i)].allFinite();
    filled += ok[static_cast<size_t>(i)] ? 0 : 1;
  }
  if (filled == nodes)
    throw LearnerError("no grid node had enough textured samples (" + std::to_string(config_.min_samples) +
                       " pairs): the images are texture-less or the motion is missing");
  std::vector<uchar> ok_next = ok;
  for (bool changed = true; changed;)
  {
    changed = false;
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i)
      {
        const size_t id = static_cast<size_t>(j) * cols + i;
        if (ok[id])
          continue;
        Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(2, L);
        double r = 0.0;
        int c = 0;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di)
          {
            const int ii = i + di, jj = j + dj;
            if ((di || dj) && ii >= 0 && jj >= 0 && ii < cols && jj < rows && ok[static_cast<size_t>(jj) * cols + ii])
            {
              sum += W[static_cast<size_t>(jj) * cols + ii];
              r += rms[static_cast<size_t>(jj) * cols + ii];
              ++c;
            }
          }
        if (c > 0)
        {
          W[id] = sum / c;
          rms[id] = r / c;
          ok_next[id] = 1;
          changed = true;
        }
      }
    ok = ok_next;
  }

  BasisFlowField out(camera_, T_base_camera_, config_.dofs, cols, rows);
  const bool flow_residual = residual_unit_ == "px";
  if (flow_residual)
    out.translation_rel_var.assign(static_cast<size_t>(nodes), 0.f);
  double r2 = 0.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const size_t id = static_cast<size_t>(j) * cols + i;
      auto node = out.node(i, j);
      node = analytic_.node(i, j);
      // A learned column: the exact camera-rotation part plus the learned map of the camera
      // twist that a unit motion of that DOF causes (the adjoint of the mounting).
      for (int d : learned_)
      {
        Vector6d e = Vector6d::Zero();
        e[static_cast<int>(config_.dofs[static_cast<size_t>(d)])] = 1.0;
        const Vector6d xi = adjoint(T_base_camera_.inverse()) * e;
        const Eigen::Vector2d learned = W[id] * (config_.learn_rotation ? Eigen::VectorXd(xi) : Eigen::VectorXd(xi.head<3>()));
        node.col(d) = (config_.learn_rotation ? Eigen::Vector2f::Zero() : Eigen::Vector2f(node.col(d))) +
                      learned.cast<float>();
      }
      r2 += rms[id] * rms[id];
      if (!flow_residual)
        continue;
      // Basis uncertainty from the learning residual, relative to the learned flow's power.
      double flow2 = 0.0;
      for (const Vector6d& m : ys_)
        flow2 += (W[id] * learnedMotion(m)).squaredNorm();
      flow2 /= n;
      out.translation_rel_var[id] = static_cast<float>(std::min(4.0, rms[id] * rms[id] / std::max(flow2, 1e-12)));
    }
  out.provenance = provenance;
  report.residual_rms = std::sqrt(r2 / nodes);
  report.residual_unit = flow_residual ? "px of flow (robust std per node)" : "(normalised brightness residual)";
  report.method = method_;
  report.nodes = nodes;
  report.nodes_filled = filled;
  return out;
}

// ---------------------------------------------------------------------------------------------
struct FlowBasisLearner::State
{
  cv::Ptr<cv::DenseOpticalFlow> flow;
  cv::Mat f, gx, gy, mag;
  std::vector<float> u, v;
};

FlowBasisLearner::FlowBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                   LearnerConfig config)
  : BasisLearnerBase(camera, T_base_camera, std::move(config)), s_(new State)
{
  residual_unit_ = "px";
  method_ = "dense optical flow (" + std::string(config_.flow == "tvl1" ? "TV-L1" : "DIS, MEDIUM preset") +
            "), median per node cell, Cauchy-weighted ridge regression per node";
  if (config_.flow == "dis")
    s_->flow = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  else if (config_.flow == "tvl1")
    s_->flow = cv::optflow::DualTVL1OpticalFlow::create();
  else
    throw LearnerError("unknown optical flow '" + config_.flow + "' (dis or tvl1)");
}
FlowBasisLearner::~FlowBasisLearner() = default;

void FlowBasisLearner::addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion)
{
  if (prev8.type() != CV_8UC1 || cur8.type() != CV_8UC1 || prev8.size() != cur8.size() ||
      prev8.cols != camera_.width || prev8.rows != camera_.height)
    throw LearnerError("frames must be 8-bit grey images of the camera's size");
  s_->flow->calc(prev8, cur8, s_->f);
  addFlow(s_->f, prev8, motion);
}

void FlowBasisLearner::addFlow(const cv::Mat& flow, const cv::Mat& prev8, const Vector6d& motion)
{
  if (flow.type() != CV_32FC2 || flow.cols != camera_.width || flow.rows != camera_.height)
    throw LearnerError("the flow must be CV_32FC2 at the camera's size");
  State& s = *s_;
  cv::Sobel(prev8, s.gx, CV_32F, 1, 0, 3, 1.0 / (8.0 * 255.0));
  cv::Sobel(prev8, s.gy, CV_32F, 0, 1, 3, 1.0 / (8.0 * 255.0));
  cv::magnitude(s.gx, s.gy, s.mag);
  const int cols = config_.grid_cols, rows = config_.grid_rows;
  const double hx = 0.5 * camera_.width / (cols - 1), hy = 0.5 * camera_.height / (rows - 1);
  std::vector<cv::Vec2f> sample(static_cast<size_t>(cols) * rows);
  std::vector<uchar> valid(sample.size(), 0);
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i)
    {
      const double x = nodeX(i), y = nodeY(j);
      const int x0 = std::max(0, static_cast<int>(std::floor(x - hx))), x1 = std::min(flow.cols - 1, static_cast<int>(std::ceil(x + hx)));
      const int y0 = std::max(0, static_cast<int>(std::floor(y - hy))), y1 = std::min(flow.rows - 1, static_cast<int>(std::ceil(y + hy)));
      s.u.clear();
      s.v.clear();
      double tex = 0.0;
      for (int r = y0; r <= y1; ++r)
      {
        const cv::Vec2f* fr = flow.ptr<cv::Vec2f>(r);
        const float* mr = s.mag.ptr<float>(r);
        for (int c = x0; c <= x1; ++c)
        {
          tex += mr[c];
          if (std::isfinite(fr[c][0]) && std::isfinite(fr[c][1]))
          {
            s.u.push_back(fr[c][0]);
            s.v.push_back(fr[c][1]);
          }
        }
      }
      const size_t id = static_cast<size_t>(j) * cols + i;
      tex /= std::max(1, (x1 - x0 + 1) * (y1 - y0 + 1));
      if (s.u.size() < 4 || tex < config_.min_texture)
        continue;
      // The median of the cell: robust to the flow's errors at occlusions and edges.
      const size_t mid = s.u.size() / 2;
      std::nth_element(s.u.begin(), s.u.begin() + static_cast<long>(mid), s.u.end());
      std::nth_element(s.v.begin(), s.v.begin() + static_cast<long>(mid), s.v.end());
      const Eigen::Vector2d known = knownFlow(x, y, motion);
      sample[id] = cv::Vec2f(static_cast<float>(s.u[mid] - known.x()), static_cast<float>(s.v[mid] - known.y()));
      valid[id] = 1;
    }
  samples_.push_back(std::move(sample));
  valid_.push_back(std::move(valid));
  ys_.push_back(motion);
}

void FlowBasisLearner::solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count, std::vector<double>& rms,
                                  double ridge) const
{
  const int L = regressors_;
  const int n = static_cast<int>(ys_.size());
  std::vector<VectorK> y(static_cast<size_t>(n));
  for (int p = 0; p < n; ++p)
    y[static_cast<size_t>(p)] = learnedMotion(ys_[static_cast<size_t>(p)]);
  std::vector<double> wgt, res, sorted;
  for (size_t id = 0; id < W.size(); ++id)
  {
    std::vector<int> use;
    for (int p = 0; p < n; ++p)
      if (valid_[static_cast<size_t>(p)][id])
        use.push_back(p);
    count[id] = static_cast<int>(use.size());
    W[id] = Eigen::MatrixXd::Zero(2, L);
    if (count[id] < L + 1)
      continue;
    wgt.assign(use.size(), 1.0);
    res.assign(use.size(), 0.0);
    // Cauchy-weighted ridge regression of the node's flow on y, scale from the median residual.
    for (int it = 0; it < 6; ++it)
    {
      Eigen::MatrixXd A = Eigen::MatrixXd::Identity(L, L) * ridge;
      Eigen::MatrixXd B = Eigen::MatrixXd::Zero(L, 2);
      for (size_t q = 0; q < use.size(); ++q)
      {
        const VectorK& yy = y[static_cast<size_t>(use[q])];
        const cv::Vec2f& f = samples_[static_cast<size_t>(use[q])][id];
        A += wgt[q] * yy * yy.transpose();
        B.col(0) += wgt[q] * yy * f[0];
        B.col(1) += wgt[q] * yy * f[1];
      }
      W[id] = A.ldlt().solve(B).transpose();
      for (size_t q = 0; q < use.size(); ++q)
      {
        const cv::Vec2f& f = samples_[static_cast<size_t>(use[q])][id];
        res[q] = (Eigen::Vector2d(f[0], f[1]) - W[id] * y[static_cast<size_t>(use[q])]).norm();
      }
      sorted = res;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
      const double c = 2.385 * std::max(0.02, 1.4826 * sorted[sorted.size() / 2]);
      for (size_t q = 0; q < use.size(); ++q)
        wgt[q] = 1.0 / (1.0 + (res[q] / c) * (res[q] / c));
    }
    // Robust residual scale (px), the basis uncertainty of this node.
    rms[id] = 1.4826 * sorted[sorted.size() / 2];
  }
}

// ---------------------------------------------------------------------------------------------
GradientBasisLearner::GradientBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                           LearnerConfig config)
  : BasisLearnerBase(camera, T_base_camera, std::move(config))
{
  residual_unit_ = "brightness";
  method_ = "image gradients (brightness constancy) at pyramid level " + std::to_string(config_.gradient_level) +
            ", weighted least squares per node";
  if (config_.gradient_level < 0 || config_.gradient_level > 4)
    throw LearnerError("the gradient learner's level must be in 0..4");
  const size_t nodes = static_cast<size_t>(config_.grid_cols) * config_.grid_rows;
  const int L2 = 2 * regressors_;
  A_.assign(nodes, Eigen::MatrixXd::Zero(L2, L2));
  b_.assign(nodes, Eigen::VectorXd::Zero(L2));
  c_.assign(nodes, 0.0);
  m_.assign(nodes, 0.0);
  n_.assign(nodes, 0);
  last_pair_.assign(nodes, -1);
}

void GradientBasisLearner::addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion)
{
  if (prev8.type() != CV_8UC1 || cur8.type() != CV_8UC1 || prev8.size() != cur8.size() ||
      prev8.cols != camera_.width || prev8.rows != camera_.height)
    throw LearnerError("frames must be 8-bit grey images of the camera's size");
  const int level = config_.gradient_level;
  cv::Mat gp, gc;
  toGrayFloat(prev8, PixelEncoding::Mono8, gp);
  toGrayFloat(cur8, PixelEncoding::Mono8, gc);
  FramePyramid pp, pc;
  pp.build(gp, level + 1);
  pc.build(gc, level + 1);
  const PyramidLevel &P = pp.level(level), &C = pc.level(level);
  const double s = std::ldexp(1.0, level);
  const int L = regressors_;
  const VectorK y = learnedMotion(motion);
  const int cols = config_.grid_cols, rows = config_.grid_rows;
  const double sx = (camera_.width - 1.0) / (cols - 1), sy = (camera_.height - 1.0) / (rows - 1);
  const int pair = static_cast<int>(ys_.size());
  Eigen::VectorXd a(2 * L);
  const int B = 2;
  for (int r = B; r < P.blurred.rows - B; ++r)
    for (int c = B; c < P.blurred.cols - B; ++c)
    {
      // Full-resolution position of this pixel centre, its nearest node, the known flow.
      const double X = (c + 0.5) * s - 0.5, Y = (r + 0.5) * s - 0.5;
      const Eigen::Vector2d k = knownFlow(X, Y, motion) / s;
      const float xs = static_cast<float>(c + k.x()), ys = static_cast<float>(r + k.y());
      if (!(xs >= 0.f && ys >= 0.f && xs <= P.blurred.cols - 1 && ys <= P.blurred.rows - 1))
        continue;
      const float gx = 0.5f * (P.gx.at<float>(r, c) + bilinear(C.gx, xs, ys));
      const float gy = 0.5f * (P.gy.at<float>(r, c) + bilinear(C.gy, xs, ys));
      const float dt = bilinear(C.blurred, xs, ys) - P.blurred.at<float>(r, c);
      const double g2 = gx * gx + gy * gy;
      if (g2 < config_.min_texture * config_.min_texture)
        continue;
      // Dt + ∇I·(W y)/s = 0, W the node's 2×L learned flow in full-resolution px.
      for (int q = 0; q < L; ++q)
      {
        a[q] = gx * y[q] / s;
        a[L + q] = gy * y[q] / s;
      }
      const double inv_j = 1.0 / (0.02 * 0.02 + g2);
      const int i = std::min(cols - 1, std::max(0, static_cast<int>(std::lround(X / sx))));
      const int j = std::min(rows - 1, std::max(0, static_cast<int>(std::lround(Y / sy))));
      const size_t id = static_cast<size_t>(j) * cols + i;
      A_[id].noalias() += inv_j * a * a.transpose();
      b_[id].noalias() -= inv_j * dt * a;
      c_[id] += inv_j * dt * dt;
      m_[id] += 1.0;
      if (last_pair_[id] != pair)
      {
        last_pair_[id] = pair;
        ++n_[id];
      }
    }
  ys_.push_back(motion);
}

void GradientBasisLearner::solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count,
                                      std::vector<double>& rms, double /*ridge*/) const
{
  const int L = regressors_;
  for (size_t id = 0; id < W.size(); ++id)
  {
    count[id] = n_[id];
    W[id] = Eigen::MatrixXd::Zero(2, L);
    if (m_[id] < 1.0)
      continue;
    // A ridge relative to the node's own information keeps unexcited directions at zero.
    const double lam = 1e-6 * A_[id].diagonal().mean() + 1e-12;
    const Eigen::VectorXd w = (A_[id] + lam * Eigen::MatrixXd::Identity(2 * L, 2 * L)).ldlt().solve(b_[id]);
    W[id].row(0) = w.head(L).transpose();
    W[id].row(1) = w.tail(L).transpose();
    // Normalised brightness residual per pixel after the fit (unitless, ~1 when the model
    // explains Dt to its noise).
    rms[id] = std::sqrt(std::max(0.0, (c_[id] - w.dot(b_[id])) / m_[id]));
  }
}

// ---------------------------------------------------------------------------------------------
CombinedBasisLearner::CombinedBasisLearner(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                           LearnerConfig config)
  : BasisLearnerBase(camera, T_base_camera, config), flow_(camera, T_base_camera, config),
    gradients_(camera, T_base_camera, config)
{
  residual_unit_ = "px";
  method_ = "mean of the per-node maps of two learners: " + flow_.method_ + "; " + gradients_.method_;
}

void CombinedBasisLearner::addPair(const cv::Mat& prev8, const cv::Mat& cur8, const Vector6d& motion)
{
  flow_.addPair(prev8, cur8, motion);
  gradients_.addPair(prev8, cur8, motion);
  ys_.push_back(motion);
}

void CombinedBasisLearner::solveNodes(std::vector<Eigen::MatrixXd>& W, std::vector<int>& count,
                                      std::vector<double>& rms, double ridge) const
{
  std::vector<Eigen::MatrixXd> Wg(W.size());
  std::vector<int> cg(count.size(), 0);
  std::vector<double> rg(rms.size(), 0.0);
  flow_.solveNodes(W, count, rms, ridge);
  gradients_.solveNodes(Wg, cg, rg, ridge);
  for (size_t id = 0; id < W.size(); ++id)
  {
    const bool f = count[id] >= config_.min_samples && W[id].allFinite();
    const bool g = cg[id] >= config_.min_samples && Wg[id].allFinite();
    if (f && g)
      W[id] = 0.5 * (W[id] + Wg[id]);
    else if (!f)
      count[id] = 0;  // no flow residual for its uncertainty: filled from the neighbours
  }
}

std::unique_ptr<BasisLearnerBase> makeLearner(const std::string& method, const PinholeCamera& camera,
                                              const Eigen::Isometry3d& T_base_camera, const LearnerConfig& config)
{
  if (method == "flow")
    return std::unique_ptr<BasisLearnerBase>(new FlowBasisLearner(camera, T_base_camera, config));
  if (method == "gradients")
    return std::unique_ptr<BasisLearnerBase>(new GradientBasisLearner(camera, T_base_camera, config));
  if (method == "combined")
    return std::unique_ptr<BasisLearnerBase>(new CombinedBasisLearner(camera, T_base_camera, config));
  throw LearnerError("unknown learner '" + method + "' (flow, gradients or combined)");
}

int learnFromSequence(const FrameSource& seq, int a, int b, double time_offset_s, BasisLearnerBase& learner,
                      const std::function<void(int, int)>& progress, int step)
{
  if (step < 1)
    throw LearnerError("the frame step must be >= 1");
  const SequenceInfo& info = seq.info();
  std::vector<StampedPose> poses;
  for (const SequenceFrame& f : info.frames)
    poses.push_back({ f.stamp, f.T_odom_base });
  // Interpolation between frames only: a gap of a few frame intervals at most.
  const double max_gap = 3.0 / std::max(1.0, info.fps);
  auto poseAt = [&](int k, Eigen::Isometry3d& T) {
    const SequenceFrame& f = info.frames[static_cast<size_t>(k)];
    if (time_offset_s == 0.0)
    {
      T = f.T_odom_base;
      return true;
    }
    return interpolatePose(poses, f.stamp + time_offset_s, max_gap, T);
  };
  cv::Mat prev = seq.image(a), cur;
  int last = a, used = 0, skipped = 0;
  for (int k = a + step; k <= b; k += step)
  {
    cur = seq.image(k);
    if (cur.size() == prev.size() && cv::norm(cur, prev, cv::NORM_INF) == 0.0)
    {
      if (progress)
        progress(k - a, b - a);
      continue;  // a repeated frame: the next pair spans the merged interval
    }
    Eigen::Isometry3d T0, T1;
    if (poseAt(last, T0) && poseAt(k, T1))
    {
      learner.addPair(prev, cur, relativeMotion(T0, T1));
      ++used;
    }
    else
    {
      ++skipped;
    }
    prev = cur;
    last = k;
    if (progress)
      progress(k - a, b - a);
  }
  if (used == 0)
    throw LearnerError("no frame pair has poses at its stamps (time offset " + std::to_string(time_offset_s) +
                       " s, " + std::to_string(skipped) + " pairs without poses)");
  return used;
}

// ---------------------------------------------------------------------------------------------
cv::Mat basisPicture(const BasisFlowField& basis, double step_m, double step_rad)
{
  const int k = basis.numDofs();
  const int pw = 240, ph = std::max(60, static_cast<int>(std::lround(240.0 * basis.imageHeight() / basis.imageWidth())));
  const int ncol = std::min(3, k), nrow = (k + ncol - 1) / ncol;
  const int label = 22;
  cv::Mat out(nrow * (ph + label) + 70, ncol * pw, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<float> w(static_cast<size_t>(2 * k));
  for (int d = 0; d < k; ++d)
  {
    const bool trans = isTranslation(basis.dofs()[static_cast<size_t>(d)]);
    const double step = trans ? step_m : step_rad;
    cv::Mat mag(ph, pw, CV_32F), ang(ph, pw, CV_32F);
    for (int r = 0; r < ph; ++r)
      for (int c = 0; c < pw; ++c)
      {
        basis.sample((c + 0.5) * basis.imageWidth() / pw - 0.5, (r + 0.5) * basis.imageHeight() / ph - 0.5, w.data());
        const float u = static_cast<float>(w[static_cast<size_t>(2 * d)] * step);
        const float v = static_cast<float>(w[static_cast<size_t>(2 * d + 1)] * step);
        mag.at<float>(r, c) = std::hypot(u, v);
        ang.at<float>(r, c) = static_cast<float>((std::atan2(v, u) + M_PI) * 180.0 / M_PI / 2.0);  // OpenCV hue 0..180
      }
    double maxv = 0.0;
    cv::minMaxLoc(mag, nullptr, &maxv);
    cv::Mat hsv(ph, pw, CV_8UC3);
    for (int r = 0; r < ph; ++r)
      for (int c = 0; c < pw; ++c)
        hsv.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uchar>(std::min(179.f, ang.at<float>(r, c))),
                                            static_cast<uchar>(255.0 * mag.at<float>(r, c) / std::max(maxv, 1e-9)), 255);
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const int x0 = (d % ncol) * pw, y0 = (d / ncol) * (ph + label);
    bgr.copyTo(out(cv::Rect(x0, y0 + label, pw, ph)));
    char text[96];
    std::snprintf(text, sizeof(text), "%s: max %.2f px per %g %s", dofName(basis.dofs()[static_cast<size_t>(d)]).c_str(),
                  maxv, step, trans ? "m" : "rad");
    cv::putText(out, text, cv::Point(x0 + 4, y0 + 16), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  // Legend: the colour wheel (hue = direction, saturation = magnitude relative to the panel's max).
  const int R = 30, cx = 40, cy = out.rows - 35;
  for (int dy = -R; dy <= R; ++dy)
    for (int dx = -R; dx <= R; ++dx)
    {
      const double m = std::hypot(dx, dy) / R;
      if (m > 1.0)
        continue;
      cv::Mat px(1, 1, CV_8UC3, cv::Scalar((std::atan2(dy, dx) + M_PI) * 180.0 / M_PI / 2.0, 255.0 * m, 255));
      cv::cvtColor(px, px, cv::COLOR_HSV2BGR);
      out.at<cv::Vec3b>(cy + dy, cx + dx) = px.at<cv::Vec3b>(0, 0);
    }
  cv::putText(out, "flow direction (image axes: x right, y down); saturation = magnitude / panel max",
              cv::Point(cx + R + 10, cy + 4), cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return out;
}

}  // namespace hfr_egomotion
