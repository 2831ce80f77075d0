// benchmark: per-frame time of the package's core egomotion computation against the methods a
// user would otherwise pick, on the same frames and in one run, single-threaded unless stated.
// Each figure is the median over repeated runs of a frame sequence (with the spread as the
// interquartile range), all measured in this process one after another, so that ratios are
// comparable on a noisy machine. Prints a table; --json FILE writes the same figures.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <numeric>
#include <thread>

#include <opencv2/core/utility.hpp>

#include "benchmark_cloud.h"
#include "cli.h"
#include "hfr_egomotion/depth/depth_pipeline.h"
#include "hfr_egomotion/evaluation/baselines.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/evaluation/evaluation.h"
#include "hfr_egomotion/data/renderer.h"
#include "hfr_egomotion/runtime/simd.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: benchmark [--json FILE] [--frames N] [--repeat R] [--quick]
  --frames N    frames per rendered sequence (default 24)
  --repeat R    passes over the frames per measurement (default 5)
  --quick       fewer frames and passes (a smoke run, not for reporting)
)";

struct Figure
{
  std::string key, what;
  double median = 0.0, q1 = 0.0, q3 = 0.0, mean = 0.0;
  int samples = 0;
};

struct Task
{
  std::string key, what;
  std::function<void(int)> step;   // one frame (k ≥ 1)
  std::function<void()> reset;     // before each pass over the frames, or empty
};

// Times the tasks in rounds: each round runs one pass of every task in turn, so that a drift of
// the machine's speed during the run (these VMs drift) weighs on all of them alike. One untimed
// pass of each first: the first frame of a new object allocates its working memory and touches
// fresh pages, which a per-frame figure must not include.
std::vector<Figure> measureInterleaved(const std::vector<Task>& tasks, int frames, int repeat)
{
  std::vector<std::vector<double>> ms(tasks.size());
  auto pass = [&](size_t t, bool timed) {
    if (tasks[t].reset)
      tasks[t].reset();
    for (int k = 1; k < frames; ++k)
    {
      const auto t0 = std::chrono::steady_clock::now();
      tasks[t].step(k);
      if (timed)
        ms[t].push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  };
  for (size_t t = 0; t < tasks.size(); ++t)
    pass(t, false);
  for (int r = 0; r < repeat; ++r)
    for (size_t t = 0; t < tasks.size(); ++t)
      pass(t, true);
  std::vector<Figure> out;
  for (size_t t = 0; t < tasks.size(); ++t)
  {
    std::vector<double>& m = ms[t];
    std::sort(m.begin(), m.end());
    Figure f;
    f.key = tasks[t].key;
    f.what = tasks[t].what;
    f.samples = static_cast<int>(m.size());
    f.median = m[m.size() / 2];
    f.q1 = m[m.size() / 4];
    f.q3 = m[(3 * m.size()) / 4];
    for (double x : m)
      f.mean += x / static_cast<double>(m.size());
    std::cerr << "  " << std::left << std::setw(44) << f.key << std::right << std::fixed << std::setprecision(3)
              << f.median << " ms\n";
    out.push_back(f);
  }
  return out;
}

Figure measure(const std::string& key, const std::string& what, int frames, int repeat,
               const std::function<void(int)>& step, const std::function<void()>& reset = {})
{
  return measureInterleaved({ Task{ key, what, step, reset } }, frames, repeat).front();
}

struct Frames
{
  RenderConfig config;
  std::vector<cv::Mat> images;
  std::vector<Eigen::Isometry3d> camera_poses;  ///< T_odom_camera (optical)
};

Frames render(int w, int h, double fps, int n, TrajectoryType trajectory = TrajectoryType::SixDof)
{
  Frames f;
  f.config.width = w;
  f.config.height = h;
  f.config.fps = fps;
  f.config.frames = n;
  f.config.trajectory = trajectory;
  f.config.seed = 7;
  const SequenceRenderer r(f.config);
  RenderedFrame rf;
  for (int k = 0; k < n; ++k)
  {
    r.render(k, rf, false);
    f.images.push_back(rf.image.clone());
    f.camera_poses.push_back(rf.T_odom_base * r.baseToCamera());
  }
  return f;
}

std::string joined(const std::vector<std::string>& v)
{
  std::string s;
  for (const std::string& x : v)
    s += (s.empty() ? "" : " ") + x;
  return s;
}

// The analytic constant-depth basis (2 m, 33×33 nodes) every timed method of a sequence uses.
BasisFlowField benchmarkBasis(const Frames& fr, const std::vector<Dof>& dofs)
{
  return BasisFlowField::analytic(fr.config.camera(), fr.config.baseToCamera(), dofs, 33, 33,
                                  constantInverseDepth(2.0), "benchmark");
}

std::string instructionSets()
{
  std::vector<std::string> have;
  const std::pair<int, const char*> features[] = { { CV_CPU_SSE2, "SSE2" },       { CV_CPU_SSE4_2, "SSE4.2" },
                                                   { CV_CPU_AVX, "AVX" },         { CV_CPU_AVX2, "AVX2" },
                                                   { CV_CPU_FMA3, "FMA3" },       { CV_CPU_AVX_512F, "AVX-512F" },
                                                   { CV_CPU_NEON, "NEON" } };
  for (const auto& f : features)
    if (cv::checkHardwareSupport(f.first))
      have.push_back(f.second);
  return joined(have);
}

std::string compiledFor()
{
  std::string s = "x86-64 baseline";
#if defined(__AVX512F__)
  s = "AVX-512F";
#elif defined(__AVX2__)
  s = "AVX2";
#elif defined(__AVX__)
  s = "AVX";
#elif defined(__SSE4_2__)
  s = "SSE4.2";
#elif defined(__ARM_NEON)
  s = "NEON";
#elif defined(__SSE2__)
  s = "SSE2 (x86-64 baseline)";
#endif
  return s;
}

std::string cpuModel()
{
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0)
      return line.substr(line.find(':') + 2);
  return "unknown";
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, { "json", "frames", "repeat" }, { "quick" });
    if (args.help() || !args.positional().empty())
    {
      std::cout << kUsage;
      return args.help() ? 0 : 2;
    }
    const bool quick = args.has("quick");
    const int n = args.integer("frames", quick ? 6 : 24);
    const int repeat = args.integer("repeat", quick ? 1 : 5);
    if (n < 2 || repeat < 1)
      throw std::invalid_argument("--frames must be >= 2 and --repeat >= 1");
    cv::setNumThreads(1);
    const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    std::cerr << "rendering the benchmark frames (512x512 and 1024x1024 at 120 Hz, 640x480 at 30 Hz)\n";
    const Frames f512 = render(512, 512, 120.0, n), f1024 = render(1024, 1024, 120.0, n), f640 = render(640, 480, 30.0, n);
    std::vector<Figure> figs;

    // The core per-frame computation: the pyramid of the new 8-bit frame (from the schedule's
    // finest level on, as the gradient nodelet with ~first_gradient_level builds it), the
    // accumulation passes and the solves (the previous frame's pyramid is reused).
    auto coreTask = [&](const Frames& fr, const std::vector<Dof>& dofs, const EstimatorConfig& cfg,
                        const std::string& key, const std::string& what, int nthreads) {
      // The core's own row-band threads; OpenCV stays single-threaded (the core does not use it).
      EstimatorConfig c = cfg;
      c.threads = nthreads;
      struct State
      {
        State(const BasisFlowField& b, const EstimatorConfig& c) : est(b, c) {}
        EgomotionEstimator est;
        FramePyramid pyr[2];
        int cur = 0;
      };
      auto st = std::make_shared<State>(benchmarkBasis(fr, dofs), c);
      const Frames* f = &fr;
      return Task{ key, what,
                   [st, f, cfg](int k) {
                     FramePyramid& next = st->pyr[1 - st->cur];
                     buildSchedulePyramid(cfg, f->images[static_cast<size_t>(k)], next);
                     (void)st->est.estimate(st->pyr[st->cur], next);
                     st->cur = 1 - st->cur;
                   },
                   [st, f, cfg]() {
                     buildSchedulePyramid(cfg, f->images[0], st->pyr[0]);
                     st->cur = 0;
                   } };
    };
    auto core = [&](const Frames& fr, const std::vector<Dof>& dofs, const EstimatorConfig& cfg, const std::string& key,
                    const std::string& what, int nthreads) {
      const Task t = coreTask(fr, dofs, cfg, key, what, nthreads);
      figs.push_back(measure(t.key, t.what, n, repeat, t.step, t.reset));
    };
    const EstimatorConfig hz120;
    const EstimatorConfig hz30 = EstimatorConfig::forFrameRate(30.0);
    const BasisFlowField basis512 = benchmarkBasis(f512, allDofs());
    auto pairTask = [&](const std::string& key, const std::string& what, auto& method) {
      return Task{ key, what,
                   [&method, &f512](int k) {
                     (void)method.estimate(f512.images[static_cast<size_t>(k - 1)], f512.images[static_cast<size_t>(k)]);
                   },
                   {} };
    };
    DenseFlowBasisBaseline ultrafast(basis512, 0), fast(basis512, 1);
    OrbEssentialBaseline orb(f512.config.camera());
    KltBasisBaseline klt(basis512);
    // The headline figures, interleaved pass by pass: the core (default 120 Hz configuration)
    // and the two baselines its goal is stated against.
    std::cerr << "core estimator (default 120 Hz configuration, schedule " << formatSchedule(hz120.schedule)
              << ") and the baselines, interleaved\n";
    for (const Figure& f : measureInterleaved(
             { coreTask(f512, allDofs(), hz120, "core_512_k6_1thread_ms_median", "core 512x512, K=6, 1 thread", 1),
               pairTask("dense_flow_baseline_ms_median", "DIS ULTRAFAST + least squares of the basis flows", ultrafast),
               pairTask("feature_baseline_ms_median", "ORB (2000) + essential matrix (orb_essential)", orb) },
             n, repeat))
      figs.push_back(f);
    core(f512, pioneerDofs(), hz120, "core_512_k3_1thread_ms_median", "core 512x512, K=3, 1 thread", 1);
    core(f512, allDofs(), hz120, "core_512_k6_allthreads_ms_median", "core 512x512, K=6, all threads", threads);
    core(f1024, allDofs(), hz120, "core_1024_k6_1thread_ms_median", "core 1024x1024, K=6, 1 thread", 1);
    core(f1024, pioneerDofs(), hz120, "core_1024_k3_1thread_ms_median", "core 1024x1024, K=3, 1 thread", 1);
    core(f1024, allDofs(), hz120, "core_1024_k6_allthreads_ms_median", "core 1024x1024, K=6, all threads", threads);
    core(f640, allDofs(), hz30, "core_640x480_evaluation_config_ms_median",
         "core 640x480, K=6, evaluation's 30 Hz set (" + formatSchedule(hz30.schedule) +
             ", Cauchy, gain, depth feedback)",
         1);
    EstimatorConfig hz30_fixed = hz30;
    hz30_fixed.depth_filter = false;
    core(f640, allDofs(), hz30_fixed, "core_640x480_evaluation_config_fixed_basis_ms_median",
         "core 640x480, K=6, the same without depth feedback", 1);
    // Each instruction set the accumulation is built for and this CPU runs (simd.h); the
    // figures above use the default, the widest.
    const std::string default_target = simdTarget();
    for (const std::string& t : availableSimdTargets())
    {
      setSimdTarget(t);
      core(f512, allDofs(), hz120, "core_512_k6_1thread_" + t + "_ms_median", "core 512x512, K=6, 1 thread, " + t, 1);
    }
    setSimdTarget(default_target);

    // The floor: reading the new 8-bit frame and the previous blurred float frame once.
    {
      cv::Mat blurred;
      f512.images[0].convertTo(blurred, CV_32F, 1.0 / 255.0);
      volatile double sink = 0.0;
      figs.push_back(measure("floor_ms_median", "floor: read the 512x512 frame and the previous blurred frame", n,
                             repeat, [&](int k) {
                               sink = sink + cv::sum(f512.images[static_cast<size_t>(k)])[0] + cv::sum(blurred)[0];
                             }));
      // Where the core's time goes: the estimate from two built pyramids alone, and the new
      // frame's grey conversion and pyramid alone.
      {
        EgomotionEstimator est(basis512, hz120);
        std::vector<FramePyramid> pyr(f512.images.size());
        for (size_t k = 0; k < pyr.size(); ++k)
          buildSchedulePyramid(hz120, f512.images[k], pyr[k]);
        figs.push_back(measure("estimate_512_k6_ms_median",
                               "of which: the estimate from the two pyramids (passes, solves)", n, repeat,
                               [&](int k) {
                                 (void)est.estimate(pyr[static_cast<size_t>(k - 1)], pyr[static_cast<size_t>(k)]);
                               }));
      }
      FramePyramid p;
      figs.push_back(measure("pyramid_512_ms_median", "of which: the pyramid of the 512x512 8-bit frame", n, repeat,
                             [&](int k) {
                               buildSchedulePyramid(hz120, f512.images[static_cast<size_t>(k)], p);
                             }));
    }

    // The depth stages at 512x512 (config/depth.yaml: level 1, 256x256), on a corridor drive with
    // its true camera motion: each stage per update (once per reference_gap frames), and all of
    // them per camera frame (mean over the frames: updates and the frames between them).
    std::cerr << "depth stages (config/depth.yaml, 1 thread, 512x512 camera)\n";
    const int depth_frames = std::max(n, 3 * 8 + 1);
    const Frames fd = render(512, 512, 120.0, depth_frames, TrajectoryType::Pioneer);
    const DepthConfig dcfg = loadDepthConfig(HFR_CONFIG_DIR "/depth.yaml");
    {
      const int gap = dcfg.reference_gap, l = dcfg.level;
      const PinholeCamera lcam = fd.config.camera().atLevel(l);
      std::vector<FramePyramid> pyr(fd.images.size());
      std::vector<cv::Mat> img8(fd.images.size());
      for (size_t k = 0; k < pyr.size(); ++k)
      {
        pyr[k].build(fd.images[k], l + 1, l, l);
        toFlowImage(pyr[k].level(l).blurred, img8[k]);
      }
      auto T = [&](int a, int b) { return fd.camera_poses[static_cast<size_t>(a)].inverse() * fd.camera_poses[static_cast<size_t>(b)]; };
      const int updates = (depth_frames - 1) / gap;
      DenseFlow dis(dcfg);
      std::vector<cv::Mat> dense(static_cast<size_t>(updates + 1)), trans(static_cast<size_t>(updates + 1));
      for (int u = 1; u <= updates; ++u)
      {
        dis.compute(img8[static_cast<size_t>(u * gap)], img8[static_cast<size_t>((u - 1) * gap)], dense[static_cast<size_t>(u)]);
        translationalFlow(dense[static_cast<size_t>(u)], pyr[static_cast<size_t>(u * gap)].level(l), lcam,
                          T((u - 1) * gap, u * gap), dcfg, trans[static_cast<size_t>(u)]);
      }
      cv::Mat out;
      InverseDepthMap map(dcfg);
      const Matrix6d cov = Matrix6d::Identity() * 1e-8;
      figs.push_back(measure("depth_flow_ms_median", "depth: dense flow (DIS " + dcfg.dis_preset + ", 256x256), per update",
                             updates + 1, repeat, [&](int u) {
                               dis.compute(img8[static_cast<size_t>(u * gap)], img8[static_cast<size_t>((u - 1) * gap)], out);
                             }));
      Eigen::Isometry3d corrected;
      figs.push_back(measure("depth_subtract_ms_median",
                             "depth: rotation corrected from the flow, rotational flow subtracted, masks, per update",
                             updates + 1, repeat, [&](int u) {
                               translationalFlow(dense[static_cast<size_t>(u)], pyr[static_cast<size_t>(u * gap)].level(l),
                                                 lcam, T((u - 1) * gap, u * gap), dcfg, out, &corrected);
                             }));
      figs.push_back(measure("depth_refine_ms_median",
                             "depth: the flow refined along its epipolar lines (" +
                                 std::to_string(dcfg.epipolar_iterations) + " steps, the rotation's " +
                                 std::to_string(dcfg.epipolar_rotation_iterations) +
                                 " first; a copy of it included), per update",
                             updates + 1, repeat, [&](int u) {
                               trans[static_cast<size_t>(u)].copyTo(out);
                               (void)refineAlongEpipolar(img8[static_cast<size_t>(u * gap)],
                                                         img8[static_cast<size_t>((u - 1) * gap)],
                                                         pyr[static_cast<size_t>(u * gap)].level(l), lcam,
                                                         T((u - 1) * gap, u * gap), dcfg, out, &corrected);
                             }));
      figs.push_back(measure("depth_filter_ms_median", "depth: measurement, move and update of the map, per update",
                             updates + 1, repeat,
                             [&](int u) { (void)map.update(trans[static_cast<size_t>(u)], lcam, T((u - 1) * gap, u * gap), cov); },
                             [&]() { map.reset(); }));
      figs.push_back(measure("depth_image_ms_median", "depth: depth and variance images of the map, per update",
                             updates + 1, repeat, [&](int) {
                               cv::Mat d, v;
                               map.depthImage(d, &v);
                             }));
      // Frame k's true motion from frame k−1, with a small covariance.
      auto frameMotion = [&](int k) {
        RelativeMotion m;
        m.T = T(k - 1, k);
        m.covariance = cov;
        m.dt = 1.0 / 120.0;
        m.frames = 1;
        return m;
      };
      // Everything per camera frame, as the nodelets run it (their 8-bit image, the reference
      // chain, an update every gap frames).
      // All stages per camera frame (median and mean) with `p`; the measurement's time of each
      // update that fused something into `measurement_ms`.
      auto perCameraFrame = [&](DepthPipeline& p, const std::string& key, const std::string& what,
                                std::vector<double>& measurement_ms) {
        Figure all = measure(key + "_ms_median", what + " (median; the mean is the load)", depth_frames, repeat,
                             [&](int k) {
                               const RelativeMotion m = frameMotion(k);
                               const DepthFrameResult r = p.process(k / 120.0, pyr[static_cast<size_t>(k)].level(l), lcam, &m);
                               if (r.measured && r.depth.updated > 0)
                                 measurement_ms.push_back(r.ms_flow);
                             },
                             [&]() {
                               p.reset();
                               (void)p.process(0.0, pyr[0].level(l), lcam, nullptr);
                             });
        figs.push_back(all);
        Figure mean = all;
        mean.key = key + "_mean_ms_median";
        mean.what = what + ", mean (the CPU load at 120 Hz)";
        mean.median = mean.q1 = mean.q3 = all.mean;
        figs.push_back(mean);
        return all;
      };
      DepthPipeline dp(dcfg);
      std::vector<double> flow_ms;
      perCameraFrame(dp, "depth_stages_per_camera_frame", "depth: all stages per camera frame", flow_ms);
      // The cloud of the map after the drive (DepthMapNodelet, lazily: only while subscribed).
      {
        cv::Mat d, v;
        dp.map().depthImage(d, &v);
        size_t points = 0, voxels = 0;
        figs.push_back(measure("depth_cloud_ms_median", "depth: the PCL cloud of the confident pixels, per update",
                               updates + 1, repeat, [&](int) { points = benchmarkCloud(d, v, lcam); }));
        figs.push_back(measure("depth_voxel_cloud_ms_median",
                               "depth: the same and PCL's VoxelGrid (5 cm leaves), per update", updates + 1, repeat,
                               [&](int) { voxels = benchmarkVoxelCloud(d, v, lcam, 0.05f); }));
        std::cerr << "the cloud: " << points << " points, " << voxels << " after the voxel grid\n";
      }
      // The same with config/depth_light.yaml (DIS at finest scale 1 as the preset has it).
      {
        DepthPipeline light(loadDepthConfig(HFR_CONFIG_DIR "/depth_light.yaml"));
        std::vector<double> light_ms;
        perCameraFrame(light, "depth_light_stages_per_camera_frame",
                       "depth, config/depth_light.yaml: all stages per camera frame", light_ms);
      }
      // The same with config/depth_direct.yaml (no dense flow; each pixel matched along its epipolar
      // line from its predicted depth), and its measurement alone per update.
      DepthPipeline direct(loadDepthConfig(HFR_CONFIG_DIR "/depth_direct.yaml"));
      std::vector<double> direct_ms;
      const Figure direct_all = perCameraFrame(direct, "depth_direct_stages_per_camera_frame",
                                               "depth, direct: all stages per camera frame", direct_ms);
      if (!direct_ms.empty())
      {
        Figure m = direct_all;
        std::sort(direct_ms.begin(), direct_ms.end());
        m.key = "depth_direct_measurement_ms_median";
        m.what = "depth, direct: the measurement of a map with depths, per update";
        m.median = direct_ms[direct_ms.size() / 2];
        m.q1 = direct_ms[direct_ms.size() / 4];
        m.q3 = direct_ms[direct_ms.size() * 3 / 4];
        m.mean = std::accumulate(direct_ms.begin(), direct_ms.end(), 0.0) / static_cast<double>(direct_ms.size());
        figs.push_back(m);
      }
    }

    // The other alternatives, single-threaded, with the evaluation's parameters, at 512x512.
    std::cerr << "other alternatives (1 thread, 512x512)\n";
    for (const Task& t : { pairTask("dense_flow_fast_baseline_ms_median", "DIS FAST + least squares of the basis flows",
                                    fast),
                           pairTask("klt_baseline_ms_median", "KLT (1000) + least squares of the basis flows", klt) })
      figs.push_back(measure(t.key, t.what, n, repeat, t.step, t.reset));

    auto get = [&](const std::string& key) {
      for (const Figure& f : figs)
        if (f.key == key)
          return f.median;
      return 0.0;
    };
    const double c = get("core_512_k6_1thread_ms_median");
    std::cout << "CPU: " << cpuModel() << "; " << threads << " hardware threads\n"
              << "instruction sets this CPU has: " << instructionSets() << "; the core is compiled for "
              << compiledFor() << ", its per-frame kernels also for: " << joined(availableSimdTargets())
              << "; in use: " << simdTarget() << "\n"
              << n << " frames x " << repeat << " passes per figure; ms per frame, median [interquartile range]\n\n";
    std::cout << std::left << std::setw(70) << "what" << std::right << std::setw(9) << "median" << std::setw(20)
              << "IQR" << std::setw(16) << "core_512_k6 /" << "\n";
    for (const Figure& f : figs)
    {
      std::ostringstream iqr;
      iqr << std::fixed << std::setprecision(3) << "[" << f.q1 << ", " << f.q3 << "]";
      std::cout << std::left << std::setw(70) << f.what << std::right << std::fixed << std::setprecision(3)
                << std::setw(9) << f.median << std::setw(20) << iqr.str() << std::setw(15) << std::setprecision(2)
                << c / f.median << "x\n";
    }
    const double ratio_dense = get("dense_flow_baseline_ms_median") / c, ratio_orb = get("feature_baseline_ms_median") / c;
    const double depth_mean = get("depth_stages_per_camera_frame_mean_ms_median"),
                 chain_k3 = get("core_512_k3_1thread_ms_median");
    // The core estimate and the depth stages per camera frame (ms) as a share of one core at 120 Hz.
    const auto chainPercent = [&](double depth_ms) { return 100.0 * (chain_k3 + depth_ms) * 120.0 / 1000.0; };
    std::cout << "\nchain with depth at 120 Hz, 512x512 (core K=3 + depth stages per camera frame): "
              << std::setprecision(3) << chain_k3 << " + " << depth_mean << " ms = " << std::setprecision(1)
              << chainPercent(depth_mean) << "% of one core (the core estimate and the depth "
              << "stages only; the nodelets' own work is in scripts/demo's figure)\n";
    const double light_mean = get("depth_light_stages_per_camera_frame_mean_ms_median"),
                 direct_mean = get("depth_direct_stages_per_camera_frame_mean_ms_median");
    for (const auto& variant : { std::make_pair("config/depth_light.yaml", light_mean),
                                 std::make_pair("config/depth_direct.yaml", direct_mean) })
      std::cout << "the same with " << variant.first << ": " << std::setprecision(3) << chain_k3 << " + "
                << variant.second << " ms = " << std::setprecision(1)
                << chainPercent(variant.second) << "% of one core\n";
    std::cout << "\ncore 512x512 K=6, one thread: " << std::setprecision(3) << c << " ms; "
              << std::setprecision(1) << ratio_dense << "x faster than DIS ULTRAFAST + fit, " << ratio_orb
              << "x faster than ORB + essential matrix, " << c / get("floor_ms_median") << "x the floor\n";

    if (args.has("json"))
    {
      JsonObject j;
      for (const Figure& f : figs)
      {
        j.set(f.key, f.median);
        std::string base = f.key.substr(0, f.key.size() - std::string("_median").size());
        j.set(base + "_q1", f.q1).set(base + "_q3", f.q3);
      }
      j.set("core_vs_dense_flow_baseline_speedup", ratio_dense)
          .set("core_vs_feature_baseline_speedup", ratio_orb)
          .set("core_vs_floor_ratio", c / get("floor_ms_median"))
          .set("cpu", cpuModel())
          .set("instruction_sets_available", instructionSets())
          .set("core_compiled_for", compiledFor())
          .set("accumulation_simd_targets", joined(availableSimdTargets()))
          .set("accumulation_simd_in_use", simdTarget())
          .set("hardware_threads", threads)
          .set("frames", n)
          .set("repeat", repeat)
          .set("schedule_120hz", formatSchedule(hz120.schedule))
          .set("chain_with_depth_120hz_percent_of_one_core", chainPercent(depth_mean))
          .set("chain_with_light_depth_120hz_percent_of_one_core", chainPercent(light_mean))
          .set("chain_with_direct_depth_120hz_percent_of_one_core", chainPercent(direct_mean));
      std::ofstream js(args.str("json"));
      j.write(js);
      js << "\n";
      if (!js)
        throw std::runtime_error("cannot write " + args.str("json"));
      std::cout << "figures: " << args.str("json") << "\n";
    }
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "benchmark: " << e.what() << "\n";
    return 1;
  }
}
