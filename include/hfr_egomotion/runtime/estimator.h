/// @file estimator.h
/// @brief Direct egomotion from spatio-temporal gradients and basis flows (MAP, one K×K solve
/// per iteration, iterative warping over a pyramid schedule).
///
/// Model (doc/design.md): Dt_i | y ~ N(−Dx_i W_i y, J_i), J_i = Σu,i |Dx_i|² + σ_I² (Σu,i isotropic:
/// the configured flow variance plus the basis's own uncertainty, rel_var_i·|u_translation,i|²);
/// with prior N(y0, Λ0⁻¹) the estimate solves (Σ g_iᵀ g_i / J_i + Λ0) y = −Σ g_iᵀ Dt_i / J_i + Λ0 y0,
/// g_i = Dx_i W_i. Iterative warping: the current frame is resampled (bilinear, floating point)
/// at x + W(x) y and the increment solved for, coarse level first.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/camera.h"
#include "hfr_egomotion/runtime/gradients.h"

namespace hfr_egomotion
{
class NodeDepthFilter;

/// Iterations at one pyramid level (0 = full resolution).
struct LevelIterations
{
  int level = 0;
  int iterations = 1;
};

/// Robust loss on the normalised brightness residual e = Dt/√J (iteratively reweighted
/// least squares): L2 (none), Cauchy w = 1/(1+(e/c)²), Tukey w = (1−(e/c)²)² for |e| < c.
enum class RobustLoss
{
  L2,
  Cauchy,
  Tukey
};
/// "l2", "cauchy" or "tukey"; throws std::invalid_argument otherwise.
RobustLoss parseRobustLoss(const std::string& s);
std::string robustLossName(RobustLoss l);

/// Estimator parameters; defaults are the package's 120 Hz configuration.
struct EstimatorConfig
{
  double sigma_intensity = 0.02;    ///< σ_I, std of Dt noise, intensity in [0, 1]
  double sigma_flow_px = 1.0;       ///< √Σu, flow uncertainty of the basis, full-res pixels
  /// Schedule, coarse to fine. The finest level listed gives the published information.
  /// Default: two iterations at half resolution, the best of the schedules tried on the
  /// demo's training sequence (doc/accuracy.md) and among the cheapest.
  std::vector<LevelIterations> schedule = std::vector<LevelIterations>(1, LevelIterations{ 1, 2 });
  double prior_sigma_translation = 0.1;  ///< prior std of per-frame translation, m
  double prior_sigma_rotation = 0.1;     ///< prior std of per-frame rotation, rad
  int border_px = 2;                     ///< pixels ignored at the image border, per level
  double min_textured_fraction = 0.01;   ///< below this share of textured pixels: flagged
  double texture_gradient = 1.0 / 255.0; ///< |∇I| (intensity per pixel) counted as textured
  double max_condition = 1e7;            ///< condition number of the scaled H above which: flagged
  /// Robust loss and its scale c (in units of the residual's modelled std √J). Weights apply
  /// from a frame's second pass on, once the estimate has removed most of the motion.
  RobustLoss loss = RobustLoss::L2;
  double loss_scale = 2.385;
  /// Estimates a global gain a and offset b per frame pair (I_cur ≈ a·I_prev + b, auto-exposure)
  /// jointly with the motion; their uncertainty is marginalised out of the published information.
  bool gain_compensation = false;
  double prior_sigma_gain = 0.1;         ///< prior std of a − 1
  double prior_sigma_offset = 0.05;      ///< prior std of b, intensity in [0, 1]
  /// Constant-velocity motion prior (MotionPrior): std of the change of velocity over one
  /// second, m/s and rad/s (a random walk); 0 disables it (the zero-motion prior above is used).
  double process_noise_translation = 0.0;
  double process_noise_rotation = 0.0;
  /// Threads over row bands of each accumulation pass (1: none; 0: all hardware threads),
  /// reduced in band order so a run is repeatable for a given count.
  int threads = 1;
  /// Normal equations from per-cell moments of the gradients (exact for the bilinear basis,
  /// the default, gain compensation included) or the direct per-pixel sum.
  bool moment_accumulation = true;
  /// How the basis W is sampled per pixel: 0, bilinearly between the grid's nodes (13 moment
  /// sums per pixel); B > 0, constant over blocks of at most B×B pixels of the level, each
  /// within one grid cell, at the block's centre (5 sums per pixel, and the warped pass's flow
  /// constant per block). Both accumulations honour it. Default 8: as accurate as bilinear on
  /// the demo's training sequence and on 7-Scenes frames 0-349 (doc/accuracy.md), and twice as fast.
  int basis_block_px = 8;
  /// The warp's displacement over a frame: the basis's flow integrated along each point's path
  /// in this many midpoint steps (NodeFlowField, basis_flow.h), or, with 0, the flow at the
  /// point's start (the linear model, first order in the frame's motion).
  int warp_integration_steps = 0;
  /// Depth feedback (NodeDepthFilter, depth_filter.h): after each estimate, the scene's inverse
  /// depth per node of the basis grid is measured from the brightness residual at the schedule's
  /// finest level and fused over time, and the translational flows of the next frame's basis
  /// follow it (the mean scale stays the starting basis's). Only with translational DOF; pixels
  /// with |∇I| below twice texture_gradient are not measured.
  bool depth_filter = false;
  double depth_filter_process_noise = 0.1;  ///< relative std added to a node's inverse depth per frame
  double depth_filter_inflation = 9.0;      ///< measurement variance factor (correlated pixels)
  double depth_filter_prior = 2.0;          ///< relative std of the starting basis's inverse depth
  double depth_filter_floor = 0.3;          ///< relative std of each node's depth the basis keeps at least
  /// The smallest factor a node's inverse depth may take on the start's: 0.02 is 50 times the
  /// start's depth (1 km from the car set's 20 m); nearer 0, the far scene's nodes go farther.
  double depth_filter_min_factor = 0.02;
  int depth_filter_pixel_step = 1;          ///< every n-th row and column of the level is measured
  /// With a start that knows the ground's depth (the ground-plane basis's anchors): each
  /// estimate's translation is scaled by the median, over the ground's nodes, of their measured
  /// inverse depth over the map's (the forward speed from the ground, not from the far scene),
  /// and, with a vz DOF, its vertical speed is measured on the ground and the scale taken again
  /// with the vertical step's share out of each node's (NodeDepthFilter).
  bool depth_filter_ground_speed = true;
  /// Each measurement also scores every node's pixels at the start's depth (a bounded
  /// photometric loss); a node whose start fits better than this fraction of its map value's
  /// starts again from the start, as a map value no measurement can correct (doc/outdoors.md).
  /// 0: never (the default); 0.7 in the car set and scripts/evaluate's ground-vehicle defaults.
  double depth_filter_restart_ratio = 0.0;
  /// With a ground-plane start: the body's pitch over the road (a car dives when it brakes) is
  /// the estimates' pitch rate integrated, returning to the mounting's with this time constant
  /// in frames, and the ground's depth that holds the map's scale is the plane pitched so
  /// (doc/outdoors.md). 0: the mounting's pitch always (the default); 2 s of frames in the car
  /// set and scripts/evaluate's ground-vehicle defaults.
  double depth_filter_ground_pitch_frames = 0.0;

  /// Built-in defaults for a camera at `fps`: at 90 Hz and above the 120 Hz set (flows of a
  /// few pixels: two iterations at half resolution); below, the set chosen on 30 Hz hand-held
  /// sequences (deeper coarse-to-fine start, Cauchy weights, gain compensation, and a
  /// translation prior of 1 mm per frame for an analytic constant-depth basis or 1 cm per frame,
  /// the true scale of hand-held motion, with the constant-velocity prior, for a learned one:
  /// `learned_translation`; and the depth feedback).
  static EstimatorConfig forFrameRate(double fps, bool learned_translation = false);

  /// Number of pyramid levels the schedule needs.
  int pyramidLevels() const;
  /// The finest level the schedule uses: pyramids need gradients from there on
  /// (FramePyramid::build's first_gradient_level and first_level).
  int finestLevel() const { return schedule.empty() ? 0 : schedule.back().level; }
  /// Empty string when valid, else what is wrong.
  std::string validate() const;
};

/// Quality figures of one estimate.
struct EstimateQuality
{
  int pixels_used = 0;          ///< pixels accumulated at the finest level
  int textured_pixels = 0;      ///< pixels with |∇I| ≥ texture_gradient at the finest level
  double residual_rms = 0.0;    ///< RMS of Dt after warping by the estimate (intensity)
  double inlier_fraction = 1.0; ///< mean robust weight of the pixels used (1 with the L2 loss)
  double gain = 1.0;            ///< estimated a of I_cur ≈ a·I_prev + b (1 without compensation)
  double offset = 0.0;          ///< estimated b
  double condition_number = 0.0;///< of the Jacobi-scaled data Hessian
  int iterations = 0;
};

/// One frame's estimate: per-frame motion y of base_link over the configured DOF.
struct MotionEstimate
{
  VectorK y;            ///< K, metres and radians per frame
  MatrixK covariance;   ///< K×K, consistency model applied (never zero, never NaN)
  MatrixK information;  ///< K×K, data Hessian plus prior at the finest level
  EstimateQuality quality;
  bool valid = false;           ///< false: texture-less or ill-conditioned (see reason)
  std::string reason;           ///< why the estimate is flagged; empty when valid
};

/// Estimates per-frame motion from two frame pyramids. Allocates nothing per frame. Not
/// thread-safe: one instance per thread.
class EgomotionEstimator
{
public:
  /// Throws std::invalid_argument on an invalid config.
  EgomotionEstimator(BasisFlowField basis, EstimatorConfig config);
  ~EgomotionEstimator();
  EgomotionEstimator(EgomotionEstimator&&) noexcept;
  EgomotionEstimator& operator=(EgomotionEstimator&&) noexcept;

  /// The basis of the next estimate: the one given, or with depth feedback the one that follows
  /// the filtered depth.
  const BasisFlowField& basis() const { return basis_; }
  const EstimatorConfig& config() const { return config_; }
  /// Replaces the basis by one of the same image size, grid and DOF, keeping the working
  /// memory (the depth feedback starts again from it); throws std::invalid_argument otherwise.
  void setBasis(BasisFlowField basis);
  /// With depth feedback: back to the starting basis (after a time jump or a lost track).
  void resetDepth();
  /// The depth feedback's filter, or null without it.
  const NodeDepthFilter* depthFilter() const { return depth_.get(); }

  /// Motion from `prev` to `cur`. `prior_mean` (size K) defaults to zero motion and is where
  /// the iterations start; `prior_information` (K×K) defaults to the configured diagonal prior.
  MotionEstimate estimate(const FramePyramid& prev, const FramePyramid& cur,
                          const VectorK* prior_mean = nullptr, const MatrixK* prior_information = nullptr);

  /// Per-pixel robust weight of the last pass (finest level of the schedule, row-major, 0 at
  /// the border and where the warp leaves the image); filled only after
  /// keepInlierWeights(true). For anomaly masks and later stages.
  void keepInlierWeights(bool on) { keep_weights_ = on; }
  const cv::Mat& inlierWeights() const { return weights_; }

  /// The first level of the schedule at which `p` has no gradients (gx, gy), or −1 when it has
  /// them at every level the schedule uses (a gradient source may skip the levels below it).
  int levelWithoutGradients(const FramePyramid& p) const;

  /// The diagonal zero-motion prior of the configuration.
  const MatrixK& defaultPriorInformation() const { return prior_info_; }

private:
  /// Motion plus, with gain compensation, the gain and offset increments.
  using MatrixN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 8>;
  using VectorN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>;
  struct Accumulation
  {
    MatrixN H;
    VectorN b;
    int pixels = 0;
    int textured = 0;
    double dt2 = 0.0;
    double weight_sum = 0.0;
  };
  /// Per-level basis data; layouts built before keep their geometry and take the new values.
  void prepareBasis();
  void accumulate(int level, const PyramidLevel& prev, const PyramidLevel& cur, const VectorK& y, double gain,
                  double offset, bool robust, float* weights, Accumulation& acc) const;

  BasisFlowField basis_;
  EstimatorConfig config_;
  std::vector<std::vector<float>> level_basis_;  ///< per level: h·w·2K floats
  std::vector<std::vector<float>> level_relvar_; ///< per level: h·w basis uncertainty (or empty)
  std::vector<int> relvar_col_cell_;             ///< working memory of prepareBasis
  std::vector<float> relvar_col_a_;
  std::vector<int> translation_dofs_;            ///< indices of translational DOF in y
  std::vector<cv::Size> level_size_;
  MatrixK prior_info_;
  bool keep_weights_ = false;
  int threads_ = 1;
  struct MomentState;
  std::shared_ptr<MomentState> moments_;  ///< layouts and per-band working memory
  cv::Mat weights_;
  std::unique_ptr<NodeDepthFilter> depth_;  ///< depth feedback, or null
};

/// Constant-velocity prior for the next frame from the last estimate: the prediction
/// N(v·Δt, (Σ_v + Q·Δt)·Δt²), with v and Σ_v the last velocity and its covariance and Q the
/// configured random-walk noise (EstimatorConfig), combined with the zero-motion prior of the
/// configuration (product of the two Gaussians). Reset after a flagged frame or a restart.
class MotionPrior
{
public:
  /// `default_information`: the zero-motion prior (EgomotionEstimator::defaultPriorInformation).
  MotionPrior(const std::vector<Dof>& dofs, const EstimatorConfig& config, const MatrixK& default_information);
  bool enabled() const { return enabled_; }
  /// Prior for a frame interval of `dt` seconds; false when there is none (then use the default).
  bool predict(double dt, VectorK& mean, MatrixK& information) const;
  /// Records the estimate of a frame interval of `dt` seconds.
  void update(const MotionEstimate& est, double dt);
  void reset() { have_ = false; }

private:
  bool enabled_ = false;
  bool have_ = false;
  MatrixK default_info_;
  VectorK q_;         ///< per DOF variance growth of the velocity per second
  VectorK velocity_;
  MatrixK velocity_cov_;
};

}  // namespace hfr_egomotion

namespace hfr_egomotion
{
/// Parses a schedule such as "1:3,0:1" (level:iterations, coarse to fine).
std::vector<LevelIterations> parseSchedule(const std::string& s);
/// Builds `p` from a grey frame (8-bit, or float in [0, 1]) as an estimator with configuration
/// `c` reads it: c.pyramidLevels() levels, images and gradients from the schedule's finest level
/// on (the levels below are not computed), as the gradient nodelet with that
/// ~first_gradient_level builds them.
void buildSchedulePyramid(const EstimatorConfig& c, const cv::Mat& frame, FramePyramid& p);
/// Formats a schedule as parseSchedule reads it.
std::string formatSchedule(const std::vector<LevelIterations>& s);

/// What the scene and the robot bound (parameters of the table, motionBoundParameters, read
/// and checked by the egomotion nodelet): the coarse-to-fine start follows from them
/// (motionBoundSchedule). Only the speed over the nearest depth (the inverse time to contact)
/// and the yaw rate enter: the defaults, 15 m/s at 4 m (3.75 /s) and 30°/s, bound a car in a
/// street and a ground robot indoors alike (1.5 m/s with walls 1.5 m away: 1 /s).
struct MotionBounds
{
  double max_speed = 15.0;                  ///< m/s, along the optical axis
  double max_yaw_rate = 30.0 * M_PI / 180;  ///< rad/s, about the image's vertical axis
  double min_depth = 4.0;                   ///< m, the nearest depth at the image's side edges
  /// The egomotion nodelet puts the coarser levels the bounds need before its schedule at the
  /// first frame (motionBoundSchedule); false: the schedule as given.
  bool schedule_from_bounds = true;
};

/// The largest flow (full-resolution pixels per frame) the bounds produce at the image's side
/// edge, x_e = max(cx, width − cx)/fx from the principal point, with Δt = 1/fps:
///   rotation      fx · ω Δt · (1 + x_e²)
///   translation   fx · x_e · v Δt / (Z − v Δt)   (a point at depth Z approached by v Δt)
/// Infinite when v Δt ≥ Z.
double largestFlowPx(const MotionBounds& bounds, const PinholeCamera& camera, double fps);

/// The flow (pixels of its level) the first level of a schedule starts from: the built-in sets'
/// starts fit it (120 Hz indoors: 10.5 px at full resolution, level 1; 7-Scenes at 30 Hz, 640
/// pixels wide: 59 px, level 2).
constexpr double kFirstLevelFlowPx = 16.0;

/// The schedule for a camera: `base`, preceded by three iterations at each coarser level up to
/// the first level L = ceil(log2(largestFlowPx / kFirstLevelFlowPx)), at most the coarsest level
/// whose smaller side keeps 16 pixels (and 6, and `max_level`: the levels a pyramid has). `base`
/// is kept as it is when it starts at L or coarser already.
std::vector<LevelIterations> motionBoundSchedule(const std::vector<LevelIterations>& base, const MotionBounds& bounds,
                                                 const PinholeCamera& camera, double fps, int max_level = 6);
/// Reads an estimator parameter file (YAML, keys as in config/*.yaml); unknown keys and
/// invalid values throw std::invalid_argument naming them.
EstimatorConfig loadEstimatorConfig(const std::string& path);
/// Sets the estimator parameter of node `n` (one key of such a file) in `c`, checked by name;
/// false when the key is not an estimator parameter; throws std::invalid_argument naming it and
/// `path` on a value of the wrong type or out of range.
bool setEstimatorParameter(EstimatorConfig& c, const cv::FileNode& n, const std::string& path);

/// One numeric or boolean member of EstimatorConfig by its parameter name (in the YAML files
/// and as a ROS parameter), with its unit, range and meaning: the one table that the YAML
/// reader, the nodelet's parameter reading and the documentation follow. Exactly one of the
/// member pointers is set.
struct ConfigField
{
  const char* name;
  double EstimatorConfig::*real;
  int EstimatorConfig::*integer;
  bool EstimatorConfig::*flag;
  const char* unit;         ///< "" for none
  double min, max;          ///< range (±inf: unbounded); bounds included unless *_open
  bool min_open, max_open;
  const char* description;
  bool runtime_safe;        ///< safe to change while running (noises, priors, the loss)
};
/// Every EstimatorConfig parameter but schedule, loss and accumulation (strings).
const std::vector<ConfigField>& estimatorConfigFields();
/// Empty when `value` is in the field's range (an integer for integer fields, 0 or 1 for
/// flags), else a message naming the parameter, the value and the range.
std::string checkConfigField(const ConfigField& f, double value);
/// The range as text, e.g. "(0, inf)" or "[1, 8]".
std::string configFieldRange(const ConfigField& f);
}  // namespace hfr_egomotion
