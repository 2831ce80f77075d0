#include "hfr_egomotion/evaluation/baselines.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "hfr_egomotion/runtime/geometry.h"

namespace hfr_egomotion
{
// ---------------------------------------------------------------------------------------------
struct OrbEssentialBaseline::State
{
  PinholeCamera camera;
  cv::Ptr<cv::ORB> orb;
  cv::BFMatcher matcher{ cv::NORM_HAMMING, true };  // cross-check
  std::vector<cv::KeyPoint> kp_prev, kp_cur;
  cv::Mat desc_prev, desc_cur;
  bool have_prev = false;
};

OrbEssentialBaseline::OrbEssentialBaseline(const PinholeCamera& camera, int features) : s_(new State)
{
  s_->camera = camera;
  s_->orb = cv::ORB::create(features);
}
OrbEssentialBaseline::~OrbEssentialBaseline() = default;

PairMotion OrbEssentialBaseline::estimate(const cv::Mat& prev8, const cv::Mat& cur8, bool reuse)
{
  State& s = *s_;
  if (!reuse || !s.have_prev)
    s.orb->detectAndCompute(prev8, cv::noArray(), s.kp_prev, s.desc_prev);
  s.orb->detectAndCompute(cur8, cv::noArray(), s.kp_cur, s.desc_cur);
  PairMotion out;
  if (s.desc_prev.rows >= 5 && s.desc_cur.rows >= 5)
  {
    std::vector<cv::DMatch> matches;
    s.matcher.match(s.desc_prev, s.desc_cur, matches);
    std::vector<cv::Point2f> p0, p1;
    for (const cv::DMatch& m : matches)
    {
      p0.push_back(s.kp_prev[static_cast<size_t>(m.queryIdx)].pt);
      p1.push_back(s.kp_cur[static_cast<size_t>(m.trainIdx)].pt);
    }
    if (p0.size() >= 5)
    {
      const cv::Mat K = (cv::Mat_<double>(3, 3) << s.camera.fx, 0, s.camera.cx, 0, s.camera.fy, s.camera.cy, 0, 0, 1);
      cv::Mat mask;
      cv::Mat E = cv::findEssentialMat(p0, p1, K, cv::RANSAC, 0.999, 1.0, mask);
      // Several solutions come stacked (3n × 3); recoverPose takes the first, as is usual.
      if (E.rows > 3 && E.rows % 3 == 0)
        E = E.rowRange(0, 3).clone();
      if (E.rows == 3 && E.cols == 3)
      {
        cv::Mat R, t;
        const int ransac_inliers = cv::countNonZero(mask);
        // Near-pure rotation leaves few points that triangulate in front of both cameras;
        // the decomposition recoverPose picks is still its best answer, and it is used.
        cv::recoverPose(E, p0, p1, K, R, t, mask);
        if (ransac_inliers >= 5 && !R.empty())
        {
          // recoverPose gives x_cur = R x_prev + t: T_cur_prev. The camera motion is its inverse.
          Eigen::Matrix3d Rc;
          Eigen::Vector3d tc;
          cv::cv2eigen(R, Rc);
          cv::cv2eigen(t, tc);
          out.ok = true;
          out.R = Rc.transpose();
          out.t = -(Rc.transpose() * tc).normalized();
          out.support = ransac_inliers;
        }
      }
    }
  }
  std::swap(s.kp_prev, s.kp_cur);
  cv::swap(s.desc_prev, s.desc_cur);
  s.have_prev = true;
  return out;
}

// ---------------------------------------------------------------------------------------------
BasisFlowFit::BasisFlowFit(const BasisFlowField& basis) : basis_(basis) {}

VectorK BasisFlowFit::fit(const std::vector<cv::Point2f>& at, const std::vector<cv::Point2f>& flow) const
{
  const int k = basis_.numDofs();
  const size_t n = at.size();
  VectorK y = VectorK::Zero(k);
  if (n == 0)
    return y;
  // Rows of W at each point, sampled once.
  std::vector<float> W(n * 2 * static_cast<size_t>(k));
  for (size_t i = 0; i < n; ++i)
    basis_.sample(at[i].x, at[i].y, &W[i * 2 * static_cast<size_t>(k)]);
  MatrixK prior = MatrixK::Zero(k, k);
  for (int d = 0; d < k; ++d)
    prior(d, d) = 1.0 / 0.01;  // the estimator's default priors: 0.1 m, 0.1 rad per frame
  std::vector<double> weight(n, 1.0), res(n), sorted(n);
  for (int it = 0; it < 6; ++it)
  {
    MatrixK A = prior;
    VectorK b = VectorK::Zero(k);
    for (size_t i = 0; i < n; ++i)
    {
      const float* w = &W[i * 2 * static_cast<size_t>(k)];
      for (int p = 0; p < k; ++p)
      {
        b[p] += weight[i] * (w[2 * p] * flow[i].x + w[2 * p + 1] * flow[i].y);
        for (int q = 0; q <= p; ++q)
          A(p, q) += weight[i] * (w[2 * p] * w[2 * q] + w[2 * p + 1] * w[2 * q + 1]);
      }
    }
    A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
    y = Eigen::LDLT<MatrixK>(A).solve(b);
    for (size_t i = 0; i < n; ++i)
    {
      const float* w = &W[i * 2 * static_cast<size_t>(k)];
      double u = 0.0, v = 0.0;
      for (int p = 0; p < k; ++p)
      {
        u += w[2 * p] * y[p];
        v += w[2 * p + 1] * y[p];
      }
      res[i] = std::hypot(flow[i].x - u, flow[i].y - v);
    }
    sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(n / 2), sorted.end());
    // Cauchy weights; the scale is 2.385 robust standard deviations, at least 0.1 px.
    const double c = 2.385 * std::max(0.1, 1.4826 * sorted[n / 2]);
    for (size_t i = 0; i < n; ++i)
      weight[i] = 1.0 / (1.0 + (res[i] / c) * (res[i] / c));
  }
  return y;
}

namespace
{
PairMotion fromBasisMotion(const BasisFlowField& basis, const VectorK& y, int support)
{
  PairMotion out;
  const Eigen::Isometry3d T = cameraMotion(y, basis.dofs(), basis.baseToCamera());
  out.ok = support > 0 && y.allFinite();
  out.R = T.linear();
  out.t = T.translation();
  out.metric = true;
  out.support = support;
  return out;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
KltBasisBaseline::KltBasisBaseline(const BasisFlowField& basis, int corners) : fit_(basis), corners_(corners) {}

PairMotion KltBasisBaseline::estimate(const cv::Mat& prev8, const cv::Mat& cur8)
{
  cv::goodFeaturesToTrack(prev8, p0_, corners_, 0.01, 7.0);
  at_.clear();
  flow_.clear();
  if (!p0_.empty())
  {
    cv::calcOpticalFlowPyrLK(prev8, cur8, p0_, p1_, status_, err_, cv::Size(21, 21), 2);
    for (size_t i = 0; i < p0_.size(); ++i)
      if (status_[i])
      {
        at_.push_back(p0_[i]);
        flow_.push_back(p1_[i] - p0_[i]);
      }
  }
  y_ = fit_.fit(at_, flow_);
  return fromBasisMotion(fit_.basis(), y_, static_cast<int>(at_.size()));
}

// ---------------------------------------------------------------------------------------------
struct DenseFlowBasisBaseline::State
{
  explicit State(const BasisFlowField& b) : fit(b) {}
  BasisFlowFit fit;
  cv::Ptr<cv::DISOpticalFlow> dis;
  int stride = 8;
  cv::Mat flow;
  std::vector<cv::Point2f> at, f;
};

DenseFlowBasisBaseline::DenseFlowBasisBaseline(const BasisFlowField& basis, int preset, int stride)
  : s_(new State(basis))
{
  s_->dis = cv::DISOpticalFlow::create(preset);
  s_->stride = std::max(1, stride);
}
DenseFlowBasisBaseline::~DenseFlowBasisBaseline() = default;

PairMotion DenseFlowBasisBaseline::estimate(const cv::Mat& prev8, const cv::Mat& cur8)
{
  State& s = *s_;
  s.dis->calc(prev8, cur8, s.flow);
  s.at.clear();
  s.f.clear();
  const int st = s.stride;
  for (int r = st / 2; r < s.flow.rows; r += st)
  {
    const cv::Point2f* row = s.flow.ptr<cv::Point2f>(r);
    for (int c = st / 2; c < s.flow.cols; c += st)
    {
      s.at.emplace_back(static_cast<float>(c), static_cast<float>(r));
      s.f.push_back(row[c]);
    }
  }
  const VectorK y = s.fit.fit(s.at, s.f);
  return fromBasisMotion(s.fit.basis(), y, static_cast<int>(s.at.size()));
}

}  // namespace hfr_egomotion
