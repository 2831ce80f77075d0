// evaluate: runs the package's estimator and the methods a user would otherwise pick on the
// same frames of a real or rendered sequence, single-threaded, and scores them against ground
// truth (JSON keys in the README). `scripts/evaluate` wraps it and draws the plots.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "hfr_egomotion/evaluation/baselines.h"
#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/pipeline.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/learning/learner.h"
#include "hfr_egomotion/data/sequence_io.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: evaluate DATASET_DIR --json FILE [options]
  --format F         render (default), 7scenes, tum, kitti or euroc
  --frames A:B       frames evaluated (inclusive; default all)
  --fps N            frame rate of formats without stamps (default 30)
  --dof D            DOF of the estimator: 6dof, pioneer (vx, wy, wz), ground_vehicle (all but
                     the sideways slip vy) or a list. Default: ground_vehicle when the sequence
                     says its base_link stands on the ground (base_on_ground), else 6dof
  --depth M          constant depth of the analytic translational basis, m (default 2.0)
  --depth-spread S   relative std of the inverse depth around it, a basis uncertainty that grows
                     with the translational flow (default 2.0; 0: none)
  --basis FILE       a basis file instead of the analytic one (6 DOF or fewer); one that carries
                     its scene's depth statistics (learn_basis, make_basis --mean-depth) gets
                     the learned basis's defaults, as --train-frames does
  --train-frames A:B learn the translational bases on these frames (analytic rotation), then
                     evaluate with them; they must not overlap --frames
  --calibrate-frames A:B  fit the covariance model of hfr_egomotion and hfr_fixed_basis to
                     their errors on these frames first (they must not overlap --frames); without
                     it the basis's model is used (the analytic one: uncalibrated defaults)
  --learner L        flow (default: dense optical flow, DIS), gradients (no optical flow) or
                     combined (the mean of the two learners' maps)
  --save-basis FILE  keep the learned basis (and its picture and report next to it)
  --config FILE      estimator parameters (YAML); default: the built-in set for the frame rate
  --schedule S       the level schedule, e.g. 2:3,1:3; default: the built-in set for the frame
                     rate, started as coarse as the motion bounds below need at this image size
                     and frame rate (motionBoundSchedule, doc/outdoors.md)
  --max-speed V      motion bound: forward speed, m/s (default 15)
  --max-yaw-rate W   motion bound: yaw rate, rad/s (default 0.5236: 30 deg/s)
  --min-depth Z      motion bound: nearest depth at the image's side edges, m (default 4)
  --translation-model M  constant_depth or ground_plane: the analytic translational basis's
                     scene; ground_plane puts the ground at the mounting's height below the
                     camera (metric forward speed), rays above the horizon at --far-depth, and
                     a translation prior of max-speed / fps / 5 per frame (a metric basis).
                     Default: ground_plane when the sequence says its base_link stands on the
                     ground (base_on_ground) with the camera above it, else constant_depth
  --max-range M      ground_plane: how far the ground's depth is known from the mounting, m
                     (default 10)
  --far-depth M      ground_plane: the depth of rays above the horizon and of the ground beyond
                     --max-range, m (default 20 as in config/car_30hz.yaml, a street's facades,
                     or --max-range where that is farther)
  --ground-spread S  ground_plane: --depth-spread of the nodes that see the ground within
                     --max-range (default 0.1: the plane is known from the mounting)
  --methods LIST     comma-separated subset of hfr_egomotion,hfr_fixed_basis,orb_essential,
                     klt_basis_ls,zero_motion (default: all five; hfr_fixed_basis is the
                     estimator without its depth feedback), or hfr_true_depth: a reference
                     that gives each pair a basis from its first frame's ground-truth depth
                     image (the solver's floor when the basis knows the depth; the learned
                     basis's defaults)
  --pairs-csv FILE   per-pair estimates, errors and integrated positions (for the plots)
  --grid CxR         basis grid nodes of the analytic basis (default 33x33)
)";

const std::vector<std::string> kMethods = { "hfr_egomotion", "hfr_fixed_basis", "orb_essential", "klt_basis_ls",
                                            "zero_motion" };
/// Run only when asked for (--methods): it reads the depth images.
const std::string kTrueDepth = "hfr_true_depth";

double ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b)
{
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// One frame pair of the evaluation: previous distinct frame, current frame.
struct Pair
{
  int prev, cur;
};

// Frames lo..hi in memory, and the pairs between distinct ones: a byte-identical repeat is
// skipped, and the next pair spans the merged interval.
struct Frames
{
  int lo = 0;
  std::vector<cv::Mat> images;
  std::vector<Pair> pairs;
  int duplicates = 0;
  const cv::Mat& image(int k) const { return images[static_cast<size_t>(k - lo)]; }
};

Frames readFrames(const FrameSource& seq, int lo, int hi, const std::string& what)
{
  Frames f;
  f.lo = lo;
  cli::Progress progress("reading " + what, hi - lo + 1);
  int last = lo;
  for (int k = lo; k <= hi; ++k)
  {
    f.images.push_back(seq.image(k));
    const cv::Mat& im = f.images.back();
    if (k > lo)
    {
      const cv::Mat& lm = f.image(last);
      const bool same = im.size() == lm.size() && im.isContinuous() && lm.isContinuous() &&
                        std::memcmp(im.data, lm.data, im.total() * im.elemSize()) == 0;
      if (same)
        ++f.duplicates;
      else
      {
        f.pairs.push_back({ last, k });
        last = k;
      }
    }
    progress.update(k - lo + 1);
  }
  if (f.pairs.empty())
    throw std::invalid_argument("no two distinct frames in the range " + std::to_string(lo) + ":" + std::to_string(hi));
  return f;
}

/// "vx,vz,wx,wy,wz": the estimated DOF, as the JSON reports them.
std::string dofNames(const std::vector<Dof>& dofs)
{
  std::string s;
  for (Dof d : dofs)
    s += (s.empty() ? "" : ",") + dofName(d);
  return s;
}

struct MethodRun
{
  std::vector<PairMotion> est;
  std::vector<double> ms;
  std::vector<int> valid;            // the package's own validity flag (others: ok)
  std::vector<FrameResult> frames;   // the package's estimates with their covariances
  std::vector<Dof> dofs;
};
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         { "format", "frames", "fps", "depth", "basis", "config", "schedule", "max-speed",
                           "max-yaw-rate", "min-depth", "translation-model", "max-range", "far-depth", "methods",
                           "json", "pairs-csv", "grid", "depth-spread", "ground-spread", "train-frames", "learner",
                           "save-basis", "dof", "calibrate-frames" },
                         {});
    if (args.help() || args.positional().size() != 1 || !args.has("json"))
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    cv::setNumThreads(1);
    const std::string dir = args.positional()[0];
    const std::unique_ptr<FrameSource> source = openSequence(dir, args.str("format", "render"), args.num("fps", 30.0));
    const FrameSource& seq = *source;
    const SequenceInfo& info = seq.info();
    int a = 0, b = 0;
    cli::frameRange(args, "frames", seq.size(), a, b);
    std::vector<std::string> methods = kMethods;
    if (args.has("methods"))
    {
      methods.clear();
      std::stringstream ss(args.str("methods"));
      std::string m;
      while (std::getline(ss, m, ','))
      {
        if (m != kTrueDepth && std::find(kMethods.begin(), kMethods.end(), m) == kMethods.end())
          throw std::invalid_argument("unknown method '" + m + "'");
        methods.push_back(m);
      }
    }

    if (std::find(methods.begin(), methods.end(), kTrueDepth) != methods.end())
    {
      try
      {
        (void)seq.depth(a);
      }
      catch (const std::exception& e)
      {
        throw std::invalid_argument(kTrueDepth + " needs the sequence's depth images: " + e.what());
      }
    }
    // Grid of the analytic bases (the constant-depth one and hfr_true_depth's).
    int grid_cols = 33, grid_rows = 33;
    if (args.has("grid") && (std::sscanf(args.str("grid").c_str(), "%dx%d", &grid_cols, &grid_rows) != 2 ||
                             grid_cols < 2 || grid_rows < 2))
      throw std::invalid_argument("--grid expects COLSxROWS, each at least 2");
    // The basis: analytic rotation and constant-depth translation, never fitted to these frames.
    // A base standing on the ground is a wheeled vehicle unless told otherwise: it does not
    // slide sideways (on the street's tuning seed at 30 Hz, 6 DOF gave 0.049 deg / 1.6 deg
    // rotation and direction medians, ground_vehicle 0.037 / 0.89; at 10 Hz 0.349 / 16.2 and
    // 0.106 / 2.4, the yaw no longer traded against a sideways translation).
    const std::string dof_default = info.base_on_ground ? "ground_vehicle" : "6dof";
    BasisFlowField basis;
    bool learned = false, ground_plane = false;  // the basis: learned; analytic on the ground plane
    if (args.has("train-frames"))
    {
      int ta = 0, tb = 0;
      cli::frameRange(args, "train-frames", seq.size(), ta, tb);
      if (!(tb < a || ta > b))
        throw std::invalid_argument("--train-frames " + args.str("train-frames") + " overlap the evaluated frames " +
                                    std::to_string(a) + ":" + std::to_string(b));
      LearnerConfig lc;
      lc.dofs = parseDofs(args.str("dof", dof_default));
      const std::string method = args.str("learner", kDefaultLearner);
      const std::unique_ptr<BasisLearnerBase> learner = makeLearner(method, info.camera, info.T_base_camera, lc);
      cli::Progress progress("learning (" + method + ")", tb - ta);
      learnFromSequence(seq, ta, tb, 0.0, *learner, [&](int done, int) { progress.update(done); });
      LearnReport report;
      basis = learner->finish("translation learned (" + method + ") from frames " + std::to_string(ta) + "-" +
                                  std::to_string(tb) + " of " + dir + ", analytic rotation",
                              report);
      std::cerr << report.text();
      if (args.has("save-basis"))
      {
        basis.save(args.str("save-basis"));
        cv::imwrite(args.str("save-basis") + ".png", basisPicture(basis, 0.01, 0.01));
        std::ofstream(args.str("save-basis") + ".report.txt") << report.text();
      }
      learned = true;
    }
    else if (args.has("basis"))
    {
      basis = BasisFlowField::load(args.str("basis"));
      if (basis.imageWidth() != info.camera.width || basis.imageHeight() != info.camera.height)
        throw std::invalid_argument("the basis is for another image size");
      // A learned file (or one from depth images) holds the spread of its scene's inverse depth
      // per node: its translation has the scene's scale, and it gets the same defaults as a basis
      // learned with --train-frames. An analytic constant-depth file has none.
      learned = !basis.translation_rel_var.empty();
    }
    else
    {
      const int cols = grid_cols, rows = grid_rows;
      const double depth = args.num("depth", 2.0);
      if (!(depth > 0.0))
        throw std::invalid_argument("--depth must be > 0");
      AnalyticBasisConfig ac;
      ac.dofs = args.str("dof", dof_default);
      const bool on_ground = info.base_on_ground && info.T_base_camera.translation().z() > 0.05;
      ac.translation_model = args.str("translation-model", on_ground ? "ground_plane" : "constant_depth");
      if (ac.translation_model != "constant_depth" && ac.translation_model != "ground_plane")
        throw std::invalid_argument("--translation-model must be constant_depth or ground_plane");
      ac.assumed_depth = depth;
      ac.max_range = args.num("max-range", ac.max_range);
      ac.far_depth = args.num("far-depth", std::max(20.0, ac.max_range));
      ac.grid_cols = cols;
      ac.grid_rows = rows;
      ac.depth_spread = args.num("depth-spread", 2.0);
      ac.ground_spread = args.num("ground-spread", ac.ground_spread);
      if (!(ac.depth_spread >= 0.0) || !(ac.ground_spread >= 0.0))
        throw std::invalid_argument("--depth-spread and --ground-spread must be >= 0");
      basis = makeAnalyticBasis(info.camera, info.T_base_camera, ac, "evaluate");
      ground_plane = ac.translation_model == "ground_plane";
    }
    const double fps = info.fps > 0.0 ? info.fps : args.num("fps", 30.0);
    EstimatorConfig config = args.has("config") ? loadEstimatorConfig(args.str("config")) : EstimatorConfig::forFrameRate(fps, learned);
    MotionBounds bounds;
    bounds.max_speed = args.num("max-speed", bounds.max_speed);
    bounds.max_yaw_rate = args.num("max-yaw-rate", bounds.max_yaw_rate);
    bounds.min_depth = args.num("min-depth", bounds.min_depth);
    if (!(bounds.max_speed > 0.0) || !(bounds.max_yaw_rate > 0.0) || !(bounds.min_depth > 0.0))
      throw std::invalid_argument("--max-speed, --max-yaw-rate and --min-depth must be > 0");
    if (args.has("schedule"))
      config.schedule = parseSchedule(args.str("schedule"));
    else if (!args.has("config"))
      config.schedule = motionBoundSchedule(config.schedule, bounds, info.camera, fps);
    // A metric basis (the ground's scale): the translation prior is the motion's own scale, a
    // fifth of the largest step (on the street's tuning seed at 30 Hz a fifth gave 0.2 % of pairs
    // above 1 deg, a third 4.7 %), not the built-in sets' (a hand-held camera's, or the guard of
    // a constant-depth basis). A --config file's prior is kept as it is.
    if (!args.has("config") && ground_plane)
    {
      config.prior_sigma_translation = std::max(config.prior_sigma_translation, bounds.max_speed / fps / 5.0);
      // The depth feedback's restart test (doc/outdoors.md, "The map's value tested against the
      // start's"): chosen on the street's seeds 1-5, as in config/car_30hz.yaml.
      config.depth_filter_restart_ratio = 0.7;
      // The body's pitch over the road followed for 3 s (doc/outdoors.md, "The body's pitch", and
      // "The pitch's time constant again").
      config.depth_filter_ground_pitch_frames = 3.0 * fps;
      // A car's frame moves the road's points through rows of other depths (doc/outdoors.md,
      // "The warp along the point's path").
      config.warp_integration_steps = 1;
      // The map's prediction from the last frame (the move) is worth little at a car's motion per
      // frame: each pair measures the nodes afresh (doc/outdoors.md, "The map's process noise").
      config.depth_filter_process_noise = 0.5;
      // The far scene's nodes down to 20 km from the 20 m start, as far as no car's parallax
      // tells from infinity (doc/outdoors.md, "The map's process noise").
      config.depth_filter_min_factor = 0.001;
    }

    const Frames frames = readFrames(seq, a, b, dir);
    const std::vector<Pair>& pairs = frames.pairs;
    const int duplicates = frames.duplicates;
    auto cameraPose = [&](int k) { return info.frames[static_cast<size_t>(k)].T_odom_base * info.T_base_camera; };
    std::vector<Eigen::Isometry3d> truth;
    for (const Pair& p : pairs)
      truth.push_back(cameraPose(p.prev).inverse() * cameraPose(p.cur));

    // The package's estimator over the frames, through the per-frame pipeline of the nodelet
    // (motion prior, duplicate frames, time rules). `basisFor`, when set, gives the basis of each
    // pair (null: keep the current one).
    using BasisFor = std::function<const BasisFlowField*(const Pair&)>;
    auto runEstimator = [&](const BasisFlowField& start, const EstimatorConfig& cfg, const BasisFor& basisFor,
                            const Frames& on, MethodRun& run, cli::Progress& progress) {
      EgomotionPipeline pipeline(cfg, PipelineConfig());
      pipeline.setBasis(start);
      run.dofs = start.dofs();
      FramePyramid frame;
      size_t next = 0;  // the pair the next estimate must be
      const int hi = on.lo + static_cast<int>(on.images.size()) - 1;
      for (int k = on.pairs[0].prev; k <= hi; ++k)
      {
        const bool pair_end = next < on.pairs.size() && on.pairs[next].cur == k;
        if (pair_end && basisFor)
          if (const BasisFlowField* b = basisFor(on.pairs[next]))  // outside the timing: the estimate alone
            pipeline.replaceBasis(*b);
        const auto t0 = std::chrono::steady_clock::now();
        buildSchedulePyramid(cfg, on.image(k), frame);
        const PipelineResult out =
            pipeline.process(info.frames[static_cast<size_t>(k)].stamp, frame);
        const auto t1 = std::chrono::steady_clock::now();
        if (!pair_end && (out.outcome == FrameOutcome::Duplicate || k == on.pairs[0].prev))
          continue;
        if (!pair_end || out.outcome != FrameOutcome::Estimated)
          throw std::invalid_argument(std::string("frame ") + std::to_string(k) + ": the per-frame pipeline says '" +
                                      frameOutcomeName(out.outcome) +
                                      "' (its time rules); evaluate frames whose stamps have no gaps or jumps");
        const Pair& p = on.pairs[next++];
        const MotionEstimate& e = out.estimate;
        PairMotion pm;
        const Eigen::Isometry3d T = cameraMotion(e.y, run.dofs, info.T_base_camera);
        pm.ok = true;  // a flagged frame still publishes its (prior) answer
        pm.R = T.linear();
        pm.t = T.translation();
        pm.metric = true;
        pm.support = e.quality.pixels_used;
        run.est.push_back(pm);
        run.valid.push_back(e.valid ? 1 : 0);
        run.ms.push_back(ms(t0, t1));
        FrameResult r;  // for the consistency of the published covariance (NEES)
        r.dt = out.dt;
        r.y = e.y;
        r.information = e.information;
        r.covariance = e.covariance;
        r.truth = relativeMotion(info.frames[static_cast<size_t>(p.prev)].T_odom_base,
                                 info.frames[static_cast<size_t>(p.cur)].T_odom_base);
        r.valid = e.valid;
        r.ms = run.ms.back();
        run.frames.push_back(r);
        progress.update(static_cast<int>(run.est.size()));
      }
    };
    std::map<std::string, MethodRun> runs;
    // --calibrate-frames: each of the package's rows first runs, as configured, over those
    // frames, and its covariance model is fitted to its errors there (as run_sequence
    // --calibrate-into does), then evaluated with it.
    std::unique_ptr<Frames> calibration;
    std::string calibrated_on;
    if (args.has("calibrate-frames"))
    {
      int ca = 0, cb = 0;
      cli::frameRange(args, "calibrate-frames", seq.size(), ca, cb);
      if (!(cb < a || ca > b))
        throw std::invalid_argument("--calibrate-frames " + args.str("calibrate-frames") +
                                    " overlap the evaluated frames " + std::to_string(a) + ":" + std::to_string(b));
      calibration = std::make_unique<Frames>(readFrames(seq, ca, cb, dir + " (calibration)"));
      calibrated_on = "calibrated on frames " + std::to_string(ca) + "-" + std::to_string(cb) + " of " + dir;
    }
    auto calibrated = [&](const EstimatorConfig& c, const std::string& m) {
      BasisFlowField out = basis;
      if (!calibration)
        return out;
      MethodRun cal;
      cli::Progress progress(m + " (calibration)", static_cast<int>(calibration->pairs.size()));
      runEstimator(basis, c, nullptr, *calibration, cal, progress);
      out.covariance_model = calibrateCovariance(cal.frames, cal.dofs, calibrated_on);
      return out;
    };
    for (const std::string& m : methods)
    {
      MethodRun& run = runs[m];
      if (m == "hfr_egomotion" || m == "hfr_fixed_basis")
      {
        // hfr_fixed_basis: the same without depth feedback, the basis as given all along.
        EstimatorConfig c = config;
        if (m == "hfr_fixed_basis")
          c.depth_filter = false;
        cli::Progress progress(m, static_cast<int>(pairs.size()));
        runEstimator(calibrated(c, m), c, nullptr, frames, run, progress);
      }
      else if (m == kTrueDepth)
      {
        cli::Progress progress(m, static_cast<int>(pairs.size()));
        // A reference, not a method: each pair's basis holds the previous frame's ground-truth
        // depth (mean inverse depth per node, and its spread within the node). Against
        // hfr_egomotion it measures what the fixed basis costs.
        EstimatorConfig tc = args.has("config") ? config : EstimatorConfig::forFrameRate(fps, true);
        if (args.has("schedule"))
          tc.schedule = config.schedule;
        tc.depth_filter = false;  // the depth images are the depth
        BasisFlowField pair_basis;
        int without_depth = 0;
        auto forPair = [&](const Pair& p) -> const BasisFlowField* {
          InverseDepthGrid grid(grid_cols, grid_rows, info.camera.width, info.camera.height);
          std::function<double(double, double)> rho;
          try
          {
            grid.add(seq.depth(p.prev));
            rho = grid.field();
          }
          catch (const std::exception&)
          {
            ++without_depth;  // no valid depth in this frame: the last basis (or the main one) again
            return nullptr;
          }
          pair_basis = BasisFlowField::analytic(info.camera, info.T_base_camera, basis.dofs(), grid_cols, grid_rows,
                                                rho, "ground-truth depth of the pair's first frame");
          pair_basis.translation_rel_var = grid.relativeVariance();
          return &pair_basis;
        };
        runEstimator(basis, tc, forPair, frames, run, progress);
        if (without_depth > 0)
          std::cerr << kTrueDepth << ": " << without_depth
                    << " frames without a readable, valid depth image kept the previous basis\n";
      }
      else if (m == "orb_essential" || m == "klt_basis_ls")
      {
        cli::Progress progress(m, static_cast<int>(pairs.size()));
        OrbEssentialBaseline orb(info.camera);
        KltBasisBaseline klt(basis);
        for (const Pair& p : pairs)
        {
          const auto t0 = std::chrono::steady_clock::now();
          run.est.push_back(m == "orb_essential" ? orb.estimate(frames.image(p.prev), frames.image(p.cur))
                                                 : klt.estimate(frames.image(p.prev), frames.image(p.cur)));
          run.ms.push_back(ms(t0, std::chrono::steady_clock::now()));
          run.valid.push_back(run.est.back().ok ? 1 : 0);
          progress.update(static_cast<int>(run.est.size()));
        }
      }
      else
      {
        for (size_t i = 0; i < pairs.size(); ++i)
        {
          PairMotion z;
          z.ok = true;
          z.metric = true;
          run.est.push_back(z);
          run.ms.push_back(0.0);
          run.valid.push_back(1);
        }
      }
    }

    JsonObject jm;
    std::ostringstream nees_lines;
    nees_lines << std::fixed;
    std::cout << std::fixed << std::setprecision(3) << std::left << std::setw(15) << "method" << std::right
              << std::setw(9) << "rot med" << std::setw(9) << "rot mean" << std::setw(9) << "rot rmse" << std::setw(8)
              << ">1deg" << std::setw(9) << "dir med" << std::setw(10) << "t rmse mm" << std::setw(9) << "ms med"
              << "\n";
    for (const std::string& m : methods)
    {
      const MethodRun& run = runs[m];
      const PairScores s = scorePairs(run.est, truth, run.ms, 0.005, m == "zero_motion");
      JsonObject j = toJson(s);
      if (m == "hfr_egomotion" || m == "hfr_fixed_basis" || m == kTrueDepth)
      {
        int flagged = 0;
        for (int v : run.valid)
          flagged += v ? 0 : 1;
        j.set("flagged_frames", flagged);
        // The published covariance against the errors: eᵀΣ⁻¹e / K per valid pair, and e_d²/Σ_dd
        // per DOF, averaged (1 when the covariance is consistent).
        const Summary sm = summarize(run.frames, run.dofs);
        j.set("nees_per_dof_mean", sm.nees_per_dof_mean).set("nees_by_dof", sm.nees_by_dof);
        nees_lines << m << ": NEES per DOF " << std::setprecision(2) << sm.nees_per_dof_mean << " (";
        for (size_t d = 0; d < run.dofs.size(); ++d)
          nees_lines << (d ? " " : "") << dofName(run.dofs[d]) << " " << sm.nees_by_dof[d];
        nees_lines << "; 1 = consistent)\n";
      }
      jm.set(m, j);
      auto fig = [](double v, int w) {
        std::ostringstream o;
        o << std::fixed << std::setprecision(3) << std::setw(w);
        if (v < 0)
          o << "-";
        else
          o << v;
        return o.str();
      };
      std::cout << std::left << std::setw(15) << m << std::right << fig(s.rotation_error_deg_median, 9)
                << fig(s.rotation_error_deg_mean, 9) << fig(s.rotation_error_deg_rmse, 9)
                << fig(s.rotation_fail_fraction, 8) << fig(s.translation_direction_deg_median, 9)
                << fig(s.translation_rmse_mm, 10) << fig(s.ms_per_frame_median, 9) << "\n";
    }
    std::cout << nees_lines.str() << "duplicate frames: " << duplicates << " of " << (b - a + 1) << "\n";

    JsonObject root;
    root.set("methods", jm)
        .set("duplicate_frames", duplicates)
        .set("dataset", dir)
        .set("format", args.str("format", "render"))
        .set("frames", args.str("frames", std::to_string(a) + ":" + std::to_string(b)))
        .set("pairs", static_cast<int>(pairs.size()))
        .set("basis_provenance", basis.provenance)
        .set("dofs", dofNames(basis.dofs()))
        .set("train_frames", args.str("train-frames", ""))
        .set("covariance_model", calibration ? calibrated_on : basis.covariance_model.source)
        .set("schedule", formatSchedule(config.schedule))
        .set("prior_sigma_translation", config.prior_sigma_translation)
        .set("loss", robustLossName(config.loss))
        .set("loss_scale", config.loss_scale)
        .set("gain_compensation", config.gain_compensation ? 1 : 0)
        .set("sigma_intensity", config.sigma_intensity)
        .set("sigma_flow_px", config.sigma_flow_px)
        .set("process_noise_translation", config.process_noise_translation)
        .set("process_noise_rotation", config.process_noise_rotation)
        .set("basis_block_px", config.basis_block_px)
        .set("threads", 1);
    std::ofstream js(args.str("json"));
    root.write(js);
    js << "\n";
    if (!js)
      throw std::runtime_error("cannot write " + args.str("json"));

    if (args.has("pairs-csv"))
    {
      std::ofstream csv(args.str("pairs-csv"));
      csv << "method,frame,stamp,dt,ok,vx,vy,vz,wx,wy,wz,gt_vx,gt_vy,gt_vz,gt_wx,gt_wy,gt_wz,rot_err_deg,"
             "dir_err_deg,metric,px,py,pz,gt_px,gt_py,gt_pz,ms\n"
          << std::setprecision(9);
      const Eigen::Isometry3d& T_bc = info.T_base_camera;
      for (const std::string& m : methods)
      {
        const MethodRun& run = runs[m];
        Eigen::Isometry3d pose = info.frames[static_cast<size_t>(pairs[0].prev)].T_odom_base;
        for (size_t i = 0; i < pairs.size(); ++i)
        {
          const Pair& p = pairs[i];
          const SequenceFrame& f = info.frames[static_cast<size_t>(p.cur)];
          const double dt = f.stamp - info.frames[static_cast<size_t>(p.prev)].stamp;
          const PairMotion& e = run.est[i];
          Eigen::Isometry3d Tc = Eigen::Isometry3d::Identity();
          if (e.ok)
          {
            Tc.linear() = e.R;
            // Directions are scaled to the true distance, for the plots only.
            Tc.translation() = e.metric ? e.t : e.t * truth[i].translation().norm();
          }
          const Eigen::Isometry3d Tb = T_bc * Tc * T_bc.inverse();
          const Eigen::Isometry3d Tg = T_bc * truth[i] * T_bc.inverse();
          pose = pose * Tb;
          const Vector6d v = logSE3(Tb) / dt, g = logSE3(Tg) / dt;
          const Eigen::Vector3d tg = truth[i].translation();
          double dir = -1.0;
          if (tg.norm() >= 0.005 && Tc.translation().norm() > 0.0)
            dir = directionErrorDeg(Tc.translation(), tg);
          csv << m << "," << p.cur << "," << f.stamp << "," << dt << "," << (e.ok ? 1 : 0);
          for (int d = 0; d < 6; ++d)
            csv << "," << v[d];
          for (int d = 0; d < 6; ++d)
            csv << "," << g[d];
          csv << "," << rotationErrorDeg(Tc.linear(), truth[i].linear()) << "," << dir << "," << (e.metric ? 1 : 0)
              << "," << pose.translation().x() << "," << pose.translation().y() << "," << pose.translation().z()
              << "," << f.T_odom_base.translation().x() << "," << f.T_odom_base.translation().y() << ","
              << f.T_odom_base.translation().z() << "," << run.ms[i] << "\n";
        }
      }
      if (!csv)
        throw std::runtime_error("cannot write " + args.str("pairs-csv"));
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "evaluate: " << e.what() << "\n";
    return 1;
  }
}
