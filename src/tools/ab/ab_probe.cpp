// The probe of scripts/ab_compare: built once against each of the two libraries being compared
// and loaded into one process with dlmopen (src/tools/ab/ab_host.cpp). It times, on rendered 512×512
// frames in the default 120 Hz configuration (K = 6), one pass over the frames of: the unwarped
// and the warped moment accumulation at level 1 (internal API), their combination, the estimate
// from two built pyramids, and the pyramid of a new 8-bit frame.
#include <chrono>
#include <memory>
#include <vector>

// The same source builds against revisions before the layered layout (one flat include folder,
// src/core) and after it (include/hfr_egomotion/<layer>/, src/runtime).
#if __has_include("hfr_egomotion/runtime/estimator.h")
#include "hfr_egomotion/data/renderer.h"
#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/gradients.h"
#else
#include "hfr_egomotion/basis_flow.h"
#include "hfr_egomotion/estimator.h"
#include "hfr_egomotion/gradients.h"
#include "hfr_egomotion/renderer.h"
#endif
#include "moment_accumulation.h"

using namespace hfr_egomotion;

namespace
{
struct Probe
{
  RenderConfig rc;
  std::unique_ptr<BasisFlowField> basis;
  std::unique_ptr<EgomotionEstimator> est;
  std::vector<cv::Mat> images;
  std::vector<FramePyramid> pyr;
  detail::MomentLayout layout;
  std::vector<detail::MomentScratch> scratch;
  std::vector<float> np;
  std::vector<double> work;
  FramePyramid next;
};
Probe* probe = nullptr;

// The configuration's basis blocks, where the revision has them (EstimatorConfig::basis_block_px
// and the three-argument MomentLayout::build); else the bilinear layout.
template <typename L, typename C>
auto buildLayout(L& layout, const BasisFlowField& basis, const C& config, int) -> decltype(config.basis_block_px, void())
{
  layout.build(basis, 1, config.basis_block_px);
}
template <typename L, typename C>
void buildLayout(L& layout, const BasisFlowField& basis, const C&, long)
{
  layout.build(basis, 1);
}
}  // namespace

extern "C" int ab_parts()
{
  return 5;
}

extern "C" const char* ab_name(int what)
{
  static const char* const names[] = { "unwarped pass", "warped pass", "combination", "estimate", "pyramid" };
  return names[what];
}

extern "C" void ab_setup()
{
  probe = new Probe;
  Probe& p = *probe;
  p.rc.width = p.rc.height = 512;
  p.rc.fps = 120.0;
  p.rc.frames = 12;
  p.rc.trajectory = TrajectoryType::SixDof;
  p.rc.seed = 7;
  const SequenceRenderer renderer(p.rc);
  RenderedFrame f;
  p.basis.reset(new BasisFlowField(BasisFlowField::analytic(p.rc.camera(), p.rc.baseToCamera(), allDofs(), 33, 33,
                                                            constantInverseDepth(2.0), "ab")));
  const EstimatorConfig config;
  p.est.reset(new EgomotionEstimator(*p.basis, config));
  p.pyr.resize(static_cast<size_t>(p.rc.frames));
  for (int k = 0; k < p.rc.frames; ++k)
  {
    renderer.render(k, f, false);
    p.images.push_back(f.image.clone());
    cv::Mat gray;
    toGrayFloat(f.image, PixelEncoding::Mono8, gray);
    p.pyr[static_cast<size_t>(k)].build(gray, config.pyramidLevels(), config.finestLevel());
  }
  buildLayout(p.layout, *p.basis, config, 0);
  p.scratch.resize(1);
  p.scratch[0].resize(p.layout);
}

// Milliseconds per frame for one pass over the frames.
extern "C" double ab_run(int what)
{
  Probe& p = *probe;
  const EstimatorConfig config;
  const float y[6] = { 0.002f, -0.001f, 0.003f, 0.001f, -0.002f, 0.0015f };  // a warp of about a pixel
  const int trans[3] = { 0, 1, 2 };
  double H[21], b[6], Hg[6], Ho[6];
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k < p.rc.frames; ++k)
  {
    const FramePyramid &a = p.pyr[static_cast<size_t>(k - 1)], &c = p.pyr[static_cast<size_t>(k)];
    if (what <= 1)
    {
      const detail::MomentInput in{ &a.level(1), &c.level(1), &p.layout, nullptr, 0.25f, 0.0004f, 1.5e-5f, 2, 2,
                                    p.layout.h - 2, y, trans, 3, RobustLoss::L2, 0.1f, nullptr, what == 1, false,
                                    1.f, 0.f };
      detail::accumulateMoments(in, p.scratch[0]);
    }
    else if (what == 2)
      detail::combineMoments(p.layout, p.scratch, 1, false, H, b, Hg, Ho, p.np, p.work);
    else if (what == 3)
      (void)p.est->estimate(a, c);
    else
      p.next.build(p.images[static_cast<size_t>(k)], config.pyramidLevels(), config.finestLevel(),
                   config.finestLevel());
  }
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
         (p.rc.frames - 1);
}
