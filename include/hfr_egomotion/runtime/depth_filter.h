/// @file depth_filter.h
/// @brief The scene's inverse depth per node of the basis grid, measured from the brightness
/// residual of each estimated motion and fused over time by a Kalman filter (Matthies, Kanade
/// and Szeliski), and the translational basis that follows it.
///
/// The filter holds, per node n, a factor f_n on the translational flows of a starting basis
/// (analytic constant-depth or learned): the node's inverse depth relative to the one that basis
/// assumes. Given a frame pair's estimated motion y, a pixel's flow is u = W^ω y_ω + f·W^v y_v,
/// linear in f. Linearised around the current map, each pixel's brightness residual r after
/// warping gives r + (Dx·W^v y_v) Δf ≈ 0; the pixels nearest to a node give one measurement of
/// f_n with variance inflation / Σ (Dx·W^v y_v)²/J, gated and fused. The map is then moved into
/// the new frame with the estimated motion (each node's point re-projected) and its variance
/// inflated. The mean of f is held at 1 (for a start surer of some nodes, the ground plane's
/// road, the median of those anchors): the images fix the scene's shape but not its scale,
/// which stays the starting basis's. With anchors, the same measurements also give the
/// estimate's speed: the anchors' median measured factor over the map's is the true
/// translation over the estimated one (applyGroundScale).
#pragma once

#include <vector>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
/// The depth feedback's parameters: the estimator's depth_filter_* parameters and the noise
/// model it shares with the estimator, under the same names and with the same defaults
/// (EstimatorConfig's; from() takes them from a configuration).
struct NodeDepthFilterConfig
{
  int level = EstimatorConfig{}.finestLevel();  ///< pyramid level of the measurements
  double sigma_intensity = EstimatorConfig{}.sigma_intensity;  ///< σ_I of the residual, intensity in [0, 1]
  double sigma_flow_px = EstimatorConfig{}.sigma_flow_px;      ///< flow uncertainty, full-resolution pixels
  double loss_scale = EstimatorConfig{}.loss_scale;            ///< Cauchy scale on the normalised residual
  /// Measurement variance factor: correlation of neighbouring pixels' residuals.
  double depth_filter_inflation = EstimatorConfig{}.depth_filter_inflation;
  /// Relative std added per frame to a node's inverse depth.
  double depth_filter_process_noise = EstimatorConfig{}.depth_filter_process_noise;
  /// Relative std of the starting inverse depth.
  double depth_filter_prior = EstimatorConfig{}.depth_filter_prior;
  /// Relative std the basis keeps at least per node.
  double depth_filter_floor = EstimatorConfig{}.depth_filter_floor;
  /// The smallest factor on the start's inverse depth a node reaches, in (0, 1].
  double depth_filter_min_factor = EstimatorConfig{}.depth_filter_min_factor;
  /// |∇I| below which a pixel is skipped (no depth information): twice texture_gradient.
  double min_gradient = 2.0 * EstimatorConfig{}.texture_gradient;
  /// Every n-th row and column of the level is measured.
  int depth_filter_pixel_step = EstimatorConfig{}.depth_filter_pixel_step;
  /// With anchors (a start that knows the ground): the estimate's translation from the ground.
  bool depth_filter_ground_speed = EstimatorConfig{}.depth_filter_ground_speed;
  /// A node whose pixels the start's depth fits better (its loss under this fraction of the
  /// map's) starts again from the start; 0: never.
  double depth_filter_restart_ratio = EstimatorConfig{}.depth_filter_restart_ratio;
  /// With anchors: the body's pitch over the road, the estimates' pitch rate integrated and
  /// returning to the mounting's with this time constant (frames); 0: the mounting's always.
  double depth_filter_ground_pitch_frames = EstimatorConfig{}.depth_filter_ground_pitch_frames;
  /// The warp's displacement: the flow integrated along each point's path in this many steps
  /// (EstimatorConfig::warp_integration_steps).
  int warp_integration_steps = EstimatorConfig{}.warp_integration_steps;

  /// The depth feedback's parameters of an estimator configuration.
  static NodeDepthFilterConfig from(const EstimatorConfig& c);
};

/// Per-node inverse-depth filter on the grid of a translational basis. Not thread-safe.
class NodeDepthFilter
{
public:
  /// `start`: the basis the map starts from and whose scale it keeps (its camera, mount, DOF,
  /// grid, rotational flows and mean translational flows). Throws std::invalid_argument on
  /// invalid parameters or a basis without translational DOF.
  NodeDepthFilter(const BasisFlowField& start, NodeDepthFilterConfig config);

  /// Measures the map with the motion `e` from `prev` to `cur` (pyramids of the two frames,
  /// both holding config.level, with gradients in `prev`), then moves it into `cur`'s frame. A
  /// flagged estimate (e.valid false) or pyramids without that level only inflate the variance.
  /// With depth_filter_ground_speed and a start that knows the ground, it also measures the
  /// ground scale of e's translation (groundScale()); the map is measured and moved with e as
  /// given.
  void update(const FramePyramid& prev, const FramePyramid& cur, const MotionEstimate& e);
  /// e (the estimate the last update was given) with its translation scaled by the ground
  /// scale and, with a vz DOF, the ground's vertical speed step added, and their uncertainty
  /// added to its covariance and information: Cov(s v + dz e_z) = s² Cov(v) + var(s) v vᵀ +
  /// var(dz) e_z e_zᵀ. Leaves e as it is when the last update measured no scale.
  void applyGroundScale(MotionEstimate& e) const;
  /// The last update's vertical speed step from the ground (m per frame; 0 when not measured).
  double groundVerticalStep() const { return ground_vz_; }

  /// The starting basis with each node's translational flows scaled by its factor, and the
  /// relative variance of that factor per node (plus the configured floor).
  BasisFlowField basis() const;
  /// The same into `out`, reusing its storage when it already has this grid and DOF (the
  /// estimator's own basis: nothing is allocated per frame).
  void writeBasis(BasisFlowField& out) const;

  /// Per node (row-major): the factor on the starting basis's translational flows, its
  /// variance, and the inverse depth it stands for (1/m, factor × the start's).
  const std::vector<double>& factor() const { return f_; }
  const std::vector<double>& variance() const { return var_; }
  std::vector<double> inverseDepth() const;
  /// The last update's ground scale: the median over the measured anchors of their measured
  /// factor over the map's (the true translation over the estimated, if the ground is where the
  /// start puts it), with a vertical speed among the DOF each factor's share of the vertical
  /// step taken out first; and its variance; 1 and 0 when it was not applied.
  double groundScale() const { return ground_scale_; }
  double groundScaleVariance() const { return ground_scale_var_; }
  /// Share of the nodes whose factor is known to better than its starting uncertainty / √10.
  double measuredFraction() const;
  /// Nodes the last update started again from the start (depth_filter_restart_ratio).
  int restartedNodes() const { return restarted_; }
  /// The body's pitch over the road that the anchors' scale follows (rad, nose down positive;
  /// depth_filter_ground_pitch_frames; 0 when off).
  double groundPitch() const { return pitch_; }
  /// Sets node `n`'s factor and its variance (a map carried over from elsewhere; tests).
  void setNode(size_t n, double factor, double variance);
  /// Back to the starting basis's map (after a jump or a lost track).
  void reset();
  /// The basis the map started from, as given.
  const BasisFlowField& startingBasis() const { return start_; }

private:
  void measure(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e);
  /// ground_scale_ and ground_scale_var_ from the anchors' measurements of this pair (h_, b_
  /// with e's translation, then further passes with it scaled), then with vz the vertical step
  /// and the scale given it (ground_sums_ passes).
  void measureGroundScale(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e);
  /// The anchors' median measured factor over the map's in h_, b_, and its variance; false
  /// when too few anchors were measured.
  bool anchorRatio(double& median, double& variance);
  /// h_, b_: per node, Σ w g²/J and −Σ w g r/J of the pixels nearest to it (of the nodes from
  /// grid row first_node_row on; the others' are left at 0).
  void accumulate(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e,
                  int first_node_row = 0);
  /// The map's pass (accumulate) or, kGround, the ground's: per node into ground_sums_, the
  /// normal equations of a relative scale step of the translation and a vertical step. With
  /// score_start, the map's pass also sums each node's pixels' bounded loss at its map value
  /// and at the start's (loss_cur_, loss_alt_: the restart test).
  template <bool kGround>
  void accumulatePass(const PyramidLevel& prev, const PyramidLevel& cur, const MotionEstimate& e,
                      int first_node_row, bool score_start = false);
  /// The relative scale step and the vertical step (m per frame) the anchors' ground_sums_ give
  /// together, and their variances; false when too few anchors were measured or the two are not
  /// told apart.
  bool solveGroundVertical(double& ds, double& dz, double& var_s, double& var_z);
  /// The body's pitch over the road, from the estimate's pitch rate.
  void trackPitch(const MotionEstimate& e);
  void move(const MotionEstimate& e);
  void holdMean();
  void prepareLevel(int w, int h);

  /// Where a pixel row or column of the measured level falls on the grid.
  struct Tap
  {
    int node = 0;        ///< first node of its cell
    double frac = 0.0;   ///< position in the cell
    int nearest = 0;     ///< the nearest node
  };

  BasisFlowField start_;
  NodeDepthFilterConfig config_;
  std::vector<int> rot_, trans_;     ///< DOF indices
  std::vector<double> rho_start_;    ///< per node, the inverse depth the start assumes
  std::vector<size_t> anchors_;      ///< the nodes whose median factor holds the scale (empty: a weighted mean)
  std::vector<double> restart_var_;  ///< per node, the variance the restart test starts it again with
  std::vector<double> scale_weight_; ///< without anchors: per node, its weight in that mean (empty: 1)
  std::vector<double> anchor_f_;     ///< scratch of holdMean, anchorRatio and solveGroundVertical
  std::vector<Eigen::Vector3d> anchor_ray_;  ///< per anchor, its node's ray in base_link (z = 1 in the camera)
  double pitch_ = 0.0;               ///< the body's pitch over the road (rad, nose down positive)
  double roll_ = 0.0;                ///< its roll (rad), for the pitch's rate in a turn
  bool ground_measured_ = false;     ///< the last update measured the ground scale
  double ground_scale_ = 1.0, ground_scale_var_ = 0.0;
  double ground_vz_ = 0.0, ground_vz_var_ = 0.0;  ///< the vertical speed step from the ground (m per frame)
  int vz_ = -1;                      ///< the DOF index of vz, or -1
  int wy_ = -1;                      ///< the DOF index of wy, or -1
  int wx_ = -1, wz_ = -1;            ///< the DOF indices of wx and wz, or -1
  std::vector<double> ground_sums_;  ///< per node, the ground pass's five sums
  int anchor_row0_ = 0;              ///< the first grid row with an anchor
  std::vector<double> h0_, b0_;      ///< the pair's own accumulation while the ground scale's passes run
  MotionEstimate scaled_;            ///< the estimate with its translation scaled (those passes)
  std::vector<double> f_, var_;
  std::vector<double> h_, b_;        ///< per-node accumulation of one measurement
  std::vector<double> loss_cur_, loss_alt_;  ///< per node: its pixels' bounded loss at the map's depth and at the start's
  int restarted_ = 0;                ///< nodes the last update started again
  struct Splat
  {
    size_t node;  ///< the node a point lands on
    double w;     ///< its bilinear weight there
    double f;     ///< its factor there
    double rel;   ///< its relative variance
  };
  std::vector<Splat> splat_;  ///< the move's splat
  std::vector<bool> reached_; ///< the move's nodes that a point reached
  int level_w_ = 0, level_h_ = 0;
  std::vector<Tap> row_taps_;
  std::vector<int> col_node_, near_begin_;  ///< per column its cell; per node its first nearest column (+ end)
  std::vector<float> col_frac_;
  std::vector<float> node_uv_, row_uv_;  ///< per node (per node column of a row): the pass's flows
  std::vector<float> node_warp_;         ///< per node: the warps' displacements (warp_integration_steps)
};
}  // namespace hfr_egomotion
